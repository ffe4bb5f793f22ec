"""The interface every control law implements, the four of the paper and yours.

Each bus cycle the master hands a law a :class:`ControlInput` (the time, the
reference with its first two derivatives, and the joint positions from the encoders)
and takes back joint torques [N·m]. A law gets the controller's dynamic model and
the cycle time at :meth:`ControlLaw.reset`, before the first cycle of a run; all its
state is its own and explicit, so a reset makes a run repeatable.

A law of yours plugs in by module path (``mypkg.mymodule:MyLaw``): a class whose
constructor takes no required arguments and that has ``name``, ``reset`` and
``compute`` as below.

Two methods are optional; the master uses them when a law has them:

* ``estimates() -> dict[str, np.ndarray]``: what the law's observers estimated for the
  latest :meth:`ControlLaw.compute`, by name: ``"velocity_rad_s"`` (q̇ [rad/s]) and
  ``"disturbance_rad_s2"`` (the lumped disturbance d [rad/s²], method.md §1), each
  only if the law has that estimate; recorded per cycle and scored against the truth.
* ``describe() -> dict``: the law's configuration (gain preset, gains, checks),
  JSON-serialisable, recorded in the result.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from controller.model.dynamics_model import DynamicsModel


@dataclass(frozen=True)
class Reference:
    """Where the joints should be, at one instant."""

    position_rad: np.ndarray
    """q_r [rad]."""
    velocity_rad_s: np.ndarray
    """q̇_r [rad/s]."""
    acceleration_rad_s2: np.ndarray
    """q̈_r [rad/s²]."""


@dataclass(frozen=True)
class ControlInput:
    """What a law receives each cycle."""

    time_s: float
    """Time along the reference [s] (0 at the start of the run)."""
    reference: Reference
    """The reference at ``time_s``."""
    measured_position_rad: np.ndarray
    """Joint positions from the encoders, latched at ``time_s`` [rad]."""


@runtime_checkable
class ControlLaw(Protocol):
    """A motion controller run once per bus cycle inside the master."""

    name: str
    """Short name for results, e.g. "idc"."""

    def reset(self, model: DynamicsModel, cycle_s: float, position_rad: np.ndarray) -> None:
        """Forget all state; the run starts at ``position_rad`` [rad] at rest."""
        ...

    def compute(self, control_input: ControlInput) -> np.ndarray:
        """Joint torques to apply from the next Sync0 on [N·m]."""
        ...
