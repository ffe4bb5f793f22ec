"""``hil log`` (hil/log.py): the summary of a recording, its CSV export, truncated files,
and the exit status."""

from __future__ import annotations

import csv
import json

import pytest

from hil.cli import main as hil_main
from hil.log import CSV_FILES, summarize
from recorder.message_queue import TokenChange
from tests.recording_samples import key, master_event, new_writer, sample_recording, write_run


def rows(path):
    with path.open(newline="") as stream:
        return list(csv.reader(stream))


def test_a_clean_recording_s_summary(tmp_path):
    path = tmp_path / "run.mcap"
    sample_recording(path, cycles=40)
    summary = summarize(path)
    assert summary.clean_end and summary.problems() == []
    assert (summary.first_cycle, summary.last_cycle, summary.cycles) == (0, 39, 40)
    assert summary.duration_s == pytest.approx(0.040)
    assert summary.configuration["seed"] == 7 and summary.configuration["cycle_s"] == 1e-3
    assert summary.configuration["config"] == {"law": "idc", "seed": 7}
    channels = {c.topic: c for c in summary.channels}
    assert channels["ecat/out"].messages == 40 and channels["ecat/out"].gaps == 0
    assert channels["ecat/in/5"].schema == "InputFrame"
    assert channels["telemetry/master"].messages == 4 and channels["telemetry/master"].gaps is None
    assert [(e.cycle, e.source, e.kind, e.text) for e in summary.events] == [
        (None, "recorder", "token_appeared", "master/alive appeared"),
        (39, "master", "phase", "STOPPED"),
    ]
    assert summary.errors == ()
    text = summary.text()
    assert "ended cleanly (stopped: test over)" in text
    assert "master frames 0..39: 40 cycles" in text
    assert "a complete log of a clean run" in text


def test_gaps_errors_and_fault_announcements_are_reported(tmp_path):
    path = tmp_path / "run.mcap"
    writer, _ = new_writer(path)
    skip = {"ecat/in/2": {10, 11}, "plant/state": set(range(20, 30)) | {40}}
    write_run(writer, range(50), skip=skip)
    writer.write_message(
        key("faults/slave/3"),
        b'{"target": "slave 3", "cycle": 12, "active": ["frame_loss probability=0.2"]}',
        1,
    )
    writer.write_message(key("events"), master_event(45, "error", "safety stop: drive 3"), 2)
    writer.write(TokenChange(key("ecat/alive/3"), False, 3))
    writer.finish("done")
    summary = summarize(path)
    channels = {c.topic: c for c in summary.channels}
    assert channels["ecat/in/2"].gaps == 1 and channels["ecat/in/2"].missing_cycles == 2
    assert [g.to_dict()["first_missing"] for g in channels["plant/state"].first_gaps] == [20, 40]
    assert channels["plant/state"].missing_cycles == 11
    fault = next(e for e in summary.events if e.kind == "faults")
    assert (fault.cycle, fault.source) == (12, "slave 3")
    assert "frame_loss probability=0.2" in fault.text
    assert [(e.kind, e.cycle) for e in summary.errors] == [("error", 45), ("peer_lost", 49)]
    problems = summary.problems()
    assert "2 error event(s)" in problems and "3 gap(s)" in problems
    text = summary.text()
    assert "ecat/in/2: 1 gap(s), 2 cycle(s) missing: 10..11" in text
    assert "plant/state: 2 gap(s), 11 cycle(s) missing: 20..29, 40" in text


def test_the_csv_export_has_a_row_per_frame_input_state_telemetry_and_event(tmp_path):
    path = tmp_path / "run.mcap"
    sample_recording(path, cycles=25)
    out = tmp_path / "csv"
    summary = summarize(path, out)
    assert sorted(p.name for p in out.iterdir()) == sorted(CSV_FILES)
    assert summary.csv_rows == {
        "ecat_out.csv": 25,
        "ecat_in.csv": 25 * 6,
        "plant_state.csv": 25,
        "telemetry.csv": 3,
        "events.csv": 2,
    }
    frames = rows(out / "ecat_out.csv")
    assert frames[0][:3] == ["cycle", "controlword_1", "target_torque_per_mille_1"]
    assert len(frames[0]) == 1 + 2 * 6 and frames[1][:3] == ["0", "15", "10"]
    inputs = rows(out / "ecat_in.csv")
    assert inputs[0] == [
        "cycle",
        "slave",
        "statusword",
        "position_counts",
        "torque_per_mille",
        "error_code",
        "working_counter",
        "sync0_offset_ns",
    ]
    assert inputs[1 + 6 * 3 + 2] == ["3", "3", str(0x1237), "3003", "-5", "0", "1", "120"]
    states = rows(out / "plant_state.csv")
    assert states[0][:2] == ["cycle", "q1_rad"] and "qd6_rad_s" in states[0]
    assert states[0][-1] == "tau6_nm" and len(states[1]) == 1 + 18
    assert rows(out / "telemetry.csv")[1][2] == "RUNNING"
    assert rows(out / "events.csv")[2][:4] == ["24", "0.024", "master", "phase"]


def test_batched_inputs_are_exported_one_row_per_slave(tmp_path):
    path = tmp_path / "run.mcap"
    writer, _ = new_writer(path)
    write_run(writer, range(10), batched=True)
    writer.finish("done")
    out = tmp_path / "csv"
    summary = summarize(path, out)
    channels = {c.topic: c for c in summary.channels}
    assert channels["ecat/inputs/1"].schema == "InputBatch" and channels["ecat/inputs/1"].gaps == 0
    assert summary.csv_rows["ecat_in.csv"] == 60
    assert [r[1] for r in rows(out / "ecat_in.csv")[1:7]] == ["1", "2", "3", "4", "5", "6"]


@pytest.mark.parametrize("fraction", [0.05, 0.3, 0.5, 0.77, 0.99])
def test_a_truncated_recording_is_summarized_up_to_the_cut(tmp_path, fraction):
    whole = tmp_path / "run.mcap"
    sample_recording(whole, cycles=200)
    data = whole.read_bytes()
    path = tmp_path / "cut.mcap"
    path.write_bytes(data[: int(len(data) * fraction)])
    summary = summarize(path, tmp_path / "csv")
    assert not summary.clean_end
    assert summary.ending.startswith(
        f"truncated (no footer): {summary.messages} messages read up to cycle {summary.last_cycle}"
    )
    assert summary.ending in summary.problems()
    assert summary.configuration["seed"] == 7  # the metadata comes first
    assert 0 < summary.last_cycle < 200
    assert summary.csv_rows["ecat_out.csv"] == summary.cycles
    assert sum(c.gaps for c in summary.channels if c.gaps is not None) == 0


def test_exit_status_and_output(tmp_path, capsys):
    clean = tmp_path / "clean.mcap"
    sample_recording(clean, cycles=10)
    assert hil_main(["log", str(clean)]) == 0
    assert "a complete log of a clean run" in capsys.readouterr().out

    assert hil_main(["log", str(clean), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["clean_end"] and not report["truncated"] and report["gaps"] == 0
    assert report["master_frames"] == {"first_cycle": 0, "last_cycle": 9, "cycles": 10}
    assert report["channels"]["ecat/out"]["messages"] == 10
    assert report["configuration"]["seed"] == 7

    cut = tmp_path / "cut.mcap"
    cut.write_bytes(clean.read_bytes()[:-100])
    assert hil_main(["log", str(cut)]) == 1
    assert "truncated (no footer)" in capsys.readouterr().out

    other = tmp_path / "result.json"
    other.write_text("{}")
    assert hil_main(["log", str(other), "--csv", str(tmp_path / "csv")]) == 2
    assert "not an MCAP file" in capsys.readouterr().err
    assert not (tmp_path / "csv").exists()  # nothing exported from a foreign file
