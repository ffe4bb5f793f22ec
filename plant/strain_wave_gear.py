"""A strain-wave (harmonic-drive) reducer's torque against its twist: stiffening, with
hysteresis and no backlash.

Harmonic Drive's catalogues give a reducer's torsional stiffness as three slopes K₁, K₂,
K₃ between the torque points T₁ and T₂: the twist φ at an output torque T is

    φ = T/K₁                                  for |T| ≤ T₁,
    φ = T₁/K₁ + (|T| − T₁)/K₂                 for T₁ < |T| ≤ T₂,
    φ = T₁/K₁ + (T₂ − T₁)/K₂ + (|T| − T₂)/K₃  beyond,

with the sign of T (:func:`twist_at_torque`; :func:`elastic_torque` is its inverse). The
gear has no backlash: its lost motion is the width of a hysteresis loop, the friction of
the teeth sliding in the mesh as the flexspline winds up and back. The catalogues state
that width at zero torque after loading to ± the rated torque, the *hysteresis loss*
(under 1 arc-minute for ratios of 50 and more).

The loop here is Dahl's friction model in the twist, a torque τ_h that follows the twist's
changes with a stiffness σ and saturates at ± τ_max:

    dτ_h/dφ = σ·(1 − sign(dφ)·τ_h/τ_max),

integrated exactly over each change of twist (:func:`hysteresis_after`), so that it stays
within ± τ_max whatever the step. The reducer passes τ_e(φ) + τ_h. Loaded far one way,
τ_h sits at τ_max; the loop's width at zero torque is then 2·τ_max/K₁, so a loss h gives
τ_max = K₁·h/2 (:func:`hysteresis_torque_for_loss`). Unlike a dead band, the loop never
leaves the link free: a small oscillation runs round a thin loop and loses energy at
every reversal, which is how a strain-wave gear damps small motions.

σ sets how sharply the loop turns at a reversal: τ_h crosses the loop within a twist of
about 1.5·τ_max/σ, and the tangent stiffness right after a reversal is K + 2σ. It is
given as the *sharpness* σ/K₁ (:data:`DEFAULT_SHARPNESS`: the loop turns within about
half its width). No catalogue states it; it is a profile's value to calibrate. A small
loop's energy per cycle grows with σ²: with the loop of 1′ on this arm, a sharpness of
0.5 left NSC's J2 and J3 ringing (0.16° on case I) where 1.5 damps them (0.056° with
loops of 0.5′ to 1′; the rigid arm's 0.051°).
"""

from __future__ import annotations

import numpy as np

# Compiled, in the module of the plant's compiled sub-step: numba's cache notices an edit
# only in the file of the function it compiled (plant/layered_substep.py).
from plant.layered_substep import elastic_torque, hysteresis_after

__all__ = [
    "DEFAULT_SHARPNESS",
    "elastic_torque",
    "hysteresis_after",
    "hysteresis_torque_for_loss",
    "knees",
    "twist_at_torque",
]

DEFAULT_SHARPNESS = 1.5
"""The Dahl stiffness σ of the mesh's hysteresis as a share of K₁ (module docstring)."""


def twist_at_torque(
    torque_nm: np.ndarray,
    k1_nm_rad: np.ndarray,
    k2_nm_rad: np.ndarray,
    k3_nm_rad: np.ndarray,
    t1_nm: np.ndarray,
    t2_nm: np.ndarray,
) -> np.ndarray:
    """The catalogue's twist at ``torque_nm`` [rad] (module docstring; every argument
    per joint, stiffnesses > 0 and 0 ≤ T₁ ≤ T₂)."""
    torque = np.asarray(torque_nm, dtype=float)
    size = np.abs(torque)
    low = np.minimum(size, t1_nm)
    middle = np.clip(size - t1_nm, 0.0, np.subtract(t2_nm, t1_nm))
    high = np.maximum(size - t2_nm, 0.0)
    return np.copysign(low / k1_nm_rad + middle / k2_nm_rad + high / k3_nm_rad, torque)


def knees(
    k1_nm_rad: np.ndarray, k2_nm_rad: np.ndarray, t1_nm: np.ndarray, t2_nm: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The twists at T₁ and T₂ [rad] (:func:`elastic_torque`)."""
    knee1 = np.asarray(t1_nm, dtype=float) / k1_nm_rad
    return knee1, knee1 + (np.asarray(t2_nm, dtype=float) - t1_nm) / k2_nm_rad


def hysteresis_torque_for_loss(k1_nm_rad: np.ndarray, loss_rad: np.ndarray) -> np.ndarray:
    """τ_max of the loop whose width at zero torque is ``loss_rad`` [N·m]: K₁·h/2."""
    return 0.5 * np.asarray(k1_nm_rad, dtype=float) * np.asarray(loss_rad, dtype=float)
