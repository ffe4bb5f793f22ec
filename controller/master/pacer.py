"""When the master runs each cycle: at once (lockstep) or on the wall clock (realtime).

The realtime pacer sleeps to :data:`SPIN_S` before the deadline and spins the rest. On
this machine (SCHED_FIFO, 1 kHz, 3,000 wake-ups) a sleep alone woke 36 µs late at the
median (p99 72 µs) at 2 % of a CPU; spinning the last 50 µs woke 0.4 µs late (p99 23 µs)
at 4 %; the last 200 µs, 0.4 µs (p99 1.3 µs) but at 19 % of a CPU, which the rig's other
processes need more than the master needs those 20 µs. The process asks for SCHED_FIFO
before it opens its session (:func:`contract.process.request_realtime_priority`).
"""

from __future__ import annotations

import time

SPIN_S = 50e-6
"""How long before a deadline the pacer stops sleeping and spins [s]."""


class LockstepPacer:
    """Virtual time: never late. As fast as the rig goes, or, with ``cycle_s``, paced to
    the wall clock: cycle k starts no earlier than k·T after the first, so that bus time
    advances at the clock's speed when the rig keeps up (what a user watching the arm
    expects), at its own speed when it cannot. Either way the run's bits are the same:
    lockstep waits for every reply whenever the cycle starts."""

    deadline_s: float | None = None

    def __init__(self, cycle_s: float | None = None) -> None:
        self.cycle_s = cycle_s
        """Bus cycle the pacing follows [s]; None: no pacing."""
        self._t0: float | None = None
        self._first = 0

    def start(self) -> None:
        """Begin the first cycle now."""
        self._t0 = None

    def wait(self, cycle: int) -> int:
        """Wait for cycle ``cycle``'s start; return how late it was [ns] (0 in lockstep)."""
        if self.cycle_s is None:
            return 0
        now = time.perf_counter()
        if self._t0 is None:
            self._t0, self._first = now, cycle
            return 0
        deadline = self._t0 + (cycle - self._first) * self.cycle_s
        if now - deadline > self.cycle_s:
            # Slower than the clock: go on from here rather than rush to catch up.
            self._t0 += now - deadline
        elif deadline > now:
            time.sleep(deadline - now)
        return 0

    def reply_deadline(self) -> float | None:
        """When to stop waiting for the previous cycle's replies (None: until complete)."""
        return None


class RealtimePacer:
    """Wall clock: cycle k starts at t0 + k·T."""

    def __init__(self, cycle_s: float, spin_s: float = SPIN_S, scheduling: str = "default"):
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
