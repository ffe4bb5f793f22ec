"""Every fault of the rig injected into a running rig, for NSC and IDC: what must hold.

One lockstep run per law carries a timeline of every fault that does not stop a run
(jitter, a burst of lost frames, random frame loss, encoder noise, a torque limit, a
push, a payload change), then a drive fault; it must end in the safety stop the drive
fault causes and nothing else: no process crashes, no joint leaves its limits, every
injection is logged at the cycle of its time, and the arm is at rest soon after the
quick stop. A served rig (``hil up``) then recovers from the same drive fault, injected
from the command line, without restarting a process.
"""

from __future__ import annotations

import signal
import subprocess
import sys

import numpy as np
import pytest

from contract.arm import JOINTS
from tests.integration.conftest import assert_nothing_left, rig_processes

pytestmark = pytest.mark.integration

CASE = "tests/fixtures/short_case.toml"

TIMELINE = (
    "0.2 slave 1 jitter model=heavy:scale=20us,dof=3 duration_s=0.4",
    "0.4 slave 2 frame_loss burst_cycles=5",
    "0.6 slave 3 encoder_noise std_counts=30 duration_s=0.3",
    "0.8 slave 4 torque_limit per_mille=150 duration_s=0.2",
    "1.0 plant push torques_nm=0,40,0,0,0,0 duration_s=0.2",
    "1.2 plant payload mass_kg=1.0",
    "1.4 slave 5 frame_loss probability=0.1 duration_s=0.3",
    "1.9 slave 6 drive_fault error_code=0x2310",
)
"""Times [s] along the tracked run, targets, faults (``hil run --fault``)."""

STANDSTILL_WITHIN_S = 0.5
"""After the quick stop every joint's true speed is below 1e-3 rad/s within this [s]."""

LIMIT_MARGIN_RAD = 1e-6
"""Slack on the joint limits for the integrator's rounding [rad]."""


def _hil(rig, *words: str, timeout: float = 60) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "hil.cli", words[0], "--prefix", rig.prefix]
    command += ["--base-port", str(rig.base_port), *words[1:]]
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("law", ["nsc", "idc"])
def test_every_fault_on_a_timeline_and_a_drive_fault_end_in_a_safe_stop(rig, law):
    faults = [word for text in TIMELINE for word in ("--fault", text)]
    code = rig.run("--law", law, "--case", CASE, "--duration", "3", *faults, "--drive-host")
    result = rig.result()
    assert code == 1, rig.output()  # the run ended in its safety stop, as it must
    assert result["error"].startswith("a drive left Operation enabled: slave 6 ")
    assert "0x2310" in result["error"]
    assert_nothing_left(rig)
    assert "Traceback" not in rig.output()

    # Each injection, logged in the cycle whose run time reached its time.
    injections = [e for e in result["events"] if e["kind"] == "injection"]
    assert len(injections) == len(TIMELINE), result["events"]
    cycle_s = result["cycle_s"]
    for event, text in zip(injections, TIMELINE, strict=True):
        at_s = float(text.split()[0])
        # The first cycle at or after its time (the approach need not end on a cycle).
        assert at_s - 1e-9 <= event["time_s"] < at_s + cycle_s, (event, text)
    first = injections[0]
    for event in injections:
        assert event["cycle"] - first["cycle"] == round(
            (event["time_s"] - first["time_s"]) / cycle_s
        )
    # The drive fault acts from its cycle; the master sees it in the next one's reply.
    assert result["error_cycle"] == injections[-1]["cycle"] + 1 == result["stop_cycle"]
    # The burst and the random losses show as short working counters of their slaves only.
    wkc = result["slave_wkc_errors"]
    assert wkc[1] == 5 and wkc[4] > 0
    assert wkc[0] == wkc[2] == wkc[3] == 0

    # No joint left its limits (ground truth of every tracked cycle).
    trace = np.load(rig.out / "trace.npz")
    truth = trace["truth"][:, 1 : 1 + len(JOINTS)]  # rows [c, q…, q̇…, τ…]
    assert len(truth) >= result["cycles"] > 1000
    for index, joint in enumerate(JOINTS):
        assert truth[:, index].min() >= joint.position_min_rad - LIMIT_MARGIN_RAD
        assert truth[:, index].max() <= joint.position_max_rad + LIMIT_MARGIN_RAD
    # At rest soon after the quick stop, having moved little.
    stop = result["stop"]
    assert stop["time_to_standstill_s"] is not None
    assert stop["time_to_standstill_s"] < STANDSTILL_WITHIN_S, stop
    assert stop["max_travel_deg"] < 5.0, stop


def _master(rig) -> dict:
    return rig.status().get("master") or {}


def _pids(rig) -> list[int]:
    return sorted(pid for pid, _ in rig_processes(rig.prefix))


def test_a_served_rig_recovers_from_a_drive_fault_without_restarting_a_process(rig):
    rig.start("up", "--no-dashboard", "--drive-host", "--law", "nsc", "--case", CASE)
    rig.wait_for(lambda: _master(rig).get("phase") == "RUNNING", 60, "the first run")
    processes = _pids(rig)

    injected = _hil(rig, "inject", "--timeout", "5", "slave", "2", "drive_fault")
    assert injected.returncode == 0, injected.stderr
    stopped = rig.wait_for(
        lambda: (m := _master(rig)).get("phase") == "IDLE" and m.get("runs") == 1 and m,
        60,
        "the safety stop and an idle master",
    )
    assert "slave 2 " in stopped["results"][-1]["error"]
    faulted = {s["slave"]: s for s in rig.status()["slaves"]}
    assert faulted[2]["cia402_state"] == "FAULT" and faulted[2]["error_code"] == "0x2310"

    # Fault reset and re-enable: every drive back in Operation enabled, holding.
    enabled = _hil(rig, "enable")
    assert enabled.returncode == 0, enabled.stderr

    def holding():
        report = rig.status()
        master = report.get("master") or {}
        slaves = report.get("slaves") or []
        ok = (
            master.get("phase") == "RUNNING"
            and master.get("trajectory") == "hold"
            and len(slaves) == 6
            and all(s.get("cia402_state") == "OPERATION_ENABLED" for s in slaves)
        )
        return report if ok else None

    report = rig.wait_for(holding, 60, "every drive enabled again, holding the pose")
    assert {s["error_code"] for s in report["slaves"]} == {"0x0000"}

    # Resume: the case again, to its end, cleanly.
    assert _hil(rig, "stop").returncode == 0
    rig.wait_for(lambda: _master(rig).get("runs") == 2, 60, "the hold run's end")
    started = _hil(rig, "start", "--case", CASE)
    assert started.returncode == 0, started.stderr
    finished = rig.wait_for(
        lambda: (m := _master(rig)).get("runs") == 3 and m, 120, "the resumed case's end"
    )
    assert finished["results"][-1]["error"] is None
    assert finished["results"][-1]["mrmse_joint_deg"] < 0.5

    assert _pids(rig) == processes  # no process was restarted
    rig.process.send_signal(signal.SIGINT)
    assert rig.wait(60) == 0, rig.output()
    assert_nothing_left(rig)
