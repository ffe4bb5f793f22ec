"""Which torque acts on the arm while an observer integrates one cycle (method.md §6a).

The torque a law computes in cycle k acts from the next Sync0 on, so over the interval
[t_k, t_{k+1}) that an observer integrates at cycle k the arm feels the command of the
previous cycle. **[choice of method.md §6a]** The observers are fed that torque: the
law's own previous return value (the drive's clamping is not modelled here).

Before the first command of a run there is no previous one. **[choice]** The run
starts at rest (:meth:`controller.laws.law.ControlLaw.reset`), so the torque taken to act
then is the model's holding torque h(q0, 0) + f_ric(0), the one that keeps the model at
rest; on the rig it stands for the hold phase's last command.
"""

from __future__ import annotations

import numpy as np

from controller.model.dynamics_model import DynamicsModel


class DelayedTorque:
    """The previous command of a law, as the torque acting now [N·m]."""

    def __init__(self) -> None:
        self._acting_nm: np.ndarray | None = None

    def reset(self, model: DynamicsModel, position_rad: np.ndarray) -> None:
        """Take the model's holding torque at ``position_rad`` [rad] as acting now."""
        q = np.asarray(position_rad, dtype=float)
        rest = np.zeros_like(q)
        self._acting_nm = model.bias(q, rest) + model.friction(rest)

    @property
    def acting_nm(self) -> np.ndarray:
        """The torque acting over the current cycle [N·m] (a copy)."""
        if self._acting_nm is None:
            raise RuntimeError("DelayedTorque used before reset")
        return self._acting_nm.copy()

    def command(self, torque_nm: np.ndarray) -> np.ndarray:
        """Remember this cycle's command (it acts over the next cycle); returns it."""
        self._acting_nm = np.array(torque_nm, dtype=float)
        return torque_nm
