"""The holding brakes' delays (plant/spring_brake.py): the layer alone, then measured back
from the arm's truth."""

from __future__ import annotations

import numpy as np
import pytest

from contract.arm import HOME_POSE_DEG, JOINT_COUNT
from contract.errors import ConfigError
from plant.arm import ArmPlant
from plant.command import JointCommand
from plant.spring_brake import BrakeTiming, SpringBrakes
from plant.truth import build_true_robot

CYCLE_S = 1e-3


def commands(brake: bool, torque: float = 0.0, joints: int = 2) -> list[JointCommand]:
    return [JointCommand(torque, 0.0, brake) for _ in range(joints)]


@pytest.mark.parametrize(
    ("engage", "release", "message"),
    [(-0.001, 0.0, "engage delay"), (0.0, 0.6, "release delay"), (1.0, 0.0, "engage delay")],
)
def test_delays_out_of_range_are_refused(engage, release, message) -> None:
    with pytest.raises(ConfigError, match=message):
        BrakeTiming(engage, release)


def test_without_delays_the_layer_is_the_identity() -> None:
    assert BrakeTiming().ideal
    brakes = SpringBrakes(BrakeTiming(), CYCLE_S, 2)
    for brake in (False, True, False):
        given = commands(brake, 1.5)
        assert brakes.apply(given) == given


def test_the_brake_closes_after_its_engagement_delay() -> None:
    brakes = SpringBrakes(BrakeTiming(engage_delay_s=0.02, release_delay_s=0.05), CYCLE_S, 2)
    released = [brakes.apply(commands(False)) for _ in range(60)]
    # The release takes 50 cycles: the brake holds through the first 50.
    holding = [cycle[0].brake_engaged for cycle in released]
    assert holding == [True] * 50 + [False] * 10
    engaged = [brakes.apply(commands(True))[0].brake_engaged for _ in range(30)]
    assert engaged == [False] * 20 + [True] * 10
    assert brakes.closed == [True, True]


def test_a_command_taken_back_in_time_cancels_the_move() -> None:
    brakes = SpringBrakes(BrakeTiming(engage_delay_s=0.02), CYCLE_S, 1)
    for _ in range(5):
        brakes.apply(commands(False, joints=1))  # released at once (no release delay)
    for _ in range(10):
        assert not brakes.apply(commands(True, joints=1))[0].brake_engaged
    for _ in range(30):
        assert not brakes.apply(commands(False, joints=1))[0].brake_engaged


def test_reset_closes_every_brake_at_once() -> None:
    brakes = SpringBrakes(BrakeTiming(engage_delay_s=0.03), CYCLE_S, 2)
    brakes.apply(commands(False))
    brakes.reset()
    assert brakes.closed == [True, True]


def _speeds_after_stop(timing: BrakeTiming) -> tuple[float, list[float]]:
    """Swing joint 1 to speed, then command its brake with no torque: its true speed
    before the command and in each of the 60 cycles after [rad/s]."""
    robot = build_true_robot(seed=3)
    with ArmPlant(robot, cycle_s=CYCLE_S, brake_timing=timing) as arm:
        arm.reset(np.radians(HOME_POSE_DEG))
        swing = [JointCommand(0.0, 0.0, True) for _ in range(JOINT_COUNT)]
        swing[0] = JointCommand(40.0, 0.0, False)
        for _ in range(150):
            result = arm.step(swing)
        before = abs(float(result.velocities_rad_s[0]))
        stop = [JointCommand(0.0, 0.0, True) for _ in range(JOINT_COUNT)]
        return before, [abs(float(arm.step(stop).velocities_rad_s[0])) for _ in range(60)]


def test_an_engagement_delay_measured_from_the_truth() -> None:
    before, at_once = _speeds_after_stop(BrakeTiming())
    assert before > 0.5  # it was moving
    bite = before - at_once[0]  # what the brake takes off in its first cycle
    assert bite > 0.1 * before
    slowed, delayed = _speeds_after_stop(BrakeTiming(engage_delay_s=0.03, release_delay_s=0.02))
    # The release delay held the joint for 20 cycles of the swing: it is slower then.
    assert slowed < before
    drops = [a - b for a, b in zip([slowed, *delayed], delayed, strict=False)]
    # The first cycle that loses as much speed as a biting brake: the 31st after the
    # command (30 cycles coasting on friction alone, then the brake).
    first_bite = next(n for n, drop in enumerate(drops, start=1) if drop > bite / 2)
    assert first_bite == 31
    assert all(drop < bite / 10 for drop in drops[:30])
