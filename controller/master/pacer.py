"""When the master runs each cycle: at once (lockstep) or on the wall clock (realtime).

The realtime pacer sleeps to an absolute deadline minus a margin and spins the rest,
which measured far tighter than sleeping alone on a loaded 2-core machine. The
process asks for SCHED_FIFO before it opens its session
(:func:`contract.process.request_realtime_priority`).
"""

from __future__ import annotations

import time


class LockstepPacer:
    """Virtual time: never waits, never late."""

    deadline_s: float | None = None

    def start(self) -> None:
        """Begin cycle 0 now."""

    def wait(self, cycle: int) -> int:
        """Wait for cycle ``cycle``'s start; return how late it was [ns]."""
        return 0

    def reply_deadline(self) -> float | None:
        """When to stop waiting for the previous cycle's replies (None: until complete)."""
        return None


class RealtimePacer:
    """Wall clock: cycle k starts at t0 + k·T."""

    def __init__(self, cycle_s: float, spin_s: float = 200e-6, scheduling: str = "default"):
        self.cycle_s = cycle_s
        self.spin_s = spin_s
        self.scheduling = scheduling
        """The scheduling policy the process runs under (for results)."""
        self._t0 = 0.0
        self.skipped_deadlines = 0
        """Deadlines given up after stalls longer than a cycle."""

    def start(self) -> None:
        self._t0 = time.perf_counter()

    def wait(self, cycle: int) -> int:
        deadline = self._t0 + cycle * self.cycle_s
        behind = time.perf_counter() - deadline
        if behind > self.cycle_s:
            # Overrun by more than a cycle (a stall): re-phase to the next deadline rather
            # than run the missed cycles back to back, as a real master does.
            skipped = int(behind // self.cycle_s)
            self._t0 += skipped * self.cycle_s
            self.skipped_deadlines += skipped
            deadline += skipped * self.cycle_s
        remaining = deadline - time.perf_counter()
        if remaining > self.spin_s:
            time.sleep(remaining - self.spin_s)
        while time.perf_counter() < deadline:
            pass
        return round((time.perf_counter() - deadline) * 1e9)

    def reply_deadline(self) -> float | None:
        return time.monotonic()
