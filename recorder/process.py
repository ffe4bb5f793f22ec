"""The recorder process: every message of a running rig into one MCAP file.

Joins the rig as a client, as the dashboard does (it dials every process's endpoint,
or ``--connect``), subscribes to every key the rig publishes
(:func:`recorded_key_expressions`) and to every liveliness token, waits (bounded) until
it sees the plant's and the drives' tokens, then declares ``{prefix}/recorder/alive``
so that a launcher can start the master knowing that nothing will be missed. Zenoh's
callbacks only queue what comes (:mod:`recorder.message_queue`); one thread writes it
(:mod:`recorder.writer_thread`, :mod:`recorder.log_writer`).

It stops on SIGINT or SIGTERM, or by itself once the master's token, having been seen,
disappears (the run is over), and then writes the summary and the footer. Killed, it
leaves a file whose every record up to the last flush (100 ms) can be read.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import threading
import time
from datetime import datetime, timezone
from pathlib import Path

import zenoh

from contract import __version__ as hil_version
from contract.arm import JOINT_COUNT
from contract.errors import ConfigError
from contract.keys import Keys
from contract.process import PeerWatch, add_common_arguments, session_config
from contract.rig_layout import (
    RECORDER_ROLE,
    add_base_port_argument,
    add_router_argument,
    client_endpoints,
    client_mode,
)
from contract.session import close_session, open_session
from contract.stop_signal import StopSignal
from contract.wire import WIRE_VERSION
from recorder.log_writer import LogWriter
from recorder.message_queue import DEFAULT_CAPACITY, MessageQueue, Received, TokenChange
from recorder.writer_thread import WriterThread

RIG_WAIT_S = 10.0
"""How long to wait for the plant's and drives' tokens before declaring ours anyway [s]."""

LINGER_S = 0.3
"""After the master's token went: how long to keep taking the others' last messages [s]."""

FINISH_TIMEOUT_S = 8.0
"""How long writing the queue's rest and the footer may take at the stop [s] (within the
launcher's 10 s grace before SIGKILL)."""

POLL_S = 0.1
"""How often the main loop looks at the stop conditions [s]."""

FAST_RETRY = {
    "connect/retry": {"period_init_ms": 10, "period_max_ms": 20, "period_increase_factor": 1.5}
}
"""Dial a process that is not up yet every 20 ms at most (the rig's own peers back off
to 500 ms): started before the master, the recorder must be linked to it before its
first frame, which follows its start by little more than its bring-up."""


def recorded_key_expressions(keys: Keys) -> tuple[str, ...]:
    """Every key expression the rig publishes on (queries and replies are not recorded)."""
    return (
        keys.output_frame,
        keys.input_frames,
        keys.input_batches,
        keys.plant_state,
        keys.plant_commands,
        keys.plant_command_batches,
        keys.all_telemetry,
        keys.active_faults,
        keys.events,
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_common_arguments(parser)
    group = parser.add_argument_group("recorder")
    group.add_argument("--out", type=Path, required=True, help="MCAP file to write")
    add_base_port_argument(group)
    add_router_argument(group)
    group.add_argument(
        "--config-json",
        default="{}",
        help="a JSON object recorded in the file's 'rig' metadata (the launching command's "
        "configuration: law, case, …)",
    )
    group.add_argument(
        "--queue-size",
        type=int,
        default=DEFAULT_CAPACITY,
        help=f"messages held for the writer at most; more are dropped and counted "
        f"(default {DEFAULT_CAPACITY})",
    )
    group.add_argument(
        "--wait-for-rig-s",
        type=float,
        default=RIG_WAIT_S,
        help="how long to wait for the plant's and drives' tokens before declaring the "
        f"recorder's own [s] (default {RIG_WAIT_S:g})",
    )


def _parse_config(text: str) -> dict:
    try:
        config = json.loads(text)
    except ValueError as error:
        raise ConfigError(f"--config-json must be a JSON object: {error}") from None
    if not isinstance(config, dict):
        raise ConfigError(f"--config-json must be a JSON object, got {type(config).__name__}")
    return config


def rig_metadata(args: argparse.Namespace, config: dict) -> dict[str, str]:
    """The ``rig`` metadata record: what a reader needs to know about the run."""
    return {
        "prefix": args.prefix,
        "mode": args.mode,
        "seed": str(args.seed),
        "cycle_s": repr(args.cycle_ms * 1e-3),
        "command_line": shlex.join(getattr(sys, "orig_argv", sys.argv)),
        "hil_version": hil_version,
        "wire_version": str(WIRE_VERSION),
        "started_utc": datetime.now(timezone.utc).isoformat(timespec="milliseconds"),
        "config": json.dumps(config),
    }


class _RigWatch:
    """Token changes go to the queue; the master's going (after it came) ends the recording."""

    def __init__(self, keys: Keys, queue: MessageQueue) -> None:
        self._master = keys.master_alive
        self._queue = queue
        self._master_seen = False
        self.master_gone = threading.Event()
        """Set when the master's token disappears after having been seen."""

    def on_change(self, key: str, alive: bool) -> None:
        self._queue.put_token_change(TokenChange(key, alive, time.time_ns()))
        if key != self._master:
            return
        if alive:
            self._master_seen = True
        elif self._master_seen:
            self.master_gone.set()


def _callback(queue: MessageQueue):
    put = queue.put
    now = time.time_ns

    def on_sample(sample: zenoh.Sample) -> None:
        put(Received(str(sample.key_expr), sample.payload.to_bytes(), now()))

    return on_sample


def main(args: argparse.Namespace) -> int:
    stop = StopSignal()
    stop.install()
    try:
        keys = Keys(args.prefix)
        config = _parse_config(args.config_json)
        if not args.cycle_ms > 0:
            raise ConfigError(f"--cycle-ms must be positive, got {args.cycle_ms}")
        if args.queue_size < 1:
            raise ConfigError(f"--queue-size must be at least 1, got {args.queue_size}")
        if args.wait_for_rig_s < 0:
            raise ConfigError(f"--wait-for-rig-s must be ≥ 0, got {args.wait_for_rig_s}")
        connect = client_endpoints(args)
        zenoh_config = session_config(args, RECORDER_ROLE, client_mode(args), connect, FAST_RETRY)
        args.out.parent.mkdir(parents=True, exist_ok=True)
        stream = args.out.open("wb")
    except (ConfigError, OSError) as error:
        print(f"recorder: {error}", file=sys.stderr)
        return 2
    queue = MessageQueue(args.queue_size)
    writer = LogWriter(stream, keys.prefix, args.cycle_ms * 1e-3)
    writer.write_rig_metadata(rig_metadata(args, config))
    thread = WriterThread(queue, writer)
    thread.start()
    session = None
    subscribers = []
    watch = None
    token = None
    try:
        session = open_session(zenoh_config)
        on_sample = _callback(queue)
        subscribers = [
            session.declare_subscriber(k, on_sample) for k in recorded_key_expressions(keys)
        ]
        rig = _RigWatch(keys, queue)
        watch = PeerWatch(session, keys.all_alive, rig.on_change)
        expected = {keys.plant_alive, *(keys.slave_alive(s) for s in range(1, JOINT_COUNT + 1))}
        missing = watch.wait_for(expected, args.wait_for_rig_s, stop)
        token = session.liveliness().declare_token(keys.recorder_alive)
        print(
            f"recorder: recording the rig under '{keys.prefix}' to {args.out} (connecting to "
            f"{len(connect)} endpoint(s)"
            + (f"; not seen within {args.wait_for_rig_s:g} s: {sorted(missing)}" if missing else "")
            + ")",
            file=sys.stderr,
            flush=True,
        )
        while not stop.wait(POLL_S):
            if not thread.is_alive():
                stop.set("error: writing failed")
            elif rig.master_gone.is_set():
                # The master sent its last; the others' last messages are on their way.
                stop.wait(LINGER_S)
                stop.set("the master's token disappeared: the run is over")
    except ConfigError as error:
        print(f"recorder: {error}", file=sys.stderr)
        stop.set(f"error: {error}")
    finally:
        # No more callbacks, then the rest of the queue and the footer, then the session:
        # a session's close has no timeout, and the file must be complete before it.
        for subscriber in subscribers:
            subscriber.undeclare()
        if watch is not None:
            watch.close()
        if token is not None:
            token.undeclare()
        finished = thread.stop(stop.reason or "stopped", FINISH_TIMEOUT_S)
        if session is not None:
            close_session(session, "recorder")
    counts = thread.counts
    if not finished or counts is None:
        print(f"recorder: {args.out} left without its footer ({thread.error})", file=sys.stderr)
        return 1
    messages = sum(counts.messages.values())
    gaps = sum(g["gaps"] for g in counts.gaps.values())
    print(
        f"recorder: stopped ({stop.reason}); {messages} messages on {len(counts.messages)} "
        f"channels, master frames up to cycle {counts.last_master_cycle}, {gaps} gap(s), "
        f"{sum(counts.malformed.values())} malformed, {counts.dropped.total} dropped; "
        f"{args.out}",
        file=sys.stderr,
        flush=True,
    )
    return 0 if not stop.reason.startswith("error") else 1
