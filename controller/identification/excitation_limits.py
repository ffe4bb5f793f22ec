"""What an excitation may use of the arm, and how much of it a given one uses.

:func:`excitation_limits` turns the joint limits of :data:`contract.arm.JOINTS` into the
bounds an excitation must keep (margins, the wrist singularity, the floor);
:class:`ExcitationKinematics` evaluates the torque and heights an excitation needs, with
their derivatives for the optimiser; :func:`limit_usage` says how much of each bound an
excitation uses, and :func:`scale_into_limits` scales one until it fits.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio

from contract.arm import FLANGE_FRAME, JOINT_COUNT, JOINTS
from contract.errors import ConfigError
from controller.model.dynamics_model import DynamicsModel
from controller.references.fourier_excitation import FourierExcitation

WRIST_JOINT = "joint5"
"""Its origin is taken as the wrist centre, and its angle must stay away from 0 (the wrist
singularity: J4 and J6 aligned)."""


CHECK_STEP_S = 0.01
"""Grid step on which an excitation's use of its limits is checked [s]."""


COULOMB_SMOOTHING_RAD_S = 0.02
"""Velocity scale of the plant's smoothed Coulomb friction, fc·tanh(q̇ / this) [rad/s]."""


@dataclass(frozen=True)
class ExcitationLimits:
    """What an excitation may use: the limits of :data:`contract.arm.JOINTS` less the margins."""

    position_min_rad: tuple[float, ...]
    """Lowest position per joint [rad] (limit + margin; for J5 possibly the singularity margin)."""
    position_max_rad: tuple[float, ...]
    """Highest position per joint [rad]."""
    velocity_max_rad_s: tuple[float, ...]
    """|q̇| bound per joint [rad/s]."""
    acceleration_max_rad_s2: tuple[float, ...]
    """|q̈| bound per joint [rad/s²]."""
    torque_max_nm: tuple[float, ...]
    """|τ| bound per joint [N·m], τ = RNEA of the nominal model + published friction."""
    floor_height_m: float
    """Lowest height of the flange and of the wrist centre in the base frame [m]."""


def excitation_limits(
    rest_position_rad: Sequence[float],
    position_margin_deg: float = 5.0,
    wrist_singularity_margin_deg: float = 15.0,
    speed_fraction: float = 0.8,
    torque_fraction: float = 0.7,
    floor_height_m: float = 0.05,
) -> ExcitationLimits:
    """The default margins: 5° inside the position limits, 80 % of the velocity and
    acceleration limits, 70 % of the peak torque, flange and wrist centre above 5 cm.

    [choice] 70 % of the peak torque, below the 80 % that :func:`controller.references.feasibility.
    check_feasible` allows, because the true inertias differ from the nominal by ~10 % and
    feedback needs room. J5 stays at least ``wrist_singularity_margin_deg`` from 0 on the
    side of its rest value (it never crosses the singularity).
    """
    rest = np.asarray(rest_position_rad, dtype=float)
    if rest.shape != (JOINT_COUNT,):
        raise ConfigError(f"rest pose needs {JOINT_COUNT} values, got shape {rest.shape}")
    margin = math.radians(position_margin_deg)
    low = np.array([joint.position_min_rad for joint in JOINTS]) + margin
    high = np.array([joint.position_max_rad for joint in JOINTS]) - margin
    wrist = [joint.name for joint in JOINTS].index(WRIST_JOINT)
    wrist_margin = math.radians(wrist_singularity_margin_deg)
    if rest[wrist] >= 0.0:
        low[wrist] = max(low[wrist], wrist_margin)
    else:
        high[wrist] = min(high[wrist], -wrist_margin)
    if np.any(rest <= low) or np.any(rest >= high):
        raise ConfigError(
            f"rest pose {np.degrees(rest).round(2).tolist()} deg is not strictly inside the "
            f"allowed positions [{np.degrees(low).round(2).tolist()}, "
            f"{np.degrees(high).round(2).tolist()}] deg"
        )
    return ExcitationLimits(
        position_min_rad=tuple(float(v) for v in low),
        position_max_rad=tuple(float(v) for v in high),
        velocity_max_rad_s=tuple(speed_fraction * j.velocity_max_rad_s for j in JOINTS),
        acceleration_max_rad_s2=tuple(speed_fraction * j.acceleration_max_rad_s2 for j in JOINTS),
        torque_max_nm=tuple(torque_fraction * j.max_torque_nm for j in JOINTS),
        floor_height_m=float(floor_height_m),
    )


class ExcitationKinematics:
    """Torque (nominal RNEA + published friction) and heights, with their derivatives."""

    def __init__(self, model: DynamicsModel) -> None:
        self.model = model.model
        self.data = self.model.createData()
        self.flange = self.model.getFrameId(FLANGE_FRAME)
        self.wrist = self.model.getJointId(WRIST_JOINT)
        self.coulomb = np.array([joint.coulomb_nm for joint in JOINTS])
        self.viscous = np.array([joint.viscous_nm_s_rad for joint in JOINTS])

    def torque(self, position, velocity, acceleration, smoothed: bool = False) -> np.ndarray:
        """τ per sample [N·m], shape (N, 6); Coulomb friction fc·sign(q̇), or with
        ``smoothed`` fc·tanh(q̇ / 0.02 rad/s) as in the plant."""
        rigid = np.array(
            [
                pinocchio.rnea(self.model, self.data, q, v, a)
                for q, v, a in zip(position, velocity, acceleration, strict=True)
            ]
        )
        coulomb = np.tanh(velocity / COULOMB_SMOOTHING_RAD_S) if smoothed else np.sign(velocity)
        return rigid + self.coulomb * coulomb + self.viscous * velocity

    def torque_derivatives(self, position, velocity, acceleration):
        """τ (N, 6), smoothed Coulomb friction, and ∂τ/∂q, ∂τ/∂q̇, ∂τ/∂q̈ (N, 6, 6).

        [choice] The optimiser's torque constraint smooths Coulomb friction like the plant
        does: with sign(q̇) a constraint would jump by 2 fc whenever a grid instant's
        velocity changes sign, which stalls SLSQP. The final check uses sign(q̇).
        """
        count = len(position)
        torque = np.empty((count, JOINT_COUNT))
        by_position = np.empty((count, JOINT_COUNT, JOINT_COUNT))
        by_velocity = np.empty_like(by_position)
        by_acceleration = np.empty_like(by_position)
        for n in range(count):
            torque[n] = pinocchio.rnea(
                self.model, self.data, position[n], velocity[n], acceleration[n]
            )
            pinocchio.computeRNEADerivatives(
                self.model, self.data, position[n], velocity[n], acceleration[n]
            )
            by_position[n] = self.data.dtau_dq
            by_velocity[n] = self.data.dtau_dv
            # Only the upper triangle of M is filled.
            by_acceleration[n] = np.triu(self.data.M) + np.triu(self.data.M, 1).T
        smooth = np.tanh(velocity / COULOMB_SMOOTHING_RAD_S)
        torque += self.coulomb * smooth + self.viscous * velocity
        slope = self.viscous + self.coulomb * (1.0 - smooth**2) / COULOMB_SMOOTHING_RAD_S
        by_velocity += slope[:, :, None] * np.eye(JOINT_COUNT)
        return torque, by_position, by_velocity, by_acceleration

    def heights(self, position) -> np.ndarray:
        """z of the flange and of the wrist centre per sample [m], shape (N, 2)."""
        result = np.empty((len(position), 2))
        for n, q in enumerate(position):
            pinocchio.forwardKinematics(self.model, self.data, q)
            pinocchio.updateFramePlacement(self.model, self.data, self.flange)
            result[n] = (
                self.data.oMf[self.flange].translation[2],
                self.data.oMi[self.wrist].translation[2],
            )
        return result

    def height_derivatives(self, position) -> tuple[np.ndarray, np.ndarray]:
        """Heights (N, 2) and ∂z/∂q (N, 2, 6)."""
        heights = np.empty((len(position), 2))
        gradient = np.empty((len(position), 2, JOINT_COUNT))
        frame = pinocchio.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for n, q in enumerate(position):
            pinocchio.computeJointJacobians(self.model, self.data, q)
            pinocchio.updateFramePlacement(self.model, self.data, self.flange)
            heights[n] = (
                self.data.oMf[self.flange].translation[2],
                self.data.oMi[self.wrist].translation[2],
            )
            gradient[n, 0] = pinocchio.getFrameJacobian(self.model, self.data, self.flange, frame)[
                2
            ]
            gradient[n, 1] = pinocchio.getJointJacobian(self.model, self.data, self.wrist, frame)[2]
        return heights, gradient


@dataclass(frozen=True, eq=False)
class LimitUsage:
    """How much of each allowed range an excitation uses (1 = at the bound of the
    :class:`ExcitationLimits`), per joint, over one period on a grid."""

    position: np.ndarray
    """Excursion from rest toward the nearer bound, as a fraction of rest-to-bound, (6,)."""
    velocity: np.ndarray
    """max |q̇| / bound, (6,)."""
    acceleration: np.ndarray
    """max |q̈| / bound, (6,)."""
    torque: np.ndarray
    """max |τ| / bound, (6,)."""
    clearance: np.ndarray
    """Flange, wrist centre: (z_rest − z_min) / (z_rest − floor), (2,); ≤ 1 above the floor."""
    lowest_height_m: np.ndarray
    """Lowest z of the flange and of the wrist centre [m], (2,)."""

    def worst(self) -> float:
        """The largest ratio of all."""
        return float(
            max(
                np.max(self.position),
                np.max(self.velocity),
                np.max(self.acceleration),
                np.max(self.torque),
                np.max(self.clearance),
            )
        )


def limit_usage(
    excitation: FourierExcitation,
    limits: ExcitationLimits,
    model: DynamicsModel | None = None,
    step_s: float = CHECK_STEP_S,
) -> LimitUsage:
    """Use of ``limits`` by ``excitation`` over one period, sampled every ``step_s`` [s]."""
    kinematics = ExcitationKinematics(model or DynamicsModel())
    check_rest_pose(excitation.rest_position_rad, limits, kinematics)
    return sampled_limit_usage(excitation, limits, kinematics, step_s)


def check_rest_pose(
    rest_position_rad: Sequence[float], limits: ExcitationLimits, kinematics: ExcitationKinematics
) -> None:
    """Raise unless the rest pose is strictly inside the positions and above the floor
    (the usage ratios divide by the room between them)."""
    rest = np.asarray(rest_position_rad, dtype=float)
    if np.any(rest <= np.asarray(limits.position_min_rad)) or np.any(
        rest >= np.asarray(limits.position_max_rad)
    ):
        raise ConfigError(
            f"rest pose {np.degrees(rest).round(2).tolist()} deg is not strictly inside the "
            "position limits of the excitation"
        )
    heights = kinematics.heights(rest[None, :])[0]
    if np.any(heights <= limits.floor_height_m):
        raise ConfigError(
            f"at the rest pose the flange and wrist centre are at {heights.round(3).tolist()} "
            f"m, not above the floor height {limits.floor_height_m} m"
        )


def sampled_limit_usage(
    excitation: FourierExcitation,
    limits: ExcitationLimits,
    kinematics: ExcitationKinematics,
    step_s: float,
) -> LimitUsage:
    count = max(2, math.ceil(excitation.period_s / step_s))
    times = np.linspace(0.0, excitation.period_s, count + 1)
    position, velocity, acceleration = excitation.sample_arrays(times)
    rest = np.asarray(excitation.rest_position_rad)
    above = (position.max(axis=0) - rest) / (np.asarray(limits.position_max_rad) - rest)
    below = (rest - position.min(axis=0)) / (rest - np.asarray(limits.position_min_rad))
    torque = kinematics.torque(position, velocity, acceleration)
    heights = kinematics.heights(position)
    rest_heights = kinematics.heights(rest[None, :])[0]
    return LimitUsage(
        position=np.maximum(above, below),
        velocity=np.max(np.abs(velocity), axis=0) / np.asarray(limits.velocity_max_rad_s),
        acceleration=np.max(np.abs(acceleration), axis=0)
        / np.asarray(limits.acceleration_max_rad_s2),
        torque=np.max(np.abs(torque), axis=0) / np.asarray(limits.torque_max_nm),
        clearance=(rest_heights - heights.min(axis=0)) / (rest_heights - limits.floor_height_m),
        lowest_height_m=heights.min(axis=0),
    )


def scale_into_limits(
    excitation: FourierExcitation,
    limits: ExcitationLimits,
    kinematics: ExcitationKinematics,
    target: float = 1.0,
) -> FourierExcitation:
    """The largest multiple of ``excitation`` (smaller or larger) whose worst usage is
    ≤ ``target``.

    Position, velocity and acceleration usage scale exactly with the factor; torque and
    heights do not, so the factor is found by bisection below the linear one.
    """
    usage = sampled_limit_usage(excitation, limits, kinematics, CHECK_STEP_S)
    linear = max(np.max(usage.position), np.max(usage.velocity), np.max(usage.acceleration))
    factor = target / linear
    candidate = excitation.scaled(factor)
    if sampled_limit_usage(candidate, limits, kinematics, CHECK_STEP_S).worst() <= target:
        return candidate
    low, high = 0.0, factor
    for _ in range(20):
        middle = 0.5 * (low + high)
        if sampled_limit_usage(
            excitation.scaled(middle), limits, kinematics, CHECK_STEP_S
        ).worst() <= (target):
            low = middle
        else:
            high = middle
    if low == 0.0:
        raise ConfigError("no multiple of the excitation fits the limits: is the rest pose inside?")
    return excitation.scaled(low)
