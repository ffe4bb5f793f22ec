"""Joint friction of the true robot: Coulomb, smoothed near zero velocity, plus viscous;
and, as layers of their own, what a real joint adds.

:func:`friction_torque` is the ideal arm's, a pure function of the velocity. The
smoothing is what a real joint shows (stiction is not a discontinuity) and what keeps an
explicit integrator stable: near rest the Coulomb term acts as a damper of slope
``coulomb / smoothing``, so the smoothing velocity must exceed
``substep · coulomb / inertia``.

:class:`FrictionLayers` adds, each term off by default:

* the Stribeck effect: breakaway friction above Coulomb falling off with speed
  (a static-to-Coulomb ratio of 1.1–1.5 and a Stribeck speed of a few 10 mrad/s at
  the joint are typical of harmonic-drive joints; Kennedy & Desai 2005, Wolf et al.
  2018);
* a ripple of the Coulomb term with the motor's angle (a harmonic drive's at twice the
  wave generator's rotation, some 10 % of it; Tuttle & Seering 1996);
* a drift with the joint's temperature: friction heats the joint (a first-order thermal
  mass, minutes of time constant) and warm grease is thinner, so viscous friction falls
  by some 1 %/K and Coulomb by less (Bittencourt & Gunnarsson 2012, an industrial arm's
  joint from 30 to 50 °C).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from contract.errors import ConfigError
from plant.layered_substep import layered_friction_at

DEFAULT_SMOOTHING_RAD_S = 0.02
"""Velocity below which Coulomb friction fades linearly-ish (tanh) [rad/s]."""


def friction_torque(
    velocity_rad_s: np.ndarray,
    coulomb_nm: np.ndarray,
    viscous_nm_s_rad: np.ndarray,
    smoothing_rad_s: float = DEFAULT_SMOOTHING_RAD_S,
) -> np.ndarray:
    """Friction torque opposing motion [N·m]: fc·tanh(q̇/v_s) + fv·q̇."""
    return (
        coulomb_nm * np.tanh(velocity_rad_s / smoothing_rad_s) + viscous_nm_s_rad * velocity_rad_s
    )


MAX_STRIBECK_RATIO = 3.0
"""Largest static-to-Coulomb friction ratio accepted."""


@dataclass(frozen=True)
class FrictionLayers:
    """What a real joint's friction adds to Coulomb and viscous (every term off: ideal)."""

    stribeck_ratio: float = 1.0
    """Breakaway (static) friction over Coulomb friction; 1: no Stribeck bump."""
    stribeck_velocity_rad_s: float = 0.05
    """Speed over which friction falls from static to Coulomb, exp(−(q̇/v_s)²) [rad/s]."""
    ripple_fraction: float = 0.0
    """Amplitude of the position-dependent ripple of the Coulomb term, a fraction of it."""
    ripple_periods_per_motor_revolution: float = 2.0
    """Ripple periods per revolution of the motor (a harmonic drive's: 2 per turn of the
    wave generator)."""
    heat_capacity_j_k: float = 0.0
    """Thermal capacity of a joint [J/K]; 0: no thermal drift."""
    thermal_resistance_k_w: float = 0.5
    """From the joint to the air [K/W]: the steady rise per watt of friction loss."""
    coulomb_per_kelvin: float = 0.0
    """Relative change of Coulomb friction per kelvin of warming [1/K] (< 0: it falls)."""
    viscous_per_kelvin: float = 0.0
    """Relative change of viscous friction per kelvin of warming [1/K]."""
    initial_rise_k: float = 0.0
    """Temperature above ambient the joints start at [K] (a warm arm)."""

    def __post_init__(self) -> None:
        checks = (
            ("stribeck ratio", self.stribeck_ratio, 1.0, MAX_STRIBECK_RATIO, ""),
            ("Stribeck velocity", self.stribeck_velocity_rad_s, 1e-4, 10.0, " rad/s"),
            ("friction ripple", self.ripple_fraction, 0.0, 0.5, ""),
            ("ripple periods", self.ripple_periods_per_motor_revolution, 0.0, 1000.0, ""),
            ("heat capacity", self.heat_capacity_j_k, 0.0, 1e6, " J/K"),
            ("thermal resistance", self.thermal_resistance_k_w, 1e-3, 100.0, " K/W"),
            ("Coulomb drift", self.coulomb_per_kelvin, -0.02, 0.02, " /K"),
            ("viscous drift", self.viscous_per_kelvin, -0.02, 0.02, " /K"),
            ("initial rise", self.initial_rise_k, 0.0, 60.0, " K"),
        )
        for name, value, low, high, unit in checks:
            if not low <= value <= high:
                raise ConfigError(f"{name} must be in [{low:g}, {high:g}]{unit}, got {value}")

    @property
    def thermal(self) -> bool:
        """Whether friction drifts with temperature."""
        return self.heat_capacity_j_k > 0.0

    @property
    def ideal(self) -> bool:
        """Whether every term is off."""
        return (
            self.stribeck_ratio == 1.0
            and self.ripple_fraction == 0.0
            and not self.thermal
            and self.initial_rise_k == 0.0
        )


def drift_factors(layers: FrictionLayers, rise_k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Coulomb, viscous) scale factors at a temperature rise [K], never below 10 %."""
    return (
        np.maximum(0.1, 1.0 + layers.coulomb_per_kelvin * rise_k),
        np.maximum(0.1, 1.0 + layers.viscous_per_kelvin * rise_k),
    )


def layered_friction_torque(
    velocity_rad_s: np.ndarray,
    motor_angle_rad: np.ndarray,
    coulomb_nm: np.ndarray,
    viscous_nm_s_rad: np.ndarray,
    layers: FrictionLayers,
    smoothing_rad_s: float = DEFAULT_SMOOTHING_RAD_S,
) -> np.ndarray:
    """Friction with the Stribeck bump and the ripple at the motor's angle [N·m]:
    (f_c·(1 + a·sin(n·θ_motor)) + (f_s − f_c)·exp(−(q̇/v_s)²))·tanh(q̇/v_ε) + f_v·q̇.

    ``coulomb_nm`` and ``viscous_nm_s_rad`` are at the joint's present temperature; the
    arrays broadcast. Each joint's value is :func:`layered_friction_at`'s, as the plant's
    sub-step computes it."""
    directions = np.tanh(np.asarray(velocity_rad_s, dtype=float) / smoothing_rad_s)
    arrays = np.broadcast_arrays(
        np.asarray(velocity_rad_s, dtype=float),
        directions,
        np.asarray(motor_angle_rad, dtype=float),
        np.asarray(coulomb_nm, dtype=float),
        np.asarray(viscous_nm_s_rad, dtype=float),
    )
    values = [
        layered_friction_at(
            velocity,
            direction,
            angle,
            coulomb,
            viscous,
            layers.ripple_fraction,
            layers.ripple_periods_per_motor_revolution,
            layers.stribeck_ratio,
            layers.stribeck_velocity_rad_s,
        )
        for velocity, direction, angle, coulomb, viscous in zip(
            *(array.ravel() for array in arrays), strict=True
        )
    ]
    return np.array(values, dtype=float).reshape(arrays[0].shape)


def warmed(
    rise_k: np.ndarray, loss_w: np.ndarray, dt_s: float, layers: FrictionLayers
) -> np.ndarray:
    """Each joint's temperature rise [K] after ``dt_s`` of ``loss_w`` [W] of friction
    heat: a first-order thermal mass, exact for a held loss (steady rise loss · R)."""
    steady = loss_w * layers.thermal_resistance_k_w
    decay = np.exp(-dt_s / (layers.heat_capacity_j_k * layers.thermal_resistance_k_w))
    return steady + (rise_k - steady) * decay
