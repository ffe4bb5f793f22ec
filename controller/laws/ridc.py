"""RIDC: inverse dynamics control plus the nonlinear disturbance observer (method.md §4).

    τ = M(x1) (−f(x1, x2) − d̂ + ẍ_r − Kp z1 − Kd z2)

evaluated as printed, with f = :meth:`controller.model.dynamics_model.DynamicsModel.drift`
(which the observer needs anyway). x2 is the backward difference of the encoder positions
(:class:`~controller.laws.velocity.BackwardDifference`), d̂ comes from
:class:`~controller.laws.disturbance_observer.DisturbanceObserver`, fed the previous
cycle's command (:mod:`controller.laws.delayed_torque`) and integrated by explicit Euler
at the bus cycle. Each cycle the law reads d̂_k from this cycle's velocity, then steps
the observer. Default gains: Table I (:data:`~controller.laws.gains.RIDC_PAPER`).
"""

from __future__ import annotations

import numpy as np

from controller.laws.gains import RidcGains
from controller.laws.law import ControlInput
from controller.laws.preset_law import ObservedBaseline


class Ridc(ObservedBaseline[RidcGains]):
    """IDC plus a disturbance observer, with encoder-difference velocity.

    :meth:`estimates` gives the velocity (backward difference) [rad/s] and d̂ [rad/s²] of
    the latest compute.
    """

    name = "ridc"

    def __init__(
        self,
        gains: RidcGains | None = None,
        preset: str = "default",
        velocity_cutoff_hz: float | None = None,
    ) -> None:
        """``gains`` or a ``preset`` ("paper", "stable", "default": all the paper's);
        ``velocity_cutoff_hz`` low-pass filters the velocity (None: off)."""
        super().__init__(gains, preset, RidcGains, velocity_cutoff_hz)
        self._kp = np.asarray(self.gains.kp)
        self._kd = np.asarray(self.gains.kd)

    def compute(self, control_input: ControlInput) -> np.ndarray:
        q = control_input.measured_position_rad
        reference = control_input.reference
        observed = self._observe(q)
        acceleration = (
            -observed.drift_rad_s2
            - observed.disturbance_rad_s2
            + reference.acceleration_rad_s2
            - self._kp * (q - reference.position_rad)
            - self._kd * (observed.velocity_rad_s - reference.velocity_rad_s)
        )
        return self._command(observed, observed.mass_matrix @ acceleration)
