"""NSC: the paper's non-smooth observer and non-smooth controller (method.md §5).

Positions only: the observer (:class:`~controller.laws.nonsmooth_observer.
NonsmoothObserver`) estimates z1, z2 and the lumped disturbance d (ẑ3); the controller,
with ẑ̄1 = ẑ1 and ẑ̄2 = ẑ2 / ℓ, is

    u*  = −f̃ − ẑ3 + ẍ_r,        f̃ = f(x_r, ẋ_r)
    v_c = −K1 sig^{1+2σ}(ẑ̄1) − K2 sig^{(1+2σ)/(1+σ)}(ẑ̄2)
    τ   = M (ℓ² v_c + u*)

Choices:

* f̃ = f(x_r, ẋ_r) is computed each cycle from the reference the law is handed. It is a
  function of the reference alone, so this is numerically the paper's offline
  pretreatment along the reference, without a table or interpolation.
* **[choice of method.md §5]** M = M(x1) at the measured position by default;
  ``mass_at_reference=True`` uses M(x_r) (again a function of the reference alone). The
  observer's M⁻¹(x1) τ always uses the measured position, as printed.
* Each cycle k the law first steps the observer from t_k to t_{k+1} (explicit Euler at
  the bus cycle) with this cycle's measurement, the reference at t_k and the previous
  command, which is the torque acting over [t_k, t_{k+1}) (method.md §6a); then it
  computes τ from the stepped estimate ẑ(t_{k+1}), the state at the instant τ starts to
  act. **[choice]** Using the estimate for t_k instead (ẑ(t_k), propagated at cycle
  k − 1, which has not seen this cycle's measurement) is the other reading of "explicit
  Euler". In the closed-loop test on the nominal arm it tracks slightly worse with the
  default (stable) gains (MRMSE_J 0.000058° against 0.000056°), and about 3 times worse
  with the paper's L1 = 8 on joints 1–2 (0.0013° against 0.0005°), whose chatter grew.
* :meth:`Nsc.estimates` reports the observer's estimates for the latch instant t_k,
  x̂2 = ẑ2 + ẋ_r and ẑ3 as they enter this cycle's observer step (x̂2 before the
  clipping of ⟨f̂⟩_N), so that they line up with the truth at t_k.
* The observer starts at the first :meth:`Nsc.compute` after :meth:`Nsc.reset` from the
  measured position error, the arm at rest (ẑ2 = −ẋ_r) and ẑ3 = 0: the reference is not
  known at reset.
* Gains: the ``default`` preset (:func:`~controller.laws.gains.resolve_preset`), which
  at 1 ms is the stable preset on every joint (L1 8 → 10 on joints 1–2, 5 → 8 on joints
  3–6), because the paper's gains fail the observer check on every joint (joints 1–2
  by their discrete limit cycle, joints 3–6 by Hurwitz). The check is logged at reset
  (a warning when it fails, naming the failed criterion per joint) and recorded by
  :meth:`describe`.
"""

from __future__ import annotations

import logging
from dataclasses import replace
from typing import Any

import numpy as np

from controller.laws.delayed_torque import DelayedTorque
from controller.laws.gains import NOMINAL_CYCLE_S, NscGains, observer_check
from controller.laws.law import ControlInput
from controller.laws.nonsmooth import sig
from controller.laws.nonsmooth_observer import NonsmoothEstimate, NonsmoothObserver
from controller.laws.preset_law import PresetLaw
from controller.model.dynamics_model import DynamicsModel
from controller.model.mass_solve import solve

_log = logging.getLogger(__name__)


class Nsc(PresetLaw[NscGains]):
    """Observer-based non-smooth control from positions only.

    :meth:`estimates` gives x̂2 = ẑ2 + ẋ_r [rad/s] and ẑ3 [rad/s²] for the latest
    compute's t_k (module doc).
    """

    name = "nsc"

    def __init__(
        self,
        gains: NscGains | None = None,
        preset: str = "default",
        mass_at_reference: bool = False,
        observer_integration: str | None = None,
    ) -> None:
        """``gains`` or a ``preset`` ("paper", "stable", "default"); ``mass_at_reference``
        takes M at the reference instead of the measured position; ``observer_integration``
        replaces the scheme the gains name (:mod:`~controller.laws.observer_integration`)."""
        super().__init__(gains, preset, NscGains)
        if observer_integration is not None:
            self.gains = replace(self.gains, observer_integration=observer_integration)
        self.mass_at_reference = mass_at_reference
        """True: τ = M(x_r)(…); False: τ = M(x1)(…)."""
        self.check = observer_check(self.gains, NOMINAL_CYCLE_S)
        """The observer check at the cycle of the latest reset (1 ms before one)."""
        sigma, ell = self.gains.sigma, self.gains.ell
        self._ell = ell
        self._k1 = np.asarray(self.gains.k1)
        self._k2 = np.asarray(self.gains.k2)
        self._position_exponent = 1.0 + 2.0 * sigma
        self._velocity_exponent = (1.0 + 2.0 * sigma) / (1.0 + sigma)
        self._observer = NonsmoothObserver(self.gains)
        self._torque = DelayedTorque()
        self._observer_started = False

    def reset(self, model: DynamicsModel, cycle_s: float, position_rad: np.ndarray) -> None:
        """Start at rest at ``position_rad`` [rad]; check (and log) the observer at ``cycle_s``."""
        super().reset(model, cycle_s, position_rad)
        self._torque.reset(model, position_rad)
        self._observer_started = False
        self.check = observer_check(self.gains, cycle_s)
        if self.check.ok:
            _log.info("%s (preset %s)", self.check.summary(), self.preset)
        else:
            _log.warning("%s (preset %s)", self.check.summary(), self.preset)

    def compute(self, control_input: ControlInput) -> np.ndarray:
        model = self._model_for_compute()
        q = control_input.measured_position_rad
        reference = control_input.reference
        position_error = q - reference.position_rad
        if not self._observer_started:
            self._observer.reset(position_error, -reference.velocity_rad_s)
            self._observer_started = True
        at_latch = self._observer.estimate
        mass_at_q = model.mass_matrix(q)
        input_acceleration = solve(mass_at_q, self._torque.acting_nm)
        at_next_sync = self._observer.update(
            position_error, reference, input_acceleration, model.drift, self._cycle_s
        )
        self._latest = {
            "velocity_rad_s": at_latch.velocity_error_rad_s + reference.velocity_rad_s,
            "disturbance_rad_s2": at_latch.disturbance_rad_s2,
        }
        return self._torque.command(self._control(at_next_sync, control_input, mass_at_q))

    def _control(
        self, estimate: NonsmoothEstimate, control_input: ControlInput, mass_at_q: np.ndarray
    ) -> np.ndarray:
        """τ = M (ℓ² v_c + u*) from ``estimate`` (the one for t_{k+1}) [N·m]; ``mass_at_q``
        is M(x1) [kg·m²], already computed for the observer."""
        assert self._model is not None
        reference = control_input.reference
        reference_drift = self._model.drift(reference.position_rad, reference.velocity_rad_s)
        feedforward = -reference_drift - estimate.disturbance_rad_s2 + reference.acceleration_rad_s2
        scaled_velocity_error = estimate.velocity_error_rad_s / self._ell
        feedback = -self._k1 * sig(estimate.position_error_rad, self._position_exponent)
        feedback = feedback - self._k2 * sig(scaled_velocity_error, self._velocity_exponent)
        if self.mass_at_reference:
            mass = self._model.mass_matrix(reference.position_rad)
        else:
            mass = mass_at_q
        return mass @ (self._ell**2 * feedback + feedforward)

    def _describe_law(self) -> dict[str, Any]:
        """Where M is taken, the observer, and its check."""
        return {
            "mass_at_reference": self.mass_at_reference,
            "observer": "non-smooth observer, "
            + (
                "explicit Euler"
                if self._observer.integration.is_euler
                else self._observer.integration.text
            )
            + " per cycle, previous command",
            "observer_check": self.check.as_dict(),
        }
