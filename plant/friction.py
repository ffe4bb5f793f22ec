"""Joint friction of the true robot: Coulomb, smoothed near zero velocity, plus viscous.

A pure function of the velocity. The smoothing is what a real joint shows (stiction is
not a discontinuity) and what keeps an explicit integrator stable: near rest the
Coulomb term acts as a damper of slope ``coulomb / smoothing``, so the smoothing
velocity must exceed ``substep · coulomb / inertia`` (see the plant's stability check).
"""

from __future__ import annotations

import numpy as np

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
