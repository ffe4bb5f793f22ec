"""The CoE mailbox server (drive_emulator/ethercat/mailbox.py), message by message.

Requests are built as SOEM builds them (wire reference §5: mailbox header length,
address, channel, type | counter << 4; CoE header service << 12; SDO command, index,
subindex, 4 bytes) and padded to the mailbox, since the ESC hands over all of SM0. Replies
are read as SOEM reads them: expedited size 4 − ((cmd >> 2) & 3), normal upload size at
12..15, segments of length − 3 bytes (less the unused count when that is 7), aborts with
command 0x80, service 2 and the CiA 301 code at 12.
"""

from __future__ import annotations

import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from drive_emulator.drive import DEVICE_NAME, DEVICE_TYPE, Drive, DriveConfig
from drive_emulator.ethercat.mailbox import MailboxServer
from drive_emulator.object_dictionary import DataType, ObjectDictionary, SdoAbort
from tests.drive_emulator.ethercat.master import (
    coe_request,
    decode,
    download_request,
    upload_request,
)

MAILBOX = 128
SDO_RESPONSE, SDO_REQUEST = 3, 2
COE, ERROR = 3, 0

# CiA 301 abort codes, written out from the standard.
NO_OBJECT = 0x06020000
NO_SUBINDEX = 0x06090011
READ_ONLY = 0x06010002
VALUE_TOO_HIGH = 0x06090031
DEVICE_STATE = 0x08000022
TOGGLE_BIT = 0x05030000
UNSUPPORTED_ACCESS = 0x06010000
COMMAND_SPECIFIER = 0x05040001
OUT_OF_MEMORY = 0x05040005

# ETG.1000.4 mailbox error details.
UNSUPPORTED_PROTOCOL = 0x0002
SERVICE_NOT_SUPPORTED = 0x0004
SIZE_TOO_SHORT = 0x0006
INVALID_SIZE = 0x0008

LONG_TEXT = "".join(chr(ord("A") + number % 26) for number in range(150))


class Store:
    def __init__(self, value: int = 0) -> None:
        self.value = value

    def set(self, value: int) -> SdoAbort:
        self.value = value
        return SdoAbort.OK


def dictionary() -> tuple[ObjectDictionary, dict[int, Store]]:
    od = ObjectDictionary()
    stores = {0x2000: Store(), 0x2001: Store(), 0x2002: Store()}
    od.add_writable(
        0x2000, 0, "u8", DataType.UNSIGNED8, lambda: stores[0x2000].value, stores[0x2000].set
    )
    od.add_writable(
        0x2001,
        0,
        "u16",
        DataType.UNSIGNED16,
        lambda: stores[0x2001].value,
        stores[0x2001].set,
        maximum=1000,
    )
    od.add_writable(
        0x2002, 0, "u32", DataType.UNSIGNED32, lambda: stores[0x2002].value, stores[0x2002].set
    )
    od.constant(0x2003, 0, "long text", DataType.VISIBLE_STRING, LONG_TEXT)
    od.constant(0x2004, 0, "constant", DataType.UNSIGNED16, 0x1234)
    return od, stores


def drive_server(mailbox_size: int = MAILBOX, allowed: bool = True) -> MailboxServer:
    return MailboxServer(Drive(DriveConfig(slave=1)).od, mailbox_size, lambda: allowed)


def padded(message: bytes, size: int = MAILBOX) -> bytes:
    return message.ljust(size, b"\0")


def ask(server: MailboxServer, message: bytes):
    reply = server.handle(padded(message, server.mailbox_size))
    assert reply is not None
    assert len(reply) <= server.mailbox_size
    return decode(reply)


def sdo(command: int, index: int = 0, subindex: int = 0, payload: bytes = bytes(4)) -> bytes:
    return coe_request(struct.pack("<BHB", command, index, subindex) + payload)


def segment_payload(reply) -> bytes:
    """The data of an upload segment response, as ecx_SDOread takes it."""
    size = reply.length - 3
    if size == 7:
        size -= (reply.command >> 1) & 7
    return reply.sdo[1 : 1 + size]


# ---------------------------------------------------------------------- uploads


@pytest.mark.parametrize(
    ("index", "subindex", "command", "value"),
    [
        (0x1018, 0, 0x4F, b"\x04"),
        (0x1C12, 1, 0x4B, struct.pack("<H", 0x1600)),
        (0x1000, 0, 0x43, struct.pack("<I", DEVICE_TYPE)),
    ],
    ids=["1 byte", "2 bytes", "4 bytes"],
)
def test_expedited_upload_declares_the_true_size(index, subindex, command, value) -> None:
    reply = ask(drive_server(), upload_request(index, subindex))
    assert reply.kind == COE
    assert reply.service == SDO_RESPONSE
    assert reply.length == 10
    assert reply.command == command
    assert reply.command & 0x02  # expedited
    assert reply.index == (index, subindex)
    size = 4 - ((reply.command >> 2) & 3)
    assert size == len(value)
    assert reply.sdo[4 : 4 + size] == value


def test_sync_manager_type_count_uploads_into_one_byte() -> None:
    reply = ask(drive_server(), upload_request(0x1C00, 0))
    assert reply.command == 0x4F
    assert reply.sdo[4] == 4


def test_normal_upload_of_the_device_name() -> None:
    reply = ask(drive_server(), upload_request(0x1008, 0))
    name = DEVICE_NAME.encode("ascii")
    assert reply.service == SDO_RESPONSE
    assert reply.command == 0x41
    assert reply.index == (0x1008, 0)
    assert struct.unpack_from("<I", reply.sdo, 4)[0] == len(name)
    assert reply.length == 10 + len(name)
    assert reply.sdo[8 : 8 + len(name)] == name


def test_empty_string_uploads_as_a_normal_transfer_of_size_0() -> None:
    od = ObjectDictionary()
    od.constant(0x2000, 0, "empty", DataType.VISIBLE_STRING, "")
    reply = ask(MailboxServer(od, MAILBOX, lambda: True), upload_request(0x2000, 0))
    assert reply.service == SDO_RESPONSE
    assert reply.command == 0x41  # expedited cannot say 0 bytes: 4 − ((cmd >> 2) & 3) ≥ 1
    assert struct.unpack_from("<I", reply.sdo, 4)[0] == 0
    assert reply.length == 10


def segmented_upload(server: MailboxServer, index: int) -> tuple[bytes, list, int]:
    """Initiate and segments until the last: (data, the segment replies, announced size)."""
    first = ask(server, upload_request(index, 0))
    assert first.command == 0x41
    total = struct.unpack_from("<I", first.sdo, 4)[0]
    data = bytearray(first.sdo[8 : first.length - 2])
    replies, toggle = [], 0
    for _ in range(100):
        reply = ask(server, sdo(0x60 | toggle))
        replies.append(reply)
        assert reply.service == SDO_RESPONSE
        assert reply.command & 0xE0 == 0
        assert reply.command & 0x10 == toggle
        data += segment_payload(reply)
        toggle ^= 0x10
        if reply.command & 0x01:
            return bytes(data), replies, total
    raise AssertionError("no last segment")


@pytest.mark.parametrize("text", [LONG_TEXT, DEVICE_NAME], ids=["150 bytes", "0x1008"])
def test_segmented_upload_reassembles_the_whole_string(text) -> None:
    od, _stores = dictionary()
    od.constant(0x2005, 0, "device name", DataType.VISIBLE_STRING, DEVICE_NAME)
    server = MailboxServer(od, 32, lambda: True)
    data, replies, total = segmented_upload(server, 0x2003 if text == LONG_TEXT else 0x2005)
    assert data == text.encode("ascii")
    assert total == len(text)
    assert [reply.command & 0x01 for reply in replies] == [0] * (len(replies) - 1) + [1]


def test_segmented_upload_toggles_alternate() -> None:
    od, _stores = dictionary()
    server = MailboxServer(od, 32, lambda: True)
    _data, replies, _total = segmented_upload(server, 0x2003)
    assert len(replies) >= 3
    assert [reply.command & 0x10 for reply in replies] == [
        0x10 * (number % 2) for number in range(len(replies))
    ]


def test_segmented_upload_of_the_drive_name_with_a_small_mailbox() -> None:
    data, replies, _total = segmented_upload(drive_server(32), 0x1008)
    assert data == DEVICE_NAME.encode("ascii")
    assert replies[-1].command & 0x01


def test_upload_segment_with_the_wrong_toggle_aborts() -> None:
    od, _stores = dictionary()
    server = MailboxServer(od, 32, lambda: True)
    ask(server, upload_request(0x2003, 0))
    reply = ask(server, sdo(0x70))
    assert reply.service == SDO_REQUEST
    assert reply.command == 0x80
    assert reply.abort_code == TOGGLE_BIT


def test_upload_segment_without_a_transfer_aborts() -> None:
    reply = ask(drive_server(), sdo(0x60))
    assert reply.command == 0x80
    assert reply.abort_code == COMMAND_SPECIFIER


def test_abort_from_the_master_ends_the_transfer_without_a_reply() -> None:
    od, _stores = dictionary()
    server = MailboxServer(od, 32, lambda: True)
    ask(server, upload_request(0x2003, 0))
    assert server.handle(padded(sdo(0x80, 0x2003, 0, struct.pack("<I", 0x08000000)), 32)) is None
    reply = ask(server, sdo(0x60))
    assert reply.command == 0x80
    assert reply.abort_code == COMMAND_SPECIFIER


# -------------------------------------------------------------------- downloads


@pytest.mark.parametrize(
    ("index", "data", "command"),
    [
        (0x2000, b"\x7f", 0x2F),
        (0x2001, struct.pack("<H", 999), 0x2B),
        (0x2002, struct.pack("<I", 0xDEADBEEF), 0x23),
    ],
    ids=["1 byte", "2 bytes", "4 bytes"],
)
def test_expedited_download(index, data, command) -> None:
    od, stores = dictionary()
    server = MailboxServer(od, MAILBOX, lambda: True)
    message = download_request(index, 0, data)
    assert message[8] == command
    reply = ask(server, message)
    assert reply.service == SDO_RESPONSE
    assert reply.command == 0x60
    assert reply.index == (index, 0)
    assert stores[index].value == int.from_bytes(data, "little")


def test_expedited_download_of_the_drive_max_torque() -> None:
    drive = Drive(DriveConfig(slave=1))
    server = MailboxServer(drive.od, MAILBOX, lambda: True)
    reply = ask(server, download_request(0x6072, 0, struct.pack("<H", 500)))
    assert reply.command == 0x60
    assert reply.index == (0x6072, 0)
    assert drive.od.upload(0x6072, 0) == (SdoAbort.OK, struct.pack("<H", 500))


def test_normal_download() -> None:
    od, stores = dictionary()
    server = MailboxServer(od, MAILBOX, lambda: True)
    reply = ask(server, sdo(0x21, 0x2002, 0, struct.pack("<I", 4) + struct.pack("<I", 0x01020304)))
    assert reply.service == SDO_RESPONSE
    assert reply.command == 0x60
    assert reply.index == (0x2002, 0)
    assert stores[0x2002].value == 0x01020304


def download_segment(toggle: int, data: bytes, last: bool) -> bytes:
    command = toggle | (7 - len(data)) << 1 | int(last)
    return coe_request(bytes([command]) + data.ljust(7, b"\0"))


def test_segmented_download() -> None:
    od, stores = dictionary()
    server = MailboxServer(od, MAILBOX, lambda: True)
    initiate = ask(server, sdo(0x21, 0x2002, 0, struct.pack("<I", 4)))
    assert initiate.service == SDO_RESPONSE
    assert initiate.command == 0x60
    assert initiate.index == (0x2002, 0)
    first = ask(server, download_segment(0x00, b"\x04\x03", last=False))
    assert first.command & 0xE0 == 0x20
    assert first.command & 0x10 == 0x00
    assert stores[0x2002].value == 0
    second = ask(server, download_segment(0x10, b"\x02\x01", last=True))
    assert second.command & 0xE0 == 0x20
    assert second.command & 0x10 == 0x10
    assert stores[0x2002].value == 0x01020304


def test_segmented_download_of_seven_byte_segments() -> None:
    od, stores = dictionary()
    server = MailboxServer(od, MAILBOX, lambda: True)
    ask(server, sdo(0x21, 0x2001, 0, struct.pack("<I", 2)))
    reply = ask(server, download_segment(0x00, struct.pack("<H", 321), last=True))
    assert reply.command & 0xE0 == 0x20
    assert stores[0x2001].value == 321


def test_download_segment_with_the_wrong_toggle_aborts() -> None:
    od, stores = dictionary()
    server = MailboxServer(od, MAILBOX, lambda: True)
    ask(server, sdo(0x21, 0x2002, 0, struct.pack("<I", 4)))
    reply = ask(server, download_segment(0x10, b"\x01\x02", last=False))
    assert reply.service == SDO_REQUEST
    assert reply.command == 0x80
    assert reply.abort_code == TOGGLE_BIT
    assert stores[0x2002].value == 0


def test_download_longer_than_the_slave_takes_aborts() -> None:
    od, _stores = dictionary()
    server = MailboxServer(od, MAILBOX, lambda: True)
    reply = ask(server, sdo(0x21, 0x2002, 0, struct.pack("<I", 1 << 20)))
    assert reply.command == 0x80
    assert reply.abort_code == OUT_OF_MEMORY


# ----------------------------------------------------------------------- aborts

ABORTS = [
    ("no object", upload_request(0x2FFF, 0), NO_OBJECT),
    ("no subindex", upload_request(0x1018, 9), NO_SUBINDEX),
    ("read-only", download_request(0x1000, 0, struct.pack("<I", 1)), READ_ONLY),
    ("too high", download_request(0x6072, 0, struct.pack("<H", 0xFFFF)), VALUE_TOO_HIGH),
    ("complete access upload", upload_request(0x1C12, 0, command=0x50), UNSUPPORTED_ACCESS),
    (
        "complete access download",
        sdo(0x31, 0x1C12, 0, struct.pack("<I", 4) + bytes(4)),
        UNSUPPORTED_ACCESS,
    ),
    ("block upload", sdo(0xA0, 0x1008, 0), COMMAND_SPECIFIER),
]


@pytest.mark.parametrize(("message", "code"), [a[1:] for a in ABORTS], ids=[a[0] for a in ABORTS])
def test_abort_codes(message, code) -> None:
    reply = ask(drive_server(), message)
    index = struct.unpack_from("<HB", message, 9)
    assert reply.kind == COE
    assert reply.service == SDO_REQUEST
    assert reply.length == 10
    assert reply.command == 0x80
    assert reply.index == index
    assert reply.abort_code == code


@pytest.mark.parametrize(
    "message",
    [upload_request(0x1000, 0), download_request(0x6072, 0, struct.pack("<H", 1))],
    ids=["upload", "download"],
)
def test_no_sdo_outside_the_states_that_serve_it(message) -> None:
    reply = ask(drive_server(allowed=False), message)
    assert reply.service == SDO_REQUEST
    assert reply.command == 0x80
    assert reply.abort_code == DEVICE_STATE


def test_sdo_allowed_is_asked_at_each_request() -> None:
    allowed = [False]
    server = MailboxServer(Drive(DriveConfig(slave=1)).od, MAILBOX, lambda: allowed[0])
    assert ask(server, upload_request(0x1000, 0)).abort_code == DEVICE_STATE
    allowed[0] = True
    assert ask(server, upload_request(0x1000, 0)).command == 0x43


# --------------------------------------------------------------- mailbox errors

ERRORS = [
    ("EoE", coe_request(bytes(8), kind=2), UNSUPPORTED_PROTOCOL),
    ("FoE", coe_request(bytes(8), kind=4), UNSUPPORTED_PROTOCOL),
    ("VoE", coe_request(bytes(8), kind=15), UNSUPPORTED_PROTOCOL),
    ("length beyond the message", struct.pack("<HHBB", 200, 0, 0, 0x13) + bytes(10), INVALID_SIZE),
    ("emergency", coe_request(bytes(8), service=1), SERVICE_NOT_SUPPORTED),
    ("no CoE header", struct.pack("<HHBB", 1, 0, 0, 0x13) + b"\0", SIZE_TOO_SHORT),
    (
        "SDO cut short",
        struct.pack("<HHBB", 6, 0, 0, 0x13) + b"\x00\x20\x40\x00\x10\x00",
        SIZE_TOO_SHORT,
    ),
]


@pytest.mark.parametrize(("message", "detail"), [e[1:] for e in ERRORS], ids=[e[0] for e in ERRORS])
def test_mailbox_error_replies(message, detail) -> None:
    server = drive_server()
    reply = ask(server, message)
    assert reply.kind == ERROR
    assert reply.length == 4
    assert struct.unpack("<HH", reply.data) == (0x0001, detail)
    assert server.errors == 1


def test_too_short_message_gets_a_mailbox_error() -> None:
    server = drive_server()
    reply = server.handle(b"\x04\x00\x00\x00\x00")
    assert reply is not None
    message = decode(reply)
    assert message.kind == ERROR
    assert struct.unpack("<HH", message.data) == (0x0001, SIZE_TOO_SHORT)
    assert server.errors == 1


def test_an_answered_request_is_not_an_error() -> None:
    server = drive_server()
    ask(server, upload_request(0x2FFF, 0))
    assert server.errors == 0


# ---------------------------------------------------------------------- counter


def test_counter_cycles_from_1_to_7() -> None:
    server = drive_server()
    counters = [ask(server, upload_request(0x1000, 0)).counter for _ in range(16)]
    assert counters == [1, 2, 3, 4, 5, 6, 7] * 2 + [1, 2]


def test_counter_counts_errors_and_aborts_too() -> None:
    server = drive_server()
    counters = [
        ask(server, coe_request(bytes(8), kind=2)).counter,
        ask(server, upload_request(0x2FFF, 0)).counter,
        ask(server, upload_request(0x1000, 0)).counter,
    ]
    assert counters == [1, 2, 3]


# ------------------------------------------------------------------- robustness


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=MAILBOX))
def test_arbitrary_messages_never_raise_and_replies_fit(message) -> None:
    server = drive_server()
    reply = server.handle(message)
    if reply is not None:
        assert len(reply) <= MAILBOX
        assert decode(reply).kind in (COE, ERROR)


@settings(max_examples=100, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.integers(0, 255),
            st.sampled_from([0x1008, 0x2003, 0x2002, 0x2001]),
            st.binary(max_size=20),
        ),
        max_size=8,
    )
)
def test_arbitrary_sdo_sequences_never_raise_and_replies_fit(requests) -> None:
    od, _stores = dictionary()
    server = MailboxServer(od, 32, lambda: True)
    for command, index, payload in requests:
        reply = server.handle(padded(sdo(command, index, 0, payload.ljust(4, b"\0")), 32))
        if reply is not None:
            assert len(reply) <= 32


# ------------------------------------------------------------ SDO information

SDO_INFORMATION = 8


def information(opcode: int, data: bytes) -> bytes:
    return coe_request(struct.pack("<BBH", opcode, 0, 0) + data, service=SDO_INFORMATION)


def information_reply(message: bytes) -> tuple[int, int, bytes]:
    """(opcode with its incomplete bit, fragments left, data) of an SDO information reply."""
    length = struct.unpack_from("<H", message)[0]
    assert message[5] & 0x0F == COE
    assert struct.unpack_from("<H", message, 6)[0] >> 12 == SDO_INFORMATION
    opcode, _reserved, fragments = struct.unpack_from("<BBH", message, 8)
    return opcode, fragments, message[12 : 6 + length]


@pytest.fixture
def drive_and_server() -> tuple[Drive, MailboxServer]:
    drive = Drive(DriveConfig(slave=2))
    return drive, MailboxServer(drive.od, MAILBOX, lambda: True)


def test_the_object_list_names_every_object_of_the_dictionary(drive_and_server) -> None:
    drive, server = drive_and_server
    opcode, _fragments, data = information_reply(server.handle(information(1, b"\x01\x00")))
    indexes = list(struct.unpack(f"<{len(data) // 2}H", data))
    for fragment in server.take_fragments():
        indexes += struct.unpack(
            f"<{len(information_reply(fragment)[2]) // 2}H", information_reply(fragment)[2]
        )
    assert indexes[0] == 1  # the list type
    assert indexes[1:] == [o.index for o in drive.od.objects()]
    assert opcode & 0x7F == 2


def test_a_long_object_list_comes_in_fragments(drive_and_server) -> None:
    drive, _ = drive_and_server
    server = MailboxServer(drive.od, 32, lambda: True)  # room for 10 words a message
    first = information_reply(server.handle(information(1, b"\x01\x00")))
    rest = [information_reply(f) for f in server.take_fragments()]
    replies = [first, *rest]
    assert len(replies) > 1
    assert [fragments for _, fragments, _ in replies] == list(range(len(replies) - 1, -1, -1))
    assert all(opcode & 0x80 for opcode, _, _ in replies[:-1]) and not replies[-1][0] & 0x80
    words = b"".join(data for _, _, data in replies)
    assert list(struct.unpack(f"<{len(words) // 2}H", words))[1:] == [
        o.index for o in drive.od.objects()
    ]


def test_the_list_counts_and_the_pdo_mappable_lists(drive_and_server) -> None:
    drive, server = drive_and_server
    _, _, counts = information_reply(server.handle(information(1, b"\x00\x00")))
    total, receive, transmit = struct.unpack_from("<3H", counts, 2)
    assert total == len(drive.od.objects()) and (receive, transmit) == (3, 6)
    _, _, data = information_reply(server.handle(information(1, b"\x03\x00")))
    assert struct.unpack(f"<{len(data) // 2}H", data)[1:] == (
        0x603F,
        0x6041,
        0x6061,
        0x6064,
        0x606C,
        0x6077,
    )


def test_object_descriptions_of_a_variable_and_a_record(drive_and_server) -> None:
    _, server = drive_and_server
    opcode, _, data = information_reply(server.handle(information(3, b"\x41\x60")))
    index, data_type, maximum, code = struct.unpack_from("<HHBB", data)
    assert (opcode, index, data_type, maximum, code) == (4, 0x6041, 0x0006, 0, 7)
    assert data[6:].decode() == "Statusword"
    _, _, data = information_reply(server.handle(information(3, b"\x18\x10")))
    assert struct.unpack_from("<HHBB", data) == (0x1018, 0, 4, 9)
    assert data[6:].decode() == "Identity"


def test_entry_descriptions_give_type_length_access_and_name(drive_and_server) -> None:
    _, server = drive_and_server
    opcode, _, data = information_reply(server.handle(information(5, b"\x71\x60\x00\x07")))
    index, subindex, _info, data_type, bits, access = struct.unpack_from("<HBBHHH", data)
    assert (opcode, index, subindex, data_type, bits) == (6, 0x6071, 0, 0x0003, 16)
    assert access == 0x0007 | 0x0038 | 0x0040  # read and written in every state, RxPDO-mappable
    assert data[10:].decode() == "Target torque [per mille]"
    _, _, data = information_reply(server.handle(information(5, b"\x72\x60\x00\x07")))
    assert struct.unpack_from("<HBBHHH", data)[5] == 0x0007 | 0x0038  # 0x6072 is writable
    _, _, data = information_reply(server.handle(information(5, b"\x08\x10\x00\x07")))
    assert struct.unpack_from("<HBBHHH", data)[3:5] == (0x0009, 8 * len(DEVICE_NAME))


@pytest.mark.parametrize(
    ("request_data", "code"),
    [
        (information(3, b"\x00\x21"), NO_OBJECT),
        (information(5, b"\x00\x21\x00\x07"), NO_OBJECT),
        (information(5, b"\x18\x10\x09\x07"), NO_SUBINDEX),
        (information(5, b"\x32\x1c\x21\x07"), NO_SUBINDEX),
        (information(9, b"\x00\x00"), COMMAND_SPECIFIER),
    ],
    ids=[
        "no object",
        "no entry's object",
        "no subindex",
        "past the highest subindex",
        "unknown opcode",
    ],
)
def test_information_errors_carry_the_abort_code(drive_and_server, request_data, code) -> None:
    _, server = drive_and_server
    opcode, _, data = information_reply(server.handle(request_data))
    assert (opcode, struct.unpack("<I", data)[0]) == (7, code)


def test_no_information_before_pre_op(drive_and_server) -> None:
    drive, _ = drive_and_server
    server = MailboxServer(drive.od, MAILBOX, lambda: False)
    opcode, _, data = information_reply(server.handle(information(1, b"\x01\x00")))
    assert (opcode, struct.unpack("<I", data)[0]) == (7, DEVICE_STATE)


def test_a_gap_below_the_highest_subindex_has_an_empty_description(drive_and_server) -> None:
    _, server = drive_and_server
    opcode, _, data = information_reply(server.handle(information(5, b"\x32\x1c\x05\x07")))
    assert opcode == 6
    assert struct.unpack("<HBBHHH", data) == (0x1C32, 5, 7, 0, 0, 0)
