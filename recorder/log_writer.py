"""Writing one recording: messages, token changes and the recorder's own events to MCAP.

Laid out as :mod:`contract.log_file` says. Used from one thread only (the writer thread).
Unchunked on purpose: each record goes to the file as it comes, so that a file cut by
a SIGKILL keeps every record written before the last flush (``flush_if_due``); chunks
would hold up to a chunk of messages in memory, and a reader could recover none of an
unfinished one.
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import time
from collections import Counter
from dataclasses import dataclass
from typing import BinaryIO

from mcap.writer import CompressionType, IndexType, Writer

from contract import __version__ as hil_version
from contract.log_file import (
    JSON_ENCODING,
    PROFILE,
    RECORDER_EVENTS_TOPIC,
    RECORDER_GAPS_TOPIC,
    RECORDING_METADATA,
    RIG_METADATA,
    WIRE_ENCODING,
    CycleGaps,
    Gap,
    WireClass,
    header_cycle,
    is_json_topic,
    json_cycle,
    schema_text,
    topic_kind,
    topic_of,
    wire_class_of,
)
from recorder.message_queue import DropCount, Received, TokenChange

FLUSH_PERIOD_S = 0.1
"""Longest time a written record stays in the process's buffer: what a SIGKILL can lose."""

MASTER_FRAMES_TOPIC = "ecat/out"
"""The master's frames: their cycle dates the recorder's events."""

MASTER_TOKEN_TOPIC = "master/alive"
"""The master's liveliness token."""

RECORDER_TOKEN_TOPIC = "recorder/alive"
"""A recorder's own token (its own or another recorder's: never a lost peer)."""

_UINT64_MAX = (1 << 64) - 1


@dataclass
class _Channel:
    """One topic's channel and what has been seen on it."""

    channel_id: int
    wire_class: WireClass | None
    """The class its messages decode as; None for JSON or an unknown binary topic."""
    json: bool
    """Carries JSON objects."""
    gaps: CycleGaps | None
    """Gap tracking, for topics with one message per cycle."""
    messages: int = 0
    malformed: int = 0


@dataclass(frozen=True)
class RecordingCounts:
    """What a recording holds so far."""

    messages: dict[str, int]
    """Messages per topic."""
    malformed: dict[str, int]
    """Messages per topic whose header is not that of the topic's type, or JSON that is
    not an object (recorded raw all the same; ``hil log`` checks every field)."""
    gaps: dict[str, dict[str, int]]
    """Per topic with a message per cycle: ``{"gaps": n, "missing": m}``."""
    dropped: DropCount
    """Messages the queue dropped before they could be written."""
    last_master_cycle: int | None
    """Cycle of the latest master frame written."""


class LogWriter:
    """One MCAP recording of the rig under ``prefix``, into ``stream``.

    ``stream`` is the open file (binary, buffered), closed by :meth:`finish`; ``cycle_s``
    the bus cycle T [s], for publish and event times; the file is flushed at least every
    ``flush_period_s`` [s] while messages come.
    """

    def __init__(
        self,
        stream: BinaryIO,
        prefix: str,
        cycle_s: float,
        flush_period_s: float = FLUSH_PERIOD_S,
    ) -> None:
        self.stream = stream
        self.prefix = prefix
        self.cycle_s = cycle_s
        self.flush_period_s = flush_period_s
        self.last_master_cycle: int | None = None
        """Cycle of the latest master frame written (None before the first)."""
        self._cycle_ns = round(cycle_s * 1e9)
        self._channels: dict[str, _Channel] = {}
        self._schemas: dict[str, int] = {}
        self._alive: set[str] = set()
        self._dropped = DropCount(0, {})
        self._malformed_reported: Counter[str] = Counter()
        self._writer = Writer(
            stream,
            use_chunking=False,
            compression=CompressionType.NONE,
            index_types=IndexType.ALL,
        )
        self._writer.start(profile=PROFILE, library=f"xb4-hil recorder {hil_version}")
        self._last_flush = time.monotonic()

    # ------------------------------------------------------------------ writing

    def write_rig_metadata(self, entries: dict[str, str]) -> None:
        """The ``rig`` metadata record (configuration); flushed at once."""
        self._writer.add_metadata(RIG_METADATA, entries)
        self.flush()

    def write(self, item: Received | TokenChange) -> None:
        """Write one item taken from the queue."""
        if isinstance(item, TokenChange):
            self._token_change(item)
        else:
            self.write_message(item.key, item.payload, item.receive_time_ns)

    def write_message(self, key: str, payload: bytes, receive_time_ns: int) -> None:
        """Record one message on its topic's channel; count it, and its gap if any."""
        topic = topic_of(key, self.prefix)
        channel = self._channels.get(topic) or self._open_channel(topic, payload)
        channel.messages += 1
        cycle = None
        if channel.json:
            message, cycle = json_cycle(payload)
            good = message is not None
        else:
            wire_class = channel.wire_class or wire_class_of(payload)
            cycle = header_cycle(wire_class, payload) if wire_class is not None else None
            good = cycle is not None
        publish_time = receive_time_ns
        if cycle is not None and cycle * self._cycle_ns <= _UINT64_MAX:
            publish_time = cycle * self._cycle_ns
        self._writer.add_message(channel.channel_id, receive_time_ns, payload, publish_time)
        if not good:
            channel.malformed += 1
            self._report_malformed(topic)
            return
        if channel.gaps is not None and cycle is not None:
            gap = channel.gaps.add(cycle)
            if gap is not None:
                self._write_gap(topic, gap, receive_time_ns)
        if topic == MASTER_FRAMES_TOPIC and cycle is not None:
            self.last_master_cycle = cycle

    def write_event(self, kind: str, text: str, time_ns: int, **fields: object) -> None:
        """One of the recorder's own events, dated by the latest master frame."""
        cycle = self.last_master_cycle
        event = {
            "cycle": cycle,
            "time_s": None if cycle is None else cycle * self.cycle_s,
            "source": "recorder",
            "kind": kind,
            "text": text,
            **fields,
        }
        self._write_own(RECORDER_EVENTS_TOPIC, event, time_ns, cycle)

    def note_drops(self, dropped: DropCount, time_ns: int) -> None:
        """Record that the queue dropped messages, if it dropped more since last time."""
        new = dropped.total - self._dropped.total
        if new <= 0:
            return
        self._dropped = dropped
        self.write_event(
            "recorder_drop",
            f"recorder queue full: {new} message(s) dropped (total {dropped.total})",
            time_ns,
            dropped_total=dropped.total,
        )

    def flush_if_due(self) -> None:
        """Flush the file if the last flush is older than the flush period."""
        if time.monotonic() - self._last_flush >= self.flush_period_s:
            self.flush()

    def flush(self) -> None:
        """Hand every written record to the OS (it survives this process's SIGKILL)."""
        self.stream.flush()
        self._last_flush = time.monotonic()

    def counts(self) -> RecordingCounts:
        """What was written so far."""
        return RecordingCounts(
            messages={topic: c.messages for topic, c in self._channels.items()},
            malformed={topic: c.malformed for topic, c in self._channels.items() if c.malformed},
            gaps={
                topic: {"gaps": summary.gaps, "missing": summary.missing_cycles}
                for topic, c in self._channels.items()
                if c.gaps is not None
                for summary in (c.gaps.summary(),)
            },
            dropped=self._dropped,
            last_master_cycle=self.last_master_cycle,
        )

    def finish(self, stop_reason: str) -> RecordingCounts:
        """Write the ``recording`` metadata, the summary and the footer; close the file."""
        counts = self.counts()
        self._writer.add_metadata(
            RECORDING_METADATA,
            {
                "stop_reason": stop_reason,
                "messages": json.dumps(counts.messages),
                "malformed": json.dumps(counts.malformed),
                "gaps": json.dumps(counts.gaps),
                "dropped": str(counts.dropped.total),
                "dropped_by_key": json.dumps(counts.dropped.by_key),
                "last_master_cycle": json.dumps(counts.last_master_cycle),
            },
        )
        self._writer.finish()
        self.stream.flush()
        # Not a real file (a test's buffer) or a file system without fsync: flushed is enough.
        with contextlib.suppress(OSError, ValueError):
            os.fsync(self.stream.fileno())
        self.stream.close()
        return counts

    # ---------------------------------------------------------------- internals

    def _open_channel(self, topic: str, first_payload: bytes) -> _Channel:
        if is_json_topic(topic):
            channel_id = self._writer.register_channel(topic, JSON_ENCODING, 0)
            channel = _Channel(channel_id, None, True, None)
        else:
            kind = topic_kind(topic)
            wire_class = kind.wire_class if kind is not None else wire_class_of(first_payload)
            schema_id = self._schema_id(wire_class) if wire_class is not None else 0
            channel_id = self._writer.register_channel(topic, WIRE_ENCODING, schema_id)
            gaps = CycleGaps() if kind is not None and kind.every_cycle else None
            channel = _Channel(channel_id, wire_class, False, gaps)
        self._channels[topic] = channel
        return channel

    def _schema_id(self, wire_class: WireClass) -> int:
        name = wire_class.__name__
        if name not in self._schemas:
            self._schemas[name] = self._writer.register_schema(
                name, WIRE_ENCODING, schema_text(wire_class)
            )
        return self._schemas[name]

    def _token_change(self, change: TokenChange) -> None:
        topic = topic_of(change.key, self.prefix)
        if change.alive:
            self._alive.add(topic)
            self.write_event(
                "token_appeared", f"{topic} appeared", change.receive_time_ns, key=topic
            )
            return
        self._alive.discard(topic)
        if topic == MASTER_TOKEN_TOPIC:
            kind, text = "token_disappeared", f"{topic} disappeared: the master stopped"
        elif MASTER_TOKEN_TOPIC in self._alive and topic != RECORDER_TOKEN_TOPIC:
            # The master stops first when a rig is stopped; a peer gone before it died.
            kind, text = "peer_lost", f"{topic} disappeared while the master ran"
        else:
            kind, text = "token_disappeared", f"{topic} disappeared"
        self.write_event(kind, text, change.receive_time_ns, key=topic)

    def _write_gap(self, topic: str, gap: Gap, time_ns: int) -> None:
        content = {"topic": topic, **gap.to_dict()}
        self._write_own(RECORDER_GAPS_TOPIC, content, time_ns, gap.next_cycle)

    def _write_own(self, topic: str, content: dict, time_ns: int, cycle: int | None) -> None:
        channel = self._channels.get(topic)
        if channel is None:
            channel = self._open_channel(topic, b"")
        channel.messages += 1
        publish_time = time_ns if cycle is None else min(cycle * self._cycle_ns, _UINT64_MAX)
        self._writer.add_message(
            channel.channel_id, time_ns, json.dumps(content).encode(), publish_time
        )

    def _report_malformed(self, topic: str) -> None:
        self._malformed_reported[topic] += 1
        count = self._malformed_reported[topic]
        if count == 10 ** (len(str(count)) - 1):
            print(
                f"recorder: {count} malformed message(s) on {topic} (recorded raw)",
                file=sys.stderr,
                flush=True,
            )
