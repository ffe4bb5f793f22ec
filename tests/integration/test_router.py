"""``hil up --router``: clients that come and go dial one router instead of every
process, and the router is never on the rig's cycle path."""

from __future__ import annotations

import signal
import subprocess
import sys

import pytest

from contract.rig_layout import ROLES
from hil.log import summarize
from tests.integration.conftest import (
    all_enabled,
    answers,
    assert_nothing_left,
    master_status_seen,
    rig_processes,
)

pytestmark = pytest.mark.integration


def test_clients_join_through_the_router_and_the_rig_goes_on_without_it(rig, tmp_path):
    rig.start("up", "--router", "--no-dashboard", "--trajectory", "hold")
    router = f"tcp/127.0.0.1:{rig.base_port + len(ROLES) + 3}"
    try:
        report = rig.wait_for(
            lambda: all_enabled(rig.status("--router")),
            60,
            "eight processes and six enabled slaves, seen through the router",
        )
        assert report["plant"]["live_joints"] == [1, 2, 3, 4, 5, 6]

        # A recorder that dials the router alone records the rig's traffic.
        recording = tmp_path / "via-router.mcap"
        command = [sys.executable, "-m", "recorder", "--prefix", rig.prefix]
        recorder = subprocess.Popen(
            [*command, "--via-router", "--connect", router, "--out", str(recording)],
            stderr=subprocess.PIPE,
            text=True,
        )
        frames = rig.wait_for(
            lambda: _frames(recording) if recording.exists() else None,
            30,
            "frames recorded through the router",
        )
        recorder.send_signal(signal.SIGINT)
        assert recorder.wait(30) == 0, recorder.stderr.read()
        assert frames > 100

        # Without its router the rig runs on: the cycle path never went through it.
        (pid,) = [p for p, command in rig_processes(rig.prefix) if "hil.router" in command]
        cycles_before = rig.status()["master"]["cycle"]
        subprocess.run(["kill", "-9", str(pid)], check=True)
        later = rig.wait_for(
            lambda: (
                (r := rig.status()).get("master", {}).get("cycle", 0) > cycles_before + 500 and r
            ),
            30,
            "the master's cycles going on without the router",
        )
        assert later["master"]["phase"] == "RUNNING" and rig.process.poll() is None
    finally:
        rig.process.send_signal(signal.SIGINT)
    assert rig.wait(60) == 0, rig.output()
    assert_nothing_left(rig)


def _frames(recording) -> int | None:
    try:
        summary = summarize(recording)
    except Exception:  # a file still being written may not be readable yet
        return None
    counts = [c.messages for c in summary.channels if c.topic == "ecat/out"]
    return counts[0] if counts and counts[0] > 100 else None


UPSTREAM_DEADLOCK = "not found within"
"""What the master says when a process never declared its token: the symptom of zenoh's
start-up deadlock under peer churn (eclipse-zenoh/zenoh#2581, fixed upstream after
1.10.2, the newest release here), where a process waits for good inside a declaration
while peers connect. Seen about once in 25 starts of a secure rig with a router."""


def test_a_secure_router_forwards_what_its_clients_may_send(rig, tmp_path):
    """Over TLS the router applies the rig's access control to its clients: the
    operator's status and the observer's subscription go through, the observer's
    ``stop`` does not."""
    from hil.certificates import make_certificates

    certificates = tmp_path / "tls"
    make_certificates(certificates)
    for attempt in (1, 2):
        rig.start(
            *("up", "--router", "--no-dashboard", "--trajectory", "hold"),
            *("--tls", str(certificates)),
        )
        try:
            up = _wait_for_the_secure_rig(rig, certificates, last=attempt == 2)
            if up:
                _observe_through_the_router(rig, certificates)
        finally:
            rig.process.send_signal(signal.SIGINT)
        code = rig.wait(60)
        assert_nothing_left(rig)  # also the process that hung, which its launcher killed
        if up:
            assert code == 0, rig.output()
            return


def _wait_for_the_secure_rig(rig, certificates, last: bool) -> bool:
    """Whether the rig came up; False (once) for zenoh's start-up deadlock alone."""
    try:
        rig.wait_for(
            lambda: all_enabled(rig.status("--router", "--tls", str(certificates))),
            60,
            "eight processes and six enabled slaves, seen by the operator through the router",
        )
    except AssertionError:
        if last or UPSTREAM_DEADLOCK not in rig.output():
            raise
        print(f"zenoh's start-up deadlock ({UPSTREAM_DEADLOCK!r}); starting the rig again")
        return False
    return True


def _observe_through_the_router(rig, certificates) -> None:
    from contract.access_control import AccessControl
    from contract.session import SessionConfig, TlsIdentity, open_session

    router = f"tls/127.0.0.1:{rig.base_port + len(ROLES) + 3}"
    observer = open_session(
        SessionConfig(
            connect=(router,),
            mode="client",
            tls=TlsIdentity.from_directory(str(certificates), "observer"),
            access=AccessControl(rig.prefix),
        )
    )
    try:
        status = master_status_seen(rig, observer, "the master's status through the router")
        assert status["ok"]
        assert answers(observer, f"{rig.prefix}/master/cmd", b'{"op": "stop"}', 1.0) == []
    finally:
        observer.close()
    report = rig.status("--router", "--tls", str(certificates))
    assert report["master"]["phase"] == "RUNNING", report
