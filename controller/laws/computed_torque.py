"""Computed-torque control (inverse dynamics) on the controller's model.

    τ = M(q) (q̈_r − Kp (q − q_r) − Kd (q̇ − q̇_r)) + h(q, q̇)

q̇ is the backward difference of the encoder positions over one cycle, as on a rig
without a velocity sensor. Default gains are the paper's IDC gains (Table I).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from controller.law import ControlInput
from controller.model import DynamicsModel

PAPER_KP = (1000.0, 1000.0, 1000.0, 10000.0, 10000.0, 10000.0)
"""Proportional gains of the paper's IDC [1/s²]."""

PAPER_KD = (40.0, 40.0, 40.0, 50.0, 50.0, 50.0)
"""Derivative gains of the paper's IDC [1/s]."""


class ComputedTorque:
    """Inverse dynamics control with encoder-difference velocity."""

    name = "idc"

    def __init__(self, kp: Sequence[float] = PAPER_KP, kd: Sequence[float] = PAPER_KD) -> None:
        self.kp = np.asarray(kp, dtype=float)
        self.kd = np.asarray(kd, dtype=float)
        if (
            self.kp.shape != (6,)
            or self.kd.shape != (6,)
            or (self.kp < 0).any()
            or (self.kd < 0).any()
        ):
            raise ValueError(f"gains must be 6 values ≥ 0, got kp={kp}, kd={kd}")
        self._model: DynamicsModel | None = None
        self._cycle_s = 1e-3
        self._previous: np.ndarray | None = None

    def reset(self, model: DynamicsModel, cycle_s: float, position_rad: np.ndarray) -> None:
        self._model = model
        self._cycle_s = cycle_s
        self._previous = np.array(position_rad, dtype=float)

    def compute(self, control_input: ControlInput) -> np.ndarray:
        if self._model is None or self._previous is None:
            raise RuntimeError("ComputedTorque.compute called before reset")
        q = control_input.measured_position_rad
        velocity = (q - self._previous) / self._cycle_s
        self._previous = q.copy()
        reference = control_input.reference
        acceleration = (
            reference.acceleration_rad_s2
            - self.kp * (q - reference.position_rad)
            - self.kd * (velocity - reference.velocity_rad_s)
        )
        return self._model.mass_matrix(q) @ acceleration + self._model.bias(q, velocity)
