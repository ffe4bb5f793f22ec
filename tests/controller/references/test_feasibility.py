"""The limit check of a reference: the four cases pass, a too-fast one is rejected."""

from __future__ import annotations

import numpy as np
import pytest

from contract.arm import JOINTS
from contract.errors import ConfigError
from contract.scenario import load_case
from controller.model.dynamics_model import DynamicsModel
from controller.references.cartesian_curve import FigureEight
from controller.references.cartesian_trajectory import (
    CartesianTrajectory,
    RepeatabilityTrajectory,
    case_trajectory,
)
from controller.references.feasibility import (
    QUANTITIES,
    InfeasibleReferenceError,
    check_feasible,
    payload_model,
)
from controller.references.trajectory import PointToPoint


@pytest.fixture(scope="module")
def model() -> DynamicsModel:
    return DynamicsModel()


@pytest.fixture(scope="module")
def case_trajectories() -> dict[int, CartesianTrajectory]:
    """The four cases' references, built once (about 1 s each)."""
    return {number: case_trajectory(load_case(number)) for number in (1, 2, 3, 4)}


@pytest.mark.parametrize("number", [1, 2, 3, 4])
def test_every_case_is_feasible(
    model: DynamicsModel, case_trajectories: dict[int, CartesianTrajectory], number: int
) -> None:
    case = load_case(number)
    report = check_feasible(
        case_trajectories[number], model, case.payload_kg, case.payload_offset_m
    )
    assert report.payload_kg == case.payload_kg
    assert len(report.peaks) == len(QUANTITIES) * len(JOINTS)
    for quantity in ("position", "velocity", "acceleration"):
        assert np.all(report.ratios(quantity) < 1.0)
    assert np.all(report.ratios("torque") < 1.0 - report.torque_reserve)


def test_three_times_faster_means_three_times_the_velocity_peaks(
    model: DynamicsModel, case_trajectories: dict[int, CartesianTrajectory]
) -> None:
    slow, fast = (check_feasible(case_trajectories[n], model, 0.0) for n in (1, 3))
    ratio = fast.ratios("velocity") / np.maximum(slow.ratios("velocity"), 1e-12)
    moving = slow.ratios("velocity") > 1e-6
    # At least three times: case I passes some phases only while its rate ramps, case III
    # (three loops) passes every phase at full speed.
    assert np.all(ratio[moving] >= 3.0 * (1 - 1e-3))
    assert np.allclose(np.median(ratio[moving]), 3.0, rtol=1e-3)


def test_too_fast_a_reference_is_rejected(model: DynamicsModel) -> None:
    too_fast = CartesianTrajectory(FigureEight(), loops=4, speed=20.0, ramp_s=1.0, name="fast")
    with pytest.raises(InfeasibleReferenceError) as caught:
        check_feasible(too_fast, model, payload_kg=1.2)
    message = str(caught.value)
    # The worst violation first (the ramp's acceleration at 20×), then the others.
    assert message.startswith("reference 'fast' is infeasible: joint3 acceleration ")
    assert "against its limit ±1500.00 deg/s²" in message
    assert "joint3 velocity " in message
    assert "against its limit ±310.00 deg/s (" in message
    assert " at t = " in message
    assert issubclass(InfeasibleReferenceError, ConfigError)


def test_position_and_torque_violations_are_named(model: DynamicsModel) -> None:
    start = tuple(np.radians((0.0, 20.0, -10.0, 0.0, 60.0, 0.0)))
    past_the_limit = tuple(np.radians((0.0, 20.0, 55.0, 0.0, 60.0, 0.0)))
    with pytest.raises(
        InfeasibleReferenceError,
        match=r"'PointToPoint' is infeasible: joint3 position 55\.00 deg against its limit 50\.00",
    ):
        check_feasible(PointToPoint(start, past_the_limit, 2.0), model)
    # The drives are strong (3× rated peak); a large reserve shows the torque check at work.
    with pytest.raises(InfeasibleReferenceError, match=r"joint2 torque .* N·m") as caught:
        check_feasible(
            RepeatabilityTrajectory(repetitions=1), model, 1.2, torque_reserve=0.9, step_s=1e-2
        )
    assert "(allowed: 10 % of the peak torque)" in str(caught.value)


def test_payload_adds_mass_and_torque(model: DynamicsModel) -> None:
    loaded = payload_model(model.model, 1.2, (0.0, 0.0, 0.03))
    assert sum(i.mass for i in loaded.inertias) == pytest.approx(
        sum(i.mass for i in model.model.inertias) + 1.2
    )
    np.testing.assert_allclose(loaded.armature, model.model.armature)
    trajectory = RepeatabilityTrajectory(repetitions=1)
    light = check_feasible(trajectory, model, payload_kg=0.0, step_s=1e-2)
    heavy = check_feasible(trajectory, model, payload_kg=1.2, step_s=1e-2)
    assert heavy.ratios("torque")[1] > light.ratios("torque")[1]
    np.testing.assert_allclose(heavy.ratios("velocity"), light.ratios("velocity"))
    assert heavy.worst().ratio >= max(p.ratio for p in heavy.peaks)
