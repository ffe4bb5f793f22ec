"""What every rig process does the same way: options, signals, peers' liveliness.

Each process (master, drive, plant) parses the common options below, opens one zenoh
session, declares its liveliness token only once its subscribers are in place, stops
cleanly on SIGINT or SIGTERM, and watches its peers' tokens to react when one dies.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import os
import sys
import threading
import time
from collections import Counter
from collections.abc import Callable

import zenoh

from contract.access_control import AccessControl
from contract.errors import ConfigError
from contract.keys import Keys
from contract.pacing import Pacing
from contract.profile import DEFAULT_PROFILE, PROFILE_NAMES, Profile, with_overrides
from contract.profile_file import load_profile
from contract.session import SessionConfig, TlsIdentity, log_refusals, open_session
from contract.stop_signal import StopSignal, ignore_stop_signals

DEFAULT_CYCLE_S = 1e-3
"""Default bus cycle T [s]."""


def add_profile_argument(parser: argparse.ArgumentParser) -> None:
    """``--profile`` and ``--layers``: which non-idealities the plant or drive has
    (:mod:`contract.profile`); read them back with :func:`profile_from_arguments`."""
    parser.add_argument(
        "--profile",
        default=DEFAULT_PROFILE,
        metavar="NAME|FILE",
        help=f"non-idealities: {', '.join(PROFILE_NAMES)} or a profile file (TOML; default "
        f"{DEFAULT_PROFILE}); an option of a single layer below overrides the profile's value",
    )
    parser.add_argument(
        "--layers",
        default=None,
        metavar="JSON",
        help="some of the profile's values replaced, e.g. '{\"brake_engage_s\": 0.02}'",
    )


def profile_from_arguments(args: argparse.Namespace) -> Profile:
    """The profile ``--profile`` names with the values ``--layers`` replaces."""
    profile = load_profile(args.profile)
    if not args.layers:
        return profile
    try:
        overrides = json.loads(args.layers)
    except json.JSONDecodeError as error:
        raise ConfigError(
            f"--layers: expected a JSON object, got {args.layers!r}: {error}"
        ) from None
    return with_overrides(profile, overrides)


def add_common_arguments(parser: argparse.ArgumentParser) -> None:
    """Options every rig process takes."""
    group = parser.add_argument_group("rig")
    group.add_argument("--prefix", default="hil", help="key-expression prefix (default: hil)")
    group.add_argument(
        "--listen",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="zenoh endpoint to listen on, e.g. tcp/127.0.0.1:7447 (repeatable)",
    )
    group.add_argument(
        "--connect",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="zenoh endpoint of a peer to connect to (repeatable)",
    )
    group.add_argument(
        "--mode",
        choices=[p.value for p in Pacing],
        default=Pacing.LOCKSTEP.value,
        help="pacing: lockstep (virtual time, default) or realtime (wall clock)",
    )
    group.add_argument("--seed", type=int, default=0, help="seed of every random draw")
    group.add_argument(
        "--cycle-ms", type=float, default=DEFAULT_CYCLE_S * 1e3, help="bus cycle T [ms]"
    )
    group.add_argument(
        "--tls",
        default=None,
        metavar="DIR",
        help="run over TLS with mutual authentication, with the CA and this process's "
        "certificate and key from DIR (made by hil certs); the endpoints must be tls/…",
    )
    group.add_argument(
        "--no-low-latency",
        action="store_true",
        help="use zenoh's default transport instead of the low-latency one (all peers alike)",
    )


REALTIME_PRIORITIES = {"master": 50, "drive": 45, "plant": 40}
"""SCHED_FIFO priority of each role in realtime: the master first (it keeps the bus's
time), then the drives (they answer within the cycle), then the plant (its state is
latched at the next Sync0). Observers (dashboard, recorder) stay below every one. The
plant was once left at the normal priority: it then needed 0.8 of a CPU at 1 kHz and
at SCHED_FIFO tripped the kernel's real-time throttling; it needs 0.2–0.3 now, and at
normal priority its state was at most a cycle old at only 97 % of the Sync0s of a
1 kHz soak (99.9 % at SCHED_FIFO 40, docs/benchmark.md)."""

BUS_CPU_ROLES = frozenset({"master", "drive host"})
"""Realtime roles that share the first CPU, the plant taking the others."""


def request_realtime_priority(role: str) -> str:
    """Realtime: SCHED_FIFO at the role's priority for this thread and those it starts,
    and the CPUs it runs on.

    Call it before opening the zenoh session: threads inherit the policy and the CPUs
    of the thread that creates them, and zenoh's threads hold the GIL when they deliver
    a message; left at normal priority they made a SCHED_FIFO master wait behind busy
    processes (priority inversion: 42 ms p99 lateness measured at 1 kHz).

    ``role`` is a key of :data:`REALTIME_PRIORITIES`, or ``"drive host"`` (a drive
    process hosting several slaves, at the drives' priority). On a machine of two CPUs
    or more the bus (:data:`BUS_CPU_ROLES`: the master and a drive host) shares the
    first CPU and the plant takes the others: a pause of that CPU (a virtual machine's
    vCPU descheduled for milliseconds; cyclictest sees 8–50 ms here) then stops the
    master and its drives together, and the master re-phases with no reply lost, where
    before it went on alone on the other CPU and counted every frame of the pause short
    (ten in a row stopped 1 kHz soaks after 18 to 105 s). One process per drive is not
    pinned: six of them need more than one CPU at 1 kHz. Pinning the master alone, the
    others kept off its CPU, had left that CPU idle most of each cycle while the drives
    and the plant queued on the other. Returns what was set.
    """
    priority = REALTIME_PRIORITIES["drive" if role == "drive host" else role]
    if priority == 0:
        return "default"
    cpus = sorted(os.sched_getaffinity(0))
    pinned = ""
    if len(cpus) > 1 and (role in BUS_CPU_ROLES or role == "plant"):
        chosen = cpus[:1] if role in BUS_CPU_ROLES else cpus[1:]
        with contextlib.suppress(OSError):
            os.sched_setaffinity(0, chosen)
            pinned = f", CPU {','.join(str(cpu) for cpu in chosen)}"
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (PermissionError, AttributeError, OSError) as error:
        print(f"{role}: SCHED_FIFO not available ({error}); default scheduler", file=sys.stderr)
        return "default" + pinned
    return f"SCHED_FIFO {priority}{pinned}"


def freeze_garbage_collector() -> None:
    """Stop the cyclic garbage collector once a process is set up.

    A full collection walks every object pinocchio, numpy and zenoh left behind: tens
    of milliseconds, long enough to miss a cycle or trip a drive's watchdog. What the
    bus cycle allocates has no reference cycles, so reference counting frees it.
    """
    gc.collect()
    gc.freeze()
    gc.disable()


def run_process(prog: str, description: str | None, add_arguments, main) -> int:
    """``python -m <package>``: parse the process's options and run it.

    Once ``main`` has returned, SIGINT and SIGTERM are ignored: the process has done its
    work and only the interpreter's exit is left, during which Python puts the default
    handlers back. A launcher's stop signal that crossed a process's own stop (the
    recorder ending with the master's token, the master at the end of its run) would
    otherwise kill it there and turn its exit status into −2 or −15.
    """
    parser = argparse.ArgumentParser(prog=prog, description=description)
    add_arguments(parser)
    try:
        return main(parser.parse_args())
    finally:
        ignore_stop_signals()


def tls_identity(args: argparse.Namespace, identity: str) -> TlsIdentity | None:
    """``--tls DIR``: the files of ``identity`` (None without the option)."""
    return None if args.tls is None else TlsIdentity.from_directory(args.tls, identity)


def session_config(
    args: argparse.Namespace,
    identity: str,
    mode: str = "peer",
    connect: tuple[str, ...] | None = None,
    extra: dict | None = None,
) -> SessionConfig:
    """The zenoh settings the common options describe, for the process ``identity``
    (its certificate's name with ``--tls``, which also brings the rig's access control
    by role and the log of what zenoh refuses); ``connect`` replaces ``--connect``."""
    tls = tls_identity(args, identity)
    if tls is not None:
        log_refusals()
    return SessionConfig(
        listen=tuple(args.listen),
        connect=tuple(args.connect) if connect is None else connect,
        low_latency=not args.no_low_latency,
        tls=tls,
        access=AccessControl(args.prefix) if tls else None,
        mode=mode,
        extra=extra or {},
    )


class DropCounter(Counter):
    """Messages refused, by kind; logs the 1st, 10th, 100th… of each with the reason."""

    def __init__(self, who: str) -> None:
        super().__init__()
        self.who = who
        """Which process counts (for the log line)."""

    def drop(self, what: str, reason: object) -> None:
        """Count one refused ``what`` and say why when its count is a power of ten."""
        self[what] += 1
        count = self[what]
        if count == 10 ** (len(str(count)) - 1):
            print(
                f"{self.who}: dropped {count} bad {what}(s), latest: {reason}",
                file=sys.stderr,
                flush=True,
            )


class PeerWatch:
    """The set of live liveliness tokens under a key expression, with change callbacks."""

    def __init__(
        self,
        session: zenoh.Session,
        key_expr: str,
        on_change: Callable[[str, bool], None] | None = None,
    ) -> None:
        self._alive: set[str] = set()
        self._lock = threading.Condition()
        self._on_change = on_change
        self._subscriber = session.liveliness().declare_subscriber(
            key_expr, self._on_sample, history=True
        )

    def _on_sample(self, sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        alive = sample.kind == zenoh.SampleKind.PUT
        with self._lock:
            if alive:
                self._alive.add(key)
            else:
                self._alive.discard(key)
            self._lock.notify_all()
        if self._on_change is not None:
            self._on_change(key, alive)

    def alive(self) -> set[str]:
        """Keys of the tokens alive now."""
        with self._lock:
            return set(self._alive)

    def wait_for(self, keys: set[str], timeout: float, stop: StopSignal | None = None) -> set[str]:
        """Wait until every key in ``keys`` is alive; return those still missing."""
        deadline = time.monotonic() + timeout
        with self._lock:
            while not keys <= self._alive and not (stop is not None and stop.is_set()):
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    break
                self._lock.wait(min(remaining, 0.05))
            return keys - self._alive

    def close(self) -> None:
        self._subscriber.undeclare()


def open_rig_session(args: argparse.Namespace, identity: str) -> tuple[zenoh.Session, Keys]:
    """Open the session of the process ``identity`` and the keys the common options describe."""
    return open_session(session_config(args, identity)), Keys(args.prefix)
