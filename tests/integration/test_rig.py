"""The rig end to end: real processes, real zenoh sessions on loopback, real PyBullet
and pinocchio. Each test uses its own ports and key prefix."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time

import pytest

from controller.master.bus_cycle import MasterConfig
from hil.local_rig import local_experiment
from tests.integration.conftest import (
    all_enabled,
    assert_nothing_left,
    rig_processes,
    without_timing,
)

pytestmark = pytest.mark.integration

STANDSTILL_WITHIN_S = 0.5
"""After a safety stop every joint's true speed is below 1e-3 rad/s within this [s]."""

TRACKING_BOUND_DEG = 2.5
"""MRMSE_J bound of the computed-torque controller on the nominal model, 2 s of the
joint test trajectory: the nominal model knows neither the friction (J1's 9.35 N·m
Coulomb alone gives 1.5° at Kp = 1000) nor the ±10 % inertia errors."""


def test_lockstep_run_tracks_is_deterministic_and_matches_the_in_process_rig(rig, tmp_path):
    assert rig.run("--duration", "2", "--seed", "7") == 0, rig.output()
    first = rig.result()
    assert first["error"] is None
    assert first["mode"] == "lockstep" and first["seed"] == 7
    assert first["cycles"] == 2001
    assert first["wkc_errors"] == 0 and first["missed_cycles"] == 0
    assert 0 < first["mrmse_joint_deg"] < TRACKING_BOUND_DEG
    assert_nothing_left(rig)

    assert rig.run("--duration", "2", "--seed", "7") == 0, rig.output()
    assert without_timing(rig.result()) == without_timing(first)
    assert_nothing_left(rig)

    # The same code with no zenoh in between gives the same numbers, bit for bit.
    local = local_experiment(MasterConfig(duration_s=2.0, seed=7))
    assert without_timing(local) == without_timing(first)


def test_a_batching_drive_host_gives_the_same_bits_as_six_drive_processes(rig):
    """The layouts differ in processes and messages, never in numbers."""
    assert rig.run("--drive-host", "--duration", "2", "--seed", "7") == 0, rig.output()
    hosted = rig.result()
    assert hosted["error"] is None and hosted["cycles"] == 2001
    local = local_experiment(MasterConfig(duration_s=2.0, seed=7))
    assert without_timing(hosted) == without_timing(local)
    assert_nothing_left(rig)


def test_up_brings_every_slave_to_op_and_operation_enabled_and_stops_cleanly(rig):
    rig.start("up")

    report = rig.wait_for(
        lambda: all_enabled(rig.status()),
        60,
        "eight processes, six slaves in OP and Operation enabled",
    )
    assert report["plant"]["live_joints"] == [1, 2, 3, 4, 5, 6]
    rig.process.send_signal(signal.SIGINT)
    assert rig.wait(60) == 0, rig.output()
    assert_nothing_left(rig)
    # The master disabled the drives (brakes on) and took them out of OP before they
    # were stopped.
    output = rig.output()
    assert "run ended in error" not in output
    for slave in range(1, 7):
        assert f"drive {slave}: stopped: AL PRE_OP, READY_TO_SWITCH_ON, " in output, output
        assert f"drive {slave}: master lost" not in output


def test_a_drive_killed_mid_run_stops_the_run_and_every_process(rig):
    rig.start("run", "--duration", "30")
    rig.wait_for(
        lambda: (rig.status().get("master") or {}).get("phase") == "RUNNING", 60, "running"
    )
    os.kill(rig.pid_of("--slave 3"), signal.SIGKILL)
    code = rig.wait(120)
    assert code != 0
    result = rig.result()
    assert result["error"] is not None and "ecat/alive/3" in result["error"]
    assert result["cycles"] < 30000
    # The quick stop comes in the cycle the loss is seen, a few cycles after the drive's
    # last reply, and the arm is at rest soon after.
    last_reply = int(re.search(r"slave 3's last reply: cycle (\d+)", result["error"])[1])
    assert last_reply < result["error_cycle"] == result["stop_cycle"]
    assert result["stop"]["time_to_standstill_s"] is not None
    assert result["stop"]["time_to_standstill_s"] < STANDSTILL_WITHIN_S
    assert_nothing_left(rig)


def test_a_joint_outside_its_following_error_window_stops_the_run_brakes_on(rig):
    # A window narrower than the computed-torque law's own error: it must trip, name the
    # joint, and stop the arm as a drive fault does.
    code = rig.run(
        "--drive-host",
        "--duration",
        "5",
        "--following-error",
        "0.05",
        "--following-error-time-ms",
        "20",
    )
    assert code != 0
    result = rig.result()
    trip = result["following_error"]
    assert trip["window_deg"] == [0.05] * 6 and trip["time_ms"] == 20.0
    assert abs(trip["error_deg"]) > 0.05 and trip["outside_cycles"] == 21
    assert result["error"].startswith(f"following error on J{trip['joint']}: ")
    assert result["error_cycle"] == result["stop_cycle"] == trip["cycle"] + 1
    assert result["stop"]["time_to_standstill_s"] < STANDSTILL_WITHIN_S
    assert f"error: following error on J{trip['joint']}" in rig.output()
    assert_nothing_left(rig)


def test_a_master_killed_mid_run_leaves_the_drives_safe_and_stops_everything(rig):
    rig.start("run", "--duration", "30")
    rig.wait_for(
        lambda: (rig.status().get("master") or {}).get("phase") == "RUNNING", 60, "running"
    )
    os.kill(rig.pid_of("-m controller"), signal.SIGKILL)
    assert rig.wait(120) != 0
    assert_nothing_left(rig)
    output = rig.output()
    for slave in range(1, 7):
        assert f"drive {slave}: master lost" in output, output
    assert "brake on" in output


def test_malformed_messages_on_every_key_are_dropped_and_change_nothing(rig, tmp_path):
    """Garbage published on each key the rig subscribes to, through real zenoh."""
    fuzz = subprocess.Popen(
        [sys.executable, "-m", "tests.integration.fuzzer", rig.prefix, str(rig.base_port), "8"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    time.sleep(0.5)
    try:
        assert rig.run("--duration", "2", "--seed", "3") == 0, rig.output()
    finally:
        fuzz.wait(timeout=60)
    fuzzed = rig.result()
    assert fuzzed["error"] is None
    output = rig.output()
    assert "dropped" in output  # the processes counted what they refused
    assert "plant: dropped" in output and "bad injection request" in output
    clean = local_experiment(MasterConfig(duration_s=2.0, seed=3))
    assert without_timing(fuzzed) == without_timing(clean)
    assert rig_processes(rig.prefix) == []
