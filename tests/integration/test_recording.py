"""Recording a real rig (``--record``) and reading it back (``hil log``): every bus cycle's
messages, the configuration, a clean end; a recorder killed mid-run leaves the run going
and a truncated but readable file; a drive killed mid-run shows as its token going."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import pytest

from contract.log_file import NotMcapError
from hil.log import summarize
from tests.integration.conftest import assert_nothing_left

pytestmark = pytest.mark.integration

SLAVES = 6


def hil_log(*arguments: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "hil.cli", "log", *arguments],
        capture_output=True,
        text=True,
        timeout=120,
    )


def recorded_cycles(path) -> int:
    """The last master frame's cycle in a file being written (0 before there is one)."""
    try:
        return summarize(path).last_cycle or 0
    except NotMcapError:  # not created yet
        return 0


def test_a_recorded_run_has_every_cycle_s_messages_and_exports_to_csv(rig, tmp_path):
    path = tmp_path / "run.mcap"
    assert rig.run("--duration", "2", "--seed", "7", "--record", str(path)) == 0, rig.output()
    result = rig.result()
    bus_cycles = result["bus_cycles"]

    completed = hil_log(str(path), "--json")
    assert completed.returncode == 0, completed.stdout + completed.stderr
    report = json.loads(completed.stdout)
    assert report["clean_end"] and report["problems"] == []
    assert report["configuration"]["seed"] == 7
    assert report["configuration"]["mode"] == "lockstep"
    assert report["configuration"]["config"]["seed"] == 7
    assert report["configuration"]["config"]["duration_s"] == 2.0
    # The master's frames of every bus cycle, none missing.
    assert report["master_frames"]["cycles"] == bus_cycles
    channels = report["channels"]
    frames = channels["ecat/out"]
    assert frames["messages"] == bus_cycles and frames["gaps"] == 0 and frames["malformed"] == 0
    for slave in range(1, SLAVES + 1):
        inputs = channels[f"ecat/in/{slave}"]
        assert inputs["messages"] == bus_cycles and inputs["gaps"] == 0, inputs
        assert channels[f"plant/cmd/{slave}"]["gaps"] == 0
    states = channels["plant/state"]
    assert states["gaps"] == 0 and states["first_cycle"] == frames["first_cycle"]
    assert states["last_cycle"] >= frames["last_cycle"]
    assert channels["telemetry/master"]["messages"] > 0
    assert report["gaps"] == 0 and report["malformed"] == 0 and report["dropped"] == 0
    kinds = {(e["source"], e["kind"]) for e in report["events"]}
    assert ("recorder", "token_appeared") in kinds
    assert ("recorder", "token_disappeared") in kinds  # the master's, at the end
    assert report["errors"] == []

    completed = hil_log(str(path), "--csv", str(tmp_path / "csv"), "--json")
    assert completed.returncode == 0
    rows = json.loads(completed.stdout)["csv_rows"]
    assert rows["ecat_out.csv"] == bus_cycles
    assert rows["ecat_in.csv"] == SLAVES * bus_cycles
    assert rows["plant_state.csv"] == states["messages"]
    assert rows["telemetry.csv"] == channels["telemetry/master"]["messages"]
    assert rows["events.csv"] == len(report["events"])
    lines = (tmp_path / "csv" / "ecat_out.csv").read_text().splitlines()
    assert len(lines) == 1 + bus_cycles and lines[1].startswith(f"{frames['first_cycle']},")
    assert_nothing_left(rig)


def test_a_recorder_killed_mid_run_leaves_the_run_going_and_a_readable_file(rig, tmp_path):
    path = tmp_path / "run.mcap"
    rig.start("run", "--duration", "5", "--record", str(path))
    rig.wait_for(lambda: recorded_cycles(path) > 300, 60, "the recording to pass cycle 300")
    os.kill(rig.pid_of("-m recorder"), signal.SIGKILL)
    # The run goes on to its end; the command says the recording was lost.
    assert rig.wait(120) == 1, rig.output()
    result = rig.result()
    assert result["error"] is None and result["cycles"] == 5001
    assert "the recorder exited with -9" in rig.output()

    completed = hil_log(str(path))
    assert completed.returncode == 1, completed.stdout + completed.stderr
    assert "truncated (no footer):" in completed.stdout
    summary = summarize(path)
    assert not summary.clean_end and summary.configuration["seed"] == 0
    assert 300 < summary.last_cycle < result["bus_cycles"]
    frames = next(c for c in summary.channels if c.topic == "ecat/out")
    assert frames.gaps == 0 and frames.messages == summary.cycles
    assert_nothing_left(rig)


def test_a_drive_killed_mid_run_shows_as_its_token_going_at_a_cycle(rig, tmp_path):
    path = tmp_path / "run.mcap"
    rig.start("run", "--duration", "30", "--record", str(path))
    rig.wait_for(lambda: recorded_cycles(path) > 300, 60, "the recording to pass cycle 300")
    os.kill(rig.pid_of("--slave 3"), signal.SIGKILL)
    assert rig.wait(120) != 0
    assert "ecat/alive/3" in rig.result()["error"]

    completed = hil_log(str(path), "--json")
    assert completed.returncode == 1
    report = json.loads(completed.stdout)
    assert report["clean_end"], report["ending"]
    lost = [e for e in report["events"] if e["kind"] == "peer_lost"]
    assert [e["text"] for e in lost] == ["ecat/alive/3 disappeared while the master ran"]
    assert isinstance(lost[0]["cycle"], int) and lost[0]["cycle"] > 300
    assert lost[0] in report["errors"]
    last_input = report["channels"]["ecat/in/3"]["last_cycle"]
    assert last_input <= lost[0]["cycle"] <= report["master_frames"]["last_cycle"]
    assert_nothing_left(rig)
