"""Starting and stopping the rig's processes on one machine.

Each process gets the listen and connect options of :mod:`contract.rig_layout`.
Children get SIGTERM if the launcher itself dies, and are stopped with SIGINT, then
SIGKILL after a grace period, so nothing is left running and no port stays bound.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import random
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from contract.arm import JOINT_COUNT
from contract.errors import ConfigError, RigTimeoutError
from contract.rig_layout import RECORDER_ROLE, ROLES, RigLayout
from contract.stop_signal import STACKS_SIGNAL, STOP_SIGNALS

RECORDER_READY_S = 30.0
"""How long the launcher waits for the recorder's token before giving up [s] (the
recorder itself waits up to 10 s for the plant's and drives' tokens)."""

STOP_GRACE_S = 10.0
"""How long a process may take to stop after SIGINT before it is killed."""

RECORDER_SELF_STOP_S = 3.0
"""How long a launched recorder is given to stop by itself once the master has stopped
before it is signalled [s]: it ends 0.3 s after the master's token goes, then writes the
queue's rest and the footer (about 0.5 s measured on a loaded 2-core machine)."""

_PR_SET_PDEATHSIG = 1


def die_with_parent() -> None:  # pragma: no cover - runs in the child
    """Before a child's exec: SIGTERM to it when the thread that started it dies (Linux),
    so that a launcher killed outright leaves no process behind."""
    with contextlib.suppress(OSError):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def _prepare_child() -> None:  # pragma: no cover - runs in the child
    """Before the child's exec: :func:`die_with_parent`, and the stop signals blocked, as
    the mask survives exec, until the child's Python has its handlers in place
    (:func:`contract.stop_signal.hold_stop_signals`): a stop signal sent as it starts
    waits for them instead of killing it with a traceback."""
    die_with_parent()
    signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)


def _ephemeral_range() -> tuple[int, int]:
    try:
        low, high = Path("/proc/sys/net/ipv4/ip_local_port_range").read_text().split()
        return int(low), int(high)
    except (OSError, ValueError):
        return 32768, 60999


def free_base_port(count: int = len(ROLES) + 2, attempts: int = 200) -> int:
    """A base port with ``count`` consecutive free loopback ports, below the ephemeral range.

    Outside the ephemeral range on purpose: a peer that keeps dialling a port in that
    range before its listener is up can be given that very port as its own source
    port and connect to itself, after which the listener cannot bind (seen in tests).
    """
    low, _ = _ephemeral_range()
    top = min(low, 65535) - count
    rng = random.Random()
    for _ in range(attempts):
        base = rng.randrange(20000, max(20001, top))
        sockets = []
        try:
            for port in range(base, base + count):
                sock = socket.socket()
                sock.bind(("127.0.0.1", port))
                sockets.append(sock)
            return base
        except OSError:
            continue
        finally:
            for sock in sockets:
                sock.close()
    raise ConfigError(f"no {count} consecutive free loopback ports found below {low}")


@dataclass
class Child:
    """One launched process."""

    role: str
    """Which process of the rig."""
    process: subprocess.Popen
    """The OS process."""
    log_path: Path | None
    """Where its standard error goes (None: inherited)."""
    expected_exit: bool = False
    """Set when the launcher asked it to stop."""
    recording: Path | None = None
    """The file a recorder writes (None for every other process)."""


def _wait_for_exit(children: Sequence[Child], timeout_s: float) -> None:
    """Wait until every one of ``children`` has exited, or ``timeout_s`` has passed."""
    deadline = time.monotonic() + timeout_s
    for child in children:
        with contextlib.suppress(subprocess.TimeoutExpired):
            child.process.wait(timeout=max(0.0, deadline - time.monotonic()))


@dataclass
class Launcher:
    """Spawns rig processes and stops them all, whatever happens."""

    layout: RigLayout
    """Ports and prefix."""
    log_dir: Path | None = None
    """Directory for each process's log (None: inherit the terminal)."""
    children: list[Child] = field(default_factory=list)
    """Everything started so far."""
    here: frozenset[str] | None = None
    """The roles this launcher starts (``--host``: one host's processes); None: all."""
    tls: str | None = None
    """A secure rig: every process runs over TLS with its certificate from this directory
    (``hil certs``), the launcher's own sessions as the operator."""
    launch: dict[str, tuple[str, ...]] = field(default_factory=dict)
    """For a process that runs on another host: the command that starts it there, in its
    place (``hil.deployment``); a role not named here starts on this machine."""

    def start(
        self,
        role: str,
        module: str,
        arguments: Sequence[str],
        zenoh_arguments: Sequence[str] | None = None,
    ) -> Child | None:
        """Start ``python -m module`` as ``role`` with the rig's zenoh options (or those
        given); None when ``role`` runs on another host (:attr:`here`)."""
        if not self.starts(role):
            return None
        if zenoh_arguments is None:
            zenoh_arguments = self.layout.zenoh_arguments(role)
        command = [
            *self.launch.get(role, ()),
            sys.executable,
            "-m",
            module,
            *zenoh_arguments,
            *(("--tls", self.tls) if self.tls else ()),
            *arguments,
        ]
        log_path = None
        stderr = None
        if self.log_dir is not None:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            log_path = self.log_dir / f"{role}.log"
            stderr = log_path.open("w")
        environment = dict(os.environ, PYTHONUNBUFFERED="1")
        process = subprocess.Popen(
            command,
            stdin=subprocess.DEVNULL,
            stdout=stderr if stderr is not None else None,
            stderr=subprocess.STDOUT if stderr is not None else None,
            env=environment,
            preexec_fn=_prepare_child,
            start_new_session=True,  # a terminal's Ctrl-C reaches the launcher only
        )
        if stderr is not None:
            stderr.close()
        child = Child(role, process, log_path)
        self.children.append(child)
        return child

    def starts(self, role: str) -> bool:
        """Whether this launcher starts ``role`` (False: it runs on another host)."""
        return self.here is None or role in self.here

    def start_peers(
        self,
        mode: str,
        seed: int,
        cycle_ms: float,
        plant_args=(),
        drive_args=(),
        drive_host: bool = False,
    ):
        """Start the plant and the six drives: six processes, or one batching host."""
        common = ["--mode", mode, "--seed", str(seed), "--cycle-ms", repr(cycle_ms)]
        self.start("plant", "plant", [*common, *plant_args])
        if drive_host:
            slaves = [word for s in range(1, JOINT_COUNT + 1) for word in ("--slave", str(s))]
            self.start("drive1", "drive_emulator", [*common, *slaves, "--batch", *drive_args])
            return
        for slave in range(1, JOINT_COUNT + 1):
            self.start(
                f"drive{slave}", "drive_emulator", [*common, "--slave", str(slave), *drive_args]
            )

    def start_segment(
        self, interface: str, seed: int, cycle_ms: float, plant_args=(), segment_args=()
    ) -> None:
        """Start the plant and the EtherCAT segment on ``interface`` (in the drive host's
        place: its ports, its identity), both in realtime."""
        common = ["--mode", "realtime", "--seed", str(seed), "--cycle-ms", repr(cycle_ms)]
        self.start("plant", "plant", [*common, *plant_args])
        self.start(
            "drive1",
            "drive_emulator.ethercat",
            [*common, "--interface", interface, *segment_args],
        )

    def start_recorder(
        self,
        path: Path,
        mode: str,
        seed: int,
        cycle_ms: float,
        config_json: str,
        timeout_s: float = RECORDER_READY_S,
    ) -> Child:
        """Start the recorder into ``path`` and wait until its token says it is subscribed.

        Raises RigTimeoutError if it exits or does not declare its token within
        ``timeout_s`` (it is then stopped; see its log).
        """
        from contract.keys import Keys
        from contract.process import PeerWatch
        from contract.session import open_session
        from hil.deployment import client_session_config

        # The master and the processes started so far: a drive host leaves five drives'
        # ports unused, and the recorder dials a missing one every 20 ms.
        roles = ["master", *(c.role for c in self.children if c.role in ROLES)]
        child = self.start(
            RECORDER_ROLE,
            "recorder",
            [
                *("--mode", mode, "--seed", str(seed), "--cycle-ms", repr(cycle_ms)),
                *("--out", str(path), "--config-json", config_json),
            ],
            self.layout.recorder_arguments(roles),
        )
        child.recording = path
        key = Keys(self.layout.prefix).recorder_alive
        session = open_session(
            client_session_config(self.layout, self.tls, connect=(self.layout.recorder_endpoint,))
        )
        try:
            watch = PeerWatch(session, key)
            deadline = time.monotonic() + timeout_s
            while watch.wait_for({key}, min(0.2, max(0.0, deadline - time.monotonic()))):
                exited = child.process.poll() is not None
                if exited or time.monotonic() >= deadline:
                    self.stop(RECORDER_ROLE)
                    where = f"see {child.log_path}" if child.log_path else "see its output"
                    what = (
                        f"exited with {child.process.returncode} before it was ready"
                        if exited
                        else f"did not declare its token within {timeout_s:g} s"
                    )
                    raise RigTimeoutError(f"the recorder {what} ({where})")
            watch.close()
        finally:
            session.close()
        return child

    def unexpected_exits(self) -> list[tuple[str, int]]:
        """Children that exited without being asked to, with their exit codes."""
        return [
            (child.role, child.process.returncode)
            for child in self.children
            if child.process.poll() is not None and not child.expected_exit
        ]

    def stop(self, role: str | None = None, grace_s: float = STOP_GRACE_S) -> None:
        """SIGINT every child (or one role), then SIGKILL whatever is left after ``grace_s``.

        Every child: the recorder after the others, so that its file holds their end. A
        recorder stops by itself once the master's token is gone; when a master was
        launched it is given :data:`RECORDER_SELF_STOP_S` to do so before it is signalled,
        so that the launcher's stop does not cross its own.
        """
        if role is not None:
            self._stop_children([c for c in self.children if c.role == role], grace_s)
            return
        self._stop_children([c for c in self.children if c.role != RECORDER_ROLE], grace_s)
        recorders = [c for c in self.children if c.role == RECORDER_ROLE]
        if any(c.role == "master" for c in self.children):
            _wait_for_exit(recorders, RECORDER_SELF_STOP_S)
        self._stop_children(recorders, grace_s)

    def recording_problems(self) -> list[str]:
        """Why each launched recording is not complete (none: every one is finished).

        Judged by the file's own end (:func:`contract.log_file.finished_recording`), not by the
        recorder's exit status alone: a recorder that finished its file may still be
        killed on its way out, and one that exited 0 may have stopped on an error.
        """
        from contract.log_file import finished_recording

        problems = []
        for child in self.children:
            if child.recording is None:
                continue
            code = child.process.poll()
            reason = finished_recording(child.recording)
            if reason is None:
                problems.append(
                    f"{child.recording} has no clean end (the recorder exited with {code}; "
                    "hil log reads what it holds)"
                )
            elif reason.startswith("error"):
                problems.append(f"{child.recording}: the recorder stopped on {reason}")
        return problems

    def _stop_children(self, targets: list[Child], grace_s: float) -> None:
        for child in targets:
            child.expected_exit = True
            if child.process.poll() is None:
                child.process.send_signal(signal.SIGINT)
        deadline = time.monotonic() + grace_s
        for child in targets:
            remaining = max(0.0, deadline - time.monotonic())
            try:
                child.process.wait(timeout=remaining)
            except subprocess.TimeoutExpired:
                where = _ask_for_stacks(child)
                print(
                    f"hil: {child.role} did not stop within {grace_s} s, killing it{where}",
                    file=sys.stderr,
                )
                child.process.kill()
                child.process.wait()

    def __enter__(self) -> Launcher:
        return self

    def __exit__(self, *_exc) -> None:
        self.stop()


STACKS_WAIT_S = 0.5
"""How long a hung process is given to write its threads' stacks before it is killed [s]."""


def _ask_for_stacks(child: Child) -> str:
    """Have a hung rig process write its threads' stacks to its log (each calls
    :func:`contract.stop_signal.hold_stop_signals` first); what to add to the kill's
    message."""
    if child.log_path is None:
        return ""
    with contextlib.suppress(OSError):
        child.process.send_signal(STACKS_SIGNAL)
        time.sleep(STACKS_WAIT_S)
        return f" (its threads' stacks are at the end of {child.log_path})"
    return ""
