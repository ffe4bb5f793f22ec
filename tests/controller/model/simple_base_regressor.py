"""A small base regressor for tests, independent of controller.model.regressor/base_parameters.

Per sample the 60 inertial columns of ``pinocchio.computeJointTorqueRegressor`` plus, per
joint, rotor inertia (q̈_j), viscous (q̇_j), Coulomb (sign q̇_j) and offset (1) columns;
the base columns are the first r of a QR decomposition with pivoting of the stack over
random states.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio
import scipy.linalg

from contract.arm import JOINT_COUNT, JOINTS
from controller.model.dynamics_model import DynamicsModel


def full_regressor(
    model: pinocchio.Model, position: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
) -> np.ndarray:
    """(6N, 84): inertial columns, then rotor inertia, viscous, Coulomb, offset per joint."""
    data = model.createData()
    count = len(position)
    inertial = np.concatenate(
        [
            pinocchio.computeJointTorqueRegressor(model, data, q, v, a)
            for q, v, a in zip(position, velocity, acceleration, strict=True)
        ]
    )
    identity = np.eye(JOINT_COUNT)
    extra = [
        (acceleration[:, :, None] * identity).reshape(count * JOINT_COUNT, JOINT_COUNT),
        (velocity[:, :, None] * identity).reshape(count * JOINT_COUNT, JOINT_COUNT),
        (np.sign(velocity)[:, :, None] * identity).reshape(count * JOINT_COUNT, JOINT_COUNT),
        np.tile(identity, (count, 1)),
    ]
    return np.concatenate([inertial, *extra], axis=1)


def simple_base_regressor(
    samples: int = 200, seed: int = 0
) -> Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
    """``base_regressor(q, q̇, q̈) -> (6N, r)`` for the nominal XB4 model."""
    model = DynamicsModel().model
    rng = np.random.default_rng(seed)
    low = np.array([j.position_min_rad for j in JOINTS])
    high = np.array([j.position_max_rad for j in JOINTS])
    speed = np.array([j.velocity_max_rad_s for j in JOINTS])
    acceleration = np.array([j.acceleration_max_rad_s2 for j in JOINTS])
    stacked = full_regressor(
        model,
        rng.uniform(low, high, (samples, JOINT_COUNT)),
        rng.uniform(-speed, speed, (samples, JOINT_COUNT)),
        rng.uniform(-acceleration, acceleration, (samples, JOINT_COUNT)),
    )
    triangular, pivots = scipy.linalg.qr(stacked, mode="r", pivoting=True)
    diagonal = np.abs(np.diag(triangular))
    rank = int(np.sum(diagonal > 1e-8 * diagonal[0]))
    independent = np.sort(pivots[:rank])

    def base_regressor(q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        return full_regressor(model, q, v, a)[:, independent]

    return base_regressor
