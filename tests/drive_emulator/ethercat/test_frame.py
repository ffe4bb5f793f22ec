"""EtherCAT frames and datagrams (drive_emulator/ethercat/frame.py): what a built frame
parses into, every malformed frame refused with FrameError, the VLAN tag, and the reply.

The layout is ETG.1000.4's, as SOEM sends it:
EtherType 0x88A4; EtherCAT header bits 0..10 length, 12..15 type 1; datagram cmd u8, idx u8,
ADP u16, ADO u16, len u16 (bits 0..10 length, 14 circulating, 15 more follow), IRQ u16,
data, WKC u16.
"""

from __future__ import annotations

import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from contract.errors import WireError
from drive_emulator.ethercat.frame import Command, Frame, FrameError, build_frame

MASTER_MAC = b"\x01\x01\x01\x01\x01\x01"
ETHERNET = 14
MORE_FOLLOW = 0x8000
CIRCULATING = 0x4000

DATAGRAMS = [
    (Command.FPRD, 3, 0x1001, 0x0130, bytes(6)),
    (Command.LRW, 3, 0x0000, 0x0000, bytes(range(40))),
    (Command.FRMW, 3, 0x1001, 0x0910, bytes(8)),
]


def datagram_starts(raw: bytes) -> list[int]:
    """Byte offsets of each datagram header, walked by hand from the length fields."""
    starts, position = [], ETHERNET + 2
    while True:
        starts.append(position)
        length_field = struct.unpack_from("<H", raw, position + 6)[0]
        position += 10 + (length_field & 0x07FF) + 2
        if not length_field & MORE_FOLLOW:
            return starts


def test_command_values_are_the_standards() -> None:
    names = ["NOP", "APRD", "APWR", "APRW", "FPRD", "FPWR", "FPRW", "BRD", "BWR", "BRW"]
    names += ["LRD", "LWR", "LRW", "ARMW", "FRMW"]
    assert {command.name: int(command) for command in Command} == {
        name: value for value, name in enumerate(names)
    }


def test_built_frame_has_the_soem_headers() -> None:
    raw = build_frame(DATAGRAMS, MASTER_MAC)
    assert raw[:6] == b"\xff" * 6
    assert raw[6:12] == MASTER_MAC
    assert struct.unpack_from(">H", raw, 12)[0] == 0x88A4
    header = struct.unpack_from("<H", raw, ETHERNET)[0]
    assert header >> 12 == 1
    assert header & 0x07FF == sum(10 + len(data) + 2 for *_, data in DATAGRAMS)
    assert len(raw) == ETHERNET + 2 + (header & 0x07FF)


def test_built_frame_sets_more_follow_on_all_but_the_last_datagram() -> None:
    raw = build_frame(DATAGRAMS, MASTER_MAC)
    starts = datagram_starts(raw)
    assert len(starts) == 3
    fields = [struct.unpack_from("<H", raw, start + 6)[0] for start in starts]
    assert [bool(field & MORE_FOLLOW) for field in fields] == [True, True, False]
    assert [field & 0x07FF for field in fields] == [len(data) for *_, data in DATAGRAMS]


def test_built_frame_parses_into_its_datagrams() -> None:
    raw = build_frame(DATAGRAMS, MASTER_MAC)
    frame = Frame(raw)
    assert len(frame.datagrams) == 3
    for datagram, (command, index, adp, ado, data), start in zip(
        frame.datagrams, DATAGRAMS, datagram_starts(raw), strict=True
    ):
        assert datagram.command is command
        assert datagram.index == index
        assert datagram.position == adp
        assert datagram.offset == ado
        assert bytes(datagram.data) == data
        assert datagram.working_counter == 0
        assert datagram.start == start


def test_working_counter_is_parsed() -> None:
    raw = bytearray(build_frame([(Command.BRD, 0, 0, 0, bytes(2))], MASTER_MAC))
    struct.pack_into("<H", raw, ETHERNET + 2 + 10 + 2, 0x0102)
    assert Frame(bytes(raw)).datagrams[0].working_counter == 0x0102


def test_logical_address_is_adp_low_and_ado_high() -> None:
    raw = build_frame([(Command.LRW, 0, 0x5678, 0x1234, bytes(4))], MASTER_MAC)
    assert Frame(raw).datagrams[0].logical_address == 0x12345678


def test_empty_datagram_parses() -> None:
    frame = Frame(build_frame([(Command.NOP, 9, 0, 0, b"")], MASTER_MAC))
    assert [bytes(d.data) for d in frame.datagrams] == [b""]


def test_padding_after_the_datagrams_is_ignored() -> None:
    raw = build_frame([(Command.BRD, 0, 0, 0x0130, bytes(2))], MASTER_MAC)
    padded = raw.ljust(60, b"\0")
    frame = Frame(padded)
    assert len(frame.datagrams) == 1
    assert bytes(frame.datagrams[0].data) == bytes(2)
    assert len(frame.reply()) == 60


def test_frame_error_is_a_wire_error() -> None:
    assert issubclass(FrameError, WireError)


# ------------------------------------------------------------------ malformed frames


def good() -> bytearray:
    return bytearray(build_frame(DATAGRAMS, MASTER_MAC))


def short() -> bytes:
    return bytes(good()[:15])


def wrong_ethertype() -> bytes:
    raw = good()
    raw[12:14] = b"\x08\x00"
    return bytes(raw)


def wrong_ecat_type() -> bytes:
    raw = good()
    header = struct.unpack_from("<H", raw, ETHERNET)[0]
    struct.pack_into("<H", raw, ETHERNET, header & 0x0FFF | 4 << 12)
    return bytes(raw)


def header_length_past_the_end() -> bytes:
    raw = good()
    header = struct.unpack_from("<H", raw, ETHERNET)[0]
    struct.pack_into("<H", raw, ETHERNET, header + 1)
    return bytes(raw)


def datagram_past_the_end() -> bytes:
    raw = good()
    last = datagram_starts(raw)[-1]
    field = struct.unpack_from("<H", raw, last + 6)[0]
    struct.pack_into("<H", raw, last + 6, field + 1)
    return bytes(raw)


def datagram_header_past_the_end() -> bytes:
    raw = bytearray(build_frame([(Command.BRD, 0, 0, 0, bytes(2))], MASTER_MAC))
    struct.pack_into("<H", raw, ETHERNET, 1 << 12 | 8)  # fewer bytes than one header
    return bytes(raw)


def more_follow_on_the_last_datagram() -> bytes:
    raw = good()
    last = datagram_starts(raw)[-1]
    field = struct.unpack_from("<H", raw, last + 6)[0]
    struct.pack_into("<H", raw, last + 6, field | MORE_FOLLOW)
    return bytes(raw)


def unknown_command() -> bytes:
    raw = good()
    raw[datagram_starts(raw)[1]] = 15
    return bytes(raw)


def command_255() -> bytes:
    raw = good()
    raw[datagram_starts(raw)[0]] = 0xFF
    return bytes(raw)


def circulating() -> bytes:
    raw = good()
    first = datagram_starts(raw)[0]
    field = struct.unpack_from("<H", raw, first + 6)[0]
    struct.pack_into("<H", raw, first + 6, field | CIRCULATING)
    return bytes(raw)


def vlan_of_another_protocol() -> bytes:
    raw = good()
    return bytes(raw[:12] + b"\x81\x00\x00\x05\x08\x00" + raw[14:])


def vlan_cut_short() -> bytes:
    return bytes(good()[:12]) + b"\x81\x00\x00\x05\x88"


MALFORMED = [
    short,
    wrong_ethertype,
    wrong_ecat_type,
    header_length_past_the_end,
    datagram_past_the_end,
    datagram_header_past_the_end,
    more_follow_on_the_last_datagram,
    unknown_command,
    command_255,
    circulating,
    vlan_of_another_protocol,
    vlan_cut_short,
]


@pytest.mark.parametrize("make", MALFORMED, ids=lambda make: make.__name__)
def test_malformed_frame_raises_frame_error(make) -> None:
    with pytest.raises(FrameError):
        Frame(make())


def test_empty_bytes_raise_frame_error() -> None:
    with pytest.raises(FrameError):
        Frame(b"")


def test_the_good_frame_of_the_malformed_cases_parses() -> None:
    assert len(Frame(bytes(good())).datagrams) == 3


# ------------------------------------------------------------------------- VLAN


def test_vlan_tag_is_accepted() -> None:
    raw = build_frame(DATAGRAMS, MASTER_MAC)
    tagged = raw[:12] + b"\x81\x00\x20\x07" + raw[12:]
    frame = Frame(tagged)
    assert [(d.command, d.position, d.offset, bytes(d.data)) for d in frame.datagrams] == [
        (command, adp, ado, data) for command, _index, adp, ado, data in DATAGRAMS
    ]
    reply = frame.reply()
    assert reply[12:16] == b"\x81\x00\x20\x07"
    assert reply[16:] == tagged[16:]


# ------------------------------------------------------------------------ replies


def test_reply_marks_the_source_mac_locally_administered() -> None:
    raw = build_frame(DATAGRAMS, MASTER_MAC)
    reply = Frame(raw).reply()
    assert reply[6] == MASTER_MAC[0] | 0x02
    assert reply[:6] == raw[:6]
    assert reply[7:] == raw[7:]


def test_reply_keeps_command_and_index_of_every_datagram() -> None:
    raw = build_frame(DATAGRAMS, MASTER_MAC)
    frame = Frame(raw)
    for datagram in frame.datagrams:
        datagram.data[:] = b"\xaa" * len(datagram.data)
        datagram.working_counter = 7
        frame.store(datagram)
    reply = frame.reply()
    for start, (command, index, *_rest) in zip(datagram_starts(raw), DATAGRAMS, strict=True):
        assert reply[start] == command
        assert reply[start + 1] == index


def test_store_writes_data_working_counter_and_position_in_place() -> None:
    raw = build_frame(
        [(Command.APRD, 5, 0xFFFE, 0x0010, bytes(2)), (Command.BRD, 5, 0, 0, bytes(2))],
        MASTER_MAC,
    )
    frame = Frame(raw)
    first = frame.datagrams[0]
    first.position = 0x0004
    first.data[:] = b"\x01\x10"
    first.working_counter = 1
    frame.store(first)
    reply = frame.reply()
    start = first.start
    assert struct.unpack_from("<H", reply, start + 2)[0] == 0x0004
    assert struct.unpack_from("<H", reply, start + 4)[0] == 0x0010
    assert reply[start + 10 : start + 12] == b"\x01\x10"
    assert struct.unpack_from("<H", reply, start + 12)[0] == 1
    second = frame.datagrams[1].start
    assert reply[second:] == raw[second:]
    assert len(reply) == len(raw)


# ---------------------------------------------------------------------- properties

datagram_tuples = st.tuples(
    st.sampled_from(list(Command)),
    st.integers(0, 255),
    st.integers(0, 0xFFFF),
    st.integers(0, 0xFFFF),
    st.binary(max_size=120),
)


@settings(max_examples=100)
@given(st.lists(datagram_tuples, min_size=1, max_size=6))
def test_any_built_frame_parses_back(datagrams) -> None:
    frame = Frame(build_frame(datagrams, MASTER_MAC))
    assert [
        (d.command, d.index, d.position, d.offset, bytes(d.data), d.working_counter)
        for d in frame.datagrams
    ] == [(*datagram, 0) for datagram in datagrams]


@settings(max_examples=200)
@given(st.binary(max_size=200))
def test_arbitrary_bytes_parse_or_raise_frame_error(raw) -> None:
    try:
        frame = Frame(raw)
    except FrameError:
        return
    assert frame.datagrams
    assert len(frame.reply()) == len(raw)


@settings(max_examples=100)
@given(st.lists(datagram_tuples, min_size=1, max_size=4), st.data())
def test_truncated_frames_raise_frame_error(datagrams, data) -> None:
    raw = build_frame(datagrams, MASTER_MAC)
    cut = data.draw(st.integers(0, len(raw) - 1))
    with pytest.raises(FrameError):
        Frame(raw[:cut])
