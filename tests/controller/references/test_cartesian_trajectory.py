"""Joint references from Cartesian paths: derivatives, rest at both ends, speed, cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contract.errors import ConfigError
from contract.scenario import load_case
from controller.references.cartesian_curve import (
    CURVES,
    PLANE_HEIGHT_M,
    TOOL_ORIENTATION,
    FigureEight,
)
from controller.references.cartesian_trajectory import (
    REPEATABILITY_TARGET_M,
    CartesianTrajectory,
    RepeatabilityTrajectory,
    case_trajectory,
)
from controller.references.inverse_kinematics import FlangeInverseKinematics

CYCLE_S = 1e-3


@pytest.fixture(scope="module")
def short_loop() -> CartesianTrajectory:
    """One fast loop of the space curve: 2.5 s, every section (ramps, cruise) present."""
    return CartesianTrajectory(CURVES["space_curve"], loops=1, loop_s=2.0, ramp_s=0.5)


@pytest.fixture(scope="module")
def kinematics() -> FlangeInverseKinematics:
    return FlangeInverseKinematics(TOOL_ORIENTATION)


def test_derivatives_match_finite_differences(short_loop: CartesianTrajectory) -> None:
    q, dq, ddq = short_loop.position_rad, short_loop.velocity_rad_s, short_loop.acceleration_rad_s2
    h = CYCLE_S
    # Central differences err by h²/6 times the next derivative (estimated from q̈ itself)
    # plus the IK's rounding amplified by 1/h: 1e-10 m/rad in task space, taken as at
    # most 1e-9 rad in the joints.
    rounding = 1e-9
    jerk = np.abs(np.diff(ddq, axis=0)).max() / h
    snap = np.abs(np.diff(ddq, n=2, axis=0)).max() / h**2
    velocity_bound = 1.5 * (h**2 / 6 * jerk + rounding / h)
    acceleration_bound = 1.5 * (h**2 / 6 * snap) + 1e-9
    np.testing.assert_allclose((q[2:] - q[:-2]) / (2 * h), dq[1:-1], rtol=0, atol=velocity_bound)
    np.testing.assert_allclose(
        (dq[2:] - dq[:-2]) / (2 * h), ddq[1:-1], rtol=0, atol=acceleration_bound
    )
    # q̈ straight from q_r too: the second difference, whose rounding is 4 · rounding / h².
    second_difference_bound = 1.5 * (h**2 / 12 * snap + 4 * rounding / h**2)
    np.testing.assert_allclose(
        (q[2:] - 2 * q[1:-1] + q[:-2]) / h**2, ddq[1:-1], rtol=0, atol=second_difference_bound
    )
    assert velocity_bound < 1e-3 * np.abs(dq).max()
    assert second_difference_bound < 1e-2 * np.abs(ddq).max()
    assert acceleration_bound < 1e-4 * np.abs(ddq).max()


def test_references_are_continuous(short_loop: CartesianTrajectory) -> None:
    # No jumps anywhere, in particular where the ramps meet the cruise.
    for array in (short_loop.velocity_rad_s, short_loop.acceleration_rad_s2):
        steps = np.abs(np.diff(array, axis=0)).max()
        assert steps < 0.01 * max(np.abs(array).max(), 1e-9) + 1e-6


def test_start_and_end_at_rest_on_the_start_point(
    short_loop: CartesianTrajectory, kinematics: FlangeInverseKinematics
) -> None:
    for t in (-1.0, 0.0, short_loop.duration_s, short_loop.duration_s + 5.0):
        reference = short_loop.sample(t)
        assert np.all(reference.velocity_rad_s == 0.0)
        assert np.all(reference.acceleration_rad_s2 == 0.0)
        np.testing.assert_allclose(reference.position_rad, short_loop.start_position_rad, atol=1e-9)
    start = CURVES["space_curve"].position(0.0)[0]
    np.testing.assert_allclose(short_loop.cartesian_position(0.0), start, atol=1e-15)
    np.testing.assert_allclose(short_loop.cartesian_position(1e3), start, atol=1e-12)
    position, rotation = kinematics.forward(short_loop.start_position_rad)
    np.testing.assert_allclose(position, start, atol=1e-9)
    np.testing.assert_allclose(rotation, TOOL_ORIENTATION, atol=1e-9)


def test_sample_is_exact_on_the_grid_and_linear_between(short_loop: CartesianTrajectory) -> None:
    for k in (0, 1, 317, 1250, len(short_loop.times_s) - 1):
        reference = short_loop.sample(k * CYCLE_S)
        assert np.array_equal(reference.position_rad, short_loop.position_rad[k])
        assert np.array_equal(reference.velocity_rad_s, short_loop.velocity_rad_s[k])
        assert np.array_equal(reference.acceleration_rad_s2, short_loop.acceleration_rad_s2[k])
    middle = short_loop.sample(1250.25 * CYCLE_S).velocity_rad_s
    expected = 0.75 * short_loop.velocity_rad_s[1250] + 0.25 * short_loop.velocity_rad_s[1251]
    np.testing.assert_allclose(middle, expected, atol=1e-14)


def test_flange_follows_the_curve(
    short_loop: CartesianTrajectory, kinematics: FlangeInverseKinematics
) -> None:
    for k in range(0, len(short_loop.times_s), 97):
        position, rotation = kinematics.forward(short_loop.position_rad[k])
        np.testing.assert_allclose(position, short_loop.flange_position_m[k], atol=1e-9)
        np.testing.assert_allclose(rotation, TOOL_ORIENTATION, atol=1e-9)


def test_speed_factor_scales_the_joint_velocities() -> None:
    # Phase π is reached at 2.0 s at 1× and at 1.0 s at 3× (φ = ω (t − ramp / 2)).
    slow = CartesianTrajectory(FigureEight(), loops=1, speed=1.0, loop_s=3.0, ramp_s=1.0)
    fast = CartesianTrajectory(FigureEight(), loops=1, speed=3.0, loop_s=3.0, ramp_s=1.0)
    np.testing.assert_allclose(slow.cartesian_position(2.0), fast.cartesian_position(1.0))
    np.testing.assert_allclose(
        fast.sample(1.0).velocity_rad_s, 3.0 * slow.sample(2.0).velocity_rad_s, atol=1e-9
    )
    assert slow.duration_s == pytest.approx(4.0)
    assert fast.duration_s == pytest.approx(2.0)


def test_bad_arguments_are_rejected() -> None:
    with pytest.raises(ConfigError, match="loops"):
        CartesianTrajectory(FigureEight(), loops=0)
    with pytest.raises(ConfigError, match="speed"):
        CartesianTrajectory(FigureEight(), speed=-1.0)
    with pytest.raises(ConfigError, match="less than the ramp"):
        CartesianTrajectory(FigureEight(), loops=1, speed=10.0, ramp_s=2.0)


def test_case_trajectory_covers_the_case_on_the_cycle_grid() -> None:
    # Build time (about 1 s) is a figure, not a test: timed tests flake on a shared machine.
    case = load_case(4)
    trajectory = case_trajectory(case)
    assert trajectory.name == "case_IV"
    assert trajectory.duration_s == pytest.approx(case.duration_s)
    assert 10.0 <= trajectory.duration_s <= 14.0
    assert len(trajectory.times_s) == round(trajectory.duration_s / CYCLE_S) + 1


@pytest.fixture(scope="module")
def repeatability() -> RepeatabilityTrajectory:
    return RepeatabilityTrajectory()


def test_repeatability_stops_on_the_target_at_rest(
    repeatability: RepeatabilityTrajectory, kinematics: FlangeInverseKinematics
) -> None:
    target = np.array([0.44995, -0.00003, PLANE_HEIGHT_M])
    np.testing.assert_allclose(repeatability.target_position_m, target)
    np.testing.assert_allclose(REPEATABILITY_TARGET_M, target)
    assert len(repeatability.stop_times_s) == 6
    for stop in repeatability.stop_times_s:
        # The whole dwell before the stop instant is at rest on the target.
        for t in np.linspace(stop - repeatability.dwell_s, stop, 5):
            reference = repeatability.sample(float(t))
            assert np.all(reference.velocity_rad_s == 0.0)
            np.testing.assert_allclose(
                repeatability.cartesian_position(float(t)), target, atol=1e-9
            )
        _, rotation = kinematics.forward(repeatability.sample(stop).position_rad)
        np.testing.assert_allclose(rotation, TOOL_ORIENTATION, atol=1e-9)
    assert repeatability.stop_times_s[-1] < repeatability.duration_s


def test_repeatability_away_pose_and_ends(repeatability: RepeatabilityTrajectory) -> None:
    away = repeatability.away_position_m
    assert away[2] == pytest.approx(PLANE_HEIGHT_M)
    assert np.linalg.norm(away - repeatability.target_position_m) == pytest.approx(0.1)
    for t in (0.0, repeatability.duration_s):
        reference = repeatability.sample(t)
        np.testing.assert_allclose(reference.position_rad, repeatability.start_position_rad)
        assert np.all(reference.velocity_rad_s == 0.0)
    np.testing.assert_allclose(repeatability.cartesian_position(0.0), away, atol=1e-9)


def test_repeatability_derivatives_match_finite_differences(
    repeatability: RepeatabilityTrajectory,
) -> None:
    step = 1e-5
    for t in np.linspace(0.01, repeatability.duration_s - 0.01, 301):
        before, here, after = (repeatability.sample(float(t + k * step)) for k in (-1, 0, 1))
        np.testing.assert_allclose(
            (after.position_rad - before.position_rad) / (2 * step), here.velocity_rad_s, atol=1e-6
        )
        np.testing.assert_allclose(
            (after.velocity_rad_s - before.velocity_rad_s) / (2 * step),
            here.acceleration_rad_s2,
            atol=1e-4,
        )


def test_durations_of_the_shipped_cases() -> None:
    for number in (1, 2, 3, 4):
        case = load_case(number)
        assert 10.0 <= case.duration_s <= 14.0
        assert math.isclose(case.speed, 1.0) or math.isclose(case.speed, 3.0)
