"""The recording of a run: how its MCAP file is laid out, and reading it back, cut short or not.

The recorder (``recorder/``) writes it and ``hil log`` (:mod:`hil.log`) reads it; this
module is what both agree on. The layout:

* one channel per key expression seen; the topic is the key without the rig's prefix
  (``ecat/in/3``);
* wire messages (:mod:`contract.wire`) keep their bytes: message encoding ``hil-wire``, and
  one schema per message type (name = the wire class, encoding ``hil-wire``, data = a
  text of the layout and the wire version, :func:`schema_text`);
* JSON messages (the master's events, fault announcements, the recorder's own events
  and gaps) keep their text: message encoding ``json``, no schema;
* ``log_time`` is when the recorder received the message (ns since the Unix epoch);
  ``publish_time`` is the message's cycle × T [ns] when it has a cycle, else its
  ``log_time`` (what MCAP asks for when a publish time is unknown);
* a metadata record ``rig`` first (:data:`RIG_METADATA`), and, on a clean stop, one
  named ``recording`` (:data:`RECORDING_METADATA`) before the summary and footer.

The file is written without chunks, so every complete record is readable from a file
cut anywhere: :class:`LogReader` reads records until the footer or the first one that
is incomplete, and says which.
"""

from __future__ import annotations

import io
import json
import re
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

from mcap.exceptions import McapError
from mcap.records import Channel as McapChannel
from mcap.records import Chunk, Schema
from mcap.records import Message as McapMessage
from mcap.stream_reader import ReadDataStream, breakup_chunk

from contract.errors import HilError, WireError
from contract.wire import (
    HEADER,
    MAGIC,
    WIRE_VERSION,
    InputBatch,
    InputFrame,
    MessageType,
    OutputFrame,
    PlantCommand,
    PlantCommandBatch,
    PlantState,
    SlaveTelemetry,
    Telemetry,
)

WIRE_ENCODING = "hil-wire"
"""Message and schema encoding of a channel that carries :mod:`contract.wire` messages."""

JSON_ENCODING = "json"
"""Message encoding of a channel that carries JSON objects (no schema)."""

PROFILE = ""
"""MCAP profile: none of the well-known ones (ROS 1/2) applies."""

RIG_METADATA = "rig"
"""Metadata record written first: prefix, mode, seed, cycle_s, command_line, hil_version,
wire_version, started_utc, and ``config`` (the JSON object the launching command passed)."""

RECORDING_METADATA = "recording"
"""Metadata record written on a clean stop: stop_reason, messages, malformed, dropped
(JSON texts of counts), so a reader need not count them again."""

RECORDER_EVENTS_TOPIC = "recorder/events"
"""The recorder's own events (JSON, like the master's): tokens appearing and
disappearing, queue overflows."""

RECORDER_GAPS_TOPIC = "recorder/gaps"
"""One JSON object per gap the recorder saw: topic, after_cycle, next_cycle, missing."""

MASTER_EVENTS_TOPIC = "events"
"""The master's events, ``{prefix}/events``."""

FAULTS_TOPIC_PREFIX = "faults/"
"""Fault announcements of drives and plant, ``{prefix}/faults/**``."""

ERROR_KINDS = frozenset({"error", "safety_stop", "peer_lost"})
"""Event kinds that mean the run went wrong (``peer_lost``: a rig process's token went
while the master's was alive)."""

MCAP_MAGIC = b"\x89MCAP0\r\n"
"""First and last eight bytes of an MCAP file."""

WireClass = type[
    OutputFrame
    | InputFrame
    | InputBatch
    | PlantCommand
    | PlantCommandBatch
    | PlantState
    | Telemetry
    | SlaveTelemetry
]


@dataclass(frozen=True)
class TopicKind:
    """What a family of topics carries."""

    pattern: re.Pattern[str]
    """Topics of the family."""
    wire_class: WireClass
    """The message class every message should decode as."""
    every_cycle: bool
    """One message per bus cycle is expected: missing cycles are gaps."""


_NUMBER = r"[0-9]+"
_RUN = r"[0-9]+(?:-[0-9]+)?"
"""A batch's run of slaves, ``first-last`` (a recording made before 2026-12-24 names its
first slave only)."""

TOPIC_KINDS: tuple[TopicKind, ...] = (
    TopicKind(re.compile(r"ecat/out"), OutputFrame, True),
    TopicKind(re.compile(rf"ecat/in/{_NUMBER}"), InputFrame, True),
    TopicKind(re.compile(rf"ecat/inputs/{_RUN}"), InputBatch, True),
    TopicKind(re.compile(rf"plant/cmd/{_NUMBER}"), PlantCommand, True),
    TopicKind(re.compile(rf"plant/cmds/{_RUN}"), PlantCommandBatch, True),
    TopicKind(re.compile(r"plant/state"), PlantState, True),
    # Telemetry is decimated (one message every few cycles): no gaps to look for.
    TopicKind(re.compile(r"telemetry/master"), Telemetry, False),
    TopicKind(re.compile(r"telemetry/slaves"), SlaveTelemetry, False),
)

WIRE_CLASSES: dict[MessageType, WireClass] = {
    MessageType.OUTPUT_FRAME: OutputFrame,
    MessageType.INPUT_FRAME: InputFrame,
    MessageType.PLANT_COMMAND: PlantCommand,
    MessageType.PLANT_STATE: PlantState,
    MessageType.TELEMETRY: Telemetry,
    MessageType.INPUT_BATCH: InputBatch,
    MessageType.PLANT_COMMAND_BATCH: PlantCommandBatch,
    MessageType.SLAVE_TELEMETRY: SlaveTelemetry,
}
"""Published wire messages by type byte (the mailbox's are queries, never recorded)."""


def topic_of(key: str, prefix: str) -> str:
    """The channel topic of ``key``: the key without ``prefix/`` (a foreign key stays whole)."""
    head = prefix + "/"
    return key[len(head) :] if key.startswith(head) else key


def is_json_topic(topic: str) -> bool:
    """Whether a topic carries JSON (events, fault announcements, the recorder's own)."""
    return (
        topic == MASTER_EVENTS_TOPIC
        or topic.startswith(FAULTS_TOPIC_PREFIX)
        or topic.startswith("recorder/")
    )


def topic_kind(topic: str) -> TopicKind | None:
    """The known family of a wire topic, or None (an unknown one, e.g. new telemetry)."""
    for kind in TOPIC_KINDS:
        if kind.pattern.fullmatch(topic):
            return kind
    return None


def wire_class_of(payload: bytes) -> WireClass | None:
    """The class a message's header names, if the header is one of this wire version."""
    if len(payload) < HEADER.size:
        return None
    magic, version, message_type, _ = HEADER.unpack_from(payload)
    if magic != MAGIC or version != WIRE_VERSION:
        return None
    return WIRE_CLASSES.get(message_type)  # type: ignore[call-overload]


_TYPE_OF_CLASS = {wire_class: message_type for message_type, wire_class in WIRE_CLASSES.items()}


def header_cycle(wire_class: WireClass, payload: bytes) -> int | None:
    """The cycle of a message whose header is that of ``wire_class`` (magic, version, type),
    else None. The recorder's check: a fraction of a microsecond, where a full decode
    costs several on the receive path; ``hil log`` decodes every field."""
    if len(payload) < HEADER.size:
        return None
    magic, version, message_type, cycle = HEADER.unpack_from(payload)
    if magic != MAGIC or version != WIRE_VERSION or message_type != _TYPE_OF_CLASS[wire_class]:
        return None
    return cycle


def decode_wire(wire_class: WireClass, payload: bytes):
    """The decoded message, or None if it breaks the contract (size, header, any field)."""
    try:
        return wire_class.decode(payload)
    except (WireError, ValueError, struct.error):
        # A recorder and a log reader keep going on any garbage: counted, never raised.
        return None


def schema_text(wire_class: WireClass) -> bytes:
    """The schema data of a wire class: the header, its type and its documented layout."""
    message_type = next(t for t, c in WIRE_CLASSES.items() if c is wire_class)
    doc = " ".join((wire_class.__doc__ or "").split())
    return (
        f"{wire_class.__name__}: hil wire version {WIRE_VERSION}, message type "
        f"{int(message_type)}, little-endian. Header (12 bytes): magic 'HX', version u8, "
        f"type u8, cycle u64. {doc} Layout: contract/wire.py and the README's wire contract."
    ).encode()


def json_cycle(payload: bytes) -> tuple[dict | None, int | None]:
    """A JSON message as an object and its ``cycle`` (None each if absent or not JSON)."""
    try:
        message = json.loads(payload)
    except (ValueError, UnicodeDecodeError):
        return None, None
    if not isinstance(message, dict):
        return None, None
    cycle = message.get("cycle")
    valid = isinstance(cycle, int) and not isinstance(cycle, bool) and cycle >= 0
    return message, cycle if valid else None


# ------------------------------------------------------------------------------ gaps


@dataclass(frozen=True)
class Gap:
    """Cycles missing between two consecutive messages of a channel."""

    after_cycle: int
    """The last cycle seen before the gap."""
    next_cycle: int
    """The first cycle seen after it."""

    @property
    def missing(self) -> int:
        """How many cycles are missing."""
        return self.next_cycle - self.after_cycle - 1

    def to_dict(self) -> dict:
        return {
            "after_cycle": self.after_cycle,
            "next_cycle": self.next_cycle,
            "first_missing": self.after_cycle + 1,
            "last_missing": self.next_cycle - 1,
            "missing": self.missing,
        }


@dataclass(frozen=True)
class GapSummary:
    """What :class:`CycleGaps` found on one channel."""

    first_cycle: int | None
    """The first cycle seen (None: no message)."""
    last_cycle: int | None
    """The highest cycle seen."""
    gaps: int
    """Places where cycles were missing."""
    missing_cycles: int
    """Cycles missing in all."""
    out_of_order: int
    """Messages whose cycle was not after the one before (repeated or late)."""
    first_gaps: tuple[Gap, ...]
    """The first few gaps, in order."""


class CycleGaps:
    """Missing cycles on a channel that should carry one message per cycle."""

    def __init__(self, keep: int = 5) -> None:
        self._keep = keep
        self._first: int | None = None
        self._last: int | None = None
        self._gaps = 0
        self._missing = 0
        self._out_of_order = 0
        self._first_gaps: list[Gap] = []

    def add(self, cycle: int) -> Gap | None:
        """Take the next message's cycle; return the gap it closes, if any."""
        last = self._last
        if last is None:
            self._first = self._last = cycle
            return None
        if cycle <= last:
            self._out_of_order += 1
            return None
        self._last = cycle
        if cycle == last + 1:
            return None
        gap = Gap(last, cycle)
        self._gaps += 1
        self._missing += gap.missing
        if len(self._first_gaps) < self._keep:
            self._first_gaps.append(gap)
        return gap

    def summary(self) -> GapSummary:
        return GapSummary(
            self._first,
            self._last,
            self._gaps,
            self._missing,
            self._out_of_order,
            tuple(self._first_gaps),
        )


# ---------------------------------------------------------------------------- reading


class NotMcapError(HilError):
    """The file is not an MCAP file (wrong magic) or cannot be read at all."""


@dataclass(frozen=True)
class ChannelInfo:
    """One channel of the file."""

    channel_id: int
    topic: str
    message_encoding: str
    schema_name: str | None
    """Name of its schema (the wire class), None for a schemaless channel."""


@dataclass(frozen=True)
class LogMessage:
    """One message as read back."""

    channel: ChannelInfo
    log_time_ns: int
    """When the recorder received it [ns since the Unix epoch]."""
    publish_time_ns: int
    """cycle × T [ns] for a message with a cycle, else its log time."""
    data: bytes
    """The bytes as received."""


@dataclass(frozen=True)
class LogEnding:
    """How the file ended."""

    clean: bool
    """The footer and the closing magic were read: the recorder stopped cleanly."""
    detail: str
    """Why it is not clean (empty when it is): cut after a record, mid-record, …"""
    bytes_read: int
    """Bytes of complete records read (the rest, if any, was not usable)."""
    file_bytes: int
    """Size of the file."""


_OPCODE_HEADER = 0x01
_OPCODE_FOOTER = 0x02
_OPCODE_SCHEMA = 0x03
_OPCODE_CHANNEL = 0x04
_OPCODE_MESSAGE = 0x05
_OPCODE_CHUNK = 0x06
_OPCODE_METADATA = 0x0C
_OPCODE_METADATA_INDEX = 0x0D
_OPCODE_DATA_END = 0x0F

_RECORD_HEAD = struct.Struct("<BQ")
_FOOTER_BODY_BYTES = 20
_FOOTER_RECORD = struct.Struct("<BQQQI")
"""Opcode, length, summary start, summary offset start, summary CRC."""
_MESSAGE_HEAD = struct.Struct("<HIQQ")

MAX_RECORD_BYTES = 1 << 30
"""Longer records are taken for damage, not data: this recorder writes none over a few kB."""


@dataclass
class LogReader:
    """Reads an MCAP file record by record, to the footer or to where it was cut.

    Iterate :meth:`messages`; the channels, schemas, metadata and :attr:`ending` are
    complete once it is exhausted. Raises :class:`NotMcapError` for a file that is not
    MCAP (a file shorter than the magic that starts like it counts as cut short).
    """

    path: Path
    channels: dict[int, ChannelInfo] = field(default_factory=dict)
    schemas: dict[int, str] = field(default_factory=dict)
    """Schema id → name."""
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    """Metadata records by name (the last one of a name wins)."""
    ending: LogEnding | None = None
    """Set when :meth:`messages` is exhausted."""

    def messages(self) -> Iterator[LogMessage]:
        try:
            stream = self.path.open("rb")
        except OSError as error:
            raise NotMcapError(f"cannot read {self.path}: {error}") from None
        with stream:
            size = self.path.stat().st_size
            magic = stream.read(len(MCAP_MAGIC))
            if magic != MCAP_MAGIC:
                if len(magic) < len(MCAP_MAGIC) and MCAP_MAGIC.startswith(magic):
                    self.ending = LogEnding(False, "cut inside the opening magic", 0, size)
                    return
                raise NotMcapError(f"{self.path} is not an MCAP file (it starts with {magic!r})")
            yield from self._records(stream, size)

    def _records(self, stream: BinaryIO, size: int) -> Iterator[LogMessage]:
        offset = len(MCAP_MAGIC)
        in_summary = False
        while True:
            head = stream.read(_RECORD_HEAD.size)
            if not head:
                self.ending = LogEnding(False, "ends after a complete record", offset, size)
                return
            if len(head) < _RECORD_HEAD.size:
                self.ending = LogEnding(False, "cut inside a record's header", offset, size)
                return
            opcode, length = _RECORD_HEAD.unpack(head)
            if length > MAX_RECORD_BYTES or offset + _RECORD_HEAD.size + length > size:
                self.ending = LogEnding(
                    False, f"cut inside a record (opcode 0x{opcode:02x})", offset, size
                )
                return
            body = stream.read(length)
            if len(body) < length:
                self.ending = LogEnding(False, "cut inside a record", offset, size)
                return
            try:
                if opcode == _OPCODE_MESSAGE and not in_summary:
                    message = self._message(body)
                    if message is not None:
                        yield message
                elif opcode == _OPCODE_CHANNEL and not in_summary:
                    self._channel(body)
                elif opcode == _OPCODE_SCHEMA and not in_summary:
                    self._schema(body)
                elif opcode == _OPCODE_METADATA:
                    self._metadata(body)
                elif opcode == _OPCODE_CHUNK and not in_summary:
                    yield from self._chunk(body)
                elif opcode == _OPCODE_DATA_END:
                    # What follows repeats schemas and channels, and indexes: nothing new.
                    in_summary = True
                elif opcode == _OPCODE_FOOTER:
                    offset += _RECORD_HEAD.size + length
                    closing = stream.read(len(MCAP_MAGIC))
                    clean = closing == MCAP_MAGIC
                    detail = "" if clean else "footer without the closing magic"
                    self.ending = LogEnding(clean, detail, offset + len(closing), size)
                    return
            except (struct.error, ValueError, KeyError, IndexError, McapError) as error:
                self.ending = LogEnding(
                    False, f"damaged record (opcode 0x{opcode:02x}): {error}", offset, size
                )
                return
            offset += _RECORD_HEAD.size + length

    def _message(self, body: bytes) -> LogMessage | None:
        channel_id, _, log_time, publish_time = _MESSAGE_HEAD.unpack_from(body)
        channel = self.channels.get(channel_id)
        if channel is None:
            return None
        return LogMessage(channel, log_time, publish_time, body[_MESSAGE_HEAD.size :])

    def _channel(self, body: bytes) -> None:
        reader = _Fields(body)
        channel_id = reader.unsigned(2)
        schema_id = reader.unsigned(2)
        topic = reader.text()
        encoding = reader.text()
        self.channels[channel_id] = ChannelInfo(
            channel_id, topic, encoding, self.schemas.get(schema_id)
        )

    def _schema(self, body: bytes) -> None:
        reader = _Fields(body)
        schema_id = reader.unsigned(2)
        self.schemas[schema_id] = reader.text()

    def _metadata(self, body: bytes) -> None:
        name, entries = _metadata_record(body)
        self.metadata[name] = entries

    def _chunk(self, body: bytes) -> Iterator[LogMessage]:
        """Messages of a chunk (not written by this recorder; other tools write them)."""
        chunk = Chunk.read(ReadDataStream(io.BytesIO(body)))
        for record in breakup_chunk(chunk):
            if isinstance(record, Schema):
                self.schemas[record.id] = record.name
            elif isinstance(record, McapChannel):
                self.channels[record.id] = ChannelInfo(
                    record.id,
                    record.topic,
                    record.message_encoding,
                    self.schemas.get(record.schema_id),
                )
            elif isinstance(record, McapMessage):
                channel = self.channels.get(record.channel_id)
                if channel is not None:
                    yield LogMessage(channel, record.log_time, record.publish_time, record.data)


def finished_recording(path: Path) -> str | None:
    """The recorder's stop reason if ``path`` is a finished recording, else None.

    Finished means what the recorder writes last, in this order, is all there: the
    ``recording`` metadata (:data:`RECORDING_METADATA`), the summary, the footer and the
    closing magic. Reads only the end of the file (the footer points at the summary, the
    summary at the metadata), so it costs the same for a recording of hours. This, not
    the recorder's exit status, says whether a recording is complete: a recorder that
    finished its file can still be killed on its way out.
    """
    try:
        with path.open("rb") as stream:
            size = stream.seek(0, io.SEEK_END)
            tail = _FOOTER_RECORD.size + len(MCAP_MAGIC)
            if size < len(MCAP_MAGIC) + tail:
                return None
            stream.seek(size - tail)
            opcode, length, summary_start, _, _ = _FOOTER_RECORD.unpack(
                stream.read(_FOOTER_RECORD.size)
            )
            if opcode != _OPCODE_FOOTER or length != _FOOTER_BODY_BYTES:
                return None
            if stream.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
                return None
            summary_end = size - tail
            if not len(MCAP_MAGIC) <= summary_start < summary_end:
                return None
            stream.seek(summary_start)
            summary = stream.read(summary_end - summary_start)
            for offset in _metadata_offsets(summary):
                stream.seek(offset)
                head = stream.read(_RECORD_HEAD.size)
                if len(head) < _RECORD_HEAD.size:
                    return None
                record_opcode, record_length = _RECORD_HEAD.unpack(head)
                if record_opcode != _OPCODE_METADATA or record_length > MAX_RECORD_BYTES:
                    return None
                name, entries = _metadata_record(stream.read(record_length))
                if name == RECORDING_METADATA:
                    return entries.get("stop_reason", "")
    except (OSError, ValueError, struct.error, UnicodeDecodeError):
        return None
    return None


def _metadata_record(body: bytes) -> tuple[str, dict[str, str]]:
    """The name and entries of a metadata record's body."""
    reader = _Fields(body)
    name = reader.text()
    map_bytes = reader.unsigned(4)
    end = reader.position + map_bytes
    entries: dict[str, str] = {}
    while reader.position < end:
        key = reader.text()
        entries[key] = reader.text()
    return name, entries


def _metadata_offsets(summary: bytes) -> Iterator[int]:
    """Where the summary section's metadata index records say the metadata records are."""
    position = 0
    while position + _RECORD_HEAD.size <= len(summary):
        opcode, length = _RECORD_HEAD.unpack_from(summary, position)
        body = summary[position + _RECORD_HEAD.size : position + _RECORD_HEAD.size + length]
        if len(body) < length:
            return
        if opcode == _OPCODE_METADATA_INDEX:
            yield int.from_bytes(body[:8], "little")
        position += _RECORD_HEAD.size + length


class _Fields:
    """Little-endian fields of one record body, read in order."""

    def __init__(self, body: bytes) -> None:
        self.body = body
        self.position = 0

    def unsigned(self, size: int) -> int:
        end = self.position + size
        if end > len(self.body):
            raise ValueError("record shorter than its fields")
        value = int.from_bytes(self.body[self.position : end], "little")
        self.position = end
        return value

    def text(self) -> str:
        length = self.unsigned(4)
        end = self.position + length
        if end > len(self.body):
            raise ValueError("record shorter than its fields")
        value = self.body[self.position : end].decode()
        self.position = end
        return value
