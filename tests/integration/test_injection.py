"""Fault injection on a running rig, end to end: ``hil inject`` and raw zenoh queries
to the drive that applies the fault, real processes, real zenoh on loopback."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from contract.json_request import json_request
from contract.keys import Keys
from contract.rig_layout import RigLayout
from contract.session import SessionConfig, open_session
from tests.integration.conftest import assert_nothing_left

pytestmark = pytest.mark.integration


def inject(rig, *words: str) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "hil.cli", "inject", "--prefix", rig.prefix]
    command += ["--base-port", str(rig.base_port), "--timeout", "5", *words]
    return subprocess.run(command, capture_output=True, text=True, timeout=60)


def test_a_drive_fault_injected_mid_run_stops_it_and_bad_requests_change_nothing(rig):
    rig.start("run", "--duration", "30")
    rig.wait_for(
        lambda: (rig.status().get("master") or {}).get("phase") == "RUNNING", 60, "running"
    )

    # Malformed: refused by the client itself, before any session is opened.
    malformed = inject(rig, "slave", "3", "frame_loss", "probability=2")
    assert malformed.returncode == 2, malformed
    assert "probability must be in [0, 1]" in malformed.stderr

    # An unknown fault sent as it is: the drive answers why, and goes on.
    layout = RigLayout(base_port=rig.base_port, prefix=rig.prefix)
    session = open_session(SessionConfig(connect=tuple(layout.all_endpoints())))
    try:
        from hil.one_shot import wait_for_token

        keys = Keys(rig.prefix)
        assert wait_for_token(session, keys.slave_alive(3), timeout_s=10)
        reply = json_request(session, keys.inject_slave(3), {"fault": "explode"}, 5.0)
    finally:
        session.close()
    assert reply["ok"] is False
    assert "unknown fault 'explode'" in reply["error"]
    assert (rig.status().get("master") or {}).get("phase") == "RUNNING"

    injected = inject(rig, "slave", "3", "drive_fault", "error_code=0x5530")
    assert injected.returncode == 0, injected
    answer = json.loads(injected.stdout)
    assert answer["ok"] is True and answer["fault"] == "drive_fault"
    assert isinstance(answer["cycle"], int)

    assert rig.wait(120) != 0
    result = rig.result()
    assert "left Operation enabled" in result["error"], result["error"]
    assert "FAULT" in result["error"]
    assert result["error_cycle"] >= answer["cycle"]
    assert_nothing_left(rig)

    output = rig.output()
    assert f"slave 3: inject drive_fault error_code=0x5530 at cycle {answer['cycle']}" in output
    # The first request drive 3 refused was the raw one: the malformed one never came.
    assert "drive 3: dropped 1 bad injection request(s), latest: unknown fault 'explode'" in output
