"""The launcher's handling of a recorder (hil/launcher.py): where it listens and dials,
and that it is stopped after every other process."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import time

import pytest

from contract.errors import RigTimeoutError
from contract.rig_layout import RECORDER_ROLE, ROLES, RigLayout
from hil.launcher import Child, Launcher, free_base_port
from tests.recording_samples import sample_recording

STOPPING_S = 0.3
"""How long a stand-in process takes to stop after SIGINT [s]."""


def test_a_recorder_dials_every_process_and_listens_on_its_own_port():
    layout = RigLayout(base_port=20000, prefix="lab")
    arguments = layout.zenoh_arguments(RECORDER_ROLE)
    assert arguments[:4] == ["--prefix", "lab", "--listen", "tcp/127.0.0.1:20009"]
    dialled = [arguments[i + 1] for i, word in enumerate(arguments) if word == "--connect"]
    assert dialled == layout.all_endpoints()
    assert layout.recorder_endpoint not in layout.all_endpoints()
    assert layout.recorder_endpoint != layout.dashboard_endpoint
    assert int(layout.recorder_endpoint.rsplit(":", 1)[1]) == 20000 + len(ROLES) + 1


def stand_in(role: str, stamps) -> Child:
    """A process that writes when it got SIGINT and when it is about to exit."""
    script = textwrap.dedent(
        f"""
        import signal, sys, time
        def on_interrupt(*_):
            print("interrupted", time.monotonic(), flush=True)
            time.sleep({STOPPING_S})
            print("exiting", time.monotonic(), flush=True)
            sys.exit(0)
        signal.signal(signal.SIGINT, on_interrupt)
        print("ready", flush=True)
        time.sleep(60)
        """
    )
    log = (stamps / f"{role}.log").open("w")
    process = subprocess.Popen([sys.executable, "-c", script], stdout=log)
    return Child(role, process, None)


def stamp(stamps, role: str, what: str) -> float:
    for line in (stamps / f"{role}.log").read_text().splitlines():
        if line.startswith(what):
            return float(line.split()[1])
    raise AssertionError(f"{role} never said {what!r}")


def test_stopping_everything_stops_the_recorder_after_the_others(tmp_path):
    launcher = Launcher(RigLayout(base_port=20000))
    roles = ["master", RECORDER_ROLE, "plant", "drive1"]
    launcher.children = [stand_in(role, tmp_path) for role in roles]
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and not all(
        "ready" in (tmp_path / f"{r}.log").read_text() for r in roles
    ):
        time.sleep(0.05)
    launcher.stop(grace_s=10)
    assert all(child.process.returncode == 0 for child in launcher.children)
    last_other_exit = max(stamp(tmp_path, r, "exiting") for r in roles if r != RECORDER_ROLE)
    assert stamp(tmp_path, RECORDER_ROLE, "interrupted") >= last_other_exit
    # The others were stopped together, not one after the other.
    starts = [stamp(tmp_path, r, "interrupted") for r in roles if r != RECORDER_ROLE]
    assert max(starts) - min(starts) < STOPPING_S


def test_a_launched_recorder_dials_only_the_master_and_the_processes_started():
    layout = RigLayout(base_port=20000, prefix="lab")
    arguments = layout.recorder_arguments(["master", "plant", "drive1"])
    dialled = [arguments[i + 1] for i, word in enumerate(arguments) if word == "--connect"]
    assert dialled == [layout.endpoint(r) for r in ("master", "plant", "drive1")]
    assert arguments[2:4] == ["--listen", layout.recorder_endpoint]


def test_a_recorder_that_cannot_start_is_reported_with_its_exit_code(tmp_path):
    launcher = Launcher(RigLayout(base_port=free_base_port()), tmp_path / "logs")
    with pytest.raises(RigTimeoutError, match=r"exited with 2 before it was ready.*recorder\.log"):
        # A directory cannot be the file: the recorder refuses it at once.
        launcher.start_recorder(tmp_path, "lockstep", 0, 1.0, "{}", timeout_s=30)
    assert "recorder:" in (tmp_path / "logs" / "recorder.log").read_text()
    assert all(child.process.poll() is not None for child in launcher.children)


def exited(code: int) -> subprocess.Popen:
    process = subprocess.Popen([sys.executable, "-c", f"import os; os._exit({code & 0xFF})"])
    process.wait()
    process.returncode = code  # as a signal's death reads: −2 for SIGINT
    return process


def test_a_finished_recording_is_complete_whatever_its_recorder_s_exit_status(tmp_path):
    path = tmp_path / "run.mcap"
    sample_recording(path)
    launcher = Launcher(RigLayout(base_port=20000))
    launcher.children = [Child(RECORDER_ROLE, exited(-2), None, recording=path)]
    assert launcher.recording_problems() == []


def test_a_recording_without_its_end_is_incomplete_even_after_exit_0(tmp_path):
    path = tmp_path / "run.mcap"
    sample_recording(path)
    path.write_bytes(path.read_bytes()[:-100])
    launcher = Launcher(RigLayout(base_port=20000))
    launcher.children = [Child(RECORDER_ROLE, exited(0), None, recording=path)]
    (problem,) = launcher.recording_problems()
    assert "run.mcap has no clean end (the recorder exited with 0" in problem


def test_a_process_that_does_not_stop_leaves_its_stacks_in_its_log_and_is_killed(tmp_path, capsys):
    script = textwrap.dedent(
        """
        import signal, threading, time
        from contract.stop_signal import hold_stop_signals
        hold_stop_signals()
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a process stuck past its stop
        def stuck_in_a_wait():
            threading.Event().wait()
        print("ready", flush=True)
        stuck_in_a_wait()
        """
    )
    log_path = tmp_path / "plant.log"
    with log_path.open("w") as log:
        process = subprocess.Popen([sys.executable, "-c", script], stdout=log, stderr=log)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and "ready" not in log_path.read_text():
        time.sleep(0.05)
    launcher = Launcher(RigLayout(base_port=20000))
    launcher.children = [Child("plant", process, log_path)]
    launcher.stop(grace_s=0.5)
    assert process.returncode == -9
    assert f"its threads' stacks are at the end of {log_path}" in capsys.readouterr().err
    assert "in stuck_in_a_wait" in log_path.read_text()
