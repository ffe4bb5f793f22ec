"""``hil log FILE [--csv DIR] [--json]``: what a recording holds, and its export to CSV.

Reads a file written by the recorder (``hil run --record``, ``hil up --record``,
``hil record``), cut short or not (:class:`~contract.log_file.LogReader`), in one pass:
the configuration (the ``rig`` metadata), the master frames' first and last cycle,
messages and malformed ones per channel, gaps per channel with one message per cycle
(found anew from the messages, so a truncated file gets them too), the events (the
master's, the recorder's: tokens appearing and disappearing, queue drops; fault
announcements), the errors among them, and how the file ended.

Exit status: 0 for a complete log of a clean run; 1 when the log shows a problem (an
error event, a lost peer, gaps, malformed messages, recorder drops, or a file cut
short: the summary lists which), so that a script can check a recording with it; 2
for a file that is not MCAP or cannot be read.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import json
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from contract.log_file import (
    ERROR_KINDS,
    FAULTS_TOPIC_PREFIX,
    JSON_ENCODING,
    MASTER_EVENTS_TOPIC,
    RECORDER_EVENTS_TOPIC,
    RECORDING_METADATA,
    RIG_METADATA,
    ChannelInfo,
    CycleGaps,
    Gap,
    LogMessage,
    LogReader,
    NotMcapError,
    WireClass,
    decode_wire,
    topic_kind,
    wire_class_of,
)
from contract.wire import (
    InputBatch,
    InputFrame,
    OutputFrame,
    PlantState,
    Telemetry,
)

SHOWN_GAPS = 5
"""Gap ranges listed per channel (the counts cover them all)."""

DEFAULT_CYCLE_S = 1e-3
"""Bus cycle assumed when the file's metadata is missing (cut before it) [s]."""

MASTER_FRAMES_TOPIC = "ecat/out"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", type=Path, help="an MCAP file written by the recorder")
    parser.add_argument(
        "--csv",
        type=Path,
        default=None,
        metavar="DIR",
        help="export ecat_out.csv, ecat_in.csv, plant_state.csv, telemetry.csv and "
        "events.csv to this directory",
    )
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")


# -------------------------------------------------------------------------- results


@dataclass(frozen=True)
class ChannelSummary:
    """One channel of the recording."""

    topic: str
    message_encoding: str
    schema: str | None
    """The wire class its messages are (None: JSON or unknown)."""
    messages: int
    malformed: int
    """Messages that did not decode (recorded raw)."""
    first_cycle: int | None
    last_cycle: int | None
    gaps: int | None
    """Places where cycles are missing; None for a channel without one message per cycle."""
    missing_cycles: int | None
    out_of_order: int | None
    first_gaps: tuple[Gap, ...]

    def to_dict(self) -> dict:
        return {
            "topic": self.topic,
            "message_encoding": self.message_encoding,
            "schema": self.schema,
            "messages": self.messages,
            "malformed": self.malformed,
            "first_cycle": self.first_cycle,
            "last_cycle": self.last_cycle,
            "gaps": self.gaps,
            "missing_cycles": self.missing_cycles,
            "out_of_order": self.out_of_order,
            "first_gaps": [gap.to_dict() for gap in self.first_gaps],
        }


@dataclass(frozen=True)
class LogEvent:
    """An event of the run, from the master, the recorder or a fault announcement."""

    cycle: int | None
    time_s: float | None
    """Bus time of the cycle [s]."""
    source: str
    """``master``, ``recorder``, or the target of a fault announcement (``slave 3``)."""
    kind: str
    """The master's kinds (``phase``, ``injection``, ``error``, …), the recorder's
    (``token_appeared``, ``token_disappeared``, ``peer_lost``, ``recorder_drop``), or
    ``faults`` for an announcement of the active faults."""
    text: str
    topic: str
    """The channel it came on."""
    log_time_ns: int
    """When the recorder received it [ns since the Unix epoch]."""

    @property
    def error(self) -> bool:
        return self.kind in ERROR_KINDS

    def to_dict(self) -> dict:
        return {
            "cycle": self.cycle,
            "time_s": self.time_s,
            "source": self.source,
            "kind": self.kind,
            "text": self.text,
            "topic": self.topic,
            "log_time_ns": self.log_time_ns,
        }


@dataclass(frozen=True)
class LogSummary:
    """What ``hil log`` reports about one file."""

    path: Path
    file_bytes: int
    configuration: dict
    """The ``rig`` metadata: prefix, mode, seed, cycle_s, command_line, hil_version,
    wire_version, started_utc, and ``config`` (what the launching command passed)."""
    recording: dict | None
    """The ``recording`` metadata of a clean stop (stop_reason, counts), else None."""
    clean_end: bool
    """Footer read: the recorder stopped cleanly."""
    ending_detail: str
    """Where a file that did not end cleanly was cut."""
    messages: int
    malformed: int
    first_cycle: int | None
    """First master frame's cycle."""
    last_cycle: int | None
    """Last master frame's cycle."""
    cycle_s: float
    wall_s: float
    """From the first message received to the last [s]."""
    channels: tuple[ChannelSummary, ...]
    events: tuple[LogEvent, ...]
    dropped: int
    """Messages the recorder's queue dropped."""
    csv_rows: dict[str, int] | None = None
    """Rows written per CSV file (header not counted), when exported."""

    @property
    def cycles(self) -> int:
        """Master frames' cycles from first to last."""
        if self.first_cycle is None or self.last_cycle is None:
            return 0
        return self.last_cycle - self.first_cycle + 1

    @property
    def duration_s(self) -> float:
        """Bus time the master frames cover [s]."""
        return self.cycles * self.cycle_s

    @property
    def errors(self) -> tuple[LogEvent, ...]:
        return tuple(event for event in self.events if event.error)

    @property
    def ending(self) -> str:
        if self.clean_end:
            reason = (self.recording or {}).get("stop_reason")
            return "ended cleanly" + (f" (stopped: {reason})" if reason else "")
        last = "no master frame" if self.last_cycle is None else f"up to cycle {self.last_cycle}"
        return f"truncated (no footer): {self.messages} messages read {last} ({self.ending_detail})"

    def problems(self) -> list[str]:
        """What makes this log not a complete record of a clean run (empty: nothing)."""
        found = []
        if not self.clean_end:
            found.append(self.ending)
        if self.errors:
            found.append(f"{len(self.errors)} error event(s)")
        gaps = sum(c.gaps or 0 for c in self.channels)
        if gaps:
            found.append(f"{gaps} gap(s)")
        if self.malformed:
            found.append(f"{self.malformed} malformed message(s)")
        if self.dropped:
            found.append(f"{self.dropped} message(s) dropped by the recorder")
        return found

    def to_dict(self) -> dict:
        return {
            "file": str(self.path),
            "file_bytes": self.file_bytes,
            "configuration": self.configuration,
            "recording": self.recording,
            "clean_end": self.clean_end,
            "truncated": not self.clean_end,
            "ending": self.ending,
            "messages": self.messages,
            "malformed": self.malformed,
            "master_frames": {
                "first_cycle": self.first_cycle,
                "last_cycle": self.last_cycle,
                "cycles": self.cycles,
            },
            "cycle_s": self.cycle_s,
            "duration_s": self.duration_s,
            "wall_s": self.wall_s,
            "channels": {c.topic: c.to_dict() for c in self.channels},
            "gaps": sum(c.gaps or 0 for c in self.channels),
            "events": [event.to_dict() for event in self.events],
            "errors": [event.to_dict() for event in self.errors],
            "dropped": self.dropped,
            "problems": self.problems(),
            "csv_rows": self.csv_rows,
        }

    def text(self) -> str:
        return "\n".join(_text_lines(self))


# ------------------------------------------------------------------------ reading


@dataclass
class _ChannelCount:
    info: ChannelInfo
    wire_class: WireClass | None
    gaps: CycleGaps | None
    messages: int = 0
    malformed: int = 0
    first_cycle: int | None = None
    last_cycle: int | None = None

    def summary(self) -> ChannelSummary:
        gaps = self.gaps.summary() if self.gaps is not None else None
        return ChannelSummary(
            topic=self.info.topic,
            message_encoding=self.info.message_encoding,
            schema=self.info.schema_name,
            messages=self.messages,
            malformed=self.malformed,
            first_cycle=self.first_cycle,
            last_cycle=self.last_cycle,
            gaps=None if gaps is None else gaps.gaps,
            missing_cycles=None if gaps is None else gaps.missing_cycles,
            out_of_order=None if gaps is None else gaps.out_of_order,
            first_gaps=() if gaps is None else gaps.first_gaps,
        )


@dataclass
class _Summarizer:
    """Takes each message once, decoded; builds the summary and feeds the CSV export."""

    cycle_s: Callable[[], float]
    export: _CsvExport | None = None
    channels: dict[int, _ChannelCount] = field(default_factory=dict)
    events: list[LogEvent] = field(default_factory=list)
    dropped: int = 0
    first_log_ns: int | None = None
    last_log_ns: int | None = None

    def add(self, message: LogMessage) -> None:
        count = self.channels.get(message.channel.channel_id)
        if count is None:
            count = self._channel(message.channel)
        count.messages += 1
        if self.first_log_ns is None:
            self.first_log_ns = message.log_time_ns
        self.last_log_ns = message.log_time_ns
        if message.channel.message_encoding == JSON_ENCODING:
            self._json(count, message)
            return
        wire_class = count.wire_class or wire_class_of(message.data)
        decoded = decode_wire(wire_class, message.data) if wire_class is not None else None
        if decoded is None:
            count.malformed += 1
            return
        cycle = decoded.cycle
        if count.first_cycle is None:
            count.first_cycle = cycle
        count.last_cycle = cycle if count.last_cycle is None else max(count.last_cycle, cycle)
        if count.gaps is not None:
            count.gaps.add(cycle)
        if self.export is not None:
            self.export.add(decoded)

    def _channel(self, info: ChannelInfo) -> _ChannelCount:
        kind = topic_kind(info.topic) if info.message_encoding != JSON_ENCODING else None
        wire_class = kind.wire_class if kind is not None else None
        gaps = CycleGaps(SHOWN_GAPS) if kind is not None and kind.every_cycle else None
        count = _ChannelCount(info, wire_class, gaps)
        self.channels[info.channel_id] = count
        return count

    def _json(self, count: _ChannelCount, message: LogMessage) -> None:
        try:
            content = json.loads(message.data)
        except ValueError:
            content = None
        if not isinstance(content, dict):
            count.malformed += 1
            return
        topic = message.channel.topic
        cycle = content.get("cycle")
        cycle = cycle if isinstance(cycle, int) and not isinstance(cycle, bool) else None
        if cycle is not None:
            if count.first_cycle is None:
                count.first_cycle = cycle
            count.last_cycle = cycle if count.last_cycle is None else max(count.last_cycle, cycle)
        time_s = content.get("time_s")
        if not isinstance(time_s, (int, float)) or isinstance(time_s, bool):
            time_s = None if cycle is None else cycle * self.cycle_s()
        if topic.startswith(FAULTS_TOPIC_PREFIX):
            active = content.get("active")
            faults = "; ".join(str(a) for a in active) if isinstance(active, list) else ""
            source, kind = str(content.get("target", topic)), "faults"
            text = f"active faults: {faults}" if faults else "no active fault"
        elif topic in (MASTER_EVENTS_TOPIC, RECORDER_EVENTS_TOPIC):
            source = str(content.get("source", "master" if topic == MASTER_EVENTS_TOPIC else ""))
            kind, text = str(content.get("kind", "")), str(content.get("text", ""))
            total = content.get("dropped_total")
            if kind == "recorder_drop" and isinstance(total, int):
                self.dropped = max(self.dropped, total)
        else:
            return  # the recorder's gap records: gaps are counted from the messages
        self.events.append(LogEvent(cycle, time_s, source, kind, text, topic, message.log_time_ns))


def _configuration(metadata: dict[str, str]) -> dict:
    configuration: dict = dict(metadata)
    for name, convert in (("seed", int), ("cycle_s", float), ("wire_version", int)):
        if name in configuration:
            with contextlib.suppress(ValueError):  # else shown as written
                configuration[name] = convert(configuration[name])
    if "config" in configuration:
        with contextlib.suppress(ValueError):
            configuration["config"] = json.loads(configuration["config"])
    return configuration


def summarize(path: Path, csv_directory: Path | None = None) -> LogSummary:
    """Read ``path`` once; with ``csv_directory``, export its CSV files on the way.

    Raises NotMcapError for a file that is not MCAP.
    """
    reader = LogReader(Path(path))

    def cycle_s() -> float:
        value = reader.metadata.get(RIG_METADATA, {}).get("cycle_s")
        try:
            return float(value) if value is not None else DEFAULT_CYCLE_S
        except ValueError:
            return DEFAULT_CYCLE_S

    messages = reader.messages()
    first = next(messages, None)  # raises NotMcapError before any CSV file is made
    export = _CsvExport(csv_directory) if csv_directory is not None else None
    summarizer = _Summarizer(cycle_s, export)
    try:
        if first is not None:
            summarizer.add(first)
        for message in messages:
            summarizer.add(message)
    finally:
        if export is not None:
            export.close(summarizer.events)
    ending = reader.ending
    assert ending is not None  # set when messages() is exhausted
    channels = tuple(
        sorted((c.summary() for c in summarizer.channels.values()), key=lambda c: c.topic)
    )
    frames = next((c for c in channels if c.topic == MASTER_FRAMES_TOPIC), None)
    recording = reader.metadata.get(RECORDING_METADATA)
    dropped = summarizer.dropped
    if recording is not None:
        with contextlib.suppress(ValueError):
            dropped = max(dropped, int(recording.get("dropped", "0")))
    wall_s = 0.0
    if summarizer.first_log_ns is not None and summarizer.last_log_ns is not None:
        wall_s = (summarizer.last_log_ns - summarizer.first_log_ns) * 1e-9
    return LogSummary(
        path=Path(path),
        file_bytes=ending.file_bytes,
        configuration=_configuration(reader.metadata.get(RIG_METADATA, {})),
        recording=dict(recording) if recording is not None else None,
        clean_end=ending.clean,
        ending_detail=ending.detail,
        messages=sum(c.messages for c in channels),
        malformed=sum(c.malformed for c in channels),
        first_cycle=None if frames is None else frames.first_cycle,
        last_cycle=None if frames is None else frames.last_cycle,
        cycle_s=cycle_s(),
        wall_s=wall_s,
        channels=channels,
        events=tuple(summarizer.events),
        dropped=dropped,
        csv_rows=None if export is None else dict(export.rows),
    )


# ---------------------------------------------------------------------------- CSV


CSV_FILES = ("ecat_out.csv", "ecat_in.csv", "plant_state.csv", "telemetry.csv", "events.csv")
"""What ``--csv DIR`` writes, each with a header row."""


class _CsvExport:
    """The run as CSV: one row per frame, slave input, plant state, telemetry, event."""

    def __init__(self, directory: Path) -> None:
        directory.mkdir(parents=True, exist_ok=True)
        self.directory = directory
        self._files: dict[str, TextIO] = {}
        self._writers: dict[str, Any] = {}
        self.rows: dict[str, int] = dict.fromkeys(CSV_FILES, 0)
        for name in CSV_FILES:
            stream = (directory / name).open("w", newline="")
            self._files[name] = stream
            self._writers[name] = csv.writer(stream)
        self._headers_written: set[str] = set()
        self._header(
            "ecat_in.csv",
            [
                "cycle",
                "slave",
                "statusword",
                "position_counts",
                "torque_per_mille",
                "error_code",
                "working_counter",
                "sync0_offset_ns",
            ],
        )

    def _header(self, name: str, columns: list[str]) -> None:
        if name not in self._headers_written:
            self._writers[name].writerow(columns)
            self._headers_written.add(name)

    def _row(self, name: str, values: list) -> None:
        self._writers[name].writerow(values)
        self.rows[name] += 1

    def add(self, message: object) -> None:
        """Take one decoded wire message (kinds without a CSV file are skipped)."""
        if isinstance(message, OutputFrame):
            count = len(message.outputs)
            self._header(
                "ecat_out.csv",
                ["cycle"]
                + [
                    column
                    for slave in range(1, count + 1)
                    for column in (f"controlword_{slave}", f"target_torque_per_mille_{slave}")
                ],
            )
            values: list = [message.cycle]
            for output in message.outputs:
                values += [output.controlword, output.target_torque_per_mille]
            self._row("ecat_out.csv", values)
        elif isinstance(message, InputFrame):
            self._input(message)
        elif isinstance(message, InputBatch):
            for frame in message.frames:
                self._input(frame)
        elif isinstance(message, PlantState):
            joints = range(1, len(message.positions_rad) + 1)
            self._header(
                "plant_state.csv",
                ["cycle"]
                + [f"q{j}_rad" for j in joints]
                + [f"qd{j}_rad_s" for j in joints]
                + [f"tau{j}_nm" for j in joints],
            )
            self._row(
                "plant_state.csv",
                [
                    message.cycle,
                    *message.positions_rad,
                    *message.velocities_rad_s,
                    *message.applied_torques_nm,
                ],
            )
        elif isinstance(message, Telemetry):
            joints = range(1, len(message.reference_rad) + 1)
            self._header(
                "telemetry.csv",
                [
                    "cycle",
                    "time_s",
                    "phase",
                    "working_counter",
                    "expected_working_counter",
                    "wkc_errors",
                    "missed_cycles",
                    "lateness_ns",
                    "execution_ns",
                ]
                + [f"reference{j}_rad" for j in joints]
                + [f"measured{j}_rad" for j in joints]
                + [f"torque{j}_nm" for j in joints],
            )
            self._row(
                "telemetry.csv",
                [
                    message.cycle,
                    message.time_ns * 1e-9,
                    message.phase.name,
                    message.working_counter,
                    message.expected_working_counter,
                    message.wkc_errors,
                    message.missed_cycles,
                    message.lateness_ns,
                    message.execution_ns,
                    *message.reference_rad,
                    *message.measured_rad,
                    *message.torque_nm,
                ],
            )

    def _input(self, frame: InputFrame) -> None:
        self._row(
            "ecat_in.csv",
            [
                frame.cycle,
                frame.slave,
                frame.statusword,
                frame.position_counts,
                frame.torque_per_mille,
                frame.error_code,
                frame.working_counter,
                frame.sync0_offset_ns,
            ],
        )

    def close(self, events: list[LogEvent]) -> None:
        """Write the events and the headers of files that got no row; close every file."""
        self._header(
            "events.csv", ["cycle", "time_s", "source", "kind", "topic", "text", "log_time_ns"]
        )
        for event in events:
            self._row(
                "events.csv",
                [
                    event.cycle,
                    event.time_s,
                    event.source,
                    event.kind,
                    event.topic,
                    event.text,
                    event.log_time_ns,
                ],
            )
        for name in CSV_FILES:
            self._header(name, ["cycle"])
        for stream in self._files.values():
            stream.close()


# --------------------------------------------------------------------------- text


def _text_lines(summary: LogSummary) -> list[str]:
    configuration = summary.configuration
    config = configuration.get("config")
    config = config if isinstance(config, dict) else {}
    lines = [
        f"file      {summary.path} ({summary.file_bytes / 1e6:.2f} MB): {summary.ending}",
    ]
    if configuration:
        cycle = configuration.get("cycle_s")
        cycle_text = f"{cycle * 1e3:g} ms" if isinstance(cycle, float) else str(cycle)
        lines.append(
            f"rig       prefix {configuration.get('prefix')!r}, {configuration.get('mode')}, "
            f"seed {configuration.get('seed')}, cycle {cycle_text}, "
            f"hil {configuration.get('hil_version')}, wire version "
            f"{configuration.get('wire_version')}, started {configuration.get('started_utc')}"
        )
        shown = {k: v for k, v in config.items() if v not in (None, [], "") and k != "command_line"}
        if shown:
            lines.append("config    " + ", ".join(f"{k} {v}" for k, v in shown.items()))
        command = config.get("command_line") or configuration.get("command_line")
        if command:
            lines.append(f"command   {command}")
    else:
        lines.append("rig       no configuration (the file was cut before it)")
    if summary.first_cycle is None:
        lines.append("cycles    no master frame")
    else:
        lines.append(
            f"cycles    master frames {summary.first_cycle}..{summary.last_cycle}: "
            f"{summary.cycles} cycles, {summary.duration_s:.3f} s of bus time "
            f"({summary.wall_s:.2f} s recorded)"
        )
    lines.append(
        f"messages  {summary.messages} on {len(summary.channels)} channels, "
        f"{summary.malformed} malformed, {summary.dropped} dropped by the recorder"
    )
    lines.append(
        f"  {'channel':<22s} {'encoding':<8s} {'schema':<18s} {'messages':>9s} "
        f"{'malformed':>9s} {'cycles':>17s} {'gaps':>5s} {'missing':>8s}"
    )
    for channel in summary.channels:
        span = "" if channel.first_cycle is None else f"{channel.first_cycle}..{channel.last_cycle}"
        gaps = "" if channel.gaps is None else str(channel.gaps)
        missing = "" if channel.missing_cycles is None else str(channel.missing_cycles)
        lines.append(
            f"  {channel.topic:<22s} {channel.message_encoding:<8s} {channel.schema or '':<18s} "
            f"{channel.messages:>9d} {channel.malformed:>9d} {span:>17s} {gaps:>5s} {missing:>8s}"
        )
    gapped = [c for c in summary.channels if c.gaps]
    if gapped:
        lines.append("gaps")
        for channel in gapped:
            ranges = ", ".join(
                str(g.after_cycle + 1)
                if g.missing == 1
                else f"{g.after_cycle + 1}..{g.next_cycle - 1}"
                for g in channel.first_gaps
            )
            more = ", …" if channel.gaps > len(channel.first_gaps) else ""
            lines.append(
                f"  {channel.topic}: {channel.gaps} gap(s), {channel.missing_cycles} cycle(s) "
                f"missing: {ranges}{more}"
            )
    else:
        lines.append("gaps      none")
    lines.append(f"events    {len(summary.events)}")
    for event in summary.events:
        cycle = "" if event.cycle is None else str(event.cycle)
        lines.append(f"  {cycle:>9s}  {event.source:<9s} {event.kind:<18s} {event.text}")
    if summary.errors:
        lines.append(f"errors    {len(summary.errors)}")
        for event in summary.errors:
            lines.append(f"  cycle {event.cycle}: {event.source} {event.kind}: {event.text}")
    else:
        lines.append("errors    none")
    if summary.csv_rows is not None:
        lines.append(
            "csv       "
            + ", ".join(f"{name} {rows} rows" for name, rows in summary.csv_rows.items())
        )
    problems = summary.problems()
    lines.append(
        "verdict   " + ("; ".join(problems) if problems else "a complete log of a clean run")
    )
    return lines


def main(args: argparse.Namespace) -> int:
    try:
        summary = summarize(args.file, args.csv)
    except NotMcapError as error:
        print(f"hil log: {error}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(summary.to_dict(), indent=2))
    else:
        print(summary.text())
    return 1 if summary.problems() else 0
