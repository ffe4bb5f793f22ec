"""The wire contract: every message that crosses a process boundary.

Binary, fixed layout, little-endian, versioned. Every message starts with the same
12-byte header::

    offset  size  field
    0       2     magic b"HX"
    2       1     wire version (WIRE_VERSION)
    3       1     message type (MessageType)
    4       8     cycle counter, uint64 (the bus cycle the message belongs to)

followed by the body of its type. Each message class below documents its body byte by
byte; the README repeats the table. ``decode`` checks magic, version, type, size and the
range of every field and raises a :class:`~contract.errors.WireError` subclass whose message
says what was expected and what came, so a receiver can count and drop it.

Messages are frozen dataclasses with a docstring per field, checked in
``__post_init__``: a message that exists is a valid message. A decoded message is built
without running those checks again where the layout already guarantees them (a ``B``
field is an integer in [0, 255]); what the layout does not guarantee (a slave number
of at least 1, a finite float) ``decode`` checks itself, with the same messages. On the
cycle path that halves the cost of decoding (docs/benchmark.md).
"""

from __future__ import annotations

import functools
import itertools
import math
import operator
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum

from contract.errors import (
    FieldOutOfRangeError,
    WrongMessageError,
    WrongSizeError,
    WrongVersionError,
)

MAGIC = b"HX"
"""First two bytes of every message."""

WIRE_VERSION = 1
"""Version of this contract; a receiver rejects any other."""

HEADER = struct.Struct("<2sBBQ")
"""magic, version, message type, cycle."""

UINT64_MAX = (1 << 64) - 1


class MessageType(IntEnum):
    """Byte 3 of every message."""

    OUTPUT_FRAME = 1
    """Master → slaves: one frame per cycle with every slave's RxPDO."""
    INPUT_FRAME = 2
    """Slave → master: the slave's TxPDO of the cycle."""
    PLANT_COMMAND = 3
    """Drive → plant: the joint torque and when it takes effect."""
    PLANT_STATE = 4
    """Plant → drives: the true joint state at the start of a cycle."""
    MAILBOX_REQUEST = 5
    """Master → slave: acyclic SDO or application-layer request."""
    MAILBOX_RESPONSE = 6
    """Slave → master: answer to a mailbox request."""
    TELEMETRY = 7
    """Master → display and recorder: references, measurements, bus statistics."""
    INPUT_BATCH = 8
    """Drive host → master: the TxPDOs of every slave it hosts, for one cycle."""
    PLANT_COMMAND_BATCH = 9
    """Drive host → plant: the commands of every joint it drives, for one cycle."""
    SLAVE_TELEMETRY = 10
    """Master → display: each slave's state from its latest TxPDO (decimated)."""


def _check_int(name: str, value: int, low: int, high: int) -> None:
    # The common case first: a plain int in range (an IntEnum or a bool goes the long way).
    if value.__class__ is int and low <= value <= high:
        return
    if not isinstance(value, int) or isinstance(value, bool) or not low <= value <= high:
        raise FieldOutOfRangeError(f"{name} must be an integer in [{low}, {high}], got {value!r}")


@functools.cache
def trusted_builder(cls):
    """A function of the values of the message class ``cls``'s fields, in order, that
    makes the message without running its ``__post_init__`` (see :func:`trusted`):
    generated once per class, each field set by name (a third of the cost of a loop over
    the fields), a wrong number of values a TypeError."""
    names = tuple(cls.__dataclass_fields__)
    parameters = ", ".join(f"v{index}" for index in range(len(names)))
    lines = [f"def build({parameters}):", "    message = new(cls)", "    fields = message.__dict__"]
    lines += [f"    fields[{name!r}] = v{index}" for index, name in enumerate(names)]
    lines.append("    return message")
    namespace = {"new": object.__new__, "cls": cls}
    exec("\n".join(lines), namespace)
    return namespace["build"]


def _decoded(cls, values):
    """An instance of the message class ``cls`` from the values of its fields, in order,
    as decoded: its ``__post_init__`` is not run (see the module docstring)."""
    return trusted_builder(cls)(*values)


def trusted(cls, *values):
    """A message of class ``cls`` from the values of its fields, in order, that its
    producer guarantees valid: in range by construction (a drive's own, clamped where
    it computes them), so ``__post_init__``'s checks are not repeated on the cycle path.
    Each value is checked once, where it enters: what comes off the wire by ``decode``,
    what a user gives by the constructor. The encoder's ``struct`` refuses an integer
    outside its field all the same. (A cycle path keeps :func:`trusted_builder`'s
    function for its class.)"""
    return trusted_builder(cls)(*values)


def _check_finite(name: str, values: tuple[float, ...], length: int) -> None:
    if len(values) != length:
        raise FieldOutOfRangeError(f"{name} must have {length} values, got {len(values)}")
    for value in values:
        if not math.isfinite(value):
            raise FieldOutOfRangeError(f"{name} must be finite, got {value!r}")


def _check_header(payload: bytes, message_type: MessageType, size: int) -> int:
    """Validate the header and size of ``payload``; return its cycle counter."""
    if len(payload) < HEADER.size:
        raise WrongSizeError(
            f"{message_type.name}: expected {size} bytes, got {len(payload)} "
            "(shorter than the 12-byte header)"
        )
    magic, version, kind, cycle = HEADER.unpack_from(payload)
    if magic != MAGIC:
        raise WrongMessageError(f"{message_type.name}: expected magic {MAGIC!r}, got {magic!r}")
    if version != WIRE_VERSION:
        raise WrongVersionError(
            f"{message_type.name}: expected wire version {WIRE_VERSION}, got {version}"
        )
    if kind != message_type:
        got = MessageType(kind).name if kind in MessageType._value2member_map_ else kind
        raise WrongMessageError(f"expected message type {message_type.name}, got {got}")
    if len(payload) != size:
        raise WrongSizeError(f"{message_type.name}: expected {size} bytes, got {len(payload)}")
    return cycle


def _header(message_type: MessageType, cycle: int) -> bytes:
    return HEADER.pack(MAGIC, WIRE_VERSION, message_type, cycle)


@functools.lru_cache(maxsize=64)
def _repeated(head: str, entry: str, count: int) -> struct.Struct:
    """The whole message as one struct: the header, the body's ``head`` and ``count``
    entries of layout ``entry`` (formats without their ``<``), made once per count and
    packed or unpacked in one call instead of one per entry."""
    return struct.Struct("<" + HEADER.format[1:] + head + entry * count)


# --------------------------------------------------------------------------- PDOs


@dataclass(frozen=True)
class RxPdo:
    """One slave's outputs (master → slave), 6 bytes: ``<H b x h``."""

    controlword: int
    """Controlword, object 0x6040, uint16."""
    mode_of_operation: int
    """Modes of operation, object 0x6060, int8 (10 = cyclic synchronous torque)."""
    target_torque_per_mille: int
    """Target torque, object 0x6071, int16 [per mille of rated torque]."""

    LAYOUT = struct.Struct("<Hbxh")

    def __post_init__(self) -> None:
        _check_int("controlword", self.controlword, 0, 0xFFFF)
        _check_int("mode_of_operation", self.mode_of_operation, -128, 127)
        _check_int("target_torque_per_mille", self.target_torque_per_mille, -32768, 32767)


_RXPDO_FIELDS = operator.attrgetter("controlword", "mode_of_operation", "target_torque_per_mille")


@dataclass(frozen=True)
class OutputFrame:
    """The master's output frame for one cycle, on ``{prefix}/ecat/out``.

    Body: ``dc_time_ns`` uint64, ``slave_count`` uint8, 3 pad bytes, then
    ``slave_count`` × :class:`RxPdo` (slave 1 first). 24 + 6·n bytes.
    """

    cycle: int
    """Bus cycle k this frame's set-points are for."""
    dc_time_ns: int
    """Master's distributed-clock time of the cycle's start, k·T [ns]."""
    outputs: tuple[RxPdo, ...]
    """Per slave, slave 1 first."""

    BODY = struct.Struct("<QB3x")

    def __post_init__(self) -> None:
        _check_int("cycle", self.cycle, 0, UINT64_MAX)
        _check_int("dc_time_ns", self.dc_time_ns, 0, UINT64_MAX)
        _check_int("slave count", len(self.outputs), 1, 255)

    @classmethod
    def size_for(cls, slave_count: int) -> int:
        """Bytes of a frame for ``slave_count`` slaves."""
        return HEADER.size + cls.BODY.size + RxPdo.LAYOUT.size * slave_count

    def encode(self) -> bytes:
        count = len(self.outputs)
        fields = _RXPDO_FIELDS
        values = [value for output in self.outputs for value in fields(output)]
        return _repeated("QB3x", "Hbxh", count).pack(
            MAGIC,
            WIRE_VERSION,
            MessageType.OUTPUT_FRAME,
            self.cycle,
            self.dc_time_ns,
            count,
            *values,
        )

    @classmethod
    def decode(cls, payload: bytes) -> OutputFrame:
        count = payload[HEADER.size + 8] if len(payload) >= HEADER.size + cls.BODY.size else 0
        cycle = _check_header(payload, MessageType.OUTPUT_FRAME, cls.size_for(max(count, 1)))
        _check_int("slave count", count, 1, 255)
        values = _repeated("QB3x", "Hbxh", count).unpack(payload)
        outputs = tuple(
            _decoded(RxPdo, values[start : start + 3]) for start in range(6, 6 + 3 * count, 3)
        )
        return _decoded(cls, (cycle, values[4], outputs))


@dataclass(frozen=True)
class InputFrame:
    """One slave's TxPDO for one cycle, on ``{prefix}/ecat/in/{slave}``.

    Body (``<BBHHbxiihHBxHi``, 28 bytes): slave, AL state, AL status code, statusword,
    modes of operation display, pad, position actual, velocity actual, torque actual,
    error code, working-counter contribution, pad, missed Sync0 events, Sync0 offset.
    """

    cycle: int
    """The cycle of the output frame this answers (echoed)."""
    slave: int
    """Slave position on the bus, 1 to 255 (slave j drives joint j)."""
    al_state: int
    """EtherCAT application-layer state (AL status register 0x0130, with error flag)."""
    al_status_code: int
    """AL status code (register 0x0134), 0 = no error."""
    statusword: int
    """Statusword, object 0x6041, uint16."""
    mode_display: int
    """Modes of operation display, object 0x6061, int8."""
    position_counts: int
    """Position actual value, object 0x6064, int32 [motor encoder counts]."""
    velocity_counts_s: int
    """Velocity actual value, object 0x606C, int32 [motor encoder counts/s]."""
    torque_per_mille: int
    """Torque actual value, object 0x6077, int16 [per mille of rated torque]."""
    error_code: int
    """Error code, object 0x603F, uint16 (0 = no error)."""
    working_counter: int
    """This slave's working-counter increment for the frame (0 = frame not processed)."""
    missed_sync_events: int
    """Sync0 events whose set-point came late (object 0x1C32:0B), mod 65536."""
    sync0_offset_ns: int
    """When this cycle's Sync0 fired relative to k·T (the drawn jitter) [ns]."""

    LAYOUT = struct.Struct("<BBHHbxiihHBxHi")
    SIZE = HEADER.size + LAYOUT.size

    def __post_init__(self) -> None:
        _check_int("cycle", self.cycle, 0, UINT64_MAX)
        _check_int("slave", self.slave, 1, 255)
        _check_int("al_state", self.al_state, 0, 255)
        _check_int("al_status_code", self.al_status_code, 0, 0xFFFF)
        _check_int("statusword", self.statusword, 0, 0xFFFF)
        _check_int("mode_display", self.mode_display, -128, 127)
        _check_int("position_counts", self.position_counts, -(1 << 31), (1 << 31) - 1)
        _check_int("velocity_counts_s", self.velocity_counts_s, -(1 << 31), (1 << 31) - 1)
        _check_int("torque_per_mille", self.torque_per_mille, -32768, 32767)
        _check_int("error_code", self.error_code, 0, 0xFFFF)
        _check_int("working_counter", self.working_counter, 0, 255)
        _check_int("missed_sync_events", self.missed_sync_events, 0, 0xFFFF)
        _check_int("sync0_offset_ns", self.sync0_offset_ns, -(1 << 31), (1 << 31) - 1)

    def encode(self) -> bytes:
        return pack_input_frame(self.cycle, _INPUT_BODY(self))

    @classmethod
    def decode(cls, payload: bytes) -> InputFrame:
        cycle = _check_header(payload, MessageType.INPUT_FRAME, cls.SIZE)
        return cls.from_body(cycle, cls.LAYOUT.unpack_from(payload, HEADER.size))

    @classmethod
    def from_body(cls, cycle: int, fields: tuple) -> InputFrame:
        """The frame of ``cycle`` whose body unpacked to ``fields`` (LAYOUT's order)."""
        _check_int("slave", fields[0], 1, 255)
        return _decoded(cls, (cycle, *fields))


_INPUT_BODY = operator.attrgetter(*list(InputFrame.__dataclass_fields__)[1:])
"""The values of an input frame's body, in LAYOUT's order (every field but the cycle)."""


def pack_input_frame(cycle: int, body: Sequence[int]) -> bytes:
    """An :class:`InputFrame`'s payload from its cycle and body (its other fields, in
    order), unchecked: for a producer whose values are in range by construction (see
    :func:`trusted`), which need not make the message to send it."""
    return _header(MessageType.INPUT_FRAME, cycle) + InputFrame.LAYOUT.pack(*body)


# ------------------------------------------------------------------------ the plant


@dataclass(frozen=True)
class PlantCommand:
    """Drive → plant, on ``{prefix}/plant/cmd/{joint}``.

    Body (``<BBxxid``, 16 bytes): joint, brake engaged, pad, offset, torque.
    """

    cycle: int
    """The cycle whose interval [k·T, (k+1)·T) this torque acts in."""
    joint: int
    """Joint number, 1 to 255 (joint j is driven by slave j)."""
    brake_engaged: bool
    """True: the holding brake is closed (no torque reaches the motor)."""
    offset_ns: int
    """When the torque takes effect, after k·T (the drive's Sync0 instant) [ns]."""
    torque_nm: float
    """Motor torque at the joint, after the drive's scaling and clamping [N·m]."""

    LAYOUT = struct.Struct("<BBxxid")
    SIZE = HEADER.size + LAYOUT.size

    def __post_init__(self) -> None:
        _check_int("cycle", self.cycle, 0, UINT64_MAX)
        _check_int("joint", self.joint, 1, 255)
        if not isinstance(self.brake_engaged, bool):
            raise FieldOutOfRangeError(f"brake_engaged must be a bool, got {self.brake_engaged!r}")
        _check_int("offset_ns", self.offset_ns, -(1 << 31), (1 << 31) - 1)
        _check_finite("torque_nm", (self.torque_nm,), 1)

    def encode(self) -> bytes:
        return pack_plant_command(self.cycle, _COMMAND_BODY(self))

    @classmethod
    def decode(cls, payload: bytes) -> PlantCommand:
        cycle = _check_header(payload, MessageType.PLANT_COMMAND, cls.SIZE)
        return cls.from_body(cycle, cls.LAYOUT.unpack_from(payload, HEADER.size))

    @classmethod
    def from_body(cls, cycle: int, fields: tuple) -> PlantCommand:
        """The command of ``cycle`` whose body unpacked to ``fields`` (LAYOUT's order)."""
        joint, brake, offset_ns, torque = fields
        _check_int("joint", joint, 1, 255)
        if brake > 1:
            raise FieldOutOfRangeError(f"brake_engaged must be 0 or 1, got {brake}")
        if not math.isfinite(torque):
            raise FieldOutOfRangeError(f"torque_nm must be finite, got {torque!r}")
        return _decoded(cls, (cycle, joint, brake == 1, offset_ns, torque))


_COMMAND_BODY = operator.attrgetter("joint", "brake_engaged", "offset_ns", "torque_nm")


def pack_plant_command(cycle: int, body: Sequence[float]) -> bytes:
    """A :class:`PlantCommand`'s payload from its cycle and body (joint, brake engaged,
    offset [ns], torque [N·m]), unchecked (see :func:`pack_input_frame`)."""
    return _header(MessageType.PLANT_COMMAND, cycle) + PlantCommand.LAYOUT.pack(*body)


@dataclass(frozen=True)
class PlantState:
    """Plant → drives (and recorder), on ``{prefix}/plant/state``.

    The joint state at k·T, the start of cycle k (published when the plant has
    integrated cycle k−1), as the encoders see it: at the motor shafts, in joint units.
    That is the true joint state of a rigid joint; a flexible joint's link lags its motor
    by the reducer's twist, and the links' truth stays in the plant (its history).

    Body: ``sim_time_ns`` uint64, ``joint_count`` uint8, 7 pad bytes, then
    ``joint_count`` float64 each of positions, velocities and the mean motor torque
    applied over cycle k−1. 28 + 24·n bytes.
    """

    cycle: int
    """k: this state is at the start of cycle k."""
    sim_time_ns: int
    """Plant time k·T [ns]."""
    positions_rad: tuple[float, ...]
    """Motor angles over the gear ratios [rad at the joint]."""
    velocities_rad_s: tuple[float, ...]
    """Motor speeds over the gear ratios [rad/s at the joint]."""
    applied_torques_nm: tuple[float, ...]
    """Motor torque applied over the previous cycle, time-averaged [N·m]."""

    BODY = struct.Struct("<QB7x")

    def __post_init__(self) -> None:
        _check_int("cycle", self.cycle, 0, UINT64_MAX)
        _check_int("sim_time_ns", self.sim_time_ns, 0, UINT64_MAX)
        count = len(self.positions_rad)
        _check_int("joint count", count, 1, 255)
        _check_finite("positions_rad", self.positions_rad, count)
        _check_finite("velocities_rad_s", self.velocities_rad_s, count)
        _check_finite("applied_torques_nm", self.applied_torques_nm, count)

    @classmethod
    def size_for(cls, joint_count: int) -> int:
        """Bytes of a state for ``joint_count`` joints."""
        return HEADER.size + cls.BODY.size + 24 * joint_count

    def encode(self) -> bytes:
        count = len(self.positions_rad)
        return b"".join(
            (
                _header(MessageType.PLANT_STATE, self.cycle),
                self.BODY.pack(self.sim_time_ns, count),
                struct.pack(
                    f"<{3 * count}d",
                    *self.positions_rad,
                    *self.velocities_rad_s,
                    *self.applied_torques_nm,
                ),
            )
        )

    @classmethod
    def decode(cls, payload: bytes) -> PlantState:
        count = payload[HEADER.size + 8] if len(payload) > HEADER.size + 8 else 0
        cycle = _check_header(payload, MessageType.PLANT_STATE, cls.size_for(max(count, 1)))
        sim_time_ns, _ = cls.BODY.unpack_from(payload, HEADER.size)
        _check_int("joint count", count, 1, 255)
        values = struct.unpack_from(f"<{3 * count}d", payload, HEADER.size + cls.BODY.size)
        positions, velocities, torques = (
            values[:count],
            values[count : 2 * count],
            values[2 * count :],
        )
        _check_finite("positions_rad", positions, count)
        _check_finite("velocities_rad_s", velocities, count)
        _check_finite("applied_torques_nm", torques, count)
        return _decoded(cls, (cycle, sim_time_ns, positions, velocities, torques))


# ------------------------------------------------------------------------ batches


def _encode_batch(kind: MessageType, cycle: int, bodies: list[bytes]) -> bytes:
    return b"".join((_header(kind, cycle), struct.pack("<B3x", len(bodies)), *bodies))


def _batch_bodies(payload: bytes, kind: MessageType, body_size: int) -> tuple[int, list[bytes]]:
    """Cycle and the bodies of a batch (count u8, 3 pad, count × body)."""
    count = payload[HEADER.size] if len(payload) > HEADER.size else 0
    cycle = _check_header(payload, kind, HEADER.size + 4 + body_size * max(count, 1))
    start = HEADER.size + 4
    return cycle, [
        payload[start + i * body_size : start + (i + 1) * body_size] for i in range(count)
    ]


def _batch_count(payload: bytes, kind: MessageType, body_size: int, entries: str) -> int:
    """The count of ``entries`` of a batch whose header and size are checked (≥ 1)."""
    count = payload[HEADER.size] if len(payload) > HEADER.size else 0
    _check_header(payload, kind, HEADER.size + 4 + body_size * max(count, 1))
    _check_int(f"{entries} count", count, 1, 255)
    return count


@dataclass(frozen=True)
class InputBatch:
    """A drive host's TxPDOs for one cycle, on ``{prefix}/ecat/inputs/{first}-{last}``.

    Body: count u8, 3 pad, then count × the :class:`InputFrame` body (28 bytes each).
    One message instead of one per slave: every message received costs a Python process
    far more than its content (see docs/benchmark.md).
    """

    cycle: int
    """The cycle every frame answers."""
    frames: tuple[InputFrame, ...]
    """One per hosted slave, each with ``cycle`` equal to the batch's."""

    def __post_init__(self) -> None:
        _check_int("frame count", len(self.frames), 1, 255)
        if any(frame.cycle != self.cycle for frame in self.frames):
            raise FieldOutOfRangeError(f"every frame of a batch must be for cycle {self.cycle}")

    def encode(self) -> bytes:
        return pack_input_batch(self.cycle, [_INPUT_BODY(frame) for frame in self.frames])

    @classmethod
    def decode(cls, payload: bytes) -> InputBatch:
        count = _batch_count(payload, MessageType.INPUT_BATCH, InputFrame.LAYOUT.size, "frame")
        values = _repeated("B3x", "BBHHbxiihHBxHi", count).unpack(payload)
        cycle, size = values[3], 12
        frames = []
        for start in range(5, 5 + size * count, size):
            slave = values[start]
            if slave < 1:
                _check_int("slave", slave, 1, 255)
            frames.append(_decoded(InputFrame, (cycle, *values[start : start + size])))
        return _decoded(cls, (cycle, tuple(frames)))


@dataclass(frozen=True)
class PlantCommandBatch:
    """A drive host's joint commands for one cycle, on ``{prefix}/plant/cmds/{first}-{last}``.

    Body: count u8, 3 pad, then count × the :class:`PlantCommand` body (16 bytes each).
    """

    cycle: int
    """The cycle every command is for."""
    commands: tuple[PlantCommand, ...]
    """One per hosted joint, each with ``cycle`` equal to the batch's."""

    def __post_init__(self) -> None:
        _check_int("command count", len(self.commands), 1, 255)
        if any(command.cycle != self.cycle for command in self.commands):
            raise FieldOutOfRangeError(f"every command of a batch must be for cycle {self.cycle}")

    def encode(self) -> bytes:
        return pack_plant_command_batch(
            self.cycle, [_COMMAND_BODY(command) for command in self.commands]
        )

    @classmethod
    def decode(cls, payload: bytes) -> PlantCommandBatch:
        count = _batch_count(
            payload, MessageType.PLANT_COMMAND_BATCH, PlantCommand.LAYOUT.size, "command"
        )
        values = _repeated("B3x", "BBxxid", count).unpack(payload)
        cycle = values[3]
        from_body = PlantCommand.from_body
        commands = tuple(
            from_body(cycle, values[start : start + 4]) for start in range(5, 5 + 4 * count, 4)
        )
        return _decoded(cls, (cycle, commands))


def pack_input_batch(cycle: int, bodies: Sequence[Sequence[int]]) -> bytes:
    """An :class:`InputBatch`'s payload from its cycle and its frames' bodies (each
    frame's fields but the cycle, in order), unchecked (see :func:`pack_input_frame`)."""
    count = len(bodies)
    return _repeated("B3x", "BBHHbxiihHBxHi", count).pack(
        MAGIC, WIRE_VERSION, MessageType.INPUT_BATCH, cycle, count, *itertools.chain(*bodies)
    )


def pack_plant_command_batch(cycle: int, bodies: Sequence[Sequence[float]]) -> bytes:
    """A :class:`PlantCommandBatch`'s payload from its cycle and its commands' bodies
    (joint, brake engaged, offset [ns], torque [N·m]), unchecked (see
    :func:`pack_input_frame`)."""
    count = len(bodies)
    return _repeated("B3x", "BBxxid", count).pack(
        MAGIC,
        WIRE_VERSION,
        MessageType.PLANT_COMMAND_BATCH,
        cycle,
        count,
        *itertools.chain(*bodies),
    )


# ------------------------------------------------------------------------- mailbox


class MailboxService(IntEnum):
    """What a mailbox request asks for."""

    SDO_UPLOAD = 1
    """CoE SDO upload: read an object dictionary entry."""
    SDO_DOWNLOAD = 2
    """CoE SDO download: write an object dictionary entry."""
    AL_CONTROL = 3
    """Write the AL control register 0x0120: request an application-layer state.
    ``index`` holds the requested state, ``subindex`` 1 to acknowledge an error."""
    AL_STATUS = 4
    """Read the AL status register 0x0130 and AL status code 0x0134."""


READ_SERVICES = frozenset({MailboxService.SDO_UPLOAD, MailboxService.AL_STATUS})
"""The mailbox services that change nothing in a slave."""


def _check_mailbox(message: MailboxRequest | MailboxResponse) -> None:
    """The fields both mailbox messages share."""
    if message.service not in MailboxService._value2member_map_:
        raise FieldOutOfRangeError(f"service must be a MailboxService, got {message.service!r}")
    _check_int("index", message.index, 0, 0xFFFF)
    _check_int("subindex", message.subindex, 0, 0xFF)
    if not isinstance(message.data, bytes):
        raise FieldOutOfRangeError(f"data must be bytes, got {type(message.data).__name__}")
    _check_int("data size", len(message.data), 0, 8)
    _check_int("cycle", message.cycle, 0, UINT64_MAX)


def _decoded_service(service: int, size: int) -> MailboxService:
    """Service and data size as read off the wire, checked."""
    if service not in MailboxService._value2member_map_:
        raise FieldOutOfRangeError(f"service must be one of 1..4, got {service}")
    if size > 8:
        raise FieldOutOfRangeError(f"data size must be at most 8, got {size}")
    return MailboxService(service)


@dataclass(frozen=True)
class MailboxRequest:
    """Master → slave, as a zenoh query on ``{prefix}/ecat/sdo/{slave}``.

    Body (``<BHBB8s``, 13 bytes): service, index, subindex, data size, data.
    """

    service: MailboxService
    """What is asked."""
    index: int
    """Object index (SDO) or requested AL state (AL control)."""
    subindex: int
    """Object subindex (SDO) or error acknowledge (AL control)."""
    data: bytes = b""
    """Value to write, little-endian, at most 8 bytes (SDO download only)."""
    cycle: int = 0
    """Bus cycle at which the master sent it (for logs)."""

    LAYOUT = struct.Struct("<BHBB8s")
    SIZE = HEADER.size + LAYOUT.size

    def __post_init__(self) -> None:
        _check_mailbox(self)

    def encode(self) -> bytes:
        return _header(MessageType.MAILBOX_REQUEST, self.cycle) + self.LAYOUT.pack(
            self.service, self.index, self.subindex, len(self.data), self.data
        )

    @classmethod
    def decode(cls, payload: bytes) -> MailboxRequest:
        cycle = _check_header(payload, MessageType.MAILBOX_REQUEST, cls.SIZE)
        service, index, subindex, size, data = cls.LAYOUT.unpack_from(payload, HEADER.size)
        return cls(_decoded_service(service, size), index, subindex, data[:size], cycle)


@dataclass(frozen=True)
class MailboxResponse:
    """Slave → master, the reply to a :class:`MailboxRequest`.

    Body (``<BHBIB8s``, 17 bytes): service, index, subindex, abort code, data size, data.
    For AL services, ``index`` is the AL status register and ``abort_code`` the AL status
    code; for SDO services, ``abort_code`` is the CoE abort code (0 = success).
    """

    service: MailboxService
    """The service answered."""
    index: int
    """As in the request (SDO) or the AL status register value (AL services)."""
    subindex: int
    """As in the request."""
    abort_code: int
    """CoE SDO abort code or AL status code; 0 = success."""
    data: bytes = b""
    """Value read, little-endian, at most 8 bytes."""
    cycle: int = 0
    """Echo of the request's cycle."""

    LAYOUT = struct.Struct("<BHBIB8s")
    SIZE = HEADER.size + LAYOUT.size

    def __post_init__(self) -> None:
        _check_mailbox(self)
        _check_int("abort_code", self.abort_code, 0, 0xFFFFFFFF)

    def encode(self) -> bytes:
        return _header(MessageType.MAILBOX_RESPONSE, self.cycle) + self.LAYOUT.pack(
            self.service, self.index, self.subindex, self.abort_code, len(self.data), self.data
        )

    @classmethod
    def decode(cls, payload: bytes) -> MailboxResponse:
        cycle = _check_header(payload, MessageType.MAILBOX_RESPONSE, cls.SIZE)
        service, index, subindex, abort, size, data = cls.LAYOUT.unpack_from(payload, HEADER.size)
        return cls(_decoded_service(service, size), index, subindex, abort, data[:size], cycle)


# ----------------------------------------------------------------------- telemetry


class MasterPhase(IntEnum):
    """What the master is doing, in telemetry and status."""

    BRINGING_UP = 1
    """Walking the application layer to OP and the drives to Operation enabled."""
    RUNNING = 2
    """Tracking the trajectory."""
    STOPPING = 3
    """Disabling the drives (brakes on) at the end of a run."""
    SAFETY_STOP = 4
    """A fault made the master quick-stop every drive."""
    STOPPED = 5
    """Drives disabled; the run is over (the master exits, or idles when serving)."""
    IDLE = 6
    """Serving between runs: drives disabled, no cyclic frames, waiting for a start."""


@dataclass(frozen=True)
class Telemetry:
    """Master → display and recorder, on ``{prefix}/telemetry/master``.

    Body: ``time_ns`` int64, ``phase`` uint8, ``joint_count`` uint8, 2 pad bytes,
    ``working_counter`` uint16, ``expected_working_counter`` uint16,
    ``wkc_errors`` uint32, ``missed_cycles`` uint32, ``lateness_ns`` int32,
    ``execution_ns`` int32, then ``joint_count`` float64 each of the reference
    positions, measured positions and commanded torques. 44 + 24·n bytes.
    """

    cycle: int
    """Bus cycle k."""
    time_ns: int
    """Trajectory time [ns] (negative before the run starts)."""
    phase: MasterPhase
    """What the master is doing."""
    working_counter: int
    """Working counter of cycle k's inputs."""
    expected_working_counter: int
    """Working counter a complete cycle has."""
    wkc_errors: int
    """Cycles so far whose working counter was short."""
    missed_cycles: int
    """Cycles so far in which at least one slave's reply was missing or late."""
    lateness_ns: int
    """How late the master woke for this cycle [ns] (0 in lockstep)."""
    execution_ns: int
    """Wall-clock time the master spent on this cycle [ns]."""
    reference_rad: tuple[float, ...]
    """Reference joint positions [rad]."""
    measured_rad: tuple[float, ...]
    """Joint positions from the encoders [rad]."""
    torque_nm: tuple[float, ...]
    """Commanded joint torques [N·m]."""

    BODY = struct.Struct("<qBB2xHHIIii")

    def __post_init__(self) -> None:
        _check_int("cycle", self.cycle, 0, UINT64_MAX)
        _check_int("time_ns", self.time_ns, -(1 << 63), (1 << 63) - 1)
        if self.phase not in MasterPhase._value2member_map_:
            raise FieldOutOfRangeError(f"phase must be a MasterPhase, got {self.phase!r}")
        _check_int("working_counter", self.working_counter, 0, 0xFFFF)
        _check_int("expected_working_counter", self.expected_working_counter, 0, 0xFFFF)
        _check_int("wkc_errors", self.wkc_errors, 0, 0xFFFFFFFF)
        _check_int("missed_cycles", self.missed_cycles, 0, 0xFFFFFFFF)
        _check_int("lateness_ns", self.lateness_ns, -(1 << 31), (1 << 31) - 1)
        _check_int("execution_ns", self.execution_ns, -(1 << 31), (1 << 31) - 1)
        count = len(self.reference_rad)
        _check_int("joint count", count, 1, 255)
        _check_finite("reference_rad", self.reference_rad, count)
        _check_finite("measured_rad", self.measured_rad, count)
        _check_finite("torque_nm", self.torque_nm, count)

    @classmethod
    def size_for(cls, joint_count: int) -> int:
        """Bytes of a telemetry message for ``joint_count`` joints."""
        return HEADER.size + cls.BODY.size + 24 * joint_count

    def encode(self) -> bytes:
        count = len(self.reference_rad)
        return b"".join(
            (
                _header(MessageType.TELEMETRY, self.cycle),
                self.BODY.pack(
                    self.time_ns,
                    self.phase,
                    count,
                    self.working_counter,
                    self.expected_working_counter,
                    self.wkc_errors,
                    self.missed_cycles,
                    self.lateness_ns,
                    self.execution_ns,
                ),
                struct.pack(
                    f"<{3 * count}d", *self.reference_rad, *self.measured_rad, *self.torque_nm
                ),
            )
        )

    @classmethod
    def decode(cls, payload: bytes) -> Telemetry:
        count = payload[HEADER.size + 9] if len(payload) > HEADER.size + 9 else 0
        cycle = _check_header(payload, MessageType.TELEMETRY, cls.size_for(max(count, 1)))
        time_ns, phase, _, wkc, expected, errors, missed, late, execution = cls.BODY.unpack_from(
            payload, HEADER.size
        )
        if phase not in MasterPhase._value2member_map_:
            raise FieldOutOfRangeError(
                f"phase must be one of {[p.value for p in MasterPhase]}, got {phase}"
            )
        values = struct.unpack_from(f"<{3 * count}d", payload, HEADER.size + cls.BODY.size)
        return cls(
            cycle,
            time_ns,
            MasterPhase(phase),
            wkc,
            expected,
            errors,
            missed,
            late,
            execution,
            values[:count],
            values[count : 2 * count],
            values[2 * count :],
        )


@dataclass(frozen=True)
class SlaveStatus:
    """One slave's state as the master last received it, 16 bytes: ``<BBHHHhHi``.

    Slave, AL state, AL status code, statusword, error code, torque actual, missed
    Sync0 events, Sync0 offset: the fields of its latest :class:`InputFrame` a display
    needs, so that it never has to query a drive's mailbox during a run.
    """

    slave: int
    """Slave position on the bus, 1 to 255."""
    al_state: int
    """EtherCAT application-layer state (AL status register 0x0130, with error flag)."""
    al_status_code: int
    """AL status code (register 0x0134), 0 = no error."""
    statusword: int
    """Statusword, object 0x6041, uint16."""
    error_code: int
    """Error code, object 0x603F, uint16 (0 = no error)."""
    torque_per_mille: int
    """Torque actual value, object 0x6077, int16 [per mille of rated torque]."""
    missed_sync_events: int
    """Sync0 events whose set-point came late (object 0x1C32:0B), mod 65536."""
    sync0_offset_ns: int
    """When the slave's Sync0 fired relative to k·T in that frame's cycle [ns]."""

    LAYOUT = struct.Struct("<BBHHHhHi")

    def __post_init__(self) -> None:
        _check_int("slave", self.slave, 1, 255)
        _check_int("al_state", self.al_state, 0, 255)
        _check_int("al_status_code", self.al_status_code, 0, 0xFFFF)
        _check_int("statusword", self.statusword, 0, 0xFFFF)
        _check_int("error_code", self.error_code, 0, 0xFFFF)
        _check_int("torque_per_mille", self.torque_per_mille, -32768, 32767)
        _check_int("missed_sync_events", self.missed_sync_events, 0, 0xFFFF)
        _check_int("sync0_offset_ns", self.sync0_offset_ns, -(1 << 31), (1 << 31) - 1)

    @classmethod
    def from_input(cls, frame: InputFrame) -> SlaveStatus:
        """The status an input frame reports."""
        return cls(
            frame.slave,
            frame.al_state,
            frame.al_status_code,
            frame.statusword,
            frame.error_code,
            frame.torque_per_mille,
            frame.missed_sync_events,
            frame.sync0_offset_ns,
        )

    def body(self) -> bytes:
        """The 16 bytes of this entry."""
        return self.LAYOUT.pack(
            self.slave,
            self.al_state,
            self.al_status_code,
            self.statusword,
            self.error_code,
            self.torque_per_mille,
            self.missed_sync_events,
            self.sync0_offset_ns,
        )


@dataclass(frozen=True)
class SlaveTelemetry:
    """Master → display, on ``{prefix}/telemetry/slaves``, in the cycles of :class:`Telemetry`.

    Body: count u8, 3 pad, then count × :class:`SlaveStatus` (16 bytes each), slave
    numbers ascending. 16 + 16·n bytes. Only slaves that have answered at least once
    are listed.
    """

    cycle: int
    """Bus cycle k in which the master published it (that of the Telemetry beside it)."""
    slaves: tuple[SlaveStatus, ...]
    """One per slave that has answered, slave numbers strictly ascending."""

    def __post_init__(self) -> None:
        _check_int("cycle", self.cycle, 0, UINT64_MAX)
        _check_int("slave count", len(self.slaves), 1, 255)
        numbers = [status.slave for status in self.slaves]
        if numbers != sorted(set(numbers)):
            raise FieldOutOfRangeError(f"slave numbers must be strictly ascending, got {numbers}")

    def encode(self) -> bytes:
        return _encode_batch(
            MessageType.SLAVE_TELEMETRY, self.cycle, [status.body() for status in self.slaves]
        )

    @classmethod
    def decode(cls, payload: bytes) -> SlaveTelemetry:
        cycle, bodies = _batch_bodies(payload, MessageType.SLAVE_TELEMETRY, SlaveStatus.LAYOUT.size)
        return cls(cycle, tuple(SlaveStatus(*SlaveStatus.LAYOUT.unpack(b)) for b in bodies))
