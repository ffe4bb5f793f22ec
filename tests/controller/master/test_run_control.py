"""The master's commands, and several runs on one bus (what a serving master does)."""

from __future__ import annotations

import numpy as np
import pytest

from contract.cia402 import PowerState
from contract.stop_signal import LinkedStop, StopSignal
from contract.wire import MasterPhase
from controller.experiments.spec import ExperimentSpec, prepare
from controller.master.bus_cycle import Master, MasterConfig
from controller.master.run_control import RunControl
from controller.references.trajectory import HoldPose
from hil.local_rig import local_master

CYCLE_S = 1e-3


def control(serving: bool = True) -> RunControl:
    return RunControl(
        serving=serving,
        defaults=ExperimentSpec(trajectory="joint_test", duration_s=1.0, model="nominal"),
        prepare=lambda spec: prepare(spec, CYCLE_S),
        process_stop=StopSignal(),
        mode="lockstep",
        cycle_s=CYCLE_S,
    )


def test_status_before_any_run_is_idle_with_no_results():
    reply = control().handle({"op": "status"})
    assert reply["ok"] and reply["phase"] == "IDLE" and reply["results"] == []
    assert reply["serving"] is True


@pytest.mark.parametrize(
    ("request_", "why"),
    [
        ("start", "JSON object"),
        ({"op": "launch"}, "op must be"),
        ({"op": "start", "law": "bogus"}, "law must be one of"),
        ({"op": "start", "speed": 3}, "unknown ['speed']"),
        ({"op": "start", "duration_s": "long"}, "duration_s has the wrong type"),
        ({"op": "start", "duration_s": True}, "duration_s has the wrong type"),
        ({"op": "start", "duration_s": -1.0}, "duration must be in"),
        ({"op": "start", "case": "no-such-case"}, "case"),
        ({"op": "start", "profile": "rough"}, "profile must be one of"),
        ({"op": "start", "profile": 1}, "profile has the wrong type"),
        ({"op": "enable", "law": "nsc"}, "enable takes no arguments"),
        ({"op": "stop"}, "no run in progress"),
    ],
)
def test_a_bad_request_is_refused_with_the_reason_and_changes_nothing(request_, why):
    commands = control()
    reply = commands.handle(request_)
    assert reply["ok"] is False and why in reply["error"], reply
    assert commands.wait_for_start(0.0) is None


def test_a_one_shot_master_refuses_to_start_another_run():
    reply = control(serving=False).handle({"op": "start"})
    assert reply["ok"] is False and "without --serve" in reply["error"]


def test_an_accepted_start_is_prepared_and_handed_to_the_main_loop_once():
    commands = control()
    reply = commands.handle({"op": "start", "law": "nsc", "duration_s": 0.5})
    assert reply == {"ok": True, "law": "nsc", "trajectory": "joint_test"}
    again = commands.handle({"op": "start"})
    assert again["ok"] is False and "about to start" in again["error"]
    request = commands.wait_for_start(0.0)
    assert request.spec.law == "nsc" and request.spec.duration_s == 0.5
    assert request.prepared.law.name == "nsc"
    assert commands.wait_for_start(0.0) is None


def test_a_start_may_name_the_profile_the_rig_is_switched_to():
    commands = control()
    assert commands.handle({"op": "start", "profile": "realistic"})["ok"]
    request = commands.wait_for_start(0.0)
    assert request.spec.profile == request.prepared.profile == "realistic"
    assert request.prepared.extras["profile"] == "realistic"
    assert commands.handle({"op": "start"})["ok"]
    assert commands.wait_for_start(0.0).prepared.profile is None  # the rig as it is


def test_enable_holds_the_pose_with_the_default_law():
    commands = control()
    assert commands.handle({"op": "enable"})["ok"]
    request = commands.wait_for_start(0.0)
    assert request.spec.trajectory == "hold" and request.spec.law == "idc"
    assert isinstance(request.prepared.trajectory, HoldPose)


def test_stop_ends_the_run_only_when_serving_and_the_process_when_not():
    for serving in (True, False):
        commands = control(serving)
        master, _ = local_master(MasterConfig(duration_s=0.1), trajectory=None)
        run_stop = commands.run_stop()
        commands.begin(master, prepare(commands.defaults, CYCLE_S))
        assert commands.handle({"op": "status"})["phase"] == "BRINGING_UP"
        assert commands.handle({"op": "start"})["ok"] is False
        assert commands.handle({"op": "stop"}) == {"ok": True}
        assert run_stop.is_set()
        assert commands.process_stop.is_set() is not serving


def test_a_linked_stop_follows_its_parent_but_not_the_other_way():
    parent = StopSignal()
    child = LinkedStop(parent)
    child.set("run over")
    assert child.is_set() and not parent.is_set()
    other = LinkedStop(parent)
    assert not other.wait(0.02)
    parent.set("SIGINT")
    assert other.is_set() and other.wait(0.0)


def _next_run(previous: Master, bus, trajectory, duration_s: float) -> Master:
    config = MasterConfig(duration_s=duration_s, trajectory=trajectory.name)
    return Master(
        bus,
        previous.law,
        previous.model,
        config,
        trajectory=trajectory,
        first_cycle=previous.next_cycle,
    )


def test_runs_after_a_fault_reset_go_on_counting_cycles_and_hold_where_the_arm_is():
    first, bus = local_master(MasterConfig(duration_s=1.0))
    drive = bus.drives[2]
    original_cycle = bus.bank.cycle
    faulted = []

    def faulting_cycle(cycle, *frame_and_state):
        # A drive fault in the middle of the run: the master quick-stops every drive.
        if cycle == 900 and not faulted:
            drive.power.raise_fault(0x5530)
            faulted.append(cycle)
        return original_cycle(cycle, *frame_and_state)

    bus.bank.cycle = faulting_cycle
    result = first.run()
    assert faulted and result["error"] is not None and first.phase is MasterPhase.STOPPED
    assert drive.power.state is PowerState.FAULT
    pose = bus.arm.joint_state()[0].copy()

    second = _next_run(first, bus, HoldPose(), 0.5)
    result = second.run()
    assert result["error"] is None, result["error"]
    assert result["cycles"] > 400
    # Cycles went on where the first run stopped: the plant and the drives never saw
    # the cycle counter go back.
    assert second.trace.arrays().plant_cycles[0] > first.next_cycle
    held = np.asarray(second.trajectory.position_rad)
    np.testing.assert_allclose(held, pose, atol=2e-3)
    assert np.max(np.abs(bus.arm.joint_state()[0] - pose)) < 2e-3
