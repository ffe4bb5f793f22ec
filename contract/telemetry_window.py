"""The last second of the master's telemetry, for a live view of a realtime rig.

The master publishes a :class:`~contract.wire.Telemetry` message every few cycles with
its counters so far; what a person watching a realtime run wants is how it goes now: the
share of the recent cycles whose working counter was short, and how late the master woke
in them (of the cycles the telemetry samples). The status line of ``hil up`` and the
dashboard both show these.
"""

from __future__ import annotations

from collections import deque

from contract.wire import Telemetry

DEFAULT_SPAN_S = 1.0
"""How much of the run the window covers [s]."""


class TelemetryWindow:
    """The recent messages of a run, and what they say together."""

    def __init__(self, cycle_s: float, span_s: float = DEFAULT_SPAN_S) -> None:
        self.span_cycles = max(1, round(span_s / cycle_s))
        """The window's length [cycles]."""
        self._messages: deque[tuple[int, int, int]] = deque()

    def add(self, message: Telemetry) -> None:
        """Take the latest message (a message of an earlier cycle restarts the window: a
        new run, or a new master)."""
        entries = self._messages
        if entries and message.cycle < entries[-1][0]:
            entries.clear()
        entries.append((message.cycle, message.wkc_errors, message.lateness_ns))
        while entries[-1][0] - entries[0][0] > self.span_cycles:
            entries.popleft()

    def short_wkc_share(self) -> float | None:
        """Share of the window's cycles with a short working counter (None: too few)."""
        entries = self._messages
        if len(entries) < 2 or entries[-1][0] == entries[0][0]:
            return None
        cycles = entries[-1][0] - entries[0][0]
        return max(0, entries[-1][1] - entries[0][1]) / cycles

    def worst_lateness_us(self) -> float | None:
        """The latest wake-up among the sampled cycles of the window [µs]."""
        if not self._messages:
            return None
        return max(lateness for _, _, lateness in self._messages) / 1e3
