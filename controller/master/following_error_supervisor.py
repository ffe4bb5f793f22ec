"""The master's supervision of each joint's following error, cycle by cycle.

A joint trips when its measured position has been outside ``reference ± window`` for
longer than the time-out (:class:`contract.following_error.FollowingErrorWindow`);
coming back inside resets its count, as a drive's 0x6065/0x6066 supervision does. The
supervisor is pure state and arithmetic: the master feeds it the error of every cycle
it tracks (the approach move included) and stops the run on a trip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from contract.following_error import FollowingErrorWindow


@dataclass(frozen=True)
class FollowingErrorTrip:
    """Why the supervision stopped the run."""

    joint: int
    """The joint that tripped (1-based); the one farthest out when several trip at once."""
    error_deg: float
    """Its following error (measured − reference) in the cycle it tripped [deg]."""
    outside_cycles: int
    """Cycles it had been outside its window, that one included."""
    window: FollowingErrorWindow
    """The window it left."""

    def message(self, cycle_s: float) -> str:
        """One line for the run's error and the status line."""
        return (
            f"following error on J{self.joint}: {self.error_deg:+.2f}° outside its "
            f"±{self.window.window_deg[self.joint - 1]:g}° window for "
            f"{self.outside_cycles * cycle_s * 1e3:g} ms (time-out {self.window.time_ms:g} ms)"
        )

    def as_dict(self, cycle: int) -> dict:
        """For ``result.json``: joint, error [deg], the cycle it tripped, the window."""
        return {
            "joint": self.joint,
            "error_deg": self.error_deg,
            "cycle": cycle,
            "outside_cycles": self.outside_cycles,
            **self.window.as_dict(),
        }


class FollowingErrorSupervisor:
    """Counts, per joint, the cycles in a row spent outside the window."""

    def __init__(self, window: FollowingErrorWindow, cycle_s: float) -> None:
        self.window = window
        self._window_rad = np.radians(np.asarray(window.window_deg, dtype=float))
        # Outside for more than the time-out: the cycle that passes it trips (0 ms: the
        # first cycle outside).
        self._trip_after = math.floor(window.time_ms * 1e-3 / cycle_s + 1e-9) + 1
        self._outside = np.zeros(len(window.window_deg), dtype=np.int64)
        self._counting = False
        """Whether some joint's count is above 0 (a flag, not a reduction per cycle)."""

    def reset(self) -> None:
        """Forget the counts (a new run)."""
        self._outside[:] = 0
        self._counting = False

    def update(self, error_rad: np.ndarray) -> FollowingErrorTrip | None:
        """One cycle's following error (measured − reference) [rad], joint 1 first; a
        trip, or None. A non-finite error counts as outside."""
        outside = ~(np.abs(error_rad) <= self._window_rad)
        if not outside.any():
            if self._counting:
                self._outside[:] = 0
                self._counting = False
            return None
        self._outside = np.where(outside, self._outside + 1, 0)
        self._counting = True
        tripped = self._outside >= self._trip_after
        if not tripped.any():
            return None
        excess = np.where(tripped, np.abs(error_rad) / self._window_rad, -1.0)
        excess = np.where(np.isnan(excess), np.inf, excess)
        joint = int(np.argmax(excess))
        return FollowingErrorTrip(
            joint=joint + 1,
            error_deg=float(np.degrees(error_rad[joint])),
            outside_cycles=int(self._outside[joint]),
            window=self.window,
        )
