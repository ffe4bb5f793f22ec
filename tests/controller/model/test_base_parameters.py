"""Base parameters: rank, regrouping, determinism and recovery from exact data."""

from __future__ import annotations

import numpy as np
import pinocchio
import pytest

from contract.arm import HOME_POSE_DEG, JOINTS, URDF_PATH
from controller.model.base_parameters import BaseParameters, random_joint_states
from controller.model.regressor import PARAMETER_NAMES, stacked_regressor, standard_parameters
from hil.referee.identification_truth import true_standard_parameters
from plant.truth import build_true_robot


@pytest.fixture(scope="module")
def model() -> pinocchio.Model:
    return pinocchio.buildModelFromUrdf(str(URDF_PATH))


@pytest.fixture(scope="module")
def base(model) -> BaseParameters:
    return BaseParameters.from_random_samples(model, seed=0)


def _nominal_standard(model) -> np.ndarray:
    armature = [joint.rotor_inertia_kg_m2 for joint in JOINTS]
    return standard_parameters(model, armature, np.zeros(6), np.zeros(6), np.zeros(6))


def _fourier_trajectory(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A smooth excitation: 5 harmonics of 0.1 Hz per joint about home, 10 s at 100 Hz."""
    rng = np.random.default_rng(seed)
    time = np.arange(0.0, 10.0, 0.01)[:, None]
    position = np.tile(np.radians(HOME_POSE_DEG), (len(time), 1))
    velocity = np.zeros_like(position)
    acceleration = np.zeros_like(position)
    for harmonic in range(1, 6):
        omega = 2.0 * np.pi * 0.1 * harmonic
        sine, cosine = rng.normal(0.0, 0.3 / harmonic, (2, 6))
        phase = omega * time
        position += sine * np.sin(phase) + cosine * np.cos(phase)
        velocity += omega * (sine * np.cos(phase) - cosine * np.sin(phase))
        acceleration -= omega**2 * (sine * np.sin(phase) + cosine * np.cos(phase))
    return position, velocity, acceleration


def test_58_base_parameters_of_84(base: BaseParameters) -> None:
    assert base.count == 58
    assert base.regrouping.shape == (58, 84)
    np.testing.assert_array_equal(base.regrouping[:, list(base.independent)], np.eye(58))
    assert [PARAMETER_NAMES[i] for i in base.unidentifiable] == [
        f"J1.{name}" for name in ("m", "mc_x", "mc_y", "mc_z", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz")
    ]
    regrouped = {PARAMETER_NAMES[i] for i in base.regrouped}
    assert {"J1.Ia", "J2.Ia", "J2.m", "J6.m", "J6.mc_x"} <= regrouped
    assert len(regrouped) == 17
    # Every friction and offset term is identifiable on its own.
    for joint in range(6):
        for offset in (11, 12, 13):
            index = 14 * joint + offset
            assert index in base.independent
            assert np.count_nonzero(base.regrouping[:, index]) == 1


def test_names_lead_with_the_independent_parameter(base: BaseParameters) -> None:
    for index, name in zip(base.independent, base.names, strict=True):
        assert name.split(" ")[0] == PARAMETER_NAMES[index]
    assert base.names[base.independent.index(9)].startswith("J1.Izz + J1.Ia + 0.00376225·J2.m")
    assert "J2.mc_z + 0.275·J3.m + 0.275·J4.m + 0.275·J5.m + 0.275·J6.m" in base.names
    assert base.describe().count("\n") == 58 + 1


def test_base_regressor_has_full_rank_and_spans_the_regressor(model, base: BaseParameters) -> None:
    fresh = stacked_regressor(model, *random_joint_states(100, seed=123))
    reduced = base.base_regressor(fresh)
    assert reduced.shape == (600, 58)
    assert np.linalg.matrix_rank(reduced) == 58
    assert np.linalg.cond(reduced) < 1e4
    assert np.linalg.norm(fresh - reduced @ base.regrouping) <= 1e-9 * np.linalg.norm(fresh)
    np.testing.assert_array_equal(
        base.stacked_base_regressor(model, *random_joint_states(100, seed=123)), reduced
    )


def test_deterministic_for_a_seed_and_canonical_across_seeds(model, base) -> None:
    again = BaseParameters.from_random_samples(model, seed=0)
    assert again.independent == base.independent and again.names == base.names
    np.testing.assert_array_equal(again.regrouping, base.regrouping)
    other = BaseParameters.from_random_samples(model, seed=5, samples=150)
    assert other.independent == base.independent and other.names == base.names
    np.testing.assert_allclose(other.regrouping, base.regrouping, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    ("robot_seed", "data"), [(0, "random samples"), (1, "random samples"), (0, "trajectory")]
)
def test_exact_data_recovers_the_true_base_parameters(
    model, base: BaseParameters, robot_seed: int, data: str
) -> None:
    true_standard = true_standard_parameters(build_true_robot(robot_seed, payload_kg=0.0))
    true_base = base.base_values(true_standard)
    states = (
        random_joint_states(200, seed=77) if data == "random samples" else _fourier_trajectory(3)
    )
    stacked = stacked_regressor(model, *states)
    torque = stacked @ true_standard  # exact, noise-free, from the true standard parameters
    estimate = np.linalg.lstsq(base.base_regressor(stacked), torque, rcond=None)[0]
    error = np.abs(estimate - true_base)
    assert np.linalg.norm(error) <= 1e-6 * np.linalg.norm(true_base)
    nonzero = true_base != 0.0  # the true robot has no torque offsets
    assert np.all(error[nonzero] <= 1e-6 * np.abs(true_base[nonzero]))
    assert np.all(error[~nonzero] <= 1e-9)


def test_closest_standard_has_the_base_values_and_stays_near_nominal(model, base) -> None:
    nominal = _nominal_standard(model)
    np.testing.assert_allclose(base.closest_standard(base.base_values(nominal), nominal), nominal)
    true_standard = true_standard_parameters(build_true_robot(0, payload_kg=0.0))
    true_base = base.base_values(true_standard)
    corrected = base.closest_standard(true_base, nominal)
    np.testing.assert_allclose(base.base_values(corrected), true_base, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(
        corrected[list(base.unidentifiable)], nominal[list(base.unidentifiable)]
    )
    # Minimum norm: no other set with these base values is nearer the nominal one.
    assert np.linalg.norm(corrected - nominal) <= np.linalg.norm(true_standard - nominal)


def test_invalid_regroupings_are_rejected(base: BaseParameters) -> None:
    with pytest.raises(ValueError, match="expected shape"):
        BaseParameters(base.independent, base.regrouping[:, :80], base.names)
    with pytest.raises(ValueError, match="identity"):
        BaseParameters(base.independent, 2.0 * base.regrouping, base.names)
    with pytest.raises(ValueError, match="ascending"):
        BaseParameters(base.independent[::-1], base.regrouping, base.names)
    with pytest.raises(ValueError, match="names"):
        BaseParameters(base.independent, base.regrouping, base.names[:3])
    with pytest.raises(ValueError, match="at least"):
        BaseParameters.from_random_samples(pinocchio.buildModelFromUrdf(str(URDF_PATH)), 5)
