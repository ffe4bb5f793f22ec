"""The nonlinear disturbance observer of RIDC and DSTC (method.md §4).

    d̂ = Ld (x2 − P)
    Ṗ = M(x1)⁻¹ τ + f(x1, x2) + d̂

so that, with ẋ2 = M⁻¹τ + f + d, the estimate obeys d/dt d̂ = Ld (d − d̂): its error
decays as exp(−Ld t) for a constant d.

Discrete time (method.md §6a): explicit Euler with the step ``dt_s`` passed in. At the
cycle with measurements (x1_k, x2_k) the observer

1. reads out d̂_k = Ld (x2_k − P_k), the estimate the law uses in this cycle;
2. advances P_{k+1} = P_k + dt (M(x1_k)⁻¹ τ + f(x1_k, x2_k) + d̂_k), where τ is the torque
   that acts on the arm over [t_k, t_{k+1}): **[choice of method.md §6a]** on the rig,
   with one cycle of transport delay, the command of the *previous* cycle.

For a constant d and exact velocities the error then obeys e_{k+1} = (1 − Ld·dt) e_k,
the sampled exp(−Ld t) to first order (stable for Ld·dt < 2).
"""

from __future__ import annotations

import numpy as np

from controller.model.mass_solve import solve


class DisturbanceObserver:
    """d̂ of method.md §4 with explicit state P [rad/s] and d̂ [rad/s²]."""

    def __init__(self, gain_per_s: np.ndarray) -> None:
        self.gain_per_s = np.array(gain_per_s, dtype=float)
        """Ld per joint [1/s]."""
        self._internal_rad_s: np.ndarray | None = None
        self._estimate_rad_s2: np.ndarray | None = None

    def reset(self, velocity_rad_s: np.ndarray) -> None:
        """Start with d̂ = 0 at the velocity ``velocity_rad_s`` [rad/s] (P = x2)."""
        self._internal_rad_s = np.array(velocity_rad_s, dtype=float)
        self._estimate_rad_s2 = np.zeros_like(self._internal_rad_s)

    def update(
        self,
        velocity_rad_s: np.ndarray,
        applied_torque_nm: np.ndarray,
        mass_matrix: np.ndarray,
        drift_rad_s2: np.ndarray,
        dt_s: float,
    ) -> np.ndarray:
        """d̂_k for this cycle's velocity x2_k, then one Euler step of P (module docstring).

        ``applied_torque_nm`` is the torque acting over the step [N·m], ``mass_matrix``
        M(x1_k) [kg·m²] and ``drift_rad_s2`` f(x1_k, x2_k) [rad/s²] from the model; the
        step is ``dt_s`` [s]. Returns d̂_k [rad/s²] (a new array).
        """
        if self._internal_rad_s is None:
            raise RuntimeError("DisturbanceObserver.update called before reset")
        estimate = self.gain_per_s * (velocity_rad_s - self._internal_rad_s)
        derivative = solve(mass_matrix, applied_torque_nm) + drift_rad_s2 + estimate
        self._internal_rad_s = self._internal_rad_s + dt_s * derivative
        self._estimate_rad_s2 = estimate
        return estimate.copy()

    @property
    def estimate_rad_s2(self) -> np.ndarray:
        """d̂ of the latest update [rad/s²] (zeros right after reset)."""
        if self._estimate_rad_s2 is None:
            raise RuntimeError("DisturbanceObserver used before reset")
        return self._estimate_rad_s2.copy()

    @property
    def internal_state_rad_s(self) -> np.ndarray:
        """P, the observer's state, for the next update [rad/s]."""
        if self._internal_rad_s is None:
            raise RuntimeError("DisturbanceObserver used before reset")
        return self._internal_rad_s.copy()
