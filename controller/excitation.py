"""Excitation trajectories for identification: a finite Fourier series per joint (method.md §3).

Joint j follows the classic form of Swevers et al. (1997), L harmonics of the base
frequency ω_f = 2π f_f:

    q_j(t)  = q0_j + Σ_{l=1..L} (a_jl / (ω_f l)) sin(ω_f l t) − (b_jl / (ω_f l)) cos(ω_f l t)
    q̇_j(t)  = Σ_l a_jl cos(ω_f l t) + b_jl sin(ω_f l t)
    q̈_j(t)  = Σ_l ω_f l (−a_jl sin(ω_f l t) + b_jl cos(ω_f l t))

a_jl, b_jl are velocity amplitudes [rad/s]. Defaults: **L = 5 harmonics of f_f = 0.1 Hz**
(one period 10 s, harmonics 0.1 … 0.5 Hz; the validation trajectory uses 0.08 Hz, 12.5 s).
[choice] 0.1 rather than 0.05 Hz: within the position limits the accelerations, and so the
excitation of the inertial parameters against gravity and friction, grow with the square of
the frequency; at 0.5 Hz the top harmonic is still far below the tracking bandwidth.

Start and end at rest: [choice] by constraining the coefficients, not by a window.
Per joint, q̇(0) = Σ_l a_jl = 0, q̈(0) = ω_f Σ_l l b_jl = 0, and q(0) = q_rest fixes the
offset, q0_j = q_rest_j + Σ_l b_jl / (ω_f l). The series is periodic, so the same holds at
every multiple of the period: the trajectory starts and ends at the rest pose with zero
velocity and acceleration, its first and second derivatives are continuous at both ends
(the jerk is not), and it may be repeated for several periods (periods can be averaged to
reduce noise). A window would distort the spectrum and spend its ramps at low speed, where
Coulomb friction is smoothed in the plant. The constraints are eliminated, not imposed:
a_j1 = −Σ_{l≥2} a_jl and b_j1 = −Σ_{l≥2} l b_jl, so each joint has 2(L − 1) free
coefficients (8 for L = 5, 48 in all).

:func:`optimise_excitation` chooses the free coefficients that minimise the condition
number of the stacked base regressor sampled along one period (plus a small penalty on time
spent near zero velocity, :func:`design_excitation`), subject to, on a grid of the period,
the joint position, velocity and acceleration limits of :data:`hil.arm.JOINTS` with
margins, the torque the nominal model needs plus the published friction, the wrist
singularity (J5 kept on the side of its rest value, away from 0) and the floor (flange and
wrist centre above 5 cm): see :func:`excitation_limits`. :func:`validation_excitation` is a
second, different one for validation. :func:`condition_number`, :func:`limit_usage` and
:func:`slow_velocity_fraction` describe any excitation; the torque check of
:func:`controller.feasibility.check_feasible` takes it as it is.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import pinocchio
import scipy.linalg
import scipy.optimize

from controller.law import Reference
from controller.model import DynamicsModel
from hil.arm import FLANGE_FRAME, HOME_POSE_DEG, JOINT_COUNT, JOINTS
from hil.errors import ConfigError

BaseRegressor = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
"""``base_regressor(q, q̇, q̈) -> W_b``: q [rad], q̇ [rad/s], q̈ [rad/s²] of shape (N, 6); W_b
of shape (6N, r), rows 6n … 6n + 5 the six joint torques of sample n (checked)."""

DEFAULT_BASE_FREQUENCY_HZ = 0.1
"""f_f of the identification excitation [Hz]: one period is 10 s."""

VALIDATION_BASE_FREQUENCY_HZ = 0.08
"""f_f of the validation excitation [Hz] (12.5 s): other frequencies than the fit's."""

DEFAULT_HARMONICS = 5
"""L, harmonics per joint."""

DEFAULT_SAMPLES = 300
"""Instants per period at which the regressor is stacked for the condition number."""

DEFAULT_CONSTRAINT_SAMPLES = 120
"""Instants per period at which the optimiser imposes the limits (83 ms at 0.1 Hz, 24 per
cycle of the 5th harmonic: a peak between two instants passes them by < 1 %). The result is
checked on a 10 ms grid and scaled back into the limits if needed. [choice] 120 rather than
200: the same condition numbers, in half the time (SLSQP's QP grows with the rows)."""

DEFAULT_MAX_ITERATIONS = 60
"""SLSQP iterations, over all restarts: what bounds the run time (about 5–15 s here)."""

WRIST_JOINT = "joint5"
"""Its origin is taken as the wrist centre, and its angle must stay away from 0 (the wrist
singularity: J4 and J6 aligned)."""

DEFAULT_SLOW_VELOCITY_WEIGHT = 1.0
"""w of the slowness penalty (:func:`design_excitation`); 0 turns it off."""

DEFAULT_SLOW_VELOCITY_RAD_S = 0.1
"""v_s of the slowness penalty [rad/s]: the width of the velocity band it discourages."""

_CHECK_STEP_S = 0.01
_SLOW_SAMPLES = 1000
_COULOMB_SMOOTHING_RAD_S = 0.02
_START_FILL = 0.9
_FEASIBILITY_TOLERANCE = 1e-6
_RESTARTS = 3
_FINITE_DIFFERENCE_STEP = 1e-6


@dataclass(frozen=True)
class FourierExcitation:
    """A finite Fourier series per joint, at rest at ``rest_position_rad`` at both ends.

    Satisfies :class:`controller.trajectory.Trajectory`: before 0 and after ``duration_s``
    the reference is the rest pose at rest.
    """

    rest_position_rad: tuple[float, ...]
    """q_rest [rad]: the pose at t ≤ 0 and t ≥ ``duration_s``."""
    base_frequency_hz: float
    """f_f = ω_f / 2π [Hz]; one period is 1 / f_f."""
    sine_coefficients_rad_s: tuple[tuple[float, ...], ...]
    """a_jl [rad/s], 6 rows (joints) of L values (harmonics 1 … L); Σ_l a_jl = 0."""
    cosine_coefficients_rad_s: tuple[tuple[float, ...], ...]
    """b_jl [rad/s], 6 rows of L values; Σ_l l b_jl = 0."""
    periods: int = 1
    """How many times the period is run."""
    name: str = "fourier_excitation"
    """Name in results."""
    duration_s: float = field(init=False)
    """periods / f_f [s] (derived)."""

    def __post_init__(self) -> None:
        if len(self.rest_position_rad) != JOINT_COUNT:
            raise ConfigError(f"rest pose needs {JOINT_COUNT} values")
        if not self.base_frequency_hz > 0.0:
            raise ConfigError(f"base frequency must be > 0 Hz, got {self.base_frequency_hz}")
        if not (isinstance(self.periods, int) and self.periods >= 1):
            raise ConfigError(f"periods must be an integer ≥ 1, got {self.periods}")
        sine = np.asarray(self.sine_coefficients_rad_s, dtype=float)
        cosine = np.asarray(self.cosine_coefficients_rad_s, dtype=float)
        if sine.ndim != 2 or sine.shape[0] != JOINT_COUNT or sine.shape != cosine.shape:
            raise ConfigError(
                f"coefficients need shape ({JOINT_COUNT}, L) each, got {sine.shape} and "
                f"{cosine.shape}"
            )
        if sine.shape[1] < 2:
            raise ConfigError("at least 2 harmonics are needed to start and end at rest")
        harmonic = np.arange(1, sine.shape[1] + 1)
        tolerance = 1e-9 * (1.0 + np.max(np.abs(np.concatenate([sine, cosine]))))
        if np.max(np.abs(sine.sum(axis=1))) > tolerance:
            raise ConfigError("Σ_l a_jl must be 0 per joint (q̇ = 0 at both ends)")
        if np.max(np.abs(cosine @ harmonic)) > tolerance * harmonic[-1]:
            raise ConfigError("Σ_l l b_jl must be 0 per joint (q̈ = 0 at both ends)")
        object.__setattr__(self, "duration_s", self.periods / self.base_frequency_hz)

    @classmethod
    def from_free_coefficients(
        cls,
        rest_position_rad: Sequence[float],
        base_frequency_hz: float,
        free_coefficients_rad_s: np.ndarray,
        periods: int = 1,
        name: str = "fourier_excitation",
    ) -> FourierExcitation:
        """From the 2(L − 1) free coefficients per joint, shape (6, 2(L − 1)):
        [a_j2 … a_jL, b_j2 … b_jL] [rad/s]; a_j1 and b_j1 follow from the rest conditions."""
        free = np.asarray(free_coefficients_rad_s, dtype=float)
        if free.ndim != 2 or free.shape[0] != JOINT_COUNT or free.shape[1] % 2:
            raise ConfigError(f"free coefficients need shape (6, 2(L − 1)), got {free.shape}")
        sine, cosine = _full_coefficients(free)
        return cls(
            rest_position_rad=tuple(float(v) for v in rest_position_rad),
            base_frequency_hz=float(base_frequency_hz),
            sine_coefficients_rad_s=_as_rows(sine),
            cosine_coefficients_rad_s=_as_rows(cosine),
            periods=periods,
            name=name,
        )

    @property
    def harmonics(self) -> int:
        """L."""
        return len(self.sine_coefficients_rad_s[0])

    @property
    def period_s(self) -> float:
        """1 / f_f [s]."""
        return 1.0 / self.base_frequency_hz

    @cached_property
    def _coefficients(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return (
            np.asarray(self.rest_position_rad, dtype=float),
            np.asarray(self.sine_coefficients_rad_s, dtype=float),
            np.asarray(self.cosine_coefficients_rad_s, dtype=float),
        )

    @property
    def free_coefficients_rad_s(self) -> np.ndarray:
        """[a_j2 … a_jL, b_j2 … b_jL] per joint, shape (6, 2(L − 1)) [rad/s]."""
        _, sine, cosine = self._coefficients
        return np.concatenate([sine[:, 1:], cosine[:, 1:]], axis=1)

    @property
    def centre_position_rad(self) -> np.ndarray:
        """q0, the mean position over a period [rad]."""
        rest, _, cosine = self._coefficients
        omega = 2.0 * math.pi * self.base_frequency_hz * np.arange(1, self.harmonics + 1)
        return rest + cosine @ (1.0 / omega)

    def scaled(self, factor: float) -> FourierExcitation:
        """The same motion with every coefficient times ``factor`` (deviations from rest
        scale by it; the rest conditions still hold)."""
        _, sine, cosine = self._coefficients
        return FourierExcitation(
            self.rest_position_rad,
            self.base_frequency_hz,
            _as_rows(factor * sine),
            _as_rows(factor * cosine),
            self.periods,
            self.name,
        )

    def sample_arrays(self, times_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q [rad], q̇ [rad/s], q̈ [rad/s²] at each of ``times_s`` [s], each of shape (N, 6)."""
        times = np.asarray(times_s, dtype=float).reshape(-1)
        rest, sine, cosine = self._coefficients
        position_basis, velocity_basis, acceleration_basis = fourier_bases(
            times, self.base_frequency_hz, self.harmonics
        )
        coefficients = np.concatenate([sine, cosine], axis=1).T
        position = rest + position_basis @ coefficients
        velocity = velocity_basis @ coefficients
        acceleration = acceleration_basis @ coefficients
        # Exactly at rest outside the run (the formula gives it to rounding at the ends).
        outside = (times <= 0.0) | (times >= self.duration_s)
        position[outside] = rest
        velocity[outside] = 0.0
        acceleration[outside] = 0.0
        return position, velocity, acceleration

    def sample(self, t: float) -> Reference:
        position, velocity, acceleration = self.sample_arrays(np.array([t]))
        return Reference(position[0], velocity[0], acceleration[0])


def _full_coefficients(free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(a, b), each (6, L), from the free coefficients (6, 2(L − 1))."""
    extra = free.shape[1] // 2
    harmonic = np.arange(2, extra + 2)
    sine_rest, cosine_rest = free[:, :extra], free[:, extra:]
    sine = np.concatenate([-sine_rest.sum(axis=1, keepdims=True), sine_rest], axis=1)
    cosine = np.concatenate([-(cosine_rest @ harmonic)[:, None], cosine_rest], axis=1)
    return sine, cosine


def _as_rows(values: np.ndarray) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(v) for v in row) for row in values)


def fourier_bases(
    times_s: np.ndarray, base_frequency_hz: float, harmonics: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linear maps from [a_1 … a_L, b_1 … b_L] of one joint to its q − q_rest, q̇, q̈.

    Each of shape (N, 2L), for N ``times_s`` [s]; q − q_rest uses q0 = q_rest + Σ b_l/(ω_f l).
    """
    omega = 2.0 * math.pi * base_frequency_hz * np.arange(1, harmonics + 1)
    phase = np.outer(np.asarray(times_s, dtype=float), omega)
    sine, cosine = np.sin(phase), np.cos(phase)
    position = np.concatenate([sine / omega, (1.0 - cosine) / omega], axis=1)
    velocity = np.concatenate([cosine, sine], axis=1)
    acceleration = np.concatenate([-omega * sine, omega * cosine], axis=1)
    return position, velocity, acceleration


def _free_map(harmonics: int) -> np.ndarray:
    """E, shape (2L, 2(L − 1)): full coefficients = E · free (one joint)."""
    extra = harmonics - 1
    mapping = np.zeros((2 * harmonics, 2 * extra))
    mapping[0, :extra] = -1.0
    mapping[1:harmonics, :extra] = np.eye(extra)
    mapping[harmonics, extra:] = -np.arange(2, harmonics + 1)
    mapping[harmonics + 1 :, extra:] = np.eye(extra)
    return mapping


@dataclass(frozen=True)
class ExcitationLimits:
    """What an excitation may use: the limits of :data:`hil.arm.JOINTS` less the margins."""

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

    [choice] 70 % of the peak torque, below the 80 % that :func:`controller.feasibility.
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


def default_rest_position_rad() -> tuple[float, ...]:
    """The rig's home pose (:data:`hil.arm.HOME_POSE_DEG`) [rad]: where the excitations rest."""
    return tuple(math.radians(v) for v in HOME_POSE_DEG)


class _Kinematics:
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
        coulomb = np.tanh(velocity / _COULOMB_SMOOTHING_RAD_S) if smoothed else np.sign(velocity)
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
        smooth = np.tanh(velocity / _COULOMB_SMOOTHING_RAD_S)
        torque += self.coulomb * smooth + self.viscous * velocity
        slope = self.viscous + self.coulomb * (1.0 - smooth**2) / _COULOMB_SMOOTHING_RAD_S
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
    step_s: float = _CHECK_STEP_S,
) -> LimitUsage:
    """Use of ``limits`` by ``excitation`` over one period, sampled every ``step_s`` [s]."""
    kinematics = _Kinematics(model or DynamicsModel())
    _check_rest_pose(excitation.rest_position_rad, limits, kinematics)
    return _limit_usage(excitation, limits, kinematics, step_s)


def _check_rest_pose(
    rest_position_rad: Sequence[float], limits: ExcitationLimits, kinematics: _Kinematics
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


def _limit_usage(
    excitation: FourierExcitation,
    limits: ExcitationLimits,
    kinematics: _Kinematics,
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


def _scale_into_limits(
    excitation: FourierExcitation,
    limits: ExcitationLimits,
    kinematics: _Kinematics,
    target: float = 1.0,
) -> FourierExcitation:
    """The largest multiple of ``excitation`` (smaller or larger) whose worst usage is
    ≤ ``target``.

    Position, velocity and acceleration usage scale exactly with the factor; torque and
    heights do not, so the factor is found by bisection below the linear one.
    """
    usage = _limit_usage(excitation, limits, kinematics, _CHECK_STEP_S)
    linear = max(np.max(usage.position), np.max(usage.velocity), np.max(usage.acceleration))
    factor = target / linear
    candidate = excitation.scaled(factor)
    if _limit_usage(candidate, limits, kinematics, _CHECK_STEP_S).worst() <= target:
        return candidate
    low, high = 0.0, factor
    for _ in range(20):
        middle = 0.5 * (low + high)
        if _limit_usage(excitation.scaled(middle), limits, kinematics, _CHECK_STEP_S).worst() <= (
            target
        ):
            low = middle
        else:
            high = middle
    if low == 0.0:
        raise ConfigError("no multiple of the excitation fits the limits: is the rest pose inside?")
    return excitation.scaled(low)


def random_excitation(
    seed: int,
    rest_position_rad: Sequence[float] | None = None,
    base_frequency_hz: float = DEFAULT_BASE_FREQUENCY_HZ,
    harmonics: int = DEFAULT_HARMONICS,
    periods: int = 1,
    limits: ExcitationLimits | None = None,
    model: DynamicsModel | None = None,
    name: str = "random_excitation",
    fill: float = 1.0,
) -> FourierExcitation:
    """A feasible random Fourier excitation, deterministic for ``seed``.

    Random coefficients (standard normal, projected onto the rest conditions), each joint's
    scaled so that it just reaches ``fill`` of its own position, velocity or acceleration
    bound, then all together scaled back until the torque and heights fit too (worst usage
    ≤ ``fill``).
    """
    if not 0.0 < fill <= 1.0:
        raise ConfigError(f"fill must be in (0, 1], got {fill}")
    if harmonics < 2:
        raise ConfigError(f"need at least 2 harmonics, got {harmonics}")
    rest = default_rest_position_rad() if rest_position_rad is None else rest_position_rad
    limits = limits or excitation_limits(rest)
    kinematics = _Kinematics(model or DynamicsModel())
    _check_rest_pose(rest, limits, kinematics)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x4578]))
    sine = rng.standard_normal((JOINT_COUNT, harmonics))
    cosine = rng.standard_normal((JOINT_COUNT, harmonics))
    # Project onto the rest conditions (Σ a_l = 0, Σ l b_l = 0) rather than solving them for
    # a_1, b_1: that would put Σ l b_l, the largest term, on the first harmonic, whose
    # position amplitude b_1 / ω_f then uses up the position range at low speed.
    harmonic = np.arange(1, harmonics + 1)
    sine -= sine.mean(axis=1, keepdims=True)
    cosine -= np.outer(cosine @ harmonic / (harmonic @ harmonic), harmonic)
    free = np.concatenate([sine[:, 1:], cosine[:, 1:]], axis=1)
    unscaled = FourierExcitation.from_free_coefficients(rest, base_frequency_hz, free)
    usage = _limit_usage(unscaled, limits, kinematics, _CHECK_STEP_S)
    # Position, velocity and acceleration of joint j depend only on its own coefficients,
    # linearly: one division puts each joint at its most binding bound.
    linear = np.maximum.reduce([usage.position, usage.velocity, usage.acceleration])
    excitation = FourierExcitation.from_free_coefficients(
        rest, base_frequency_hz, fill * free / linear[:, None], periods, name
    )
    return _scale_into_limits(excitation, limits, kinematics, fill)


def _check_layout(base_regressor: BaseRegressor, position, velocity, acceleration) -> None:
    """Raise unless ``base_regressor`` gives 6 rows per sample, sample-major (the gradient
    of the condition number relies on it)."""
    stacked = np.asarray(base_regressor(position, velocity, acceleration))
    count = len(position)
    if stacked.ndim != 2 or stacked.shape[0] != JOINT_COUNT * count:
        raise ValueError(
            f"base regressor: expected shape ({JOINT_COUNT * count}, r) for {count} samples, "
            f"got {stacked.shape}"
        )
    head = np.asarray(base_regressor(position[:2], velocity[:2], acceleration[:2]))
    if not np.allclose(head, stacked[: 2 * JOINT_COUNT], rtol=1e-9, atol=1e-12):
        raise ValueError(
            "base regressor: rows 6n … 6n + 5 must be the torques of sample n (sample-major)"
        )


def _gram_log_condition(gram: np.ndarray) -> tuple[float, float, float]:
    """log cond(W), λ_min and λ_max of WᵀW, from the Gram matrix ``gram`` = WᵀW.

    [choice] The Gram matrix (r × r) rather than an SVD of the tall W: ~50× faster here,
    and its eigenvalues are accurate to eps·cond² relative, 1e-8 at cond 1e4.
    """
    values = scipy.linalg.eigh(gram, eigvals_only=True, driver="evr")
    smallest, largest = max(float(values[0]), 1e-300), float(values[-1])
    return 0.5 * (math.log(largest) - math.log(smallest)), smallest, largest


def _extreme_eigenvectors(gram: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit eigenvectors of the smallest and the largest eigenvalue of ``gram``."""
    # Only two vectors: computing all of them costs more and, on this machine, calls a
    # LAPACK path that is slow when the cores are busy.
    last = len(gram) - 1
    smallest = scipy.linalg.eigh(gram, subset_by_index=[0, 0], driver="evr")[1][:, 0]
    largest = scipy.linalg.eigh(gram, subset_by_index=[last, last], driver="evr")[1][:, 0]
    return smallest, largest


def condition_number(
    excitation: FourierExcitation,
    base_regressor: BaseRegressor,
    samples: int = DEFAULT_SAMPLES,
) -> float:
    """cond(W_b) of the base regressor stacked at ``samples`` instants of one period
    (mid-points of equal intervals, so never at the rest instants where sign(q̇) = 0)."""
    times = (np.arange(samples) + 0.5) * excitation.period_s / samples
    stacked = np.asarray(base_regressor(*excitation.sample_arrays(times)))
    singular = np.linalg.svd(stacked, compute_uv=False)
    return float(singular[0] / singular[-1])


def slow_velocity_fraction(
    excitation: FourierExcitation, threshold_rad_s: float = 0.05, step_s: float = 1e-3
) -> np.ndarray:
    """Per joint, the fraction of instants (every ``step_s`` over the whole run) with
    |q̇_j| < ``threshold_rad_s``: where the plant's smoothed Coulomb friction
    (tanh(q̇ / 0.02 rad/s)) differs from the model's sign(q̇)."""
    times = np.arange(0.0, excitation.duration_s + 0.5 * step_s, step_s)
    _, velocity, _ = excitation.sample_arrays(times)
    return np.mean(np.abs(velocity) < threshold_rad_s, axis=0)


class _Problem:
    """The optimisation over y, the free coefficients divided by each joint's velocity
    bound (so that all variables are O(1)), flattened joint by joint.

    Objective: log cond(W_b) (if there is a base regressor) + the slowness penalty.
    """

    def __init__(
        self,
        base_regressor: BaseRegressor | None,
        kinematics: _Kinematics,
        limits: ExcitationLimits,
        rest: np.ndarray,
        base_frequency_hz: float,
        harmonics: int,
        samples: int,
        constraint_samples: int,
        slow_velocity_weight: float,
        slow_velocity_rad_s: float,
    ) -> None:
        self.base_regressor = base_regressor
        self.slow_velocity_weight = slow_velocity_weight
        self.slow_velocity_rad_s = slow_velocity_rad_s
        self.kinematics = kinematics
        self.rest = rest
        self.free_per_joint = 2 * (harmonics - 1)
        self.scale = np.asarray(limits.velocity_max_rad_s)
        mapping = _free_map(harmonics)
        period = 1.0 / base_frequency_hz
        objective_times = (np.arange(samples) + 0.5) * period / samples
        self.objective_bases = [
            basis @ mapping
            for basis in fourier_bases(objective_times, base_frequency_hz, harmonics)
        ]
        slow_times = (np.arange(_SLOW_SAMPLES) + 0.5) * period / _SLOW_SAMPLES
        self.slow_basis = fourier_bases(slow_times, base_frequency_hz, harmonics)[1] @ mapping
        constraint_times = np.arange(constraint_samples) * period / constraint_samples
        self.constraint_bases = [
            basis @ mapping
            for basis in fourier_bases(constraint_times, base_frequency_hz, harmonics)
        ]
        self.position_low = np.asarray(limits.position_min_rad)
        self.position_high = np.asarray(limits.position_max_rad)
        self.position_half_range = 0.5 * (self.position_high - self.position_low)
        self.velocity_max = np.asarray(limits.velocity_max_rad_s)
        self.acceleration_max = np.asarray(limits.acceleration_max_rad_s2)
        self.torque_max = np.asarray(limits.torque_max_nm)
        self.floor = limits.floor_height_m
        self.rest_heights = kinematics.heights(rest[None, :])[0]
        self.linear_offset, self.linear_matrix = self._linear_constraints()
        self._value_key: bytes | None = None
        self._value = None
        self.evaluations = 0
        self.gradient_evaluations = 0

    def coefficients(self, y: np.ndarray) -> np.ndarray:
        """Free coefficients [rad/s], shape (6, 2(L − 1))."""
        return y.reshape(JOINT_COUNT, self.free_per_joint) * self.scale[:, None]

    def _states(self, y: np.ndarray, bases) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        coefficients = self.coefficients(y).T
        position_basis, velocity_basis, acceleration_basis = bases
        return (
            self.rest + position_basis @ coefficients,
            velocity_basis @ coefficients,
            acceleration_basis @ coefficients,
        )

    def _evaluate(self, y: np.ndarray):
        """States, W_b, W_bᵀW_b and log cond, λ_min, λ_max at y (cached: SLSQP asks for the
        value and the gradient at the same point in separate calls)."""
        key = y.tobytes()
        if self._value_key != key:
            assert self.base_regressor is not None
            self.evaluations += 1
            states = self._states(y, self.objective_bases)
            stacked = np.asarray(self.base_regressor(*states))
            self._value_key = key
            gram = stacked.T @ stacked
            self._value = (states, stacked, gram, _gram_log_condition(gram))
        return self._value

    def _slowness(self, y: np.ndarray) -> tuple[float, np.ndarray]:
        """w Σ_j mean_t exp(−½ (q̇_j / v_s)²) and its gradient: how long the joints dwell
        near zero velocity (0 for none, w per joint for a joint at rest)."""
        coefficients = self.coefficients(y)
        velocity = self.slow_basis @ coefficients.T
        bell = np.exp(-0.5 * (velocity / self.slow_velocity_rad_s) ** 2)
        value = self.slow_velocity_weight * float(np.sum(np.mean(bell, axis=0)))
        slope = -velocity / self.slow_velocity_rad_s**2 * bell / len(velocity)
        gradient = self.slow_velocity_weight * (slope.T @ self.slow_basis) * self.scale[:, None]
        return value, gradient.reshape(-1)

    def objective(self, y: np.ndarray) -> float:
        """log cond(W_b) + the slowness penalty."""
        value = self._slowness(y)[0]
        if self.base_regressor is not None:
            value += self._evaluate(y)[3][0]
        return value

    def gradient(self, y: np.ndarray) -> np.ndarray:
        """∂ objective / ∂y."""
        gradient = self._slowness(y)[1]
        if self.base_regressor is not None:
            gradient += self._condition_gradient(y)
        return gradient

    def _condition_gradient(self, y: np.ndarray) -> np.ndarray:
        """∂ log cond / ∂y.

        d log cond = ½ (dλ_max/λ_max − dλ_min/λ_min) with dλ = 2 (W u)ᵀ dW u. The regressor
        of sample n depends only on (q, q̇, q̈) of sample n, so one finite difference per
        joint and quantity (18 regressor evaluations, not 48) gives ∂W/∂(q_j, q̇_j, q̈_j) at
        every sample; the chain rule through the Fourier bases gives the rest.
        """
        assert self.base_regressor is not None
        states, stacked, gram, (_, smallest, largest) = self._evaluate(y)
        vector_min, vector_max = _extreme_eigenvectors(gram)
        self.gradient_evaluations += 1
        velocity = states[1]
        count = len(velocity)
        image_max = (stacked @ vector_max).reshape(count, JOINT_COUNT)
        image_min = (stacked @ vector_min).reshape(count, JOINT_COUNT)
        gradient = np.zeros((JOINT_COUNT, self.free_per_joint))
        for kind in range(3):
            for joint in range(JOINT_COUNT):
                perturbed = [state.copy() for state in states]
                # Velocities step away from zero, so that sign(q̇) never flips.
                direction = np.where(velocity[:, joint] >= 0.0, 1.0, -1.0) if kind == 1 else 1.0
                step = _FINITE_DIFFERENCE_STEP * direction
                perturbed[kind][:, joint] += step
                difference = np.asarray(self.base_regressor(*perturbed)) - stacked
                change_max = (difference @ vector_max).reshape(count, JOINT_COUNT)
                change_min = (difference @ vector_min).reshape(count, JOINT_COUNT)
                per_sample = (
                    np.sum(image_max * change_max, axis=1) / largest
                    - np.sum(image_min * change_min, axis=1) / smallest
                ) / step
                gradient[joint] += per_sample @ self.objective_bases[kind]
        return (gradient * self.scale[:, None]).reshape(-1)

    def _linear_constraints(self) -> tuple[np.ndarray, np.ndarray]:
        """(offset, matrix) with g = offset + matrix · y ≥ 0: position, velocity and
        acceleration bounds, both sides, per instant and joint, relative to the bound.

        They are linear in the coefficients, so SLSQP keeps every iterate inside them.
        """
        offsets, rows = [], []
        rest_to_high = np.asarray(self.position_high) - self.rest
        rest_to_low = self.rest - np.asarray(self.position_low)
        for basis, above, below, unit in (
            (self.constraint_bases[0], rest_to_high, rest_to_low, self.position_half_range),
            (self.constraint_bases[1], self.velocity_max, self.velocity_max, self.velocity_max),
            (
                self.constraint_bases[2],
                self.acceleration_max,
                self.acceleration_max,
                self.acceleration_max,
            ),
        ):
            count = len(basis)
            for joint in range(JOINT_COUNT):
                block = np.zeros((count, JOINT_COUNT, self.free_per_joint))
                block[:, joint, :] = basis * self.scale[joint] / unit[joint]
                block = block.reshape(count, -1)
                offsets += [np.full(count, above[joint] / unit[joint])]
                rows += [-block]
                offsets += [np.full(count, below[joint] / unit[joint])]
                rows += [block]
        return np.concatenate(offsets), np.concatenate(rows, axis=0)

    def linear_constraints(self, y: np.ndarray) -> np.ndarray:
        return self.linear_offset + self.linear_matrix @ y

    def linear_constraint_jacobian(self, y: np.ndarray) -> np.ndarray:
        return self.linear_matrix

    def nonlinear_constraints(self, y: np.ndarray) -> np.ndarray:
        """All ≥ 0 when feasible: (bound ∓ τ) / bound per instant and joint, then the
        flange's and the wrist centre's height above the floor relative to their height at
        rest."""
        return self._nonlinear_constraints(y, jacobian=False)[0]

    def nonlinear_constraint_jacobian(self, y: np.ndarray) -> np.ndarray:
        return self._nonlinear_constraints(y, jacobian=True)[1]

    def is_feasible(self, y: np.ndarray) -> bool:
        """Whether y meets every constraint on the grid."""
        return bool(
            self.linear_constraints(y).min() >= -_FEASIBILITY_TOLERANCE
            and self.nonlinear_constraints(y).min() >= -_FEASIBILITY_TOLERANCE
        )

    def _nonlinear_constraints(self, y: np.ndarray, jacobian: bool):
        position, velocity, acceleration = self._states(y, self.constraint_bases)
        position_basis, velocity_basis, acceleration_basis = self.constraint_bases
        count = len(position)
        if jacobian:
            torque, by_position, by_velocity, by_acceleration = self.kinematics.torque_derivatives(
                position, velocity, acceleration
            )
            heights, height_gradient = self.kinematics.height_derivatives(position)
        else:
            torque = self.kinematics.torque(position, velocity, acceleration, smoothed=True)
            heights = self.kinematics.heights(position)
        ratio = (torque / self.torque_max).T.reshape(-1)
        height_ratio = ((heights - self.floor) / (self.rest_heights - self.floor)).T.reshape(-1)
        values = np.concatenate([1.0 - ratio, 1.0 + ratio, height_ratio])
        if not jacobian:
            return values, None
        # ∂τ_i(n)/∂c_jk = ∂τ_i/∂q_j B_q[n, k] + ∂τ_i/∂q̇_j B_v[n, k] + ∂τ_i/∂q̈_j B_a[n, k].
        torque_gradient = (
            np.einsum("nij,nk->nijk", by_position, position_basis)
            + np.einsum("nij,nk->nijk", by_velocity, velocity_basis)
            + np.einsum("nij,nk->nijk", by_acceleration, acceleration_basis)
        ) * self.scale[None, None, :, None]
        torque_rows = (
            (torque_gradient / self.torque_max[None, :, None, None])
            .transpose(1, 0, 2, 3)
            .reshape(JOINT_COUNT * count, -1)
        )
        height_rows = (
            (
                np.einsum("nhj,nk->nhjk", height_gradient, position_basis)
                * self.scale[None, None, :, None]
                / (self.rest_heights - self.floor)[None, :, None, None]
            )
            .transpose(1, 0, 2, 3)
            .reshape(2 * count, -1)
        )
        return values, np.concatenate([-torque_rows, torque_rows, height_rows], axis=0)


@dataclass(frozen=True, eq=False)
class ExcitationDesign:
    """An optimised excitation and how it was found."""

    excitation: FourierExcitation
    """The result (inside the limits, checked on a 10 ms grid)."""
    initial: FourierExcitation
    """The random starting point (:func:`random_excitation` of the seed, at 90 % fill)."""
    initial_condition_number: float | None
    """cond(W_b) of ``initial`` (:func:`condition_number`, same samples); None without a
    base regressor."""
    condition_number: float | None
    """cond(W_b) of ``excitation``; None without a base regressor."""
    iterations: int
    """SLSQP iterations, over all restarts."""
    objective_evaluations: int
    """Regressor stacks evaluated for the objective (not counting its gradients)."""
    gradient_evaluations: int
    """Gradients of the condition number evaluated (18 regressor stacks each)."""
    message: str
    """SLSQP's final message of each start ("; "-separated)."""
    scaled_back: bool
    """Whether the optimiser's result left the limits between grid instants and was scaled
    back into them."""
    elapsed_s: float
    """Wall-clock time of the whole design [s]."""
    usage: LimitUsage
    """Use of the limits by ``excitation``."""


def design_excitation(
    base_regressor: BaseRegressor | None,
    seed: int = 0,
    rest_position_rad: Sequence[float] | None = None,
    base_frequency_hz: float = DEFAULT_BASE_FREQUENCY_HZ,
    harmonics: int = DEFAULT_HARMONICS,
    periods: int = 1,
    samples: int = DEFAULT_SAMPLES,
    constraint_samples: int = DEFAULT_CONSTRAINT_SAMPLES,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    limits: ExcitationLimits | None = None,
    model: DynamicsModel | None = None,
    name: str = "fourier_excitation",
    slow_velocity_weight: float = DEFAULT_SLOW_VELOCITY_WEIGHT,
    slow_velocity_rad_s: float = DEFAULT_SLOW_VELOCITY_RAD_S,
) -> ExcitationDesign:
    """Minimise log cond(W_b) + the slowness penalty over the free coefficients, inside
    ``limits`` (module docstring); without ``base_regressor``, the slowness penalty alone.

    Starts from :func:`random_excitation` of ``seed`` and runs SLSQP: the position,
    velocity and acceleration bounds are linear constraints (every iterate meets them), the
    torque and heights nonlinear ones with analytic Jacobians, the condition number's
    gradient comes by the chain rule from 18 finite differences of ``base_regressor``.
    Deterministic for a seed; the iteration cap bounds the run time: with the defaults
    and the 58-parameter base regressor, 4–9 s on this 2-core machine when idle, about
    twice that when its cores are busy.

    [choice] The slowness penalty w Σ_j mean_t exp(−½ (q̇_j / 0.1 rad/s)²) (w = 1) keeps
    the joints from dwelling near zero velocity, where the plant's Coulomb friction is
    smoothed and sign(q̇) is a poor model: on the XB4 it brings the fraction of time with
    |q̇_j| < 0.05 rad/s from up to ~20 % to ≤ ~7 % per joint, at a few % of condition
    number (and often none: it also steers SLSQP away from poor local minima).
    """
    started = time.perf_counter()
    model = model or DynamicsModel()
    rest = tuple(default_rest_position_rad() if rest_position_rad is None else rest_position_rad)
    limits = limits or excitation_limits(rest)
    if max_iterations < 1:
        raise ConfigError(f"need at least 1 iteration, got {max_iterations}")
    kinematics = _Kinematics(model)
    # [choice] Start strictly inside (90 % of the most used bound): SLSQP's first steps
    # then stay feasible more often than from a point on the boundary.
    initial = random_excitation(
        seed, rest, base_frequency_hz, harmonics, periods, limits, model, name, _START_FILL
    )
    problem = _Problem(
        base_regressor,
        kinematics,
        limits,
        np.asarray(rest),
        base_frequency_hz,
        harmonics,
        samples,
        constraint_samples,
        slow_velocity_weight,
        slow_velocity_rad_s,
    )

    def variables(excitation: FourierExcitation) -> np.ndarray:
        return (excitation.free_coefficients_rad_s / problem.scale[:, None]).reshape(-1)

    start = variables(initial)
    if base_regressor is not None:
        _check_layout(base_regressor, *problem._states(start, problem.objective_bases))
    best = [problem.objective(start), start]

    def remember_best_feasible(candidate: np.ndarray) -> None:
        value = problem.objective(candidate)
        if value < best[0] and problem.is_feasible(candidate):
            best[:] = [value, candidate.copy()]

    # The objective is only piecewise smooth (sign(q̇) in the regressor flips as instants'
    # velocities change sign), so SLSQP's line search can stop early, and an iterate may
    # violate the nonlinear constraints. Keep the best feasible iterate and restart from
    # it while iterations remain and restarts still gain.
    iterations, messages = 0, []
    for _ in range(_RESTARTS):
        before = best[0]
        result = scipy.optimize.minimize(
            problem.objective,
            best[1],
            jac=problem.gradient,
            method="SLSQP",
            constraints=[
                {
                    "type": "ineq",
                    "fun": problem.linear_constraints,
                    "jac": problem.linear_constraint_jacobian,
                },
                {
                    "type": "ineq",
                    "fun": problem.nonlinear_constraints,
                    "jac": problem.nonlinear_constraint_jacobian,
                },
            ],
            callback=remember_best_feasible,
            options={"maxiter": max_iterations - iterations, "ftol": 1e-6},
        )
        remember_best_feasible(result.x)
        iterations += int(result.nit)
        messages.append(str(result.message))
        if result.success or iterations >= max_iterations or before - best[0] < 1e-3:
            break
    optimised = FourierExcitation.from_free_coefficients(
        rest, base_frequency_hz, problem.coefficients(best[1]), periods, name
    )
    usage = _limit_usage(optimised, limits, kinematics, _CHECK_STEP_S)
    # The grid of the constraints is coarser than the check's: a peak between two instants
    # may pass a bound by a fraction of a percent.
    scaled_back = usage.worst() > 1.0
    if scaled_back:
        optimised = _scale_into_limits(optimised, limits, kinematics)
        usage = _limit_usage(optimised, limits, kinematics, _CHECK_STEP_S)
        if problem.objective(variables(optimised)) > problem.objective(start):
            optimised = initial
            usage = _limit_usage(optimised, limits, kinematics, _CHECK_STEP_S)
    initial_condition = final_condition = None
    if base_regressor is not None:
        initial_condition = condition_number(initial, base_regressor, samples)
        final_condition = condition_number(optimised, base_regressor, samples)
    return ExcitationDesign(
        excitation=optimised,
        initial=initial,
        initial_condition_number=initial_condition,
        condition_number=final_condition,
        iterations=iterations,
        objective_evaluations=problem.evaluations,
        gradient_evaluations=problem.gradient_evaluations,
        message="; ".join(messages),
        scaled_back=scaled_back,
        elapsed_s=time.perf_counter() - started,
        usage=usage,
    )


def optimise_excitation(
    base_regressor: BaseRegressor, seed: int = 0, **options
) -> FourierExcitation:
    """The identification excitation: :func:`design_excitation`'s result (same options)."""
    return design_excitation(base_regressor, seed, **options).excitation


def validation_excitation(
    seed: int = 1,
    base_regressor: BaseRegressor | None = None,
    base_frequency_hz: float = VALIDATION_BASE_FREQUENCY_HZ,
    name: str = "validation_excitation",
    **options,
) -> FourierExcitation:
    """A second excitation for validation, not for the fit: another base frequency
    (0.08 Hz, 12.5 s, so other harmonics than the fit's 0.1 Hz) and another seed.

    [choice] Without ``base_regressor`` (the default) it is optimised for the slowness
    penalty alone, within the same limits: a brisk motion of every joint that owes nothing
    to the fit's criterion. With one, it is optimised like the fit's (condition number).
    Options as :func:`design_excitation`.
    """
    return design_excitation(
        base_regressor, seed, base_frequency_hz=base_frequency_hz, name=name, **options
    ).excitation
