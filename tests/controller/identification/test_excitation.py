"""The Fourier excitation: at rest at both ends, analytic derivatives, inside the limits;
its optimisation lowers the condition number and is deterministic for a seed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contract.arm import JOINTS
from contract.errors import ConfigError
from controller.identification.excitation_design import (
    ExcitationDesign,
    design_excitation,
    random_excitation,
    validation_excitation,
)
from controller.identification.excitation_limits import excitation_limits, limit_usage
from controller.identification.excitation_quality import condition_number, slow_velocity_fraction
from controller.laws.law import Reference
from controller.model.dynamics_model import DynamicsModel
from controller.references.feasibility import check_feasible
from controller.references.fourier_excitation import (
    DEFAULT_BASE_FREQUENCY_HZ,
    FourierExcitation,
    default_rest_position_rad,
)
from controller.references.trajectory import Trajectory
from tests.controller.model.simple_base_regressor import simple_base_regressor

# Fewer samples and iterations than the defaults: the same behaviour in a few seconds.
FAST = {"samples": 120, "constraint_samples": 60, "max_iterations": 25}

POSITION_MARGIN_RAD = math.radians(5.0)
WRIST_MARGIN_RAD = math.radians(15.0)


@pytest.fixture(scope="module")
def model() -> DynamicsModel:
    return DynamicsModel()


@pytest.fixture(scope="module")
def base_regressor():
    return simple_base_regressor()


@pytest.fixture(scope="module")
def design(base_regressor, model) -> ExcitationDesign:
    return design_excitation(base_regressor, seed=3, model=model, **FAST)


@pytest.fixture(scope="module")
def validation(model) -> FourierExcitation:
    return validation_excitation(seed=4, model=model, **FAST)


def _excitations(design: ExcitationDesign, validation: FourierExcitation):
    return {
        "random": design.initial,
        "optimised": design.excitation,
        "validation": validation,
    }


@pytest.mark.parametrize("which", ["random", "optimised", "validation"])
def test_starts_and_ends_at_rest_at_the_rest_pose(design, validation, which) -> None:
    excitation = _excitations(design, validation)[which]
    rest = np.asarray(default_rest_position_rad())
    assert excitation.rest_position_rad == pytest.approx(tuple(rest))
    for t in (-1.0, 0.0, excitation.duration_s, excitation.duration_s + 1.0):
        reference = excitation.sample(t)
        np.testing.assert_array_equal(reference.position_rad, rest)
        np.testing.assert_array_equal(reference.velocity_rad_s, 0.0)
        np.testing.assert_array_equal(reference.acceleration_rad_s2, 0.0)
    # Continuous at the ends: the series itself is at rest there, to rounding.
    for t in (1e-9, excitation.duration_s - 1e-9):
        reference = excitation.sample(t)
        np.testing.assert_allclose(reference.position_rad, rest, atol=1e-9)
        np.testing.assert_allclose(reference.velocity_rad_s, 0.0, atol=1e-7)
        np.testing.assert_allclose(reference.acceleration_rad_s2, 0.0, atol=1e-6)


def test_is_a_trajectory_the_feasibility_check_accepts(design, model) -> None:
    excitation = design.excitation
    trajectory: Trajectory = excitation
    assert trajectory.name == "fourier_excitation"
    assert trajectory.duration_s == pytest.approx(1.0 / DEFAULT_BASE_FREQUENCY_HZ)
    assert isinstance(trajectory.sample(1.0), Reference)
    report = check_feasible(excitation, model)
    assert np.all(report.ratios("torque") < 1.0 - report.torque_reserve)


@pytest.mark.parametrize("which", ["random", "optimised", "validation"])
def test_derivatives_match_finite_differences(design, validation, which) -> None:
    excitation = _excitations(design, validation)[which]
    step = 1e-4
    times = np.linspace(0.5, excitation.duration_s - 0.5, 97)
    before, _, _ = excitation.sample_arrays(times - step)
    position, velocity, acceleration = excitation.sample_arrays(times)
    after, _, _ = excitation.sample_arrays(times + step)
    velocity_after = excitation.sample_arrays(times + step)[1]
    velocity_before = excitation.sample_arrays(times - step)[1]
    # Central differences: error ~ step² q⃛ / 6, below 1e-6 here.
    np.testing.assert_allclose((after - before) / (2 * step), velocity, atol=1e-6)
    np.testing.assert_allclose(
        (velocity_after - velocity_before) / (2 * step), acceleration, atol=1e-5
    )
    np.testing.assert_allclose((after - 2 * position + before) / step**2, acceleration, atol=1e-4)


def test_sample_agrees_with_sample_arrays(design) -> None:
    excitation = design.excitation
    position, velocity, acceleration = excitation.sample_arrays(np.array([2.345]))
    reference = excitation.sample(2.345)
    np.testing.assert_allclose(reference.position_rad, position[0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(reference.velocity_rad_s, velocity[0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(reference.acceleration_rad_s2, acceleration[0], rtol=0, atol=1e-15)


@pytest.mark.parametrize("which", ["optimised", "validation"])
def test_stays_inside_the_limits_with_margins(design, validation, model, which) -> None:
    excitation = _excitations(design, validation)[which]
    times = np.arange(0.0, excitation.duration_s, 1e-3)
    position, velocity, acceleration = excitation.sample_arrays(times)
    low = np.array([joint.position_min_rad for joint in JOINTS]) + POSITION_MARGIN_RAD
    high = np.array([joint.position_max_rad for joint in JOINTS]) - POSITION_MARGIN_RAD
    assert np.all(position >= low - 1e-9)
    assert np.all(position <= high + 1e-9)
    assert np.all(position[:, 4] >= WRIST_MARGIN_RAD - 1e-9), "J5 near its singularity"
    speed = np.array([joint.velocity_max_rad_s for joint in JOINTS])
    acceleration_max = np.array([joint.acceleration_max_rad_s2 for joint in JOINTS])
    assert np.all(np.abs(velocity) <= 0.8 * speed * (1 + 1e-6))
    assert np.all(np.abs(acceleration) <= 0.8 * acceleration_max * (1 + 1e-6))
    heights = np.array([model.flange_position(q)[2] for q in position[::20]])
    assert heights.min() >= 0.05 - 1e-6
    usage = limit_usage(excitation, excitation_limits(excitation.rest_position_rad), model)
    assert usage.worst() <= 1.0 + 1e-9
    assert usage.lowest_height_m.min() >= 0.05 - 1e-9
    report = check_feasible(excitation, model)
    assert np.all(report.ratios("torque") <= 0.7 + 1e-6)


def test_optimisation_lowers_the_condition_number(design, base_regressor) -> None:
    assert design.condition_number < 0.5 * design.initial_condition_number
    assert design.condition_number == pytest.approx(
        condition_number(design.excitation, base_regressor, FAST["samples"])
    )
    assert design.condition_number < 100.0


def test_optimisation_is_deterministic_for_a_seed(base_regressor, model) -> None:
    options = {"samples": 60, "constraint_samples": 40, "max_iterations": 6}
    first = design_excitation(base_regressor, seed=11, model=model, **options)
    second = design_excitation(base_regressor, seed=11, model=model, **options)
    other = design_excitation(base_regressor, seed=12, model=model, **options)
    assert first.excitation == second.excitation
    assert first.condition_number == second.condition_number
    assert other.excitation != first.excitation


def test_joints_do_not_dwell_near_zero_velocity(design) -> None:
    fractions = slow_velocity_fraction(design.excitation, threshold_rad_s=0.05)
    assert fractions.shape == (6,)
    assert np.all(fractions < 0.15)
    crawling = design.excitation.scaled(1e-3)
    assert np.all(slow_velocity_fraction(crawling) > 0.9)


def test_validation_differs_from_the_fit(design, validation) -> None:
    assert validation.name == "validation_excitation"
    assert validation.base_frequency_hz != design.excitation.base_frequency_hz
    assert validation.duration_s == pytest.approx(12.5)


def test_random_excitation_is_seeded_and_reaches_its_fill(model) -> None:
    first = random_excitation(5, model=model)
    assert first == random_excitation(5, model=model)
    assert first != random_excitation(6, model=model)
    usage = limit_usage(first, excitation_limits(first.rest_position_rad), model)
    assert usage.worst() == pytest.approx(1.0, abs=1e-3)
    half = random_excitation(5, model=model, fill=0.5)
    assert limit_usage(half, excitation_limits(half.rest_position_rad), model).worst() <= 0.5


def test_periods_repeat_the_motion() -> None:
    once = random_excitation(2)
    twice = FourierExcitation(
        once.rest_position_rad,
        once.base_frequency_hz,
        once.sine_coefficients_rad_s,
        once.cosine_coefficients_rad_s,
        periods=2,
    )
    assert twice.duration_s == pytest.approx(2 * once.duration_s)
    times = np.linspace(0.1, once.duration_s - 0.1, 11)
    for first, second in zip(
        twice.sample_arrays(times), twice.sample_arrays(times + once.duration_s), strict=True
    ):
        np.testing.assert_allclose(first, second, atol=1e-9)


def test_centre_position_is_the_mean_over_a_period() -> None:
    excitation = random_excitation(7)
    times = np.arange(2000) * excitation.period_s / 2000
    position, _, _ = excitation.sample_arrays(times + 1e-6)
    np.testing.assert_allclose(position.mean(axis=0), excitation.centre_position_rad, atol=1e-6)


def test_rest_conditions_are_enforced() -> None:
    rest = default_rest_position_rad()
    zeros = tuple((0.0,) * 5 for _ in range(6))
    moving = tuple((1.0, 0.0, 0.0, 0.0, 0.0) for _ in range(6))
    with pytest.raises(ConfigError, match="q̇ = 0"):
        FourierExcitation(rest, 0.1, moving, zeros)
    with pytest.raises(ConfigError, match="q̈ = 0"):
        FourierExcitation(rest, 0.1, zeros, moving)
    with pytest.raises(ConfigError, match="base frequency"):
        FourierExcitation(rest, 0.0, zeros, zeros)
    free = np.ones((6, 8))
    excitation = FourierExcitation.from_free_coefficients(rest, 0.1, free)
    np.testing.assert_allclose(excitation.free_coefficients_rad_s, free)


def test_limits_keep_the_wrist_away_from_its_singularity() -> None:
    rest = default_rest_position_rad()
    limits = excitation_limits(rest)
    assert limits.position_min_rad[4] == pytest.approx(WRIST_MARGIN_RAD)
    flipped = list(rest)
    flipped[4] = -rest[4]
    assert excitation_limits(flipped).position_max_rad[4] == pytest.approx(-WRIST_MARGIN_RAD)
    at_singularity = list(rest)
    at_singularity[4] = 0.05
    with pytest.raises(ConfigError, match="rest pose"):
        excitation_limits(at_singularity)


def test_a_joint_major_regressor_is_rejected(base_regressor, model) -> None:
    def joint_major(position, velocity, acceleration):
        stacked = base_regressor(position, velocity, acceleration)
        count = len(position)
        return stacked.reshape(count, 6, -1).transpose(1, 0, 2).reshape(6 * count, -1)

    with pytest.raises(ValueError, match="sample-major"):
        design_excitation(joint_major, seed=0, model=model, max_iterations=1)
