"""IDC, computed-torque control (inverse dynamics) on the controller's model (method.md §4).

    τ = M(x1) (−f(x1, x2) + ẍ_r − Kp z1 − Kd z2)

with z1 = x1 − x_r, z2 = x2 − ẋ_r. Since M(x1)(−f(x1, x2)) = h(x1, x2) + f_ric(x2), it is
evaluated as M(q) (q̈_r − Kp z1 − Kd z2) + h(q, q̇) + f_ric(q̇): the same law without a
linear solve (and, with the nominal model's zero friction, bit for bit the output of
this module before the friction term was added).

q̇ is the backward difference of the encoder positions over one cycle
(:class:`~controller.laws.velocity.BackwardDifference`, unfiltered by default). Default
gains are the paper's (Table I, :data:`~controller.laws.gains.IDC_PAPER`).
"""

from __future__ import annotations

import numpy as np

from controller.law import ControlInput
from controller.laws.gains import IdcGains, choose_gains
from controller.laws.velocity import BackwardDifference
from controller.model import DynamicsModel


class ComputedTorque:
    """Inverse dynamics control with encoder-difference velocity."""

    name = "idc"

    def __init__(
        self,
        gains: IdcGains | None = None,
        preset: str = "default",
        velocity_cutoff_hz: float | None = None,
    ) -> None:
        """``gains`` or a ``preset`` ("paper", "stable", "default": all the paper's);
        ``velocity_cutoff_hz`` low-pass filters the velocity (None: off)."""
        chosen, self.preset = choose_gains(self.name, gains, preset, IdcGains)
        assert isinstance(chosen, IdcGains)
        self.gains: IdcGains = chosen
        """The gains in use."""
        self.requested_preset = preset
        """The preset asked for ("default" unless given)."""
        self.kp = np.asarray(chosen.kp, dtype=float)
        """Kp per joint [1/s²]."""
        self.kd = np.asarray(chosen.kd, dtype=float)
        """Kd per joint [1/s]."""
        self._velocity = BackwardDifference(velocity_cutoff_hz)
        self._model: DynamicsModel | None = None
        self._latest_velocity: np.ndarray | None = None

    def reset(self, model: DynamicsModel, cycle_s: float, position_rad: np.ndarray) -> None:
        self._model = model
        self._velocity.reset(position_rad, cycle_s)
        self._latest_velocity = np.zeros_like(np.asarray(position_rad, dtype=float))

    def compute(self, control_input: ControlInput) -> np.ndarray:
        if self._model is None:
            raise RuntimeError("ComputedTorque.compute called before reset")
        q = control_input.measured_position_rad
        velocity = self._velocity.update(q)
        self._latest_velocity = velocity
        reference = control_input.reference
        acceleration = (
            reference.acceleration_rad_s2
            - self.kp * (q - reference.position_rad)
            - self.kd * (velocity - reference.velocity_rad_s)
        )
        return (
            self._model.mass_matrix(q) @ acceleration
            + self._model.bias(q, velocity)
            + self._model.friction(velocity)
        )

    def estimates(self) -> dict[str, np.ndarray]:
        """The velocity used in the latest :meth:`compute` [rad/s] (backward difference)."""
        if self._latest_velocity is None:
            raise RuntimeError("ComputedTorque.estimates called before reset")
        return {"velocity_rad_s": self._latest_velocity.copy()}

    def describe(self) -> dict:
        """Configuration for results (JSON-serialisable)."""
        return {
            "law": self.name,
            "preset": self.preset,
            "requested_preset": self.requested_preset,
            "gains": self.gains.as_dict(),
            "velocity": self._velocity.describe(),
        }
