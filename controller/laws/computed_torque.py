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

from typing import Any, ClassVar

import numpy as np

from controller.laws.gains import IdcGains
from controller.laws.law import ControlInput
from controller.laws.preset_law import PresetLaw
from controller.laws.velocity import BackwardDifference
from controller.model.dynamics_model import DynamicsModel


class ComputedTorque(PresetLaw[IdcGains]):
    """Inverse dynamics control with encoder-difference velocity.

    :meth:`estimates` gives the velocity used in the latest compute [rad/s] (backward
    difference); IDC has no disturbance estimate.
    """

    name = "idc"
    estimate_names: ClassVar[tuple[str, ...]] = ("velocity_rad_s",)

    def __init__(
        self,
        gains: IdcGains | None = None,
        preset: str = "default",
        velocity_cutoff_hz: float | None = None,
    ) -> None:
        """``gains`` or a ``preset`` ("paper", "stable", "default": all the paper's);
        ``velocity_cutoff_hz`` low-pass filters the velocity (None: off)."""
        super().__init__(gains, preset, IdcGains)
        self.kp = np.asarray(self.gains.kp, dtype=float)
        """Kp per joint [1/s²]."""
        self.kd = np.asarray(self.gains.kd, dtype=float)
        """Kd per joint [1/s]."""
        self._velocity = BackwardDifference(velocity_cutoff_hz)

    def reset(self, model: DynamicsModel, cycle_s: float, position_rad: np.ndarray) -> None:
        """Start at rest at ``position_rad`` [rad]."""
        super().reset(model, cycle_s, position_rad)
        self._velocity.reset(position_rad, cycle_s)

    def compute(self, control_input: ControlInput) -> np.ndarray:
        model = self._model_for_compute()
        q = control_input.measured_position_rad
        velocity = self._velocity.update(q)
        self._latest = {"velocity_rad_s": velocity}
        reference = control_input.reference
        acceleration = (
            reference.acceleration_rad_s2
            - self.kp * (q - reference.position_rad)
            - self.kd * (velocity - reference.velocity_rad_s)
        )
        return (
            model.mass_matrix(q) @ acceleration + model.bias(q, velocity) + model.friction(velocity)
        )

    def _describe_law(self) -> dict[str, Any]:
        """How the velocity is obtained."""
        return {"velocity": self._velocity.describe()}
