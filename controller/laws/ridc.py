"""RIDC: inverse dynamics control plus the nonlinear disturbance observer (method.md §4).

    τ = M(x1) (−f(x1, x2) − d̂ + ẍ_r − Kp z1 − Kd z2)

evaluated as printed, with f = :meth:`controller.model.DynamicsModel.drift` (which the
observer needs anyway). x2 is the backward difference of the encoder positions
(:class:`~controller.laws.velocity.BackwardDifference`), d̂ comes from
:class:`~controller.laws.disturbance_observer.DisturbanceObserver`, fed the previous
cycle's command (:mod:`controller.laws.delayed_torque`) and integrated by explicit Euler
at the bus cycle. Each cycle the law reads d̂_k from this cycle's velocity, then steps
the observer. Default gains: Table I (:data:`~controller.laws.gains.RIDC_PAPER`).
"""

from __future__ import annotations

import numpy as np

from controller.law import ControlInput
from controller.laws.delayed_torque import DelayedTorque
from controller.laws.disturbance_observer import DisturbanceObserver
from controller.laws.gains import RidcGains, choose_gains
from controller.laws.velocity import BackwardDifference
from controller.model import DynamicsModel


class Ridc:
    """IDC plus a disturbance observer, with encoder-difference velocity."""

    name = "ridc"

    def __init__(
        self,
        gains: RidcGains | None = None,
        preset: str = "default",
        velocity_cutoff_hz: float | None = None,
    ) -> None:
        """``gains`` or a ``preset`` ("paper", "stable", "default": all the paper's);
        ``velocity_cutoff_hz`` low-pass filters the velocity (None: off)."""
        chosen, self.preset = choose_gains(self.name, gains, preset, RidcGains)
        assert isinstance(chosen, RidcGains)
        self.gains: RidcGains = chosen
        """The gains in use."""
        self.requested_preset = preset
        """The preset asked for ("default" unless given)."""
        self._kp = np.asarray(chosen.kp)
        self._kd = np.asarray(chosen.kd)
        self._velocity = BackwardDifference(velocity_cutoff_hz)
        self._observer = DisturbanceObserver(np.asarray(chosen.ld))
        self._torque = DelayedTorque()
        self._model: DynamicsModel | None = None
        self._cycle_s = 0.0
        self._latest: dict[str, np.ndarray] | None = None

    def reset(self, model: DynamicsModel, cycle_s: float, position_rad: np.ndarray) -> None:
        self._model = model
        self._cycle_s = cycle_s
        rest = np.zeros_like(np.asarray(position_rad, dtype=float))
        self._velocity.reset(position_rad, cycle_s)
        self._observer.reset(rest)
        self._torque.reset(model, position_rad)
        self._latest = {"velocity_rad_s": rest.copy(), "disturbance_rad_s2": rest.copy()}

    def compute(self, control_input: ControlInput) -> np.ndarray:
        if self._model is None:
            raise RuntimeError("Ridc.compute called before reset")
        q = control_input.measured_position_rad
        reference = control_input.reference
        velocity = self._velocity.update(q)
        mass = self._model.mass_matrix(q)
        drift = self._model.drift(q, velocity)
        disturbance = self._observer.update(
            velocity, self._torque.acting_nm, mass, drift, self._cycle_s
        )
        acceleration = (
            -drift
            - disturbance
            + reference.acceleration_rad_s2
            - self._kp * (q - reference.position_rad)
            - self._kd * (velocity - reference.velocity_rad_s)
        )
        self._latest = {"velocity_rad_s": velocity, "disturbance_rad_s2": disturbance}
        return self._torque.command(mass @ acceleration)

    def estimates(self) -> dict[str, np.ndarray]:
        """Velocity (backward difference) [rad/s] and d̂ [rad/s²] of the latest compute."""
        if self._latest is None:
            raise RuntimeError("Ridc.estimates called before reset")
        return {name: value.copy() for name, value in self._latest.items()}

    def describe(self) -> dict:
        """Configuration for results (JSON-serialisable)."""
        return {
            "law": self.name,
            "preset": self.preset,
            "requested_preset": self.requested_preset,
            "gains": self.gains.as_dict(),
            "velocity": self._velocity.describe(),
            "observer": "disturbance observer, explicit Euler per cycle, previous command",
        }
