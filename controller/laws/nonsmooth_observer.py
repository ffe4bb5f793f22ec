"""The non-smooth observer of NSC: z1, z2 and the disturbance d from positions only.

method.md §5, with e = z1 − ẑ1 and m_i = 1 + (i − 1)σ:

    ẑ̇1 = ẑ2 + ℓ L1 sig^{m2}(e)
    ẑ̇2 = ⟨f̂⟩_N + M⁻¹(x1) τ + ẑ3 − ẍ_r + ℓ² L2 sig^{m3}(e)
    ẑ̇3 = ℓ³ L3 sig^{m4}(e)

with ⟨f̂⟩_N = f(⟨x̂1⟩_N, ⟨x̂2⟩_N), x̂1 = ẑ1 + x_r, x̂2 = ẑ2 + ẋ_r. The state is kept in
error coordinates, as printed (z1 = x1 − x_r, z2 = x2 − ẋ_r), so ẑ3 estimates d directly.

Choices:

* **[choice of method.md §2]** N is per component: positions are clipped to the joint's
  position limits [min, max] of :data:`contract.arm.JOINTS` (the interval itself, since the
  limits of joints 2 and 3 are not symmetric about 0: a symmetric [−N, N] would have to
  pick one end), velocities to [−v_max, v_max] (:func:`clip_symmetric`).
* **[choice of method.md §6a]** Explicit Euler with the step passed in, unless the gains
  name another scheme (``observer_integration``: Euler in sub-steps, or RK4;
  :mod:`controller.laws.observer_integration`): at the cycle with measured z1_k the
  observer moves from its estimate of t_k to that of t_{k+1}, using the reference at
  t_k and the torque that acts over [t_k, t_{k+1}) (on the rig, the previous cycle's
  command), all three held over the step. Before the update, :attr:`NonsmoothObserver.estimate`
  is the estimate for t_k (propagated at cycle k − 1); the update returns the one for
  t_{k+1}. Which one a law acts on is the law's choice (:mod:`controller.laws.nsc`).
* The observer starts (:meth:`NonsmoothObserver.reset`) from what is known: the
  measured position error, the velocity error of an arm at rest (−ẋ_r) and ẑ3 = 0.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from contract.arm import JOINTS
from controller.laws.gains import NscGains
from controller.laws.law import Reference
from controller.laws.nonsmooth import sigs
from controller.laws.observer_integration import parse_integration

Drift = Callable[[np.ndarray, np.ndarray], np.ndarray]
"""f(x1, x2) [rad/s²] of method.md §1, e.g.
:meth:`controller.model.dynamics_model.DynamicsModel.drift`."""

POSITION_MIN_RAD = np.array([joint.position_min_rad for joint in JOINTS])
"""Lower bound of ⟨x̂1⟩_N: the joint position limits [rad]."""
POSITION_MAX_RAD = np.array([joint.position_max_rad for joint in JOINTS])
"""Upper bound of ⟨x̂1⟩_N: the joint position limits [rad]."""
VELOCITY_MAX_RAD_S = np.array([joint.velocity_max_rad_s for joint in JOINTS])
"""N of ⟨x̂2⟩_N: the joint velocity limits [rad/s]."""


@dataclass(frozen=True)
class NonsmoothEstimate:
    """The observer's state at one instant."""

    position_error_rad: np.ndarray
    """ẑ1, the estimate of z1 = x1 − x_r [rad]."""
    velocity_error_rad_s: np.ndarray
    """ẑ2, the estimate of z2 = x2 − ẋ_r [rad/s]."""
    disturbance_rad_s2: np.ndarray
    """ẑ3, the estimate of the lumped disturbance d [rad/s²]."""


class NonsmoothObserver:
    """ẑ1, ẑ2, ẑ3 of method.md §5 with explicit state, one step of the gains' scheme per
    update."""

    def __init__(
        self,
        gains: NscGains,
        position_min_rad: np.ndarray = POSITION_MIN_RAD,
        position_max_rad: np.ndarray = POSITION_MAX_RAD,
        velocity_max_rad_s: np.ndarray = VELOCITY_MAX_RAD_S,
    ) -> None:
        self.gains = gains
        """The observer's gains (L1, L2, L3, ℓ, σ are used)."""
        self.position_min_rad = np.array(position_min_rad, dtype=float)
        """Lower clip of x̂1 in ⟨f̂⟩_N [rad]."""
        self.position_max_rad = np.array(position_max_rad, dtype=float)
        """Upper clip of x̂1 in ⟨f̂⟩_N [rad]."""
        self.velocity_max_rad_s = np.array(velocity_max_rad_s, dtype=float)
        """Symmetric clip of x̂2 in ⟨f̂⟩_N [rad/s]."""
        if np.any(~(self.velocity_max_rad_s >= 0.0)):
            raise ValueError(
                f"observer: expected velocity bounds ≥ 0 [rad/s], got {self.velocity_max_rad_s}"
            )
        self._velocity_min_rad_s = -self.velocity_max_rad_s
        ell, sigma = gains.ell, gains.sigma
        # The gains with their powers of ℓ, and the exponents m2, m3, m4, fixed per run.
        self._gain1 = ell * np.asarray(gains.l1)
        self._gain2 = ell**2 * np.asarray(gains.l2)
        self._gain3 = ell**3 * np.asarray(gains.l3)
        self._exponents = (1.0 + sigma, 1.0 + 2.0 * sigma, 1.0 + 3.0 * sigma)
        self.integration = parse_integration(gains.observer_integration)
        """How an update integrates the equations over its step."""
        self._z1: np.ndarray | None = None
        self._z2: np.ndarray | None = None
        self._z3: np.ndarray | None = None

    def reset(self, position_error_rad: np.ndarray, velocity_error_rad_s: np.ndarray) -> None:
        """Start at ẑ1, ẑ2 given [rad, rad/s] and ẑ3 = 0."""
        self._z1 = np.array(position_error_rad, dtype=float)
        self._z2 = np.array(velocity_error_rad_s, dtype=float)
        self._z3 = np.zeros_like(self._z1)

    @property
    def estimate(self) -> NonsmoothEstimate:
        """ẑ1, ẑ2, ẑ3 now (copies)."""
        if self._z1 is None or self._z2 is None or self._z3 is None:
            raise RuntimeError("NonsmoothObserver used before reset")
        return NonsmoothEstimate(self._z1.copy(), self._z2.copy(), self._z3.copy())

    def clipped_state(self, reference: Reference) -> tuple[np.ndarray, np.ndarray]:
        """⟨x̂1⟩_N [rad] and ⟨x̂2⟩_N [rad/s] against ``reference`` (module docstring)."""
        if self._z1 is None or self._z2 is None:
            raise RuntimeError("NonsmoothObserver used before reset")
        return self._clipped(self._z1, self._z2, reference)

    def _clipped(
        self, z1: np.ndarray, z2: np.ndarray, reference: Reference
    ) -> tuple[np.ndarray, np.ndarray]:
        # np.clip's arithmetic (the larger of the value and the lower bound, then the
        # smaller of that and the upper), without its dispatch: the bounds are fixed.
        position = np.minimum(
            np.maximum(z1 + reference.position_rad, self.position_min_rad),
            self.position_max_rad,
        )
        velocity = np.minimum(
            np.maximum(z2 + reference.velocity_rad_s, self._velocity_min_rad_s),
            self.velocity_max_rad_s,
        )
        return position, velocity

    def _rates(
        self,
        state: tuple[np.ndarray, np.ndarray, np.ndarray],
        position_error_rad: np.ndarray,
        reference: Reference,
        input_acceleration_rad_s2: np.ndarray,
        drift: Drift,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """ẑ̇1, ẑ̇2, ẑ̇3 at ``state`` with the step's inputs held (module docstring)."""
        z1, z2, z3 = state
        innovation = position_error_rad - z1
        clipped_drift = drift(*self._clipped(z1, z2, reference))
        sig_m2, sig_m3, sig_m4 = sigs(innovation, self._exponents)
        z1_rate = z2 + self._gain1 * sig_m2
        z2_rate = (
            clipped_drift
            + input_acceleration_rad_s2
            + z3
            - reference.acceleration_rad_s2
            + self._gain2 * sig_m3
        )
        return z1_rate, z2_rate, self._gain3 * sig_m4

    def update(
        self,
        position_error_rad: np.ndarray,
        reference: Reference,
        input_acceleration_rad_s2: np.ndarray,
        drift: Drift,
        dt_s: float,
    ) -> NonsmoothEstimate:
        """One step of :attr:`integration` from t_k to t_k + dt; returns the new state.

        ``position_error_rad`` is the measured z1 = x1 − x_r at t_k [rad], ``reference``
        the reference at t_k, ``input_acceleration_rad_s2`` M(x1)⁻¹ τ for the torque that
        acts over the step [rad/s²], ``drift`` the model's f, ``dt_s`` the step [s].
        """
        if self._z1 is None or self._z2 is None or self._z3 is None:
            raise RuntimeError("NonsmoothObserver.update called before reset")
        state = (self._z1, self._z2, self._z3)
        if self.integration.is_euler:
            z1_rate, z2_rate, z3_rate = self._rates(
                state, position_error_rad, reference, input_acceleration_rad_s2, drift
            )
            self._z1 = self._z1 + dt_s * z1_rate
            self._z2 = self._z2 + dt_s * z2_rate
            self._z3 = self._z3 + dt_s * z3_rate
        else:
            self._z1, self._z2, self._z3 = self.integration.step(
                lambda at: self._rates(
                    at, position_error_rad, reference, input_acceleration_rad_s2, drift
                ),
                state,
                dt_s,
            )
        return self.estimate
