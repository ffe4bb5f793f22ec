"""Faults injected into the arm at run time (plant/fault_injection.py with
plant/arm.py): a push moves a free joint its way and not a braked one, for its cycles;
a payload change changes the torque that holds the arm against gravity, exactly as an
arm built with that payload, and the true robot the plant reports follows it."""

from __future__ import annotations

import numpy as np
import pinocchio
import pytest

from contract.arm import HOME_POSE_DEG, JOINT_COUNT, JOINTS
from contract.errors import ConfigError, FaultRequestError
from contract.fault_request import (
    ClearRequest,
    DriveFaultRequest,
    FrameLossRequest,
    PayloadRequest,
    PushRequest,
)
from plant.arm import GRAVITY_M_S2, ArmPlant
from plant.command import HOLD, JointCommand
from plant.fault_injection import NO_PLANT_FAULTS, InjectedPlantFaults, Payload
from plant.truth import build_true_robot, with_payload

CYCLE_S = 1e-3
HOME = np.radians(HOME_POSE_DEG)
COUNT_RAD = np.array([1.0 / j.counts_per_rad for j in JOINTS])
"""One encoder count of each joint [rad]."""
SEED = 3
START_OFFSET_M = (0.0, 0.0, 0.03)


def gravity_torque(robot, q: np.ndarray) -> np.ndarray:
    model = pinocchio.buildModelFromXML(robot.urdf)
    model.gravity.linear = np.array([0.0, 0.0, -GRAVITY_M_S2])
    return pinocchio.computeGeneralizedGravity(model, model.createData(), q).copy()


def free(torques) -> list[JointCommand]:
    return [JointCommand(float(t), 0.0, False) for t in torques]


def step(arm: ArmPlant, injected: InjectedPlantFaults, commands):
    """One plant cycle as the plant process runs it."""
    faults = injected.next_cycle()
    if faults.payload is not None:
        arm.set_payload(faults.payload.mass_kg, faults.payload.offset_m)
    return arm.step(commands, faults.external_torques_nm)


@pytest.fixture(scope="module")
def robot():
    return build_true_robot(seed=SEED, payload_kg=0.25, payload_offset_m=START_OFFSET_M)


@pytest.fixture
def arm(robot):
    with ArmPlant(robot, cycle_s=CYCLE_S) as plant:
        plant.reset(HOME)
        yield plant


@pytest.fixture
def injected(robot):
    return InjectedPlantFaults(CYCLE_S, robot.payload_kg, robot.payload_offset_m)


# ------------------------------------------------------------------------ push


@pytest.mark.parametrize(("joint", "torque_nm"), [(1, 20.0), (2, -10.0), (5, 2.0)])
def test_a_push_moves_a_free_joint_its_way(arm, injected, robot, joint, torque_nm) -> None:
    """Gravity compensated, brakes open: the arm at rest stays; pushed, the joint turns."""
    hold = free(gravity_torque(robot, HOME))
    for _ in range(200):
        unpushed = step(arm, injected, hold).positions_rad
    arm.reset(HOME)
    torques = np.zeros(JOINT_COUNT)
    torques[joint] = torque_nm
    injected.apply(PushRequest(tuple(torques), duration_s=0.1))
    for _ in range(200):
        result = step(arm, injected, hold)
    moved = result.positions_rad - unpushed
    assert np.sign(moved[joint]) == np.sign(torque_nm)
    assert abs(moved[joint]) > 100 * COUNT_RAD[joint]
    # The push is not a motor torque: the drives' applied torque does not include it.
    np.testing.assert_allclose(result.applied_torques_nm, gravity_torque(robot, HOME))


def test_a_push_acts_for_its_cycles_and_pushes_add_up(injected) -> None:
    injected.apply(PushRequest((1, 0, 0, 0, 0, 0), duration_s=3e-3))
    injected.apply(PushRequest((0, 2, 0, 0, 0, 0), duration_s=1e-3))
    torques = [injected.next_cycle().external_torques_nm for _ in range(4)]
    np.testing.assert_array_equal(torques[0], [1, 2, 0, 0, 0, 0])
    np.testing.assert_array_equal(torques[1], [1, 0, 0, 0, 0, 0])
    np.testing.assert_array_equal(torques[2], [1, 0, 0, 0, 0, 0])
    assert torques[3] is None
    assert injected.next_cycle() is NO_PLANT_FAULTS


def test_a_closed_brake_holds_against_a_push_within_its_torque(arm, injected) -> None:
    injected.apply(PushRequest((50, 50, 20, 10, 10, 5), duration_s=0.2))
    for _ in range(200):
        result = step(arm, injected, [HOLD] * JOINT_COUNT)
    assert np.all(np.abs(result.positions_rad - HOME) < 0.01)


def test_clear_ends_every_push(arm, injected, robot) -> None:
    injected.apply(PushRequest((0, 30, 0, 0, 0, 0), duration_s=5.0))
    injected.apply(ClearRequest())
    assert injected.next_cycle().external_torques_nm is None


def test_external_torques_are_checked(arm) -> None:
    with pytest.raises(ConfigError, match="external torques"):
        arm.step([HOLD] * JOINT_COUNT, [0.0] * 5)
    with pytest.raises(ConfigError, match="external torques"):
        arm.step([HOLD] * JOINT_COUNT, [np.nan] + [0.0] * 5)


# --------------------------------------------------------------------- payload

HEAVY = PayloadRequest(mass_kg=3.0, offset_m=(0.05, 0.0, 0.08))


def drift(arm: ArmPlant, injected: InjectedPlantFaults, torques, cycles: int = 300):
    """How far the arm moves from home under constant free torques [rad]."""
    for _ in range(cycles):
        result = step(arm, injected, free(torques))
    return np.abs(result.positions_rad - HOME)


def test_a_payload_change_changes_the_torque_that_holds_the_arm(arm, injected, robot) -> None:
    heavy = with_payload(robot, HEAVY.mass_kg, HEAVY.offset_m)
    old_hold, new_hold = gravity_torque(robot, HOME), gravity_torque(heavy, HOME)
    assert np.abs(new_hold - old_hold)[1:3].min() > 1.0  # N·m: J2 and J3 carry it
    assert np.all(drift(arm, injected, old_hold) < COUNT_RAD)

    arm.reset(HOME)
    injected.apply(HEAVY)
    assert np.abs(drift(arm, injected, old_hold)).max() > 100 * COUNT_RAD.max()
    arm.reset(HOME)
    assert np.all(drift(arm, injected, new_hold) < COUNT_RAD)


def test_a_changed_payload_is_the_arm_built_with_it(arm, injected, robot) -> None:
    """Mass, inertia and centre of mass all change, in PyBullet and in the armature
    correction alike: the arm moves as one loaded with that payload from the start."""
    heavy = with_payload(robot, HEAVY.mass_kg, HEAVY.offset_m)
    torques = gravity_torque(robot, HOME) + np.array([5.0, -8.0, 4.0, 1.0, -1.0, 0.5])
    injected.apply(HEAVY)
    with ArmPlant(heavy, cycle_s=CYCLE_S) as loaded:
        loaded.reset(HOME)
        for _ in range(300):
            changed = step(arm, injected, free(torques))
            reference = loaded.step(free(torques))
    assert np.abs(reference.positions_rad - HOME).max() > 0.01  # it did move
    np.testing.assert_allclose(changed.positions_rad, reference.positions_rad, atol=1e-9)
    np.testing.assert_allclose(changed.velocities_rad_s, reference.velocities_rad_s, atol=1e-7)


def test_the_true_robot_follows_the_payload(arm, injected, robot) -> None:
    injected.apply(HEAVY)
    step(arm, injected, [HOLD] * JOINT_COUNT)
    assert arm.robot.payload_kg == HEAVY.mass_kg
    assert arm.robot.payload_offset_m == HEAVY.offset_m
    rebuilt = build_true_robot(seed=SEED, payload_kg=3.0, payload_offset_m=HEAVY.offset_m)
    assert arm.robot.urdf == rebuilt.urdf
    assert arm.robot.links == robot.links  # only the payload changed


def test_a_change_keeps_the_joint_state_and_the_brakes(arm) -> None:
    arm.reset(HOME)
    for _ in range(50):
        arm.step([HOLD] * JOINT_COUNT)
    before = arm.joint_state()
    arm.set_payload(2.0, START_OFFSET_M)
    after = arm.joint_state()
    np.testing.assert_array_equal(after[0], before[0])
    np.testing.assert_array_equal(after[1], before[1])
    for _ in range(500):
        result = arm.step([HOLD] * JOINT_COUNT)
    assert np.all(np.abs(result.positions_rad - HOME) < 0.01)  # the brakes still hold


def test_a_payload_with_a_duration_gives_the_starting_one_back(injected) -> None:
    injected.apply(PayloadRequest(1.0, duration_s=2e-3))
    changes = [injected.next_cycle().payload for _ in range(4)]
    assert changes[0] == Payload(1.0, START_OFFSET_M)  # no offset given: the current one
    assert changes[1] is None
    assert changes[2] == Payload(0.25, START_OFFSET_M)
    assert changes[3] is None
    assert not injected.active


def test_clear_gives_the_starting_payload_back(injected) -> None:
    injected.apply(HEAVY)
    assert injected.next_cycle().payload == Payload(3.0, HEAVY.offset_m)
    assert injected.describe() == ["payload mass_kg=3 offset_m=0.05,0,0.08 until cleared"]
    injected.apply(PayloadRequest(2.0))  # keeps the injected offset
    assert injected.next_cycle().payload == Payload(2.0, HEAVY.offset_m)
    injected.apply(ClearRequest())
    assert injected.next_cycle().payload == Payload(0.25, START_OFFSET_M)
    assert injected.next_cycle() is NO_PLANT_FAULTS


@pytest.mark.parametrize(
    ("mass", "offset"), [(-0.1, START_OFFSET_M), (10.5, START_OFFSET_M), (1.0, (0, 0, 0.4))]
)
def test_set_payload_rejects_bad_values(arm, mass, offset) -> None:
    with pytest.raises(ConfigError):
        arm.set_payload(mass, offset)


@pytest.mark.parametrize(
    "request_", [FrameLossRequest(0.5), DriveFaultRequest()], ids=["frame_loss", "drive_fault"]
)
def test_the_plant_refuses_drive_faults(injected, request_) -> None:
    with pytest.raises(FaultRequestError, match="send it to a slave"):
        injected.apply(request_)
    assert not injected.active
