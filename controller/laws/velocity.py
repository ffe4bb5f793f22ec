"""Joint velocity from encoder positions, for the baseline laws (method.md §4).

**[choice of method.md §4]** The baselines take the backward difference of the encoder
positions over one bus cycle, q̇_k = (q_k − q_{k−1}) / T, as a rig without a velocity
sensor would; optionally through a first-order low-pass filter (off by default). It is
the cycle's mean velocity, half a cycle behind the latch instant, and carries one
encoder count per cycle of noise (5.9·10⁻⁴ rad/s on joints with a 1:81 gear at 1 ms).
"""

from __future__ import annotations

import math

import numpy as np

from contract.errors import ConfigError


class BackwardDifference:
    """q̇_k = (q_k − q_{k−1}) / T, optionally low-pass filtered; explicit state.

    The filter, when ``cutoff_hz`` is given, is the first-order low pass
    T_f v̇ + v = q̇ with T_f = 1 / (2π f_c), discretised by backward Euler:
    v_k = v_{k−1} + α (q̇_k − v_{k−1}), α = T / (T + T_f).
    """

    def __init__(self, cutoff_hz: float | None = None) -> None:
        if cutoff_hz is not None and not (math.isfinite(cutoff_hz) and cutoff_hz > 0):
            raise ConfigError(f"velocity filter: expected a cutoff > 0 Hz or None, got {cutoff_hz}")
        self.cutoff_hz = cutoff_hz
        """Cut-off frequency of the optional low-pass filter [Hz]; None: no filter."""
        self._cycle_s = 1.0
        self._alpha = 1.0
        self._previous_position: np.ndarray | None = None
        self._velocity: np.ndarray | None = None

    def reset(self, position_rad: np.ndarray, cycle_s: float) -> None:
        """Start at rest at ``position_rad`` [rad]; one update per ``cycle_s`` [s]."""
        if not cycle_s > 0:
            raise ConfigError(f"velocity: expected a cycle > 0 s, got {cycle_s}")
        self._cycle_s = cycle_s
        if self.cutoff_hz is None:
            self._alpha = 1.0
        else:
            time_constant_s = 1.0 / (2.0 * math.pi * self.cutoff_hz)
            self._alpha = cycle_s / (cycle_s + time_constant_s)
        self._previous_position = np.array(position_rad, dtype=float)
        self._velocity = np.zeros_like(self._previous_position)

    def update(self, position_rad: np.ndarray) -> np.ndarray:
        """The velocity at this cycle's positions [rad/s] (a new array)."""
        if self._previous_position is None or self._velocity is None:
            raise RuntimeError("BackwardDifference.update called before reset")
        difference = (position_rad - self._previous_position) / self._cycle_s
        self._previous_position = np.array(position_rad, dtype=float)
        if self.cutoff_hz is None:
            self._velocity = difference
        else:
            self._velocity = self._velocity + self._alpha * (difference - self._velocity)
        return self._velocity.copy()

    def describe(self) -> dict[str, object]:
        """How the velocity is obtained, for results (JSON-serialisable)."""
        return {"method": "backward difference over one cycle", "cutoff_hz": self.cutoff_hz}

    @property
    def velocity_rad_s(self) -> np.ndarray:
        """The latest velocity [rad/s] (zeros right after reset)."""
        if self._velocity is None:
            raise RuntimeError("BackwardDifference used before reset")
        return self._velocity.copy()
