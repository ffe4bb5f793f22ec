"""A secure rig (``hil certs``, ``--tls DIR``): TLS with mutual authentication between
every process and access control by role. It must give the bits of a plain rig, and
shut out everyone who is not the rig's: whoever has no certificate of its CA gets no
connection; whoever has one gets what its role allows (an observer reads, an identity
without a role nothing, a drive cannot command the master), so no set-point, no
drive's or plant's answer, no injected fault and no command of theirs reaches any
process, and the run's bits do not move.
"""

from __future__ import annotations

import datetime
import json
import os
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import pytest

from contract.access_control import AccessControl
from contract.log_file import finished_recording
from contract.rig_layout import ROLES
from contract.session import SessionConfig, TlsIdentity, open_session
from contract.wire import InputFrame, OutputFrame, PlantCommand, RxPdo
from controller.master.bus_cycle import MasterConfig
from hil.certificates import CertificateAuthority, make_certificates, write_identity
from hil.local_rig import local_experiment
from hil.log import summarize
from tests.integration.conftest import (
    answers,
    assert_nothing_left,
    master_status_seen,
    without_timing,
)

pytestmark = pytest.mark.integration

STRANGER = "mallory"
"""An identity the rig's CA signed but the access control gives no role."""

SET_POINTS, INPUTS, COMMANDS = "set-points", "inputs", "commands"
SLAVE_ANSWERS, PLANT_ANSWERS = "answers as slave 1", "answers as the plant"
SLAVE_ERRORS = "error replies as slave 1"
FORGED_REPLIES = "slave 1's TxPDO and joint 1's command, each cycle"
ATTACKS = (SET_POINTS, INPUTS, COMMANDS, SLAVE_ANSWERS, PLANT_ANSWERS, FORGED_REPLIES)
"""What an intruder tries: full-torque set-points on the master's frame key, a drive's
inputs, the master's ``stop`` and a fault injection, answering as slave 1's mailbox and
as the plant's control, and, on every frame the master sends, a forged TxPDO of slave 1
for that cycle and a 25 N·m command for joint 1 (racing slave 1's drive)."""


@pytest.fixture(scope="module")
def certificates(tmp_path_factory):
    """The rig's certificates, and those of the intruders: another CA's, an expired one
    of this CA, one of this CA for an identity without a role."""
    root = tmp_path_factory.mktemp("tls")
    make_certificates(root / "rig")
    make_certificates(root / "other")  # another CA, same identities
    authority = CertificateAuthority.load(root / "rig")
    past = datetime.datetime.now(datetime.timezone.utc) - datetime.timedelta(days=10)
    write_identity(
        root / "rig",
        authority,
        "expired",
        valid_from=past - datetime.timedelta(days=1),
        valid_until=past,
    )
    write_identity(root / "rig", authority, STRANGER)
    return root


def _files(directory: Path, identity: str, ca: Path | None = None) -> TlsIdentity:
    """An intruder's files as they are: no check (an attacker runs no such check)."""
    return TlsIdentity(
        str(ca or directory / "ca.pem"),
        str(directory / f"{identity}.pem"),
        str(directory / f"{identity}.key"),
    )


class Intruder(threading.Thread):
    """Dials every process of the rig and, until stopped, does what an attacker would
    (``attacks``, of :data:`ATTACKS`). Counts the answers it got, the queries that
    reached its own queryables and the telemetry it received."""

    def __init__(self, config: SessionConfig, prefix: str, attacks=ATTACKS) -> None:
        super().__init__(daemon=True)
        self.config = config
        self.prefix = prefix
        self.attacks = attacks
        self.answers: list[str] = []
        """Keys of the queries a process of the rig answered."""
        self.errors: list[str] = []
        """Error replies: zenoh's own ``Timeout`` when a query the rig dropped was not
        finished within the timeout (seen on a loaded machine), or a process's refusal."""
        self.asked: list[str] = []
        """Queries of the rig that reached the intruder's queryables."""
        self.telemetry = 0
        self.forged = 0
        """Forged replies put (one per frame seen)."""
        self.attempts = 0
        """Rounds of attempts made (so that a refusal is not an intruder that never ran)."""
        self.halt = threading.Event()

    def _answer(self, query) -> None:
        self.asked.append(str(query.key_expr))
        if SLAVE_ERRORS in self.attacks:
            query.reply_err(b"slave 1: mailbox busy")
        else:
            query.reply(query.key_expr, b"\x00" * 16)
        query.drop()

    def _forge(self, session, sample) -> None:
        """Slave 1's reply and joint 1's command for the frame's cycle, at once."""
        cycle = OutputFrame.decode(sample.payload.to_bytes()).cycle
        inputs = InputFrame(cycle, 1, 8, 0, 0x27, 10, 123_456, 0, 0, 0, 3, 0, 0)
        session.put(f"{self.prefix}/ecat/in/1", inputs.encode())
        command = PlantCommand(cycle, 1, False, 0, 25.0)
        session.put(f"{self.prefix}/plant/cmd/1", command.encode())
        self.forged += 1

    def run(self) -> None:
        session = open_session(self.config)
        p = self.prefix
        declared = [session.declare_subscriber(f"{p}/telemetry/master", self._on_telemetry)]
        if SLAVE_ANSWERS in self.attacks or SLAVE_ERRORS in self.attacks:
            declared.append(session.declare_queryable(f"{p}/ecat/sdo/1", self._answer))
        if FORGED_REPLIES in self.attacks:
            declared.append(
                session.declare_subscriber(f"{p}/ecat/out", lambda s: self._forge(session, s))
            )
        if PLANT_ANSWERS in self.attacks:
            declared.append(session.declare_queryable(f"{p}/plant/control", self._answer))
        try:
            cycle = 0
            while not self.halt.is_set():
                if SET_POINTS in self.attacks:
                    outputs = tuple(RxPdo(0x0F, 10, 1000) for _ in range(6))
                    frame = OutputFrame(cycle, cycle * 1_000_000, outputs)
                    session.put(f"{p}/ecat/out", frame.encode())
                if INPUTS in self.attacks:
                    inputs = InputFrame(cycle, 1, 8, 0, 0x27, 10, 0, 0, 0, 0, 3, 0, 0)
                    session.put(f"{p}/ecat/in/1", inputs.encode())
                if COMMANDS in self.attacks:
                    for key, request in (
                        (f"{p}/master/cmd", {"op": "stop"}),
                        (f"{p}/inject/slave/1", {"fault": "drive_fault", "code": 0x5530}),
                    ):
                        for reply in session.get(key, payload=json.dumps(request), timeout=0.2):
                            if reply.ok is not None:
                                self.answers.append(key)
                            else:
                                self.errors.append(reply.err.payload.to_string())
                cycle += 1
                self.attempts += 1
                time.sleep(0.01)
        finally:
            for declaration in declared:
                declaration.undeclare()
            session.close()

    def _on_telemetry(self, _sample) -> None:
        self.telemetry += 1


def _endpoints(rig, transport: str) -> tuple[str, ...]:
    return tuple(f"{transport}/127.0.0.1:{rig.base_port + i}" for i in range(len(ROLES)))


def _intruders(rig, certificates) -> dict[str, Intruder]:
    rig_files = certificates / "rig"
    no_certificate = TlsIdentity(str(rig_files / "ca.pem"), "", "")

    def tls(files: TlsIdentity, **extra) -> SessionConfig:
        return SessionConfig(connect=_endpoints(rig, "tls"), tls=files, extra=extra)

    configs = {
        "plain TCP": (SessionConfig(connect=_endpoints(rig, "tcp")), ATTACKS),
        "another CA": (tls(_files(certificates / "other", "operator")), ATTACKS),
        "expired": (tls(_files(rig_files, "expired")), ATTACKS),
        "TLS, no certificate": (
            tls(
                no_certificate,
                **{"transport/link/tls": {"root_ca_certificate": no_certificate.ca_certificate}},
            ),
            ATTACKS,
        ),
        "no role": (tls(_files(rig_files, STRANGER)), ATTACKS),
        "observer": (tls(_files(rig_files, "observer")), ATTACKS),
        # A drive speaks for its own slave only: drive 3's certificate may not speak for
        # slave 1 (its inputs, mailbox, joint), command the master, inject faults, put
        # set-points or answer as the plant.
        "a drive's certificate": (tls(_files(rig_files, "drive3")), ATTACKS),
        "a drive's certificate, erring as slave 1": (
            tls(_files(rig_files, "drive3")),
            (SLAVE_ERRORS,),
        ),
    }
    return {
        name: Intruder(config, rig.prefix, attacks) for name, (config, attacks) in configs.items()
    }


def test_a_secure_run_gives_the_plain_bits_and_intruders_change_nothing(rig, certificates):
    intruders = _intruders(rig, certificates)
    for intruder in intruders.values():
        intruder.start()
    try:
        recording = rig.out / "secure.mcap"
        code = rig.run(
            *("--duration", "2", "--seed", "7", "--tls", str(certificates / "rig")),
            *("--record", str(recording)),
        )
    finally:
        for intruder in intruders.values():
            intruder.halt.set()
        for intruder in intruders.values():
            intruder.join(10)
    assert code == 0, rig.output()
    local = local_experiment(MasterConfig(duration_s=2.0, seed=7))
    assert without_timing(rig.result()) == without_timing(local)
    # The recorder (its own identity: it subscribes and declares its token) got it all.
    assert finished_recording(recording) is not None, rig.output()[-3000:]
    assert summarize(recording).channels, "nothing recorded"
    nothing = {name: ([], []) for name in intruders}
    # Nobody's query answered, and none of the intruders' mailbox and plant queryables
    # asked by the master (it asks slave 1's mailbox at bring-up and the plant's control
    # at every start of run).
    seen = {name: (i.answers, i.asked) for name, i in intruders.items()}
    assert seen == nothing
    # No process refused one of their queries either: the rig never saw them.
    errors = {error for i in intruders.values() for error in i.errors}
    assert errors <= {"Timeout"}, errors
    assert all(i.attempts > 10 for i in intruders.values()), {
        name: i.attempts for name, i in intruders.items()
    }
    # The forger saw the master's frames and raced slave 1 on every one of them.
    assert intruders["a drive's certificate"].forged > 100
    # Connected and reading: the observer and the drive's certificate receive the
    # telemetry; nobody else does.
    received = {name: i.telemetry > 0 for name, i in intruders.items()}
    readers = {"observer", "a drive's certificate", "a drive's certificate, erring as slave 1"}
    assert received == {name: name in readers for name in intruders}, received
    # What the rig's processes saw of it, in their logs: refused handshakes, and the
    # authenticated identity that has no role.
    output = rig.output()
    assert "zenoh_link_tls" in output, output[-3000:]
    assert "did not match any configured ACL subject" in output, output[-3000:]
    assert_nothing_left(rig)


def test_a_secure_drive_host_speaks_for_its_slaves_with_its_own_identity(rig, certificates):
    """The drive host is ``drives1-6``: its batches and its six slaves' keys are its own."""
    code = rig.run(
        *("--drive-host", "--duration", "1", "--seed", "7", "--tls", str(certificates / "rig"))
    )
    assert code == 0, rig.output()[-3000:]
    local = local_experiment(MasterConfig(duration_s=1.0, seed=7))
    assert without_timing(rig.result()) == without_timing(local)
    assert_nothing_left(rig)


def test_the_operator_commands_a_secure_rig_and_others_cannot(rig, certificates):
    """The positive control: the same client code with the operator's certificate is
    answered; the observer's is connected, reads the master's status and is answered
    nothing; with any other certificate a client sees no process at all."""
    rig_files = certificates / "rig"
    rig.start("up", "--tls", str(rig_files))
    watcher = None
    try:
        report = rig.wait_for(
            lambda: (
                (r := rig.status("--tls", str(rig_files)))
                and len(r.get("processes", [])) == 8
                and r
            ),
            60,
            "eight processes seen by the operator over TLS",
        )
        assert report["master"]["phase"] in ("RUNNING", "IDLE", "BRINGING_UP"), report
        assert len(report["slaves"]) == 6 and all("al_state" in s for s in report["slaves"])
        assert "live joints" not in report["plant"].get("error", ""), report
        # Both dashboards serve their page: hil up's with controls (the operator's) and
        # a read-only one (the observer's), which stops cleanly.
        page(rig.dashboard_port)
        read_only_port = rig.dashboard_port + 1
        watcher = subprocess.Popen(
            [
                *(sys.executable, "-m", "hil.cli", "dashboard", "--read-only"),
                *("--prefix", rig.prefix, "--base-port", str(rig.base_port)),
                *("--tls", str(rig_files), "--port", str(read_only_port)),
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        page(read_only_port)
        watcher.send_signal(2)
        assert watcher.wait(30) == 0, watcher.stderr.read()
        for intruder in ("other",):
            started = time.monotonic()
            seen = rig.status("--tls", str(certificates / intruder), "--timeout", "0.5")
            assert seen.get("processes", []) == [], (intruder, seen)
            assert time.monotonic() - started < 30  # refused, not hung
        # Plain TCP: nothing answers.
        assert rig.status("--timeout", "0.5").get("processes", []) == []
        observer = open_session(
            SessionConfig(
                connect=_endpoints(rig, "tls"),
                tls=TlsIdentity.from_directory(str(rig_files), "observer"),
                access=AccessControl(rig.prefix),
            )
        )
        try:
            status = master_status_seen(rig, observer, "the master's status seen by the observer")
            assert status["ok"]
            for key in ("master/cmd", "plant/status", "ecat/sdo/1/read", "inject/plant"):
                assert answers(observer, f"{rig.prefix}/{key}", b"{}") == [], key
        finally:
            observer.close()
        # The attack itself works once it has the operator's certificate: it is the
        # certificate and its role that keep the others out.
        insider = Intruder(
            SessionConfig(
                connect=_endpoints(rig, "tls"),
                tls=TlsIdentity.from_directory(str(rig_files), "operator"),
            ),
            rig.prefix,
            (COMMANDS,),
        )
        insider.start()
        rig.wait_for(lambda: insider.answers, 30, "the insider's requests answered")
        insider.halt.set()
        insider.join(10)
        assert f"{rig.prefix}/master/cmd" in insider.answers
    finally:
        if watcher is not None and watcher.poll() is None:
            watcher.kill()
            watcher.wait(30)
        rig.process.send_signal(2)
    assert rig.wait(60) == 0, rig.output()
    assert_nothing_left(rig)


def page(port: int, timeout_s: float = 60.0) -> None:
    """Wait for the dashboard's page at ``port`` (HTTP 200)."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=2) as answer:
                if answer.status == 200:
                    return
        except OSError:
            if time.monotonic() > deadline:
                raise
        time.sleep(0.3)


def _broken_directory(certificates: Path, directory: Path, broken: str) -> None:
    """A TLS directory for the plant with one thing wrong."""
    directory.mkdir()
    rig_files, other = certificates / "rig", certificates / "other"
    files = {"ca.pem": rig_files / "ca.pem", "plant.pem": rig_files / "plant.pem"}
    files["plant.key"] = rig_files / "plant.key"
    if broken == "another CA":
        files["plant.pem"], files["plant.key"] = other / "plant.pem", other / "plant.key"
    elif broken == "expired":
        files["plant.pem"], files["plant.key"] = (
            rig_files / "expired.pem",
            rig_files / "expired.key",
        )
    elif broken == "another identity":
        files["plant.pem"], files["plant.key"] = rig_files / "master.pem", rig_files / "master.key"
    elif broken == "key of another":
        files["plant.key"] = rig_files / "master.key"
    for name, source in files.items():
        if broken != "missing" or name != "plant.key":
            (directory / name).write_bytes(source.read_bytes())
    if broken == "not PEM":
        (directory / "plant.pem").write_text("hello")
    elif broken == "unreadable key":
        (directory / "plant.key").write_text(
            "-----BEGIN PRIVATE KEY-----\nbm90IGEga2V5\n-----END PRIVATE KEY-----\n"
        )
    if broken == "missing":
        assert not (directory / "plant.key").exists()
    os.chmod(directory, 0o700)


BROKEN = {
    "missing": "cannot read",
    "not PEM": "is not a PEM file",
    "unreadable key": "is not a readable private key",
    "another CA": "was not signed by the CA",
    "expired": "UTC, not now",
    "another identity": "is the certificate of master",
    "key of another": "is not the key of",
}


@pytest.mark.parametrize("broken", BROKEN)
def test_a_wrong_tls_directory_fails_at_start_up_with_a_clear_message(
    rig, tmp_path, certificates, broken
):
    directory = tmp_path / "tls"
    _broken_directory(certificates, directory, broken)
    started = time.monotonic()
    completed = subprocess.run(
        [sys.executable, "-m", "plant", "--prefix", rig.prefix, "--tls", str(directory)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert completed.returncode == 2, completed.stderr
    assert "TLS identity 'plant'" in completed.stderr, completed.stderr
    assert BROKEN[broken] in completed.stderr, completed.stderr
    assert time.monotonic() - started < 30
