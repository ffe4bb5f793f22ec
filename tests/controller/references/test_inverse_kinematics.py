"""IK of the flange with a fixed tool orientation: round trip, rates, failures."""

from __future__ import annotations

import numpy as np
import pytest

from contract.arm import JOINTS
from contract.errors import ConfigError
from controller.references.cartesian_curve import CURVES, TOOL_POINTING_DOWN
from controller.references.inverse_kinematics import (
    ELBOW_UP_SEED_RAD,
    FlangeInverseKinematics,
    InverseKinematicsError,
)


@pytest.fixture(scope="module")
def kinematics() -> FlangeInverseKinematics:
    return FlangeInverseKinematics(TOOL_POINTING_DOWN)


@pytest.mark.parametrize("curve", list(CURVES.values()), ids=list(CURVES))
def test_round_trip_along_the_curves(kinematics: FlangeInverseKinematics, curve) -> None:
    q = np.asarray(ELBOW_UP_SEED_RAD)
    for phase in np.linspace(0.0, 2.0 * np.pi, 25):
        target = curve.position(phase)[0]
        q = kinematics.solve_position(target, q)
        position, rotation = kinematics.forward(q)
        np.testing.assert_allclose(position, target, atol=1e-9)
        np.testing.assert_allclose(rotation, TOOL_POINTING_DOWN, atol=1e-9)
        assert all(
            j.position_min_rad <= value <= j.position_max_rad
            for j, value in zip(JOINTS, q, strict=True)
        )


def test_round_trip_from_the_seed_across_the_workspace(
    kinematics: FlangeInverseKinematics,
) -> None:
    rng = np.random.default_rng(3)
    for target in rng.uniform([0.35, -0.2, 0.2], [0.55, 0.2, 0.4], size=(20, 3)):
        q = kinematics.solve_position(target)
        position, rotation = kinematics.forward(q)
        np.testing.assert_allclose(position, target, atol=1e-9)
        np.testing.assert_allclose(rotation, TOOL_POINTING_DOWN, atol=1e-9)


def test_rates_keep_the_orientation_and_match_finite_differences(
    kinematics: FlangeInverseKinematics,
) -> None:
    curve = CURVES["space_curve"]
    rate, rate_derivative = 0.9, -0.4

    def flange_at(t: float):
        phase = 1.0 + rate * t + 0.5 * rate_derivative * t * t
        speed = rate + rate_derivative * t
        point, tangent, curvature = curve.position(phase)
        return point, tangent * speed, curvature * speed**2 + tangent * rate_derivative

    step = 1e-3
    references = []
    q = np.asarray(ELBOW_UP_SEED_RAD)
    for t in (-step, 0.0, step):
        references.append(kinematics.solve(*flange_at(t), q))
        q = references[-1].position_rad
    before, here, after = references
    twist = kinematics.jacobian(here.position_rad) @ here.velocity_rad_s
    np.testing.assert_allclose(twist, np.r_[flange_at(0.0)[1], np.zeros(3)], atol=1e-12)
    np.testing.assert_allclose(
        (after.position_rad - before.position_rad) / (2 * step), here.velocity_rad_s, atol=2e-6
    )
    np.testing.assert_allclose(
        (after.velocity_rad_s - before.velocity_rad_s) / (2 * step),
        here.acceleration_rad_s2,
        atol=2e-6,
    )


def test_out_of_reach_is_an_error(kinematics: FlangeInverseKinematics) -> None:
    with pytest.raises(InverseKinematicsError, match=r"did not converge.*\[1\.2, 0\.0, 0\.3\]"):
        kinematics.solve_position([1.2, 0.0, 0.3])
    assert issubclass(InverseKinematicsError, ConfigError)


def test_solution_outside_the_limits_is_an_error(kinematics: FlangeInverseKinematics) -> None:
    # From J6 at 359° the nearest solution wraps J6 past +360°.
    seed = np.radians((0.0, 20.0, -10.0, 0.0, 80.0, 359.0))
    with pytest.raises(InverseKinematicsError, match=r"joint6 at 372\.\d+ deg leaves its limits"):
        kinematics.solve_position([0.45, 0.1, 0.3], seed)


def test_orientation_must_be_a_rotation() -> None:
    with pytest.raises(ConfigError, match="rotation"):
        FlangeInverseKinematics(2.0 * np.eye(3))
    with pytest.raises(ConfigError, match="proper rotation"):
        FlangeInverseKinematics(np.diag([1.0, 1.0, -1.0]))
