"""The plant's memory of its true states, for scoring runs after the fact.

The controller never reads the plant's truth while it runs. Reports do: the true
flange position, the true velocity an observer estimates, the true lumped
disturbance. Instead of streaming the truth over the bus every cycle (one more
reception per cycle in every listener), the plant keeps the recent states in a ring
buffer and hands out a window of cycles on request.

One row per cycle c: ``[c, q_1..q_n, q̇_1..q̇_n, τ_1..τ_n]`` where q [rad] and q̇ [rad/s]
are the true state at c·T and τ [N·m] is the motor torque applied over cycle c−1,
averaged over the cycle (that is :class:`contract.wire.PlantState`'s content).
"""

from __future__ import annotations

import io

import numpy as np

from contract.errors import HilError

DEFAULT_CAPACITY_CYCLES = 1 << 18
"""About 262 s at 1 kHz, 38 MB for six joints."""


class HistoryUnavailableError(HilError):
    """The requested cycles are not (or no longer) in the plant's history."""


class StateHistory:
    """Ring buffer of the last ``capacity`` true states, indexed by cycle."""

    def __init__(self, joint_count: int, capacity: int = DEFAULT_CAPACITY_CYCLES) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be ≥ 1 cycle, got {capacity}")
        self.joint_count = joint_count
        self.capacity = capacity
        self._rows = np.full((capacity, 1 + 3 * joint_count), np.nan)
        self._newest = -1

    def record(
        self,
        cycle: int,
        positions_rad: np.ndarray,
        velocities_rad_s: np.ndarray,
        applied_torques_nm: np.ndarray,
    ) -> None:
        """Store the state at the start of ``cycle`` (a re-sync may go back in time)."""
        n = self.joint_count
        row = self._rows[cycle % self.capacity]
        row[0] = cycle
        row[1 : 1 + n] = positions_rad
        row[1 + n : 1 + 2 * n] = velocities_rad_s
        row[1 + 2 * n :] = applied_torques_nm
        self._newest = cycle

    @property
    def newest_cycle(self) -> int:
        """The latest cycle recorded (−1: none yet)."""
        return self._newest

    def window(self, first: int, last: int) -> np.ndarray:
        """Rows of cycles ``first``..``last`` inclusive, shape (last − first + 1, 1 + 3n)."""
        if first > last or first < 0:
            raise HistoryUnavailableError(f"need 0 ≤ first ≤ last, got {first}..{last}")
        if last > self._newest:
            raise HistoryUnavailableError(
                f"cycles up to {last} asked, the plant has reached {self._newest}"
            )
        if last - first + 1 > self.capacity:
            raise HistoryUnavailableError(
                f"{last - first + 1} cycles asked, the plant keeps {self.capacity}"
            )
        cycles = np.arange(first, last + 1)
        rows = self._rows[cycles % self.capacity]
        if not np.array_equal(rows[:, 0], cycles):
            raise HistoryUnavailableError(f"cycles {first}..{last} are no longer in the history")
        return rows.copy()


def encode_window(rows: np.ndarray) -> bytes:
    """A window as ``.npy`` bytes (numpy's documented array format)."""
    buffer = io.BytesIO()
    np.save(buffer, rows, allow_pickle=False)
    return buffer.getvalue()


def decode_window(payload: bytes, joint_count: int) -> np.ndarray:
    """The inverse of :func:`encode_window`, checked for shape."""
    try:
        rows = np.load(io.BytesIO(payload), allow_pickle=False)
    except (ValueError, OSError, EOFError) as error:
        raise HistoryUnavailableError(f"plant history is not a .npy array: {error}") from error
    if rows.ndim != 2 or rows.shape[1] != 1 + 3 * joint_count or rows.dtype != np.float64:
        raise HistoryUnavailableError(
            f"plant history must be float64 of shape (N, {1 + 3 * joint_count}), "
            f"got {rows.dtype} {rows.shape}"
        )
    return rows
