"""A secure rig (``hil certs``, ``--tls DIR``): TLS with mutual authentication between
every process. It must give the bits of a plain rig, and shut out whoever has no
certificate of its CA: no connection, so no set-point, no drive's answer, no injected
fault and no command reaches any process, and the run's bits do not move.
"""

from __future__ import annotations

import datetime
import json
import subprocess
import sys
import threading
import time

import pytest

from contract.rig_layout import ROLES
from contract.session import SessionConfig, TlsIdentity, open_session
from contract.wire import InputFrame, OutputFrame, RxPdo
from controller.master.bus_cycle import MasterConfig
from hil.certificates import CertificateAuthority, make_certificates, write_identity
from hil.local_rig import local_experiment
from tests.integration.conftest import assert_nothing_left, without_timing

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def certificates(tmp_path_factory):
    """The rig's certificates, and those of three intruders: none of this CA (another
    CA's), an expired one of this CA, and none at all (plain TCP, or TLS without one)."""
    root = tmp_path_factory.mktemp("tls")
    make_certificates(root / "rig")
    make_certificates(root / "other")  # another CA, same identities
    past = datetime.datetime.now(datetime.timezone.utc) - datetime.timedelta(days=10)
    expired = root / "expired"
    expired.mkdir()
    (expired / "ca.pem").write_bytes((root / "rig" / "ca.pem").read_bytes())
    write_identity(
        expired,
        CertificateAuthority.load(root / "rig"),
        "operator",
        valid_from=past - datetime.timedelta(days=1),
        valid_until=past,
    )
    return root


class Intruder(threading.Thread):
    """Dials every process of the rig and, until stopped, does what an attacker would:
    publishes full-torque set-points and a drive's answers, and asks to inject a fault
    and to stop the master. Counts the answers it got."""

    def __init__(self, config: SessionConfig, prefix: str) -> None:
        super().__init__(daemon=True)
        self.config = config
        self.prefix = prefix
        self.answers: list[str] = []
        self.attempts = 0
        """Rounds of attempts made (so that a refusal is not an intruder that never ran)."""
        self.halt = threading.Event()

    def run(self) -> None:
        session = open_session(self.config)
        try:
            frame_key, inputs_key = f"{self.prefix}/ecat/out", f"{self.prefix}/ecat/in/1"
            cycle = 0
            while not self.halt.is_set():
                outputs = tuple(RxPdo(0x0F, 10, 1000) for _ in range(6))
                session.put(frame_key, OutputFrame(cycle, cycle * 1_000_000, outputs).encode())
                session.put(
                    inputs_key, InputFrame(cycle, 1, 8, 0, 0x27, 10, 0, 0, 0, 0, 3, 0, 0).encode()
                )
                for key, request in (
                    (f"{self.prefix}/master/cmd", {"op": "stop"}),
                    (f"{self.prefix}/inject/slave/1", {"fault": "drive_fault", "code": 0x5530}),
                ):
                    for _reply in session.get(key, payload=json.dumps(request), timeout=0.2):
                        self.answers.append(key)
                cycle += 1
                self.attempts += 1
                time.sleep(0.01)
        finally:
            session.close()


def _endpoints(rig, transport: str) -> tuple[str, ...]:
    return tuple(f"{transport}/127.0.0.1:{rig.base_port + i}" for i in range(len(ROLES)))


def _intruders(rig, certificates) -> dict[str, Intruder]:
    tls = lambda directory: TlsIdentity.from_directory(str(directory), "operator")  # noqa: E731
    no_certificate = TlsIdentity(str(certificates / "rig" / "ca.pem"), "", "")
    configs = {
        "plain TCP": SessionConfig(connect=_endpoints(rig, "tcp")),
        "another CA": SessionConfig(
            connect=_endpoints(rig, "tls"), tls=tls(certificates / "other")
        ),
        "expired": SessionConfig(connect=_endpoints(rig, "tls"), tls=tls(certificates / "expired")),
        "TLS, no certificate": SessionConfig(
            connect=_endpoints(rig, "tls"),
            tls=no_certificate,
            extra={"transport/link/tls": {"root_ca_certificate": no_certificate.ca_certificate}},
        ),
    }
    return {name: Intruder(config, rig.prefix) for name, config in configs.items()}


def test_a_secure_run_gives_the_plain_bits_and_intruders_change_nothing(rig, certificates):
    intruders = _intruders(rig, certificates)
    for intruder in intruders.values():
        intruder.start()
    try:
        code = rig.run("--duration", "2", "--seed", "7", "--tls", str(certificates / "rig"))
    finally:
        for intruder in intruders.values():
            intruder.halt.set()
        for intruder in intruders.values():
            intruder.join(10)
    assert code == 0, rig.output()
    local = local_experiment(MasterConfig(duration_s=2.0, seed=7))
    assert without_timing(rig.result()) == without_timing(local)
    assert {name: i.answers for name, i in intruders.items()} == {name: [] for name in intruders}
    assert all(i.attempts > 10 for i in intruders.values()), {
        name: i.attempts for name, i in intruders.items()
    }
    assert_nothing_left(rig)


def test_the_operator_commands_a_secure_rig_and_an_intruder_cannot(rig, certificates):
    """The positive control: the same client code with the operator's certificate is
    answered; with any other it sees no process at all."""
    rig.start("up", "--no-dashboard", "--tls", str(certificates / "rig"))
    try:
        report = rig.wait_for(
            lambda: (
                (r := rig.status("--tls", str(certificates / "rig")))
                and len(r.get("processes", [])) == 8
                and r
            ),
            60,
            "eight processes seen by the operator over TLS",
        )
        assert report["master"]["phase"] in ("RUNNING", "IDLE", "BRINGING_UP"), report
        for intruder in ("other", "expired"):
            started = time.monotonic()
            seen = rig.status("--tls", str(certificates / intruder), "--timeout", "0.5")
            assert seen.get("processes", []) == [], (intruder, seen)
            assert time.monotonic() - started < 30  # refused, not hung
        # Plain TCP: nothing answers.
        assert rig.status("--timeout", "0.5").get("processes", []) == []
        # The attack itself works once it has the rig's own certificate: it is the
        # certificate that keeps the others out.
        insider = Intruder(
            SessionConfig(
                connect=_endpoints(rig, "tls"),
                tls=TlsIdentity.from_directory(str(certificates / "rig"), "operator"),
            ),
            rig.prefix,
        )
        insider.start()
        rig.wait_for(lambda: insider.answers, 30, "the insider's requests answered")
        insider.halt.set()
        insider.join(10)
        assert f"{rig.prefix}/master/cmd" in insider.answers
    finally:
        rig.process.send_signal(2)
    assert rig.wait(60) == 0, rig.output()
    assert_nothing_left(rig)


@pytest.mark.parametrize("broken", ["missing", "not PEM"])
def test_a_wrong_tls_directory_fails_at_start_up_with_a_clear_message(rig, tmp_path, broken):
    directory = tmp_path / "tls"
    directory.mkdir()
    if broken == "not PEM":
        for name in ("ca.pem", "plant.pem", "plant.key"):
            (directory / name).write_text("hello")
    started = time.monotonic()
    completed = subprocess.run(
        [sys.executable, "-m", "plant", "--prefix", rig.prefix, "--tls", str(directory)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert completed.returncode == 2, completed.stderr
    why = "cannot read" if broken == "missing" else "is not a PEM file"
    assert "TLS identity 'plant'" in completed.stderr and why in completed.stderr
    assert time.monotonic() - started < 30
