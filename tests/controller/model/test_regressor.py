"""The standard regressor: τ = W(q, q̇, q̈) π reproduces pinocchio's dynamics plus friction."""

from __future__ import annotations

import numpy as np
import pinocchio
import pytest

from contract.arm import JOINTS, URDF_PATH
from controller.model.base_parameters import random_joint_states
from controller.model.regressor import (
    PARAMETER_NAMES,
    PARAMETER_UNITS,
    STANDARD_PARAMETER_COUNT,
    regressor,
    stacked_regressor,
    standard_parameters,
)


@pytest.fixture(scope="module")
def model() -> pinocchio.Model:
    return pinocchio.buildModelFromUrdf(str(URDF_PATH))


def test_names_follow_the_layout() -> None:
    assert len(PARAMETER_NAMES) == len(set(PARAMETER_NAMES)) == STANDARD_PARAMETER_COUNT == 84
    assert len(PARAMETER_UNITS) == 84
    assert PARAMETER_NAMES[:14] == (
        "J1.m",
        "J1.mc_x",
        "J1.mc_y",
        "J1.mc_z",
        "J1.Ixx",
        "J1.Ixy",
        "J1.Iyy",
        "J1.Ixz",
        "J1.Iyz",
        "J1.Izz",
        "J1.Ia",
        "J1.fv",
        "J1.fc",
        "J1.fo",
    )
    assert PARAMETER_NAMES[14 + 1] == "J2.mc_x"
    assert PARAMETER_NAMES[2 * 14 + 12] == "J3.fc"


def test_standard_parameters_are_pinocchios_then_the_joint_terms(model) -> None:
    armature, viscous, coulomb, offset = (np.arange(6) + k for k in (10.0, 20.0, 30.0, 40.0))
    parameters = standard_parameters(model, armature, viscous, coulomb, offset)
    assert parameters.shape == (84,)
    for joint in range(6):
        block = parameters[14 * joint : 14 * joint + 14]
        np.testing.assert_array_equal(block[:10], model.inertias[joint + 1].toDynamicParameters())
        assert block[10:].tolist() == [
            armature[joint],
            viscous[joint],
            coulomb[joint],
            offset[joint],
        ]
    with pytest.raises(ValueError, match="expected 6 values"):
        standard_parameters(model, [1.0], viscous, coulomb, offset)


@pytest.mark.parametrize("with_armature_in_model", [True, False])
def test_regressor_times_parameters_is_inverse_dynamics_plus_friction(
    model, with_armature_in_model: bool
) -> None:
    rng = np.random.default_rng(4)
    armature = np.array([joint.rotor_inertia_kg_m2 for joint in JOINTS]) + 0.01
    viscous = rng.uniform(0.5, 10.0, 6)
    coulomb = rng.uniform(0.5, 10.0, 6)
    offset = rng.uniform(-2.0, 2.0, 6)
    parameters = standard_parameters(model, armature, viscous, coulomb, offset)
    dynamics = model.copy()
    # Pinocchio's rnea adds model.armature · q̈; with a zero armature add it by hand.
    dynamics.armature = armature if with_armature_in_model else np.zeros(6)
    data = dynamics.createData()
    for q, v, a in zip(*random_joint_states(20, seed=1), strict=True):
        expected = (
            pinocchio.rnea(dynamics, data, q, v, a)
            + (0.0 if with_armature_in_model else armature * a)
            + viscous * v
            + coulomb * np.sign(v)
            + offset
        )
        torque = regressor(model, data, q, v, a) @ parameters
        assert np.linalg.norm(torque - expected) <= 1e-10 * np.linalg.norm(expected)


def test_the_regressor_ignores_the_models_own_armature(model) -> None:
    with_armature = model.copy()
    with_armature.armature = np.full(6, 5.0)
    q, v, a = (x[0] for x in random_joint_states(1, seed=2))
    np.testing.assert_array_equal(
        regressor(with_armature, with_armature.createData(), q, v, a),
        regressor(model, model.createData(), q, v, a),
    )


def test_coulomb_column_is_sign_with_sign_of_zero_zero(model) -> None:
    velocity = np.array([0.0, 0.3, -0.2, 0.0, 1e-9, -5.0])
    columns = regressor(model, model.createData(), np.zeros(6), velocity, np.zeros(6))
    coulomb = np.array([columns[j, 14 * j + 12] for j in range(6)])
    assert coulomb.tolist() == [0.0, 1.0, -1.0, 0.0, 1.0, -1.0]
    offset = np.array([columns[:, 14 * j + 13] for j in range(6)])
    np.testing.assert_array_equal(offset, np.eye(6))


def test_stacked_regressor_stacks_samples_in_order(model) -> None:
    q, v, a = random_joint_states(5, seed=3)
    stacked = stacked_regressor(model, q, v, a)
    assert stacked.shape == (30, 84)
    data = model.createData()
    for i in range(5):
        np.testing.assert_array_equal(
            stacked[6 * i : 6 * i + 6], regressor(model, data, q[i], v[i], a[i])
        )
    with pytest.raises(ValueError, match="one shape"):
        stacked_regressor(model, q, v[:4], a)
