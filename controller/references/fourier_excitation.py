"""The excitation trajectory of identification: a finite Fourier series per joint (method.md §3).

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

What the master follows in the loop; its design (the choice of coefficients) is offline,
in :mod:`controller.identification.excitation_design`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from contract.arm import HOME_POSE_DEG, JOINT_COUNT
from contract.errors import ConfigError
from controller.laws.law import Reference

DEFAULT_BASE_FREQUENCY_HZ = 0.1
"""f_f of the identification excitation [Hz]: one period is 10 s."""


VALIDATION_BASE_FREQUENCY_HZ = 0.08
"""f_f of the validation excitation [Hz] (12.5 s): other frequencies than the fit's."""


DEFAULT_HARMONICS = 5
"""L, harmonics per joint."""


@dataclass(frozen=True)
class FourierExcitation:
    """A finite Fourier series per joint, at rest at ``rest_position_rad`` at both ends.

    Satisfies :class:`controller.references.trajectory.Trajectory`: before 0 and after
    ``duration_s`` the reference is the rest pose at rest.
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


def free_coefficient_map(harmonics: int) -> np.ndarray:
    """E, shape (2L, 2(L − 1)): full coefficients = E · free (one joint)."""
    extra = harmonics - 1
    mapping = np.zeros((2 * harmonics, 2 * extra))
    mapping[0, :extra] = -1.0
    mapping[1:harmonics, :extra] = np.eye(extra)
    mapping[harmonics, extra:] = -np.arange(2, harmonics + 1)
    mapping[harmonics + 1 :, extra:] = np.eye(extra)
    return mapping


def default_rest_position_rad() -> tuple[float, ...]:
    """The rig's home pose (:data:`contract.arm.HOME_POSE_DEG`) [rad]: where excitations
    rest."""
    return tuple(math.radians(v) for v in HOME_POSE_DEG)
