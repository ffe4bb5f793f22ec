"""The arm's dynamics written linearly in its standard parameters: τ = W(q, q̇, q̈) π.

Per joint j (base to flange, :data:`contract.arm.JOINT_NAMES`) there are 14 standard
parameters (method.md §3), in this order:

====  ========  ===========  ==============================================================
 k    name      unit         meaning
====  ========  ===========  ==============================================================
 0    m         kg           mass of the body carried by joint j
 1-3  mc_x..z   kg·m         first moments m·c, c the centre of mass
 4-9  Ixx, Ixy, kg·m²        inertia tensor about the *joint frame origin* (not the COM):
      Iyy, Ixz,              I = I_C + m S(c)ᵀ S(c)
      Iyz, Izz
 10   Ia        kg·m²        rotor inertia reflected through the gear (armature)
 11   fv        N·m·s/rad    viscous friction
 12   fc        N·m          Coulomb friction
 13   fo        N·m          constant torque offset (drive current offset, cable spring)
====  ========  ===========  ==============================================================

The first ten are pinocchio's ``Inertia.toDynamicParameters()`` layout
[m, mc_x, mc_y, mc_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] (note Ixz after Iyy), expressed in
pinocchio's joint frame j: the frame of the URDF child link of joint j, which moves with
the joint, axes and origin of that link frame. Links fixed to that child (the flange, a
payload) are merged into its body by pinocchio. Standard parameter index = 14·j + k.

The regressor rows are the six joint torques; its columns are

* the ten inertial columns of ``pinocchio.computeJointTorqueRegressor`` (which ignores
  ``model.armature``; ``pinocchio.rnea`` includes it);
* Ia: q̈_j on row j; fv: q̇_j on row j; fc: sign(q̇_j) on row j; fo: 1 on row j.

Coulomb friction is modelled as fc·sign(q̇) with sign(0) = 0. The true plant smooths it,
fc·tanh(q̇ / 0.02 rad/s) (:mod:`plant.friction`): below a few times 0.02 rad/s the two
differ, so identification samples near rest (|q̇_j| ≲ 0.1 rad/s) are a model mismatch and
should be left out of the fit.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio

from contract.arm import JOINT_COUNT

INERTIAL_PARAMETERS_PER_JOINT = 10
"""Pinocchio's dynamic parameters per body: m, mc (3), I (6)."""

PARAMETERS_PER_JOINT = 14
"""Standard parameters per joint: the ten inertial ones, Ia, fv, fc, fo."""

STANDARD_PARAMETER_COUNT = PARAMETERS_PER_JOINT * JOINT_COUNT
"""Length of the standard parameter vector (84)."""

_PER_JOINT_NAMES = (
    "m",
    "mc_x",
    "mc_y",
    "mc_z",
    "Ixx",
    "Ixy",
    "Iyy",
    "Ixz",
    "Iyz",
    "Izz",
    "Ia",
    "fv",
    "fc",
    "fo",
)
_PER_JOINT_UNITS = (
    "kg",
    "kg·m",
    "kg·m",
    "kg·m",
    "kg·m²",
    "kg·m²",
    "kg·m²",
    "kg·m²",
    "kg·m²",
    "kg·m²",
    "kg·m²",
    "N·m·s/rad",
    "N·m",
    "N·m",
)

ARMATURE_OFFSET = 10
"""Index of Ia within a joint's 14 parameters."""
VISCOUS_OFFSET = 11
"""Index of fv within a joint's 14 parameters."""
COULOMB_OFFSET = 12
"""Index of fc within a joint's 14 parameters."""
TORQUE_OFFSET_OFFSET = 13
"""Index of fo within a joint's 14 parameters."""

PARAMETER_NAMES: tuple[str, ...] = tuple(
    f"J{joint + 1}.{name}" for joint in range(JOINT_COUNT) for name in _PER_JOINT_NAMES
)
"""Names of the 84 standard parameters, e.g. "J2.mc_x", "J3.fc"."""

PARAMETER_UNITS: tuple[str, ...] = tuple(
    unit for _ in range(JOINT_COUNT) for unit in _PER_JOINT_UNITS
)
"""Units of the 84 standard parameters, aligned with :data:`PARAMETER_NAMES`."""


def parameter_index(joint: int, offset: int) -> int:
    """Index in the standard vector of parameter ``offset`` (0..13) of ``joint`` (0-based)."""
    return PARAMETERS_PER_JOINT * joint + offset


def _check_model(model: pinocchio.Model) -> None:
    if model.nv != JOINT_COUNT or model.njoints != JOINT_COUNT + 1:
        raise ValueError(
            f"expected a chain of {JOINT_COUNT} one-DoF joints, got nv = {model.nv}, "
            f"{model.njoints - 1} joints"
        )


def _per_joint(values: Sequence[float] | np.ndarray, what: str) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.shape != (JOINT_COUNT,):
        raise ValueError(f"{what}: expected {JOINT_COUNT} values, got shape {array.shape}")
    return array


def standard_parameters(
    model: pinocchio.Model,
    armature_kg_m2: Sequence[float] | np.ndarray,
    viscous_nm_s_rad: Sequence[float] | np.ndarray,
    coulomb_nm: Sequence[float] | np.ndarray,
    offset_nm: Sequence[float] | np.ndarray,
) -> np.ndarray:
    """The 84 standard parameters of ``model``'s bodies plus the given joint terms.

    The inertial ten come from ``model.inertias`` (``model.armature`` is ignored: pass it
    as ``armature_kg_m2`` if it is what you mean).
    """
    _check_model(model)
    joint_terms = np.stack(
        [
            _per_joint(armature_kg_m2, "armature"),
            _per_joint(viscous_nm_s_rad, "viscous friction"),
            _per_joint(coulomb_nm, "Coulomb friction"),
            _per_joint(offset_nm, "torque offset"),
        ],
        axis=1,
    )
    parameters = np.empty(STANDARD_PARAMETER_COUNT)
    for joint in range(JOINT_COUNT):
        start = PARAMETERS_PER_JOINT * joint
        parameters[start : start + INERTIAL_PARAMETERS_PER_JOINT] = model.inertias[
            joint + 1
        ].toDynamicParameters()
        parameters[start + ARMATURE_OFFSET : start + PARAMETERS_PER_JOINT] = joint_terms[joint]
    return parameters


def regressor(
    model: pinocchio.Model,
    data: pinocchio.Data,
    position_rad: np.ndarray,
    velocity_rad_s: np.ndarray,
    acceleration_rad_s2: np.ndarray,
) -> np.ndarray:
    """W(q, q̇, q̈), shape (6, 84): τ = W π in the layout of :data:`PARAMETER_NAMES`."""
    _check_model(model)
    velocity = np.asarray(velocity_rad_s, dtype=float)
    acceleration = np.asarray(acceleration_rad_s2, dtype=float)
    inertial = pinocchio.computeJointTorqueRegressor(
        model, data, np.asarray(position_rad, dtype=float), velocity, acceleration
    )
    result = np.zeros((JOINT_COUNT, STANDARD_PARAMETER_COUNT))
    for joint in range(JOINT_COUNT):
        start = PARAMETERS_PER_JOINT * joint
        source = INERTIAL_PARAMETERS_PER_JOINT * joint
        result[:, start : start + INERTIAL_PARAMETERS_PER_JOINT] = inertial[
            :, source : source + INERTIAL_PARAMETERS_PER_JOINT
        ]
        result[joint, start + ARMATURE_OFFSET] = acceleration[joint]
        result[joint, start + VISCOUS_OFFSET] = velocity[joint]
        result[joint, start + COULOMB_OFFSET] = np.sign(velocity[joint])
        result[joint, start + TORQUE_OFFSET_OFFSET] = 1.0
    return result


def stacked_regressor(
    model: pinocchio.Model,
    position_rad: np.ndarray,
    velocity_rad_s: np.ndarray,
    acceleration_rad_s2: np.ndarray,
) -> np.ndarray:
    """W for N samples stacked, shape (6N, 84): rows 6i … 6i+5 are sample i.

    ``position_rad``, ``velocity_rad_s`` and ``acceleration_rad_s2`` have shape (N, 6).
    """
    positions = np.atleast_2d(np.asarray(position_rad, dtype=float))
    velocities = np.atleast_2d(np.asarray(velocity_rad_s, dtype=float))
    accelerations = np.atleast_2d(np.asarray(acceleration_rad_s2, dtype=float))
    if not (
        positions.shape == velocities.shape == accelerations.shape
        and positions.shape[1:] == (JOINT_COUNT,)
    ):
        raise ValueError(
            f"expected q, q̇, q̈ of one shape (N, {JOINT_COUNT}), got {positions.shape}, "
            f"{velocities.shape}, {accelerations.shape}"
        )
    if len(positions) == 0:
        return np.zeros((0, STANDARD_PARAMETER_COUNT))
    data = model.createData()
    return np.concatenate(
        [
            regressor(model, data, q, v, a)
            for q, v, a in zip(positions, velocities, accelerations, strict=True)
        ],
        axis=0,
    )
