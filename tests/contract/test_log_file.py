"""The recording's layout and reader (contract/log_file.py): topics, schemas, gap tracking, and
reading files cut anywhere, or written by other MCAP writers."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.writer import Writer

from contract.log_file import (
    WIRE_CLASSES,
    CycleGaps,
    Gap,
    LogReader,
    NotMcapError,
    decode_wire,
    finished_recording,
    is_json_topic,
    json_cycle,
    schema_text,
    topic_kind,
    topic_of,
    wire_class_of,
)
from contract.wire import InputBatch, InputFrame, OutputFrame, PlantState, Telemetry
from tests.recording_samples import output_frame, sample_recording


def test_topics_lose_the_prefix_and_are_classified():
    assert topic_of("lab/rig2/ecat/in/3", "lab/rig2") == "ecat/in/3"
    assert topic_of("other/ecat/out", "lab") == "other/ecat/out"
    assert topic_kind("ecat/in/3").wire_class is InputFrame
    assert topic_kind("ecat/inputs/1").wire_class is InputBatch
    assert topic_kind("plant/state").wire_class is PlantState
    assert topic_kind("telemetry/master").wire_class is Telemetry
    assert topic_kind("ecat/out").every_cycle and not topic_kind("telemetry/master").every_cycle
    assert topic_kind("ecat/in/x") is None and topic_kind("telemetry/new") is None
    assert is_json_topic("events") and is_json_topic("faults/slave/2")
    assert is_json_topic("recorder/events") and not is_json_topic("ecat/out")


def test_every_published_wire_class_has_a_schema_naming_its_version():
    for wire_class in WIRE_CLASSES.values():
        text = schema_text(wire_class).decode()
        assert text.startswith(f"{wire_class.__name__}: hil wire version 1")


def test_a_message_s_header_names_its_class_and_garbage_names_none():
    assert wire_class_of(output_frame(3)) is OutputFrame
    assert wire_class_of(b"HX") is None
    assert wire_class_of(b"HX\x02" + output_frame(3)[3:]) is None  # another wire version


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=200))
def test_no_bytes_make_decoding_raise(payload):
    for wire_class in WIRE_CLASSES.values():
        decode_wire(wire_class, payload)
    json_cycle(payload)


def test_json_cycle_takes_only_a_non_negative_integer_cycle():
    assert json_cycle(b'{"cycle": 5}') == ({"cycle": 5}, 5)
    assert json_cycle(b'{"cycle": true}')[1] is None
    assert json_cycle(b'{"cycle": -1}')[1] is None
    assert json_cycle(b"[1]") == (None, None)
    assert json_cycle(b"\xff") == (None, None)


def test_gaps_are_found_between_consecutive_messages():
    gaps = CycleGaps(keep=2)
    found = [gaps.add(c) for c in (10, 11, 13, 14, 14, 12, 20, 30)]
    assert found == [None, None, Gap(11, 13), None, None, None, Gap(14, 20), Gap(20, 30)]
    summary = gaps.summary()
    assert (summary.first_cycle, summary.last_cycle) == (10, 30)
    assert summary.gaps == 3 and summary.missing_cycles == 1 + 5 + 9
    assert summary.out_of_order == 2  # 14 again, then 12
    assert summary.first_gaps == (Gap(11, 13), Gap(14, 20))
    assert Gap(11, 13).to_dict() == {
        "after_cycle": 11,
        "next_cycle": 13,
        "first_missing": 12,
        "last_missing": 12,
        "missing": 1,
    }


def test_no_message_no_cycles():
    summary = CycleGaps().summary()
    assert summary.first_cycle is None and summary.gaps == 0


def read_all(path):
    reader = LogReader(path)
    messages = list(reader.messages())
    return reader, messages


def test_a_clean_file_is_read_to_its_footer(tmp_path):
    path = tmp_path / "run.mcap"
    sample_recording(path, cycles=20)
    reader, messages = read_all(path)
    assert reader.ending.clean and reader.ending.bytes_read == reader.ending.file_bytes
    frames = [m for m in messages if m.channel.topic == "ecat/out"]
    assert len(frames) == 20 and frames[4].data == output_frame(4)
    assert frames[4].publish_time_ns == 4_000_000
    assert frames[0].channel.schema_name == "OutputFrame"
    assert reader.metadata["rig"]["seed"] == "7"
    assert reader.metadata["recording"]["stop_reason"] == "test over"
    # The summary section repeats the channels: they are not counted twice.
    assert len({m.channel.channel_id for m in messages}) == len(reader.channels)


def test_a_file_cut_anywhere_gives_the_records_before_the_cut_and_says_so(tmp_path):
    path = tmp_path / "run.mcap"
    sample_recording(path, cycles=20)
    data = path.read_bytes()
    _, complete = read_all(path)
    cut_path = tmp_path / "cut.mcap"
    previous = 0
    for size in range(0, len(data), 11):
        cut_path.write_bytes(data[:size])
        reader, messages = read_all(cut_path)
        assert not reader.ending.clean, size
        assert reader.ending.detail
        assert reader.ending.bytes_read <= size
        # What is read is exactly a prefix of the whole, growing with the cut.
        assert [m.data for m in messages] == [m.data for m in complete[: len(messages)]]
        assert len(messages) >= previous
        previous = len(messages)
    assert previous == len(complete)  # cut inside the summary: every message is there


def test_a_file_cut_inside_the_opening_magic_is_cut_short_not_foreign(tmp_path):
    path = tmp_path / "cut.mcap"
    path.write_bytes(b"\x89MC")
    reader, messages = read_all(path)
    assert messages == [] and not reader.ending.clean
    assert "magic" in reader.ending.detail


def test_a_file_that_is_not_mcap_is_refused(tmp_path):
    path = tmp_path / "result.json"
    path.write_text('{"law": "idc"}')
    with pytest.raises(NotMcapError, match="not an MCAP file"):
        read_all(path)
    with pytest.raises(NotMcapError, match="cannot read"):
        read_all(tmp_path / "missing.mcap")


def test_a_record_claiming_more_bytes_than_the_file_holds_ends_the_reading(tmp_path):
    path = tmp_path / "run.mcap"
    sample_recording(path, cycles=5)
    data = bytearray(path.read_bytes())
    data[8 + 1 : 8 + 9] = (2**40).to_bytes(8, "little")  # the header record's length
    path.write_bytes(bytes(data))
    reader, messages = read_all(path)
    assert messages == [] and "cut inside a record" in reader.ending.detail


def test_a_chunked_compressed_file_from_another_writer_is_read(tmp_path):
    path = tmp_path / "chunked.mcap"
    with path.open("wb") as stream:
        writer = Writer(stream)  # the mcap package's defaults: zstd chunks, indexes
        writer.start()
        schema = writer.register_schema("OutputFrame", "hil-wire", b"x")
        channel = writer.register_channel("ecat/out", "hil-wire", schema)
        for cycle in range(50):
            writer.add_message(channel, 1000 + cycle, output_frame(cycle), cycle * 1_000_000)
        writer.finish()
    reader, messages = read_all(path)
    assert reader.ending.clean
    assert [m.data for m in messages] == [output_frame(c) for c in range(50)]
    assert messages[0].channel.schema_name == "OutputFrame"


def test_a_finished_recording_is_known_by_its_end_alone(tmp_path):
    path = tmp_path / "run.mcap"
    sample_recording(path, cycles=20)
    assert finished_recording(path) == "test over"


def test_a_recording_cut_anywhere_or_missing_is_not_finished(tmp_path):
    path = tmp_path / "run.mcap"
    sample_recording(path, cycles=20)
    data = path.read_bytes()
    cut_path = tmp_path / "cut.mcap"
    for size in [*range(0, len(data), 7), len(data) - 1]:
        cut_path.write_bytes(data[:size])
        assert finished_recording(cut_path) is None, size
    assert finished_recording(tmp_path / "absent.mcap") is None


def test_a_file_with_a_footer_but_no_recording_metadata_is_not_finished(tmp_path):
    path = tmp_path / "other.mcap"
    with path.open("wb") as stream:
        writer = Writer(stream)
        writer.start()
        writer.add_metadata("rig", {"seed": "1"})
        writer.finish()
    assert finished_recording(path) is None
