"""The profiles through the processes: ``hil run --profile realistic`` gives the in-process
rig's bits, a bad profile is refused clearly, and a served rig is switched by the
master between runs without restarting a process."""

from __future__ import annotations

import signal
import subprocess
import sys

import pytest

from controller.experiments.spec import ExperimentSpec
from controller.master.bus_cycle import MasterConfig
from hil.local_rig import local_experiment
from tests.integration.conftest import assert_nothing_left, rig_processes, without_timing

pytestmark = pytest.mark.integration


def _hil(rig, *words: str, timeout: float = 60) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "hil.cli", words[0], "--prefix", rig.prefix]
    command += ["--base-port", str(rig.base_port), *words[1:]]
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout)


def test_a_realistic_run_through_the_processes_gives_the_in_process_bits(rig):
    code = rig.run("--profile", "realistic", "--law", "nsc", "--duration", "2", "--seed", "7")
    assert code == 0, rig.output()
    result = rig.result()
    assert result["profile"] == "realistic" and result["cycles"] == 2001
    local = local_experiment(
        MasterConfig(duration_s=2.0, seed=7),
        ExperimentSpec(law="nsc", duration_s=2.0, model="nominal"),
        profile="realistic",
    )
    assert without_timing(result) == without_timing(local)
    ideal = local_experiment(
        MasterConfig(duration_s=2.0, seed=7),
        ExperimentSpec(law="nsc", duration_s=2.0, model="nominal"),
    )
    assert ideal["mrmse_joint_deg"] != result["mrmse_joint_deg"]
    assert_nothing_left(rig)


def test_a_profile_that_is_not_or_contradicts_the_case_is_refused(rig, tmp_path):
    assert rig.run("--profile", "rough") == 2
    assert "rough: no such file (profile: expected one of ['ideal', 'realistic'" in rig.output()
    case = tmp_path / "ideal_case.toml"
    case.write_text(
        'name = "mine"\ncurve = "figure_eight"\npayload_kg = 0.0\nspeed = 1.0\n'
        'loops = 1\nseed = 0\nprofile = "ideal"\n'
    )
    assert rig.run("--case", str(case), "--profile", "realistic") == 2
    assert "sets the profile to ideal; --profile realistic contradicts it" in rig.output()
    assert_nothing_left(rig)


def test_a_profile_file_through_the_processes_gives_the_in_process_bits(rig, tmp_path):
    """An arm of the user's own: the plant and the drives read the file the command was
    given; a spring the sub-steps cannot follow is refused before a process starts."""
    own = tmp_path / "own.toml"
    own.write_text(
        'base = "realistic"\n[values]\njoint_damping_nm_s_rad = [8, 16, 4, 0.8, 0.6, 0]\n'
        "torque_ripple_fraction = 0.01\n"
    )
    code = rig.run("--profile", str(own), "--law", "nsc", "--duration", "1", "--seed", "7")
    assert code == 0, rig.output()
    local = local_experiment(
        MasterConfig(duration_s=1.0, seed=7),
        ExperimentSpec(law="nsc", duration_s=1.0, model="nominal"),
        profile=str(own),
    )
    result = rig.result()
    assert without_timing(result) == without_timing(local)
    realistic = local_experiment(
        MasterConfig(duration_s=1.0, seed=7),
        ExperimentSpec(law="nsc", duration_s=1.0, model="nominal"),
        profile="realistic",
    )
    assert realistic["mrmse_joint_deg"] != result["mrmse_joint_deg"]
    stiff = tmp_path / "stiff.toml"
    stiff.write_text(
        'base = "realistic"\n[values]\n'
        "joint_stiffness_k3_nm_rad = [5.7e4, 5.7e4, 2.9e4, 1.6e4, 9.0e4, 0.0]\n"
    )
    assert rig.run("--profile", str(stiff)) == 2
    assert f"profile {stiff}: J5: a stiffness of 90000" in rig.output()
    assert_nothing_left(rig)


def test_a_served_rig_is_switched_between_runs_without_restarting_a_process(rig):
    rig.start("up", "--no-dashboard", "--drive-host")

    def master() -> dict:
        return rig.status().get("master") or {}

    rig.wait_for(lambda: master().get("phase") == "RUNNING", 90, "the first run")
    assert _hil(rig, "stop").returncode == 0
    rig.wait_for(lambda: master().get("runs") == 1, 90, "the first run's end")
    processes = sorted(pid for pid, _ in rig_processes(rig.prefix))
    assert rig.status()["plant"]["profile"] == "ideal"
    for runs, profile in ((2, "realistic"), (3, "ideal")):
        started = _hil(rig, "start", "--profile", profile, "--case", "1", "--duration", "1")
        assert started.returncode == 0, started.stderr
        finished = rig.wait_for(
            lambda runs=runs: (m := master()).get("runs") == runs and m, 90, f"run {runs}"
        )
        assert finished["results"][-1]["error"] is None
        assert rig.status()["plant"]["profile"] == profile
    refused = _hil(rig, "start", "--profile", "rough")
    assert refused.returncode == 2 and "invalid choice" in refused.stderr
    assert sorted(pid for pid, _ in rig_processes(rig.prefix)) == processes
    rig.process.send_signal(signal.SIGINT)
    assert rig.wait(60) == 0, rig.output()
    assert_nothing_left(rig)


def test_a_scenarios_layers_and_the_command_lines_replace_the_profiles_values(rig, tmp_path):
    """A case's [layers] table, then --layers on top: the processes get both, the same
    bits as in-process with the merged values; result.json names them."""
    case = tmp_path / "soft.toml"
    case.write_text(
        'name = "soft"\ncurve = "figure_eight"\npayload_kg = 0.0\nspeed = 1.0\nloops = 1\n'
        'seed = 3\nprofile = "realistic"\n[layers]\nbrake_engage_s = 0.01\n'
        "lost_motion_rad = [0, 0, 0, 0, 0, 0]\n"
    )
    layers = '{"current_loop_hz": 3000}'
    code = rig.run("--case", str(case), "--layers", layers, "--duration", "1.5", "--drive-host")
    assert code == 0, rig.output()
    result = rig.result()
    merged = {"brake_engage_s": 0.01, "lost_motion_rad": [0] * 6, "current_loop_hz": 3000}
    assert result["profile"] == "realistic" and result["layers"] == merged
    local = local_experiment(
        MasterConfig(duration_s=1.5, seed=3),
        ExperimentSpec(case=str(case), duration_s=1.5, model="nominal"),
        profile="realistic",
        layers=merged,
    )
    assert without_timing(result) == without_timing(local)
    refused = rig.run("--profile", "realistic", "--layers", '{"brake_engage_s": 0.6}')
    assert refused == 2 and "brake engage delay must be in [0, 500] ms" in rig.output()
    assert_nothing_left(rig)
