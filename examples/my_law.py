"""An example of your own control law, loaded with ``--law my_law:GravityPd``.

Put the directory holding this file on the Python path (``PYTHONPATH=examples``) and
the master imports it. A law is any class with a ``name``, a ``reset`` and a
``compute`` as in :class:`controller.laws.law.ControlLaw`; nothing to inherit.
"""

from __future__ import annotations

import numpy as np


class GravityPd:
    """PD on the joint error plus the model's gravity: τ = g(q) + Kp e + Kd ė."""

    name = "gravity_pd"

    def __init__(
        self,
        kp_nm_per_rad: float = 800.0,
        kd_nm_s_per_rad: float = 40.0,
    ) -> None:
        self.kp = kp_nm_per_rad
        self.kd = kd_nm_s_per_rad
        self._model = None
        self._cycle_s = 1e-3
        self._previous = None

    def reset(self, model, cycle_s: float, position_rad: np.ndarray) -> None:
        self._model = model
        self._cycle_s = cycle_s
        self._previous = np.array(position_rad, dtype=float)

    def compute(self, control_input) -> np.ndarray:
        q = control_input.measured_position_rad
        velocity = (q - self._previous) / self._cycle_s  # no velocity sensor: differences
        self._previous = q.copy()
        reference = control_input.reference
        return (
            self._model.gravity(q)
            + self.kp * (reference.position_rad - q)
            + self.kd * (reference.velocity_rad_s - velocity)
        )
