"""The wire contract (contract/wire.py): round trips, layouts, and every kind of rejection.

Round trips draw every field over its whole documented range (integers up to their
bounds, any finite float) and check both that decoding gives the original message and
that re-encoding gives the same bytes. Rejections must raise the documented
:class:`~contract.errors.WireError` subclass with a message that names what was expected and
what came; and no byte string whatsoever may make a decoder raise anything else.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from contract.errors import (
    FieldOutOfRangeError,
    WireError,
    WrongMessageError,
    WrongSizeError,
    WrongVersionError,
)
from contract.wire import (
    MAGIC,
    WIRE_VERSION,
    InputBatch,
    InputFrame,
    MailboxRequest,
    MailboxResponse,
    MailboxService,
    MasterPhase,
    MessageType,
    OutputFrame,
    PlantCommand,
    PlantCommandBatch,
    PlantState,
    RxPdo,
    SlaveStatus,
    SlaveTelemetry,
    Telemetry,
)

HEADER_SIZE = 12  # module docstring: magic 2, version 1, type 1, cycle 8

# --------------------------------------------------------------------- strategies


def uint(bits: int) -> st.SearchStrategy[int]:
    return st.integers(0, (1 << bits) - 1)


def sint(bits: int) -> st.SearchStrategy[int]:
    return st.integers(-(1 << (bits - 1)), (1 << (bits - 1)) - 1)


finite = st.floats(allow_nan=False, allow_infinity=False)
cycles = uint(64)
small_counts = st.integers(1, 8)

rx_pdos = st.builds(RxPdo, uint(16), sint(8), sint(16))
output_frames = st.builds(
    OutputFrame, cycles, uint(64), st.lists(rx_pdos, min_size=1, max_size=8).map(tuple)
)
input_frames = st.builds(
    InputFrame,
    cycle=cycles,
    slave=st.integers(1, 255),
    al_state=uint(8),
    al_status_code=uint(16),
    statusword=uint(16),
    mode_display=sint(8),
    position_counts=sint(32),
    velocity_counts_s=sint(32),
    torque_per_mille=sint(16),
    error_code=uint(16),
    working_counter=uint(8),
    missed_sync_events=uint(16),
    sync0_offset_ns=sint(32),
)
plant_commands = st.builds(
    PlantCommand, cycles, st.integers(1, 255), st.booleans(), sint(32), finite
)


def _vectors(count: int) -> st.SearchStrategy[tuple[float, ...]]:
    return st.lists(finite, min_size=count, max_size=count).map(tuple)


plant_states = small_counts.flatmap(
    lambda n: st.builds(PlantState, cycles, uint(64), _vectors(n), _vectors(n), _vectors(n))
)
mailbox_requests = st.builds(
    MailboxRequest,
    st.sampled_from(MailboxService),
    uint(16),
    uint(8),
    st.binary(max_size=8),
    cycles,
)
mailbox_responses = st.builds(
    MailboxResponse,
    st.sampled_from(MailboxService),
    uint(16),
    uint(8),
    uint(32),
    st.binary(max_size=8),
    cycles,
)
telemetries = small_counts.flatmap(
    lambda n: st.builds(
        Telemetry,
        cycles,
        sint(64),
        st.sampled_from(MasterPhase),
        uint(16),
        uint(16),
        uint(32),
        uint(32),
        sint(32),
        sint(32),
        _vectors(n),
        _vectors(n),
        _vectors(n),
    )
)

input_batches = st.builds(
    lambda cycle, frames: InputBatch(
        cycle, tuple(dataclasses.replace(frame, cycle=cycle) for frame in frames)
    ),
    cycles,
    st.lists(input_frames, min_size=1, max_size=8),
)
plant_command_batches = st.builds(
    lambda cycle, commands: PlantCommandBatch(
        cycle, tuple(dataclasses.replace(command, cycle=cycle) for command in commands)
    ),
    cycles,
    st.lists(plant_commands, min_size=1, max_size=8),
)

slave_statuses = st.builds(
    SlaveStatus,
    slave=st.integers(1, 255),
    al_state=uint(8),
    al_status_code=uint(16),
    statusword=uint(16),
    error_code=uint(16),
    torque_per_mille=sint(16),
    missed_sync_events=uint(16),
    sync0_offset_ns=sint(32),
)
slave_telemetries = st.builds(
    lambda cycle, statuses: SlaveTelemetry(
        cycle, tuple(sorted({s.slave: s for s in statuses}.values(), key=lambda s: s.slave))
    ),
    cycles,
    st.lists(slave_statuses, min_size=1, max_size=8),
)

MESSAGES = {
    OutputFrame: (output_frames, MessageType.OUTPUT_FRAME),
    InputFrame: (input_frames, MessageType.INPUT_FRAME),
    PlantCommand: (plant_commands, MessageType.PLANT_COMMAND),
    PlantState: (plant_states, MessageType.PLANT_STATE),
    MailboxRequest: (mailbox_requests, MessageType.MAILBOX_REQUEST),
    MailboxResponse: (mailbox_responses, MessageType.MAILBOX_RESPONSE),
    Telemetry: (telemetries, MessageType.TELEMETRY),
    InputBatch: (input_batches, MessageType.INPUT_BATCH),
    PlantCommandBatch: (plant_command_batches, MessageType.PLANT_COMMAND_BATCH),
    SlaveTelemetry: (slave_telemetries, MessageType.SLAVE_TELEMETRY),
}
CLASSES = list(MESSAGES)
any_message = st.one_of(*(strategy for strategy, _ in MESSAGES.values()))


def documented_size(message) -> int:
    """Sizes as the class docstrings state them."""
    if isinstance(message, OutputFrame):
        return 24 + 6 * len(message.outputs)
    if isinstance(message, InputFrame):
        return HEADER_SIZE + 28
    if isinstance(message, PlantCommand):
        return HEADER_SIZE + 16
    if isinstance(message, PlantState):
        return 28 + 24 * len(message.positions_rad)
    if isinstance(message, MailboxRequest):
        return HEADER_SIZE + 13
    if isinstance(message, MailboxResponse):
        return HEADER_SIZE + 17
    if isinstance(message, Telemetry):
        return 44 + 24 * len(message.reference_rad)
    if isinstance(message, InputBatch):
        return HEADER_SIZE + 4 + 28 * len(message.frames)
    if isinstance(message, PlantCommandBatch):
        return HEADER_SIZE + 4 + 16 * len(message.commands)
    if isinstance(message, SlaveTelemetry):
        return HEADER_SIZE + 4 + 16 * len(message.slaves)
    raise AssertionError(message)


def assert_says(error: pytest.ExceptionInfo, expected: str, got: str) -> None:
    """The message names what was expected ("expected ..." or "must be ...") and what came."""
    text = str(error.value)
    assert re.search(rf"\b(expected|must)\b.*{re.escape(expected)}", text), text
    assert re.search(rf"\bgot\b.*{re.escape(got)}(?![0-9])", text), text


# ------------------------------------------------------------------- round trips


def _round_trip(message) -> None:
    payload = message.encode()
    assert isinstance(payload, bytes)
    assert len(payload) == documented_size(message)
    decoded = type(message).decode(payload)
    assert decoded == message
    assert decoded.encode() == payload


@given(input_batches)
def test_input_batch_round_trip(message: InputBatch) -> None:
    _round_trip(message)


@given(plant_command_batches)
def test_plant_command_batch_round_trip(message: PlantCommandBatch) -> None:
    _round_trip(message)


@given(slave_telemetries)
def test_slave_telemetry_round_trip(message: SlaveTelemetry) -> None:
    _round_trip(message)


@given(input_frames)
def test_slave_status_carries_the_input_frames_fields(frame: InputFrame) -> None:
    status = SlaveStatus.from_input(frame)
    for name in (
        "slave",
        "al_state",
        "al_status_code",
        "statusword",
        "error_code",
        "torque_per_mille",
        "missed_sync_events",
        "sync0_offset_ns",
    ):
        assert getattr(status, name) == getattr(frame, name)


def test_slave_telemetry_body_layout() -> None:
    """count u8, 3 pad, then per slave ``<BBHHHhHi`` (README, wire contract)."""
    message = SlaveTelemetry(
        9,
        (
            SlaveStatus(2, 0x18, 0x001B, 0x0237, 0x7300, -1000, 65535, -2_000_000),
            SlaveStatus(5, 8, 0, 0x1237, 0, 12, 3, 150_000),
        ),
    )
    payload = message.encode()
    assert payload[HEADER_SIZE : HEADER_SIZE + 4] == bytes([2, 0, 0, 0])
    assert struct.unpack_from("<BBHHHhHi", payload, HEADER_SIZE + 4) == (
        2,
        0x18,
        0x001B,
        0x0237,
        0x7300,
        -1000,
        65535,
        -2_000_000,
    )
    assert struct.unpack_from("<BBHHHhHi", payload, HEADER_SIZE + 20)[0] == 5


@pytest.mark.parametrize("slaves", [(3, 3), (4, 2)])
def test_slave_telemetry_lists_each_slave_once_in_order(slaves) -> None:
    with pytest.raises(FieldOutOfRangeError) as error:
        SlaveTelemetry(0, tuple(SlaveStatus(s, 8, 0, 0, 0, 0, 0, 0) for s in slaves))
    assert_says(error, "ascending", str(list(slaves)))


def test_a_batch_holds_one_cycle_only() -> None:
    frame = InputFrame(4, 1, 8, 0, 0x1237, 10, 0, 0, 0, 0, 3, 0, 0)
    with pytest.raises(FieldOutOfRangeError, match="cycle 5"):
        InputBatch(5, (frame,))
    command = PlantCommand(4, 1, False, 0, 1.0)
    with pytest.raises(FieldOutOfRangeError, match="cycle 5"):
        PlantCommandBatch(5, (command,))


@given(output_frames)
def test_output_frame_round_trip(message: OutputFrame) -> None:
    _round_trip(message)
    assert len(message.encode()) == OutputFrame.size_for(len(message.outputs))


@given(input_frames)
def test_input_frame_round_trip(message: InputFrame) -> None:
    _round_trip(message)


@given(plant_commands)
def test_plant_command_round_trip(message: PlantCommand) -> None:
    _round_trip(message)


@given(plant_states)
def test_plant_state_round_trip(message: PlantState) -> None:
    _round_trip(message)
    assert len(message.encode()) == PlantState.size_for(len(message.positions_rad))


@given(mailbox_requests)
def test_mailbox_request_round_trip(message: MailboxRequest) -> None:
    _round_trip(message)


@given(mailbox_responses)
def test_mailbox_response_round_trip(message: MailboxResponse) -> None:
    _round_trip(message)


@given(telemetries)
def test_telemetry_round_trip(message: Telemetry) -> None:
    _round_trip(message)
    assert len(message.encode()) == Telemetry.size_for(len(message.reference_rad))


@given(any_message)
def test_header_layout(message) -> None:
    """Every message starts with magic, version, its type and the cycle, little-endian."""
    payload = message.encode()
    assert payload[:2] == MAGIC == b"HX"
    assert payload[2] == WIRE_VERSION
    assert payload[3] == MESSAGES[type(message)][1]
    assert int.from_bytes(payload[4:12], "little") == message.cycle


@given(output_frames)
def test_output_frame_body_layout(message: OutputFrame) -> None:
    """dc_time, slave count, pad, then 6 bytes per slave: controlword, mode, pad, torque."""
    payload = message.encode()
    assert int.from_bytes(payload[12:20], "little") == message.dc_time_ns
    assert payload[20] == len(message.outputs)
    for i, pdo in enumerate(message.outputs):
        chunk = payload[24 + 6 * i : 30 + 6 * i]
        assert int.from_bytes(chunk[0:2], "little") == pdo.controlword
        assert int.from_bytes(chunk[2:3], "little", signed=True) == pdo.mode_of_operation
        assert int.from_bytes(chunk[4:6], "little", signed=True) == pdo.target_torque_per_mille


@given(plant_states)
def test_plant_state_body_layout(message: PlantState) -> None:
    """sim time, joint count, 7 pad bytes, then positions, velocities, torques as float64."""
    payload = message.encode()
    n = len(message.positions_rad)
    assert int.from_bytes(payload[12:20], "little") == message.sim_time_ns
    assert payload[20] == n
    values = struct.unpack(f"<{3 * n}d", payload[28:])
    assert values == (message.positions_rad + message.velocities_rad_s + message.applied_torques_nm)


def test_extreme_values_round_trip() -> None:
    """Every integer field at both ends of its range, and the extreme finite floats."""
    big = 1.7976931348623157e308
    tiny = 5e-324
    for extreme in (0, 1):
        lo = extreme == 0
        frame = OutputFrame(
            0 if lo else (1 << 64) - 1,
            0 if lo else (1 << 64) - 1,
            (RxPdo(0 if lo else 0xFFFF, -128 if lo else 127, -32768 if lo else 32767),) * 8,
        )
        _round_trip(frame)
        _round_trip(
            InputFrame(
                0 if lo else (1 << 64) - 1,
                1 if lo else 255,
                0 if lo else 255,
                0 if lo else 0xFFFF,
                0 if lo else 0xFFFF,
                -128 if lo else 127,
                -(1 << 31) if lo else (1 << 31) - 1,
                -(1 << 31) if lo else (1 << 31) - 1,
                -32768 if lo else 32767,
                0 if lo else 0xFFFF,
                0 if lo else 255,
                0 if lo else 0xFFFF,
                -(1 << 31) if lo else (1 << 31) - 1,
            )
        )
        _round_trip(
            PlantCommand(
                0, 1 if lo else 255, lo, -(1 << 31) if lo else (1 << 31) - 1, -big if lo else big
            )
        )
        values = (-big, -tiny, 0.0, -0.0, tiny, big)
        _round_trip(PlantState(0, (1 << 64) - 1, values, values[::-1], values))
        _round_trip(
            MailboxResponse(MailboxService.AL_STATUS, 0xFFFF, 0xFF, 0xFFFFFFFF, b"\xff" * 8)
        )
        _round_trip(
            Telemetry(
                (1 << 64) - 1,
                -(1 << 63) if lo else (1 << 63) - 1,
                MasterPhase.STOPPED,
                0xFFFF,
                0xFFFF,
                0xFFFFFFFF,
                0xFFFFFFFF,
                -(1 << 31) if lo else (1 << 31) - 1,
                -(1 << 31) if lo else (1 << 31) - 1,
                values,
                values,
                values,
            )
        )


def test_negative_zero_keeps_its_sign() -> None:
    decoded = PlantCommand.decode(PlantCommand(1, 1, False, 0, -0.0).encode())
    assert math.copysign(1.0, decoded.torque_nm) == -1.0


def test_mailbox_data_with_trailing_zeros_keeps_its_length() -> None:
    """The data size field, not the zero padding, says how long the data is."""
    for data in (b"", b"\x00", b"\x01\x00\x00", b"\x00" * 8):
        decoded = MailboxRequest.decode(
            MailboxRequest(MailboxService.SDO_DOWNLOAD, 0x6072, 0, data).encode()
        )
        assert decoded.data == data


# --------------------------------------------------------------------- sizes


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
@given(data=st.data())
def test_truncated_and_extended_payloads_are_rejected(cls, data) -> None:
    message = data.draw(MESSAGES[cls][0])
    payload = message.encode()
    size = len(payload)
    # From 24 bytes on, every layout's count byte (if any) is in the payload.
    cut = data.draw(st.integers(24, size - 1), label="truncated length")
    with pytest.raises(WrongSizeError) as error:
        cls.decode(payload[:cut])
    assert_says(error, f"{size} bytes", f"{cut}")
    with pytest.raises(WrongSizeError) as error:
        cls.decode(payload + b"\x00")
    assert_says(error, f"{size} bytes", f"{size + 1}")


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
@pytest.mark.parametrize("length", [0, 1, 2, 11])
def test_shorter_than_header_is_rejected(cls, length: int) -> None:
    payload = _sample(cls).encode()[:length]
    with pytest.raises(WrongSizeError) as error:
        cls.decode(payload)
    assert_says(error, "bytes", f"{length}")
    assert "header" in str(error.value)


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_header_only_is_rejected(cls) -> None:
    payload = _sample(cls).encode()[:HEADER_SIZE]
    with pytest.raises(WrongSizeError) as error:
        cls.decode(payload)
    assert_says(error, "bytes", f"{HEADER_SIZE}")


def test_count_byte_decides_the_expected_size() -> None:
    """A frame whose slave count says 3 but carries 2 PDOs is short by 6 bytes."""
    payload = bytearray(OutputFrame(5, 0, (RxPdo(0, 0, 0),) * 2).encode())
    payload[20] = 3
    with pytest.raises(WrongSizeError) as error:
        OutputFrame.decode(bytes(payload))
    assert_says(error, f"{24 + 18} bytes", f"{24 + 12}")


# ---------------------------------------------------------- header fields


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
@settings(max_examples=30)
@given(version=st.integers(0, 255).filter(lambda v: v != WIRE_VERSION))
def test_wrong_version_is_rejected(cls, version: int) -> None:
    payload = bytearray(_sample(cls).encode())
    payload[2] = version
    with pytest.raises(WrongVersionError) as error:
        cls.decode(bytes(payload))
    assert_says(error, f"version {WIRE_VERSION}", f"{version}")


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
@settings(max_examples=30)
@given(magic=st.binary(min_size=2, max_size=2).filter(lambda m: m != MAGIC))
def test_wrong_magic_is_rejected(cls, magic: bytes) -> None:
    payload = magic + _sample(cls).encode()[2:]
    with pytest.raises(WrongMessageError) as error:
        cls.decode(payload)
    assert_says(error, repr(MAGIC), repr(magic))


@pytest.mark.parametrize(
    ("cls", "other"),
    list(itertools.permutations(CLASSES, 2)),
    ids=lambda c: c.__name__,
)
def test_wrong_message_type_is_rejected(cls, other) -> None:
    payload = _sample(other).encode()
    with pytest.raises(WrongMessageError) as error:
        cls.decode(payload)
    assert_says(error, MESSAGES[cls][1].name, MESSAGES[other][1].name)


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
@pytest.mark.parametrize("kind", [0, 11, 255])
def test_unknown_message_type_is_rejected(cls, kind: int) -> None:
    payload = bytearray(_sample(cls).encode())
    payload[3] = kind
    with pytest.raises(WrongMessageError) as error:
        cls.decode(bytes(payload))
    assert_says(error, MESSAGES[cls][1].name, str(kind))


def test_header_checks_come_before_the_size() -> None:
    """An input frame given to PlantCommand.decode is the wrong message, not the wrong size."""
    payload = _sample(InputFrame).encode()
    assert len(payload) != PlantCommand.SIZE
    with pytest.raises(WrongMessageError):
        PlantCommand.decode(payload)


# ------------------------------------------------- field ranges at construction

_OUTPUTS = (RxPdo(0, 0, 0),)
_V = (0.0,)
_INPUT_FIELDS = dict(
    cycle=0,
    slave=1,
    al_state=8,
    al_status_code=0,
    statusword=0,
    mode_display=10,
    position_counts=0,
    velocity_counts_s=0,
    torque_per_mille=0,
    error_code=0,
    working_counter=3,
    missed_sync_events=0,
    sync0_offset_ns=0,
)

_SLAVE_STATUS_FIELDS = dict(
    slave=1,
    al_state=8,
    al_status_code=0,
    statusword=0,
    error_code=0,
    torque_per_mille=0,
    missed_sync_events=0,
    sync0_offset_ns=0,
)

OUT_OF_RANGE = [
    ("controlword", 0x10000, lambda v: RxPdo(v, 10, 0)),
    ("controlword", -1, lambda v: RxPdo(v, 10, 0)),
    ("controlword", 1.0, lambda v: RxPdo(v, 10, 0)),
    ("controlword", True, lambda v: RxPdo(v, 10, 0)),
    ("mode_of_operation", 128, lambda v: RxPdo(0, v, 0)),
    ("mode_of_operation", -129, lambda v: RxPdo(0, v, 0)),
    ("target_torque_per_mille", 32768, lambda v: RxPdo(0, 10, v)),
    ("target_torque_per_mille", -32769, lambda v: RxPdo(0, 10, v)),
    ("cycle", -1, lambda v: OutputFrame(v, 0, _OUTPUTS)),
    ("cycle", 1 << 64, lambda v: OutputFrame(v, 0, _OUTPUTS)),
    ("dc_time_ns", -1, lambda v: OutputFrame(0, v, _OUTPUTS)),
    ("slave count", 0, lambda v: OutputFrame(0, 0, _OUTPUTS * v)),
    ("slave count", 256, lambda v: OutputFrame(0, 0, _OUTPUTS * v)),
    *(
        (name, value, lambda v, name=name: InputFrame(**{**_INPUT_FIELDS, name: v}))
        for name, value in [
            ("slave", 0),
            ("slave", 256),
            ("al_state", 256),
            ("al_status_code", 0x10000),
            ("statusword", -1),
            ("mode_display", 128),
            ("position_counts", 1 << 31),
            ("velocity_counts_s", -(1 << 31) - 1),
            ("torque_per_mille", 32768),
            ("error_code", 0x10000),
            ("working_counter", 256),
            ("missed_sync_events", 0x10000),
            ("sync0_offset_ns", 1 << 31),
        ]
    ),
    *(
        (name, value, lambda v, name=name: SlaveStatus(**{**_SLAVE_STATUS_FIELDS, name: v}))
        for name, value in [
            ("slave", 0),
            ("slave", 256),
            ("al_state", -1),
            ("al_status_code", 0x10000),
            ("statusword", 0x10000),
            ("error_code", -1),
            ("torque_per_mille", -32769),
            ("missed_sync_events", 0x10000),
            ("sync0_offset_ns", -(1 << 31) - 1),
        ]
    ),
    ("slave count", 0, lambda v: SlaveTelemetry(0, ())),
    ("cycle", -1, lambda v: SlaveTelemetry(v, (SlaveStatus(**_SLAVE_STATUS_FIELDS),))),
    ("joint", 0, lambda v: PlantCommand(0, v, True, 0, 0.0)),
    ("joint", 256, lambda v: PlantCommand(0, v, True, 0, 0.0)),
    ("offset_ns", 1 << 31, lambda v: PlantCommand(0, 1, True, v, 0.0)),
    ("torque_nm", math.nan, lambda v: PlantCommand(0, 1, True, 0, v)),
    ("torque_nm", math.inf, lambda v: PlantCommand(0, 1, True, 0, v)),
    ("torque_nm", -math.inf, lambda v: PlantCommand(0, 1, True, 0, v)),
    ("sim_time_ns", -1, lambda v: PlantState(0, v, _V, _V, _V)),
    ("positions_rad", math.nan, lambda v: PlantState(0, 0, (v,), _V, _V)),
    ("velocities_rad_s", math.inf, lambda v: PlantState(0, 0, _V, (v,), _V)),
    ("applied_torques_nm", -math.inf, lambda v: PlantState(0, 0, _V, _V, (v,))),
    ("joint count", 0, lambda v: PlantState(0, 0, (), (), ())),
    ("joint count", 256, lambda v: PlantState(0, 0, _V * v, _V * v, _V * v)),
    ("velocities_rad_s", 2, lambda v: PlantState(0, 0, _V, _V * v, _V)),
    ("service", 9, lambda v: MailboxRequest(v, 0, 0)),
    ("index", 0x10000, lambda v: MailboxRequest(MailboxService.SDO_UPLOAD, v, 0)),
    ("subindex", 256, lambda v: MailboxRequest(MailboxService.SDO_UPLOAD, 0, v)),
    ("data size", 9, lambda v: MailboxRequest(MailboxService.SDO_DOWNLOAD, 0, 0, b"x" * v)),
    ("abort_code", 1 << 32, lambda v: MailboxResponse(MailboxService.SDO_UPLOAD, 0, 0, v)),
    ("abort_code", -1, lambda v: MailboxResponse(MailboxService.SDO_UPLOAD, 0, 0, v)),
    ("service", 0, lambda v: MailboxResponse(v, 0, 0, 0)),
    (
        "time_ns",
        1 << 63,
        lambda v: Telemetry(0, v, MasterPhase.RUNNING, 0, 0, 0, 0, 0, 0, _V, _V, _V),
    ),
    (
        "phase",
        max(MasterPhase) + 1,
        lambda v: Telemetry(0, 0, v, 0, 0, 0, 0, 0, 0, _V, _V, _V),
    ),
    (
        "wkc_errors",
        1 << 32,
        lambda v: Telemetry(0, 0, MasterPhase.RUNNING, 0, 0, v, 0, 0, 0, _V, _V, _V),
    ),
    (
        "torque_nm",
        math.nan,
        lambda v: Telemetry(0, 0, MasterPhase.RUNNING, 0, 0, 0, 0, 0, 0, _V, _V, (v,)),
    ),
]


@pytest.mark.parametrize(
    ("field", "value", "build"), OUT_OF_RANGE, ids=[f"{f}={v!r}" for f, v, _ in OUT_OF_RANGE]
)
def test_out_of_range_fields_are_refused_at_construction(field, value, build) -> None:
    with pytest.raises(FieldOutOfRangeError) as error:
        build(value)
    text = str(error.value)
    assert field in text, text
    assert "got" in text, text
    assert "must" in text, text


@given(st.integers().filter(lambda v: not 0 <= v <= 0xFFFF))
def test_any_controlword_outside_uint16_is_refused(value: int) -> None:
    with pytest.raises(FieldOutOfRangeError, match=re.escape(repr(value))):
        RxPdo(value, 10, 0)


def test_plant_command_brake_must_be_a_bool() -> None:
    with pytest.raises(FieldOutOfRangeError, match="brake_engaged"):
        PlantCommand(0, 1, 2, 0, 0.0)


# ------------------------------------------------------ field ranges at decode


def test_decode_refuses_a_non_finite_torque() -> None:
    payload = bytearray(PlantCommand(3, 2, False, 0, 1.0).encode())
    payload[20:28] = struct.pack("<d", math.nan)
    with pytest.raises(FieldOutOfRangeError, match="torque_nm"):
        PlantCommand.decode(bytes(payload))


@pytest.mark.parametrize("brake", [2, 255])
def test_decode_refuses_a_brake_byte_other_than_0_or_1(brake: int) -> None:
    payload = bytearray(PlantCommand(3, 2, False, 0, 1.0).encode())
    payload[13] = brake
    with pytest.raises(FieldOutOfRangeError) as error:
        PlantCommand.decode(bytes(payload))
    assert_says(error, "0 or 1", str(brake))


@pytest.mark.parametrize("cls", [MailboxRequest, MailboxResponse], ids=lambda c: c.__name__)
@pytest.mark.parametrize("service", [0, 5, 255])
def test_decode_refuses_an_unknown_service(cls, service: int) -> None:
    payload = bytearray(_sample(cls).encode())
    payload[12] = service
    with pytest.raises(FieldOutOfRangeError) as error:
        cls.decode(bytes(payload))
    assert "service" in str(error.value)
    assert_says(error, "1..4", str(service))


@pytest.mark.parametrize(("cls", "offset"), [(MailboxRequest, 16), (MailboxResponse, 20)])
@pytest.mark.parametrize("size", [9, 255])
def test_decode_refuses_a_data_size_over_8(cls, offset: int, size: int) -> None:
    payload = bytearray(_sample(cls).encode())
    payload[offset] = size
    with pytest.raises(FieldOutOfRangeError) as error:
        cls.decode(bytes(payload))
    assert "data size" in str(error.value)
    assert_says(error, "8", str(size))


@pytest.mark.parametrize("phase", [0, max(MasterPhase) + 1, 255])
def test_decode_refuses_an_unknown_phase(phase: int) -> None:
    payload = bytearray(_sample(Telemetry).encode())
    payload[20] = phase
    with pytest.raises(FieldOutOfRangeError) as error:
        Telemetry.decode(bytes(payload))
    assert_says(error, str([int(p) for p in MasterPhase]), str(phase))


@pytest.mark.parametrize(
    ("cls", "count_at"),
    [(OutputFrame, 20), (PlantState, 20), (Telemetry, 21), (SlaveTelemetry, 12)],
)
def test_decode_refuses_a_count_of_zero(cls, count_at: int) -> None:
    """Count 0 with a body sized for one entry: the size matches, the count does not."""
    payload = bytearray(_sample(cls, count=1).encode())
    payload[count_at] = 0
    with pytest.raises(FieldOutOfRangeError, match="count"):
        cls.decode(bytes(payload))


# ----------------------------------------------------------- arbitrary bytes


def _sample(cls, count: int = 2):
    """A fixed valid message of ``cls`` (``count`` slaves or joints where it applies)."""
    vector = tuple(float(i) - 0.5 for i in range(count))
    return {
        OutputFrame: lambda: OutputFrame(7, 7_000_000, (RxPdo(0x0F, 10, -12),) * count),
        InputFrame: lambda: InputFrame(**{**_INPUT_FIELDS, "cycle": 7}),
        PlantCommand: lambda: PlantCommand(7, 2, False, -1500, 1.25),
        PlantState: lambda: PlantState(7, 7_000_000, vector, vector, vector),
        MailboxRequest: lambda: MailboxRequest(
            MailboxService.SDO_DOWNLOAD, 0x6072, 0, b"\x01\x02", 7
        ),
        MailboxResponse: lambda: MailboxResponse(
            MailboxService.SDO_UPLOAD, 0x6076, 0, 0, b"\x05", 7
        ),
        Telemetry: lambda: Telemetry(
            7, -5, MasterPhase.RUNNING, 18, 18, 0, 0, 10, 200, vector, vector, vector
        ),
        InputBatch: lambda: InputBatch(
            7,
            tuple(
                InputFrame(**{**_INPUT_FIELDS, "cycle": 7, "slave": slave})
                for slave in range(1, count + 1)
            ),
        ),
        PlantCommandBatch: lambda: PlantCommandBatch(
            7, tuple(PlantCommand(7, joint, False, -1500, 1.25) for joint in range(1, count + 1))
        ),
        SlaveTelemetry: lambda: SlaveTelemetry(
            7,
            tuple(
                SlaveStatus(slave, 8, 0, 0x1237, 0, -25, 0, 1200) for slave in range(1, count + 1)
            ),
        ),
    }[cls]()


def _well_framed(cls) -> st.SearchStrategy[bytes]:
    """Right magic, version and type, random body of the size the count byte calls for
    (or one byte off): these get past the header checks to the body checks."""
    kind = MESSAGES[cls][1]

    @st.composite
    def build(draw) -> bytes:
        header = MAGIC + bytes([WIRE_VERSION, kind]) + draw(st.binary(min_size=8, max_size=8))
        count = draw(st.integers(0, 255))
        if cls is OutputFrame:
            body_size = 12 + 6 * count
        elif cls is PlantState:
            body_size = 16 + 24 * count
        elif cls is Telemetry:
            body_size = 32 + 24 * count
        elif cls is InputBatch:
            body_size = 4 + 28 * count
        elif cls in (PlantCommandBatch, SlaveTelemetry):
            body_size = 4 + 16 * count
        else:
            body_size = {
                InputFrame: 28,
                PlantCommand: 16,
                MailboxRequest: 13,
                MailboxResponse: 17,
            }[cls]
        body_size = max(0, body_size + draw(st.sampled_from([0, 0, 0, -1, 1])))
        body = bytearray(draw(st.binary(min_size=body_size, max_size=body_size)))
        count_at = {
            OutputFrame: 8,
            PlantState: 8,
            Telemetry: 9,
            InputBatch: 0,
            PlantCommandBatch: 0,
            SlaveTelemetry: 0,
        }.get(cls)
        if count_at is not None and len(body) > count_at:
            body[count_at] = count
        return header + bytes(body)

    return build()


def _mutated(cls) -> st.SearchStrategy[bytes]:
    """A valid message of ``cls`` with up to three bytes overwritten by random ones."""

    @st.composite
    def build(draw) -> bytes:
        payload = bytearray(draw(MESSAGES[cls][0]).encode())
        for _ in range(draw(st.integers(1, 3))):
            payload[draw(st.integers(0, len(payload) - 1))] = draw(st.integers(0, 255))
        return bytes(payload)

    return build()


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
@given(data=st.data())
def test_any_bytes_decode_or_raise_a_wire_error(cls, data) -> None:
    payload = data.draw(
        st.one_of(st.binary(max_size=400), _well_framed(cls), _mutated(cls)), label="payload"
    )
    try:
        message = cls.decode(payload)
    except WireError:
        return
    assert isinstance(message, cls)
    assert len(message.encode()) == len(payload)
