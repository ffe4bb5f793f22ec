"""Helpers for tests that start the real rig: processes, zenoh on loopback, cleanup."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

from contract.rig_layout import ROLES
from hil.launcher import free_base_port

RUN_TIMEOUT_S = 240.0
"""Upper bound for one rig run in a test (a stuck rig fails the test, never hangs CI)."""


def rig_processes(prefix: str) -> list[tuple[int, str]]:
    """(pid, command line) of every live process started with ``--prefix prefix``."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            words = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if b"--prefix" in words and prefix.encode() in words:
            found.append((int(entry.name), b" ".join(words).decode(errors="replace")))
    return found


SLOT_VARIABLE = "HIL_TEST_SLOT"
"""Set in the environment of every command a test starts, and so of everything those
start (a campaign's Dask workers, a campaign run's rig)."""


def slot_processes(prefix: str) -> list[tuple[int, str]]:
    """(pid, command line) of every live process whose environment carries the slot's
    marker: whatever a test's command started, whatever its prefix."""
    marker = f"{SLOT_VARIABLE}={prefix}".encode()
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            if marker not in (entry / "environ").read_bytes().split(b"\0"):
                continue
            line = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        found.append((int(entry.name), line))
    return found


def bound_ports(base_port: int, others: tuple[int, ...] = ()) -> list[int]:
    """Ports of the rig's range (and ``others``) that something still listens on."""
    bound = []
    for port in (*range(base_port, base_port + len(ROLES) + 4), *others):
        with socket.socket() as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                probe.bind(("127.0.0.1", port))
            except OSError:
                bound.append(port)
    return bound


class RigRun:
    """One ``hil run`` or ``hil up`` in a subprocess, on its own ports and prefix."""

    def __init__(self, tmp_path: Path) -> None:
        self.prefix = f"t{uuid.uuid4().hex[:10]}"
        # The rig's range and one more port after it, for the dashboard's page.
        # … and one after that for a router (hil up --router).
        self.base_port = free_base_port(count=len(ROLES) + 4)
        self.dashboard_port = self.base_port + len(ROLES) + 2
        """HTTP port of ``hil up``'s dashboard (never the default 8080 a user may run)."""
        self.out = tmp_path / self.prefix
        self.process: subprocess.Popen | None = None

    def command(self, verb: str, *arguments: str) -> list[str]:
        words = [sys.executable, "-m", "hil.cli", verb]
        if verb not in ("reproduce", "campaign", "tune", "calibrate"):
            # A campaign's runs each take free ports and a prefix of their own.
            words += ["--prefix", self.prefix, "--base-port", str(self.base_port)]
        words += list(arguments)
        if (
            verb in ("run", "up", "reproduce", "repeatability", "soak")
            and "--model" not in arguments
        ):
            # Independent of an identified_model.json a developer may have made here.
            words += ["--model", "nominal"]
        if verb in ("run", "soak") and "--out" not in arguments:
            words += ["--out", str(self.out)]
        if verb == "up":
            words += ["--log-dir", str(self.out / "logs")]
            if "--dashboard-port" not in arguments:
                words += ["--dashboard-port", str(self.dashboard_port)]
        return words

    def start(
        self, verb: str, *arguments: str, env: dict | None = None, launch: tuple[str, ...] = ()
    ) -> subprocess.Popen:
        """Start ``hil verb`` (through ``launch``, e.g. in another host's namespace)."""
        self.out.mkdir(parents=True, exist_ok=True)
        self.log = (self.out / f"{verb}.log").open("w")
        self.process = subprocess.Popen(
            [*launch, *self.command(verb, *arguments)],
            stdout=self.log,
            stderr=subprocess.STDOUT,
            env={**os.environ, SLOT_VARIABLE: self.prefix, **(env or {})},
        )
        return self.process

    def wait(self, timeout: float = RUN_TIMEOUT_S) -> int:
        assert self.process is not None
        code = self.process.wait(timeout=timeout)
        self.log.close()
        return code

    def run(self, *arguments: str, timeout: float = RUN_TIMEOUT_S, env=None, launch=()) -> int:
        self.start("run", *arguments, env=env, launch=launch)
        return self.wait(timeout)

    def result(self) -> dict:
        return json.loads((self.out / "result.json").read_text())

    def output(self) -> str:
        return "\n".join(p.read_text() for p in sorted(self.out.rglob("*.log")))

    def status(self, *arguments: str, launch: tuple[str, ...] = ()) -> dict:
        """``hil status --json`` of this rig (with ``arguments``; run through ``launch``,
        e.g. in another host's network namespace)."""
        completed = subprocess.run(
            [
                *launch,
                sys.executable,
                "-m",
                "hil.cli",
                "status",
                "--json",
                "--prefix",
                self.prefix,
                "--base-port",
                str(self.base_port),
                "--timeout",
                "1",
                *arguments,
            ],
            capture_output=True,
            text=True,
            timeout=60,
        )
        return json.loads(completed.stdout) if completed.stdout.strip() else {}

    def pid_of(self, needle: str) -> int:
        for pid, command in rig_processes(self.prefix):
            if needle in command:
                return pid
        raise AssertionError(f"no live process matching {needle!r}")

    def wait_for(self, predicate, timeout: float, what: str):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = predicate()
            if value:
                return value
            time.sleep(0.3)
        raise AssertionError(f"timed out after {timeout} s waiting for {what}\n{self.output()}")

    def cleanup(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.process.kill()
        for pid, _ in rig_processes(self.prefix):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)


@pytest.fixture
def rig(tmp_path):
    """A fresh rig slot; anything it left running is killed afterwards."""
    slot = RigRun(tmp_path)
    yield slot
    slot.cleanup()


def assert_nothing_left(slot: RigRun) -> None:
    """No process of the rig runs and no port of its range (or the dashboard's) is bound."""
    ports = (slot.dashboard_port,)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and (
        rig_processes(slot.prefix) or bound_ports(slot.base_port, ports)
    ):
        time.sleep(0.2)
    assert rig_processes(slot.prefix) == []
    assert bound_ports(slot.base_port, ports) == []
    while time.monotonic() < deadline and slot_processes(slot.prefix):
        time.sleep(0.2)
    assert slot_processes(slot.prefix) == []


def all_enabled(report: dict) -> dict | None:
    """A ``hil status`` report in which eight processes run, the six slaves are in OP and
    Operation enabled and the master runs (None otherwise)."""
    slaves = report.get("slaves", [])
    ok = len(slaves) == 6 and all(
        s.get("al_state") == "OP" and s.get("cia402_state") == "OPERATION_ENABLED" for s in slaves
    )
    running = (report.get("master") or {}).get("phase") == "RUNNING"
    return report if ok and running and len(report["processes"]) == 8 else None


def without_timing(result: dict) -> dict:
    """The parts of a result that a lockstep seed determines."""
    return {key: value for key, value in result.items() if key != "timing"}


def master_status_seen(rig, session, what: str) -> dict:
    """The first status the master publishes that ``session`` receives (waits 30 s)."""
    statuses: list[bytes] = []
    subscriber = session.declare_subscriber(
        f"{rig.prefix}/master/status", lambda sample: statuses.append(sample.payload.to_bytes())
    )
    try:
        rig.wait_for(lambda: statuses, 30, what)
    finally:
        subscriber.undeclare()
    return json.loads(statuses[0])


def answers(session, key: str, payload: bytes, timeout_s: float = 0.5) -> list[bytes]:
    """What the rig's processes answer a query: the replies with a payload. (An error
    reply may be zenoh's own ``Timeout`` for a query a process dropped; anything else
    would be a refusal by the rig, which the caller did not expect.)"""
    replies = list(session.get(key, payload=payload, timeout=timeout_s))
    errors = {r.err.payload.to_string() for r in replies if r.ok is None}
    assert errors <= {"Timeout"}, errors
    return [r.ok.payload.to_bytes() for r in replies if r.ok is not None]
