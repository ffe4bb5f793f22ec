"""The reducers' twist and lost motion (plant/joint_flexibility.py): the layer alone, then
a known stiffness, ring frequency and dead band measured back from the arm's truth."""

from __future__ import annotations

import math

import numpy as np
import pinocchio
import pytest

from contract.arm import HOME_POSE_DEG, JOINT_COUNT
from contract.errors import ConfigError
from plant.arm import ArmPlant
from plant.command import JointCommand
from plant.joint_flexibility import JointFlexibility, dead_band
from plant.truth import build_true_robot

HELD = [JointCommand(0.0, 0.0, True)] * JOINT_COUNT


def one_joint(
    joint: int,
    stiffness: float,
    damping: float = 0.0,
    lost_motion: float = 0.0,
    output_friction: float = 0.0,
):
    """Only ``joint`` (0-based) flexible, the motor's inertia 0.2 kg·m² where the robot has
    none."""
    values = [0.0] * JOINT_COUNT
    k, d, b, f = list(values), list(values), list(values), list(values)
    k[joint], d[joint], b[joint], f[joint] = stiffness, damping, lost_motion, output_friction
    inertia = [None] * JOINT_COUNT
    inertia[0] = 0.2
    return JointFlexibility(tuple(k), tuple(d), tuple(b), tuple(inertia), tuple(f))


def arm_with(flexibility: JointFlexibility, substeps: int = 4) -> ArmPlant:
    arm = ArmPlant(build_true_robot(seed=1), substeps=substeps, flexibility=flexibility)
    arm.reset(np.radians(HOME_POSE_DEG))
    return arm


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"stiffness_nm_rad": (-1.0,) + (0.0,) * 5}, "stiffness"),
        ({"damping_nm_s_rad": (0.0,) * 5}, "damping_nm_s_rad has 5 values"),
        ({"lost_motion_rad": (math.radians(11 / 60),) + (0.0,) * 5}, "lost motion"),
        ({"motor_inertia_kg_m2": (0.0,) + (None,) * 5}, "motor inertia"),
    ],
)
def test_bad_settings_are_refused(changes, message) -> None:
    with pytest.raises(ConfigError, match=message):
        JointFlexibility(**changes)


def test_the_dead_band_passes_nothing_inside_and_the_excess_outside() -> None:
    band = np.array([0.002, 0.002, 0.002, 0.0])
    got = dead_band(np.array([0.0005, -0.0015, 0.004, 0.001]), band)
    np.testing.assert_allclose(got, [0.0, -0.0005, 0.003, 0.001])


def test_a_flexible_joint_needs_a_motor_inertia() -> None:
    with pytest.raises(ConfigError, match="J1: a flexible joint needs a motor inertia"):
        ArmPlant(build_true_robot(seed=1), flexibility=JointFlexibility((1e4,) + (0.0,) * 5))


def test_a_spring_too_fast_for_the_substep_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"J6: a stiffness of 4000 N·m/rad rings at \d+ Hz"):
        arm_with(one_joint(5, 4e3), substeps=2)


def test_the_spring_starts_wound_up_to_hold_the_arm_still() -> None:
    arm = arm_with(one_joint(1, 3e4, 27.0))
    start, _ = arm.joint_state()
    for _ in range(300):
        result = arm.step(HELD)
    assert np.abs(result.positions_rad - start).max() < 1e-7
    model = pinocchio.buildModelFromXML(arm.robot.urdf)
    gravity = pinocchio.computeGeneralizedGravity(model, model.createData(), start)
    twist = result.motor_positions_rad - result.positions_rad
    assert twist[1] == pytest.approx(gravity[1] / 3e4, rel=1e-6)
    assert np.count_nonzero(twist) == 1  # what the encoders see is the truth elsewhere


def test_a_known_stiffness_is_measured_back_from_a_push() -> None:
    """J2's motor braked, a 20 N·m push on its link: the link gives by 20/k."""
    arm = arm_with(one_joint(1, 3e4, 27.0))
    before, _ = arm.joint_state()
    push = np.zeros(JOINT_COUNT)
    push[1] = 20.0
    for _ in range(1000):
        result = arm.step(HELD, push)
    measured = 20.0 / (result.positions_rad[1] - before[1])
    assert measured == pytest.approx(3e4, rel=0.01)


def test_an_undamped_joint_rings_at_its_spring_and_link_inertia() -> None:
    """J3's motor braked, the other joints braked rigid: a short push sets the link
    ringing at √(k/I), I its inertia about the joint from pinocchio."""
    stiffness = 1.5e4
    arm = arm_with(one_joint(2, stiffness))
    positions, _ = arm.joint_state()
    model = pinocchio.buildModelFromXML(arm.robot.urdf)
    mass = pinocchio.crba(model, model.createData(), positions)
    expected_hz = math.sqrt(stiffness / mass[2, 2]) / (2 * math.pi)
    push = np.zeros(JOINT_COUNT)
    push[2] = 30.0
    arm.step(HELD, push)
    trace = np.array([arm.step(HELD).positions_rad[2] for _ in range(2000)])
    swing = trace - trace.mean()
    crossings = np.flatnonzero(np.diff(np.signbit(swing)))
    measured_hz = (len(crossings) - 1) / 2 / ((crossings[-1] - crossings[0]) * 1e-3)
    assert measured_hz == pytest.approx(expected_hz, rel=0.03)
    assert swing.std() > 1e-5  # it rings, undamped


def test_the_lost_motion_is_measured_back_from_pushes_either_way() -> None:
    """J1 (vertical: no gravity preload), its motor braked: pushed one way then the other,
    the link travels across the dead band plus the spring's give either side."""
    band = math.radians(2.0 / 60.0)
    stiffness = 3e4
    arm = arm_with(one_joint(0, stiffness, 11.0, band))
    push = np.zeros(JOINT_COUNT)
    ends = []
    for torque in (5.0, -5.0):
        push[0] = torque
        for _ in range(1500):
            result = arm.step(HELD, push)
        ends.append(result.positions_rad[0])
    travel = ends[0] - ends[1]
    assert travel == pytest.approx(band + 2 * 5.0 / stiffness, rel=0.02)


def test_the_motor_brake_holds_and_the_link_hangs_on_the_spring() -> None:
    """J2 flexible under gravity, brakes on: the motor side does not move at all."""
    arm = arm_with(one_joint(1, 3e4, 27.0))
    first = arm.step(HELD)
    for _ in range(500):
        last = arm.step(HELD)
    assert last.motor_positions_rad[1] == first.motor_positions_rad[1]
    assert last.motor_velocities_rad_s[1] == 0.0


def test_the_output_bearing_holds_a_link_in_its_dead_band_up_to_its_friction() -> None:
    """J1 in the middle of a 2' dead band, its motor braked: a push under the bearing's
    0.9 N·m leaves the link where it is; one above takes it to the band's edge."""
    band = math.radians(2.0 / 60.0)
    arm = arm_with(one_joint(0, 3e4, 11.0, band, output_friction=0.9))
    arm.reset(np.radians(HOME_POSE_DEG))
    start, _ = arm.joint_state()
    push = np.zeros(JOINT_COUNT)
    push[0] = 0.8
    for _ in range(500):
        held = arm.step(HELD, push)
    # PyBullet's velocity motor holds to its solver's slack: well under 1 % of the band.
    assert abs(held.positions_rad[0] - start[0]) < 0.01 * band
    push[0] = 1.2
    for _ in range(1500):
        moved = arm.step(HELD, push)
    # Across the band (reset at its edge, in contact on the side of the static torque,
    # here 0) onto the other flank, the spring then carrying what the bearing does not.
    travel = moved.positions_rad[0] - start[0]
    assert band + 0.3 / 3e4 - 1e-7 <= travel <= band + 1.2 / 3e4 + 1e-7
