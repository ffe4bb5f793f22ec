"""The latest values of a per-cycle quantity, in a fixed amount of memory.

A master serving ``hil up`` may run one trajectory for hours; its per-cycle timing
figures (execution time, lateness) are kept for the latest :data:`CAPACITY` cycles only,
like the run's trace, and their percentiles cover those.
"""

from __future__ import annotations

import numpy as np

CAPACITY = 1 << 18
"""Values kept: about 262 s at 1 kHz, 2 MB."""


class RecentValues:
    """A ring of the latest ``capacity`` integers (nanoseconds, here)."""

    def __init__(self, capacity: int = CAPACITY) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be ≥ 1, got {capacity}")
        self._values = np.zeros(capacity, dtype=np.int64)
        self._count = 0

    def append(self, value: int) -> None:
        self._values[self._count % len(self._values)] = value
        self._count += 1

    def __len__(self) -> int:
        """Values kept (at most the capacity)."""
        return min(self._count, len(self._values))

    @property
    def total(self) -> int:
        """Values appended since the start, kept or not."""
        return self._count

    def values(self) -> np.ndarray:
        """The kept values (in no particular order: for statistics)."""
        return self._values[: len(self)]
