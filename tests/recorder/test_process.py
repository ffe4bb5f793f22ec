"""The recorder process against a stand-in rig over real zenoh on loopback: it declares its
token once subscribed, records what comes, stops by itself when the master's token goes,
and on SIGTERM; bad options are refused."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
import uuid

import pytest

from contract.keys import Keys
from contract.log_file import finished_recording
from contract.process import PeerWatch
from contract.rig_layout import RECORDER_ROLE, RigLayout
from contract.session import SessionConfig, loopback_endpoint, open_session
from hil.launcher import Child, Launcher, free_base_port
from hil.log import summarize
from tests.recording_samples import master_event, output_frame

READY_TIMEOUT_S = 30.0
EXIT_TIMEOUT_S = 30.0

RACE_ATTEMPTS = 12
"""Recorders stopped while their own stop is under way, per signal."""

SIGNAL_PERIOD_S = 0.002
"""While a recorder is stopping, a stop signal every this long [s]."""

MASTER_GONE = "the master's token disappeared: the run is over"


@pytest.fixture
def stand_in_rig():
    """A session that listens like a rig process and holds the plant's and drives' tokens."""
    port = free_base_port(count=1)
    keys = Keys(f"t{uuid.uuid4().hex[:10]}")
    session = open_session(SessionConfig(listen=(loopback_endpoint(port),)))
    tokens = [session.liveliness().declare_token(keys.plant_alive)]
    tokens += [session.liveliness().declare_token(keys.slave_alive(s)) for s in range(1, 7)]
    yield session, keys, loopback_endpoint(port)
    for token in tokens:
        token.undeclare()
    session.close()


def start_recorder(keys: Keys, endpoint: str, path, *extra: str) -> subprocess.Popen:
    command = [sys.executable, "-m", "recorder", "--prefix", keys.prefix, "--connect", endpoint]
    command += ["--seed", "11", "--out", str(path), *extra]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def wait_ready(session, keys: Keys, recorder: subprocess.Popen) -> None:
    watch = PeerWatch(session, keys.recorder_alive)
    try:
        deadline = time.monotonic() + READY_TIMEOUT_S
        while watch.wait_for({keys.recorder_alive}, 0.2):
            assert recorder.poll() is None, recorder.stdout.read()
            assert time.monotonic() < deadline, "the recorder's token never came"
    finally:
        watch.close()


def test_it_records_the_rig_and_stops_when_the_master_s_token_goes(stand_in_rig, tmp_path):
    session, keys, endpoint = stand_in_rig
    path = tmp_path / "run.mcap"
    config = json.dumps({"law": "nsc", "case": "2"})
    recorder = start_recorder(keys, endpoint, path, "--config-json", config)
    try:
        wait_ready(session, keys, recorder)
        master = session.liveliness().declare_token(keys.master_alive)
        time.sleep(0.2)
        for cycle in range(100):
            if cycle != 50:
                session.put(keys.output_frame, output_frame(cycle))
        session.put(keys.output_frame, b"not a frame")
        session.put(keys.events, master_event(99, "phase", "STOPPED"))
        session.put(keys.active_faults_plant, b'{"target": "plant", "cycle": 3, "active": []}')
        time.sleep(0.3)
        master.undeclare()
        output, _ = recorder.communicate(timeout=EXIT_TIMEOUT_S)
    finally:
        if recorder.poll() is None:
            recorder.kill()
    assert recorder.returncode == 0, output
    assert "the master's token disappeared" in output
    summary = summarize(path)
    assert summary.clean_end, summary.text()
    assert summary.configuration["prefix"] == keys.prefix
    assert summary.configuration["seed"] == 11 and summary.configuration["mode"] == "lockstep"
    assert summary.configuration["config"] == {"law": "nsc", "case": "2"}
    assert "-m recorder" in summary.configuration["command_line"]
    channels = {c.topic: c for c in summary.channels}
    frames = channels["ecat/out"]
    assert (frames.messages, frames.malformed, frames.gaps, frames.missing_cycles) == (100, 1, 1, 1)
    kinds = [(e.source, e.kind, e.text.split()[0]) for e in summary.events]
    assert ("recorder", "token_appeared", "plant/alive") in kinds
    assert ("recorder", "token_appeared", "master/alive") in kinds
    assert ("master", "phase", "STOPPED") in kinds
    assert ("plant", "faults", "no") in kinds
    gone = next(e for e in summary.events if e.kind == "token_disappeared")
    assert gone.text.startswith("master/alive disappeared") and gone.cycle == 99
    assert summary.errors == ()


def test_sigterm_stops_it_cleanly(stand_in_rig, tmp_path):
    session, keys, endpoint = stand_in_rig
    path = tmp_path / "run.mcap"
    recorder = start_recorder(keys, endpoint, path)
    try:
        wait_ready(session, keys, recorder)
        for cycle in range(10):
            session.put(keys.output_frame, output_frame(cycle))
        time.sleep(0.3)
        recorder.send_signal(signal.SIGTERM)
        output, _ = recorder.communicate(timeout=EXIT_TIMEOUT_S)
    finally:
        if recorder.poll() is None:
            recorder.kill()
    assert recorder.returncode == 0, output
    summary = summarize(path)
    assert summary.clean_end and summary.recording["stop_reason"] == "SIGTERM"
    assert summary.cycles == 10


def stop_by_itself(
    session,
    keys: Keys,
    endpoint: str,
    path,
    signal_after_s: float | None,
    number: signal.Signals = signal.SIGINT,
):
    """Start a recorder, let it see the master's token come and go, and from
    ``signal_after_s`` after the token went (None: never) send it signal ``number`` every
    :data:`SIGNAL_PERIOD_S` until it exits. Returns its exit status, how long it took to
    exit after the token went [s], and its output."""
    recorder = start_recorder(keys, endpoint, path)
    try:
        wait_ready(session, keys, recorder)
        master = session.liveliness().declare_token(keys.master_alive)
        session.put(keys.output_frame, output_frame(1))
        time.sleep(0.2)
        master.undeclare()
        gone = time.monotonic()
        deadline = gone + EXIT_TIMEOUT_S
        if signal_after_s is not None:
            time.sleep(signal_after_s)
            while recorder.poll() is None and time.monotonic() < deadline:
                recorder.send_signal(number)
                time.sleep(SIGNAL_PERIOD_S)
        output, _ = recorder.communicate(timeout=max(0.0, deadline - time.monotonic()))
        return recorder.returncode, time.monotonic() - gone, output
    finally:
        if recorder.poll() is None:
            recorder.kill()
            recorder.wait()


def test_stop_signals_crossing_its_own_stop_leave_a_finished_file_and_exit_0(
    stand_in_rig, tmp_path
):
    """The launcher's stop signal and the recorder's own stop (the master's token went),
    in every order: signals from a point anywhere in the recorder's own shutdown until it
    has exited, so that every phase of it is hit, the interpreter's exit included."""
    session, keys, endpoint = stand_in_rig
    code, took_s, output = stop_by_itself(session, keys, endpoint, tmp_path / "0.mcap", None)
    assert code == 0 and finished_recording(tmp_path / "0.mcap") == MASTER_GONE, output
    for attempt in range(RACE_ATTEMPTS):
        path = tmp_path / f"{attempt + 1}.mcap"
        after_s = took_s * attempt / (RACE_ATTEMPTS - 1)
        number = (signal.SIGINT, signal.SIGTERM)[attempt % 2]
        code, _, output = stop_by_itself(session, keys, endpoint, path, after_s, number)
        assert code == 0, f"signalled {after_s:.3f} s after the token went: {output}"
        reason = finished_recording(path)
        assert reason in (MASTER_GONE, "SIGINT", "SIGTERM"), (after_s, reason, output)


def test_the_launcher_waits_for_a_recorder_that_stops_by_itself(stand_in_rig, tmp_path):
    session, keys, endpoint = stand_in_rig
    path = tmp_path / "run.mcap"
    launcher = Launcher(RigLayout(base_port=free_base_port(), prefix=keys.prefix))
    recorder = start_recorder(keys, endpoint, path)
    launcher.children = [Child(RECORDER_ROLE, recorder, None, recording=path)]
    master = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    launcher.children.append(Child("master", master, None))
    try:
        wait_ready(session, keys, recorder)
        token = session.liveliness().declare_token(keys.master_alive)
        time.sleep(0.2)
        token.undeclare()
        launcher.stop()
    finally:
        for child in launcher.children:
            if child.process.poll() is None:
                child.process.kill()
    assert recorder.returncode == 0
    # It was not signalled: it stopped for its own reason.
    assert finished_recording(path) == MASTER_GONE
    assert launcher.recording_problems() == []


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--config-json", "[1, 2]", "must be a JSON object"),
        ("--config-json", "{bad", "must be a JSON object"),
        ("--queue-size", "0", "at least 1"),
        ("--prefix", "bad prefix", "key prefix"),
    ],
)
def test_bad_options_are_refused_before_anything_is_written(tmp_path, option, value, message):
    path = tmp_path / "run.mcap"
    completed = subprocess.run(
        [sys.executable, "-m", "recorder", "--out", str(path), option, value],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert completed.returncode == 2 and message in completed.stderr
    assert not path.exists()
