"""The recording's writer: the MCAP layout read back with the mcap package's own reader,
gaps, malformed messages, token changes, drops, and flushing."""

from __future__ import annotations

import json
import time

from mcap.reader import make_reader

from contract.wire import WIRE_VERSION, OutputFrame
from hil.log import summarize
from recorder.log_writer import LogWriter
from recorder.message_queue import DropCount, TokenChange
from tests.recording_samples import (
    CYCLE_S,
    PREFIX,
    key,
    master_event,
    new_writer,
    output_frame,
    plant_state,
    sample_recording,
    write_run,
)


def read_back(path):
    with path.open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        messages = [
            (channel.topic, message)
            for _, channel, message in reader.iter_messages(log_time_order=False)
        ]
    return summary, metadata, messages


def test_a_clean_recording_is_a_valid_mcap_file_laid_out_as_documented(tmp_path):
    path = tmp_path / "run.mcap"
    sample_recording(path, cycles=30)
    summary, metadata, messages = read_back(path)
    channels = {c.topic: c for c in summary.channels.values()}
    schemas = {s.id: s for s in summary.schemas.values()}
    assert {"ecat/out", "ecat/in/1", "ecat/in/6", "plant/cmd/3", "plant/state"} <= set(channels)
    assert "telemetry/master" in channels and "events" in channels
    frames = channels["ecat/out"]
    assert frames.message_encoding == "hil-wire"
    schema = schemas[frames.schema_id]
    assert schema.name == "OutputFrame" and schema.encoding == "hil-wire"
    assert f"wire version {WIRE_VERSION}" in schema.data.decode()
    assert "slave_count" in schema.data.decode()  # the class's documented layout
    assert schemas[channels["ecat/in/2"].schema_id].name == "InputFrame"
    events = channels["events"]
    assert events.message_encoding == "json" and events.schema_id == 0
    assert summary.statistics.channel_message_counts[frames.id] == 30
    # publish_time is the cycle's bus time; log_time the receive time.
    frame_messages = [m for topic, m in messages if topic == "ecat/out"]
    assert [m.publish_time for m in frame_messages] == [c * 1_000_000 for c in range(30)]
    assert all(m.log_time > 1_700_000_000_000_000_000 for m in frame_messages)
    assert frame_messages[7].data == output_frame(7)
    assert metadata["rig"]["seed"] == "7" and metadata["rig"]["mode"] == "lockstep"
    assert json.loads(metadata["rig"]["config"]) == {"law": "idc", "seed": 7}
    recording = metadata["recording"]
    assert recording["stop_reason"] == "test over" and recording["dropped"] == "0"
    assert json.loads(recording["messages"])["ecat/out"] == 30
    assert json.loads(recording["gaps"])["ecat/in/4"] == {"gaps": 0, "missing": 0}


def test_a_missing_cycle_is_counted_and_recorded_on_the_gaps_channel(tmp_path):
    path = tmp_path / "run.mcap"
    writer, _ = new_writer(path)
    write_run(writer, range(20), skip={"ecat/out": {5}, "ecat/in/3": {8, 9, 10}})
    counts = writer.counts()
    assert counts.gaps["ecat/out"] == {"gaps": 1, "missing": 1}
    assert counts.gaps["ecat/in/3"] == {"gaps": 1, "missing": 3}
    assert counts.gaps["ecat/in/2"] == {"gaps": 0, "missing": 0}
    assert "telemetry/master" not in counts.gaps  # decimated: no gaps to look for
    writer.finish("done")
    _, _, messages = read_back(path)
    gaps = [json.loads(m.data) for topic, m in messages if topic == "recorder/gaps"]
    assert {"topic": "ecat/out", "after_cycle": 4, "next_cycle": 6} in [
        {k: g[k] for k in ("topic", "after_cycle", "next_cycle")} for g in gaps
    ]
    in3 = next(g for g in gaps if g["topic"] == "ecat/in/3")
    assert (in3["first_missing"], in3["last_missing"], in3["missing"]) == (8, 10, 3)


def test_a_message_with_a_bad_header_is_recorded_raw_and_counted_without_a_cycle(tmp_path):
    path = tmp_path / "run.mcap"
    writer, _ = new_writer(path)
    other_version = output_frame(1)[:2] + bytes([WIRE_VERSION + 1]) + output_frame(1)[3:]
    writer.write_message(key("ecat/out"), output_frame(0), 10)
    writer.write_message(key("ecat/out"), b"garbage", 11)
    writer.write_message(key("ecat/out"), other_version, 12)
    writer.write_message(key("ecat/out"), plant_state(1), 13)  # another type
    writer.write_message(key("ecat/out"), output_frame(1), 14)
    writer.write_message(key("events"), b"{not json", 15)
    counts = writer.counts()
    assert counts.malformed == {"ecat/out": 3, "events": 1}
    assert counts.gaps["ecat/out"] == {"gaps": 0, "missing": 0}  # garbage is no cycle
    writer.finish("done")
    _, _, messages = read_back(path)
    raw = [m for topic, m in messages if topic == "ecat/out"]
    assert [m.data for m in raw][1] == b"garbage"
    assert raw[1].publish_time == raw[1].log_time == 11


def test_the_recorder_checks_headers_only_and_hil_log_every_field(tmp_path):
    path = tmp_path / "run.mcap"
    writer, _ = new_writer(path)
    writer.write_message(key("ecat/out"), output_frame(0), 10)
    writer.write_message(key("ecat/out"), output_frame(1)[:-1], 11)  # one byte short
    assert writer.counts().malformed == {}  # the header is right: cheap on the receive path
    writer.finish("done")
    frames = next(c for c in summarize(path).channels if c.topic == "ecat/out")
    assert (frames.messages, frames.malformed) == (2, 1)


def test_a_first_message_of_garbage_does_not_change_a_known_topic_s_schema(tmp_path):
    path = tmp_path / "run.mcap"
    writer, _ = new_writer(path)
    writer.write_message(key("ecat/out"), b"\x00" * 40, 1)
    writer.write_message(key("telemetry/other"), output_frame(3), 2)  # unknown: from the header
    writer.write_message(key("telemetry/unknown"), b"zz", 3)  # unknown, no header: no schema
    writer.finish("done")
    summary, _, _ = read_back(path)
    channels = {c.topic: c for c in summary.channels.values()}
    assert summary.schemas[channels["ecat/out"].schema_id].name == "OutputFrame"
    assert summary.schemas[channels["telemetry/other"].schema_id].name == "OutputFrame"
    assert channels["telemetry/unknown"].schema_id == 0


def test_a_cycle_too_large_for_a_publish_time_falls_back_to_the_receive_time(tmp_path):
    path = tmp_path / "run.mcap"
    writer, _ = new_writer(path)
    huge = OutputFrame(2**63, 0, output_frame_outputs()).encode()
    writer.write_message(key("ecat/out"), huge, 77)
    writer.finish("done")
    _, _, messages = read_back(path)
    assert [m.publish_time for topic, m in messages if topic == "ecat/out"] == [77]


def output_frame_outputs():
    return OutputFrame.decode(output_frame(0)).outputs


def test_token_changes_are_events_dated_by_the_latest_master_frame(tmp_path):
    path = tmp_path / "run.mcap"
    writer, _ = new_writer(path)
    write_run(writer, range(10))  # the master's token appears first
    writer.write(TokenChange(key("ecat/alive/3"), False, 5))
    writer.write_message(key("ecat/out"), output_frame(10), 6)
    writer.write(TokenChange(key("master/alive"), False, 7))
    writer.write(TokenChange(key("plant/alive"), False, 8))
    writer.finish("done")
    _, _, messages = read_back(path)
    events = [json.loads(m.data) for topic, m in messages if topic == "recorder/events"]
    kinds = [(e["kind"], e["key"], e["cycle"]) for e in events]
    assert kinds == [
        ("token_appeared", "master/alive", None),
        ("peer_lost", "ecat/alive/3", 9),  # gone while the master ran
        ("token_disappeared", "master/alive", 10),
        ("token_disappeared", "plant/alive", 10),  # after the master: a normal stop
    ]
    assert events[1]["source"] == "recorder" and events[1]["time_s"] == 9 * CYCLE_S


def test_drops_become_an_event_only_when_there_are_new_ones(tmp_path):
    path = tmp_path / "run.mcap"
    writer, _ = new_writer(path)
    writer.note_drops(DropCount(0, {}), 1)
    writer.note_drops(DropCount(4, {"rig/ecat/out": 4}), 2)
    writer.note_drops(DropCount(4, {"rig/ecat/out": 4}), 3)
    writer.note_drops(DropCount(9, {"rig/ecat/out": 9}), 4)
    counts = writer.finish("done")
    assert counts.dropped.total == 9
    _, metadata, messages = read_back(path)
    events = [json.loads(m.data) for topic, m in messages if topic == "recorder/events"]
    assert [e["dropped_total"] for e in events] == [4, 9]
    assert all(e["kind"] == "recorder_drop" for e in events)
    assert metadata["recording"]["dropped"] == "9"
    assert json.loads(metadata["recording"]["dropped_by_key"]) == {"rig/ecat/out": 9}


def test_records_reach_the_file_within_the_flush_period(tmp_path):
    path = tmp_path / "run.mcap"
    stream = path.open("wb")
    writer = LogWriter(stream, PREFIX, CYCLE_S, flush_period_s=0.05)
    size = path.stat().st_size
    writer.write_message(key("ecat/out"), output_frame(0), 1)
    writer.flush_if_due()
    time.sleep(0.06)
    writer.write_message(key("ecat/out"), output_frame(1), 2)
    writer.flush_if_due()
    assert path.stat().st_size > size + 2 * len(output_frame(0))  # on disk, not buffered
    writer.finish("done")
    assert stream.closed


def test_json_messages_with_a_cycle_get_its_publish_time(tmp_path):
    path = tmp_path / "run.mcap"
    writer, _ = new_writer(path)
    writer.write_message(key("events"), master_event(1234, "phase", "RUNNING"), 99)
    writer.write_message(key("faults/slave/3"), b'{"target": "slave 3", "active": []}', 100)
    writer.finish("done")
    _, _, messages = read_back(path)
    times = {topic: m.publish_time for topic, m in messages}
    assert times == {"events": 1234 * 1_000_000, "faults/slave/3": 100}
