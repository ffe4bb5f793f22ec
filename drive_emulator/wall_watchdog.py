"""A realtime drive process's frame watchdog on the wall clock, blind to its own stalls.

A drive whose master stops sending frames for longer than its watchdog time faults
(0x8130), as an EtherCAT slave's sync-manager watchdog does. A real drive's watchdog is
hardware and never stops; an emulated drive's process can: a virtual machine paused for
100 ms (cyclictest sees such pauses on these machines) freezes the master and the drives
alike, and a drive that woke first then counted the pause as the master's silence and
faulted, though no frame could have come. So the time during which the drive process
itself did not run — a gap between two of its looks longer than :data:`OWN_STALL_S` —
is not counted as silence.
"""

from __future__ import annotations

OWN_STALL_S = 0.05
"""A gap between two looks longer than this is the drive process's own stall [s] (its
loop looks every 10 ms or sooner)."""


class WallWatchdog:
    """Silence since the last frame [s], less the drive process's own stalls."""

    def __init__(self, now_s: float, own_stall_s: float = OWN_STALL_S) -> None:
        self.own_stall_s = own_stall_s
        self._last_frame_s = now_s
        self._last_look_s = now_s
        self.own_stalls = 0
        """Stalls of the drive process itself not counted as silence."""

    def frame(self, now_s: float) -> None:
        """A frame came at ``now_s`` [s, monotonic]."""
        self._last_frame_s = now_s

    def silent_s(self, now_s: float) -> float:
        """The master's silence at ``now_s`` [s]; called on every look of the loop."""
        gap = now_s - self._last_look_s
        self._last_look_s = now_s
        if gap > self.own_stall_s:
            # The process did not run: neither did the emulated drive's watchdog.
            self._last_frame_s += gap
            self.own_stalls += 1
        return max(0.0, now_s - self._last_frame_s)
