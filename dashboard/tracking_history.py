"""The recent tracking of the run: joint and Cartesian errors, desired and actual flange paths.

Built from the master's decimated telemetry: each message gives the reference and the
measured joint positions; the flange positions are their forward kinematics (the
controller's model, the same as the run's MRMSE_C), the Cartesian error the distance
between the two. Only the last ``window_s`` of bus time is kept, for the plots and the
trails.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from contract.wire import Telemetry

WINDOW_S = 10.0
"""Bus time shown in the plots and the trails [s] (one loop of a case's curve at 1×)."""

MAX_SAMPLES = 2000
"""Samples kept at most (10 s of a 1 kHz rig with every 10th cycle published is 1000)."""


@dataclass(frozen=True)
class TrackingSample:
    """One telemetry message, reduced to what the plots and the trails show."""

    cycle: int
    """Bus cycle k of the message."""
    joint_error_deg: tuple[float, ...]
    """Measured minus reference position, per joint [deg]."""
    desired_flange_m: tuple[float, float, float]
    """Flange position at the reference joint positions, base frame [m]."""
    actual_flange_m: tuple[float, float, float]
    """Flange position at the measured (encoder) joint positions, base frame [m]."""

    @property
    def cartesian_error_mm(self) -> float:
        """Distance between the actual and the desired flange position [mm]."""
        return 1e3 * math.dist(self.actual_flange_m, self.desired_flange_m)


@dataclass(frozen=True)
class TrackingWindow:
    """The kept samples as arrays, oldest first (n samples, J joints)."""

    time_s: np.ndarray
    """Bus time k·T of each sample [s], shape (n,)."""
    joint_error_deg: np.ndarray
    """Measured minus reference [deg], shape (n, J)."""
    cartesian_error_mm: np.ndarray
    """Flange position error [mm], shape (n,)."""
    desired_flange_m: np.ndarray
    """Desired flange path [m], shape (n, 3)."""
    actual_flange_m: np.ndarray
    """Actual flange path [m], shape (n, 3)."""

    @property
    def size(self) -> int:
        """Number of samples n."""
        return len(self.time_s)


class TrackingHistory:
    """A sliding window of :class:`TrackingSample` over bus time."""

    def __init__(
        self,
        flange_position: Callable[[np.ndarray], np.ndarray],
        window_s: float = WINDOW_S,
        max_samples: int = MAX_SAMPLES,
    ) -> None:
        """``flange_position(q [rad]) -> [m]``: the forward kinematics to the flange."""
        self._flange_position = flange_position
        self._window_s = window_s
        self._samples: deque[TrackingSample] = deque(maxlen=max_samples)

    def add(self, message: Telemetry) -> None:
        """Add one message; a cycle lower than the last one means a new master: start over.

        A message repeating the last cycle (an idle master's) adds nothing.
        """
        if self._samples and message.cycle <= self._samples[-1].cycle:
            if message.cycle == self._samples[-1].cycle:
                return
            self._samples.clear()
        reference = np.asarray(message.reference_rad, dtype=float)
        measured = np.asarray(message.measured_rad, dtype=float)
        self._samples.append(
            TrackingSample(
                cycle=message.cycle,
                joint_error_deg=tuple(float(v) for v in np.degrees(measured - reference)),
                desired_flange_m=tuple(float(v) for v in self._flange_position(reference)),
                actual_flange_m=tuple(float(v) for v in self._flange_position(measured)),
            )
        )

    @property
    def latest(self) -> TrackingSample | None:
        """The newest sample (None: none yet)."""
        return self._samples[-1] if self._samples else None

    def window(self, cycle_s: float) -> TrackingWindow:
        """The samples of the last ``window_s`` of bus time, with bus cycle ``cycle_s`` [s]."""
        if self._samples:
            oldest = self._samples[-1].cycle - self._window_s / cycle_s
            while self._samples[0].cycle < oldest:
                self._samples.popleft()
        samples = list(self._samples)
        joints = len(samples[0].joint_error_deg) if samples else 0
        return TrackingWindow(
            time_s=np.array([s.cycle * cycle_s for s in samples], dtype=float),
            joint_error_deg=np.array([s.joint_error_deg for s in samples], dtype=float).reshape(
                len(samples), joints
            ),
            cartesian_error_mm=np.array([s.cartesian_error_mm for s in samples], dtype=float),
            desired_flange_m=np.array([s.desired_flange_m for s in samples], dtype=float).reshape(
                len(samples), 3
            ),
            actual_flange_m=np.array([s.actual_flange_m for s in samples], dtype=float).reshape(
                len(samples), 3
            ),
        )

    def clear(self) -> None:
        self._samples.clear()
