"""The two pacing modes, over one code path (see the README, "Time")."""

from __future__ import annotations

from enum import Enum


class Pacing(str, Enum):
    """How the rig's time advances."""

    LOCKSTEP = "lockstep"
    """Virtual time: every process waits for what it needs for cycle k; seeded draws
    decide jitter and losses, so one seed gives one result, bit for bit."""
    REALTIME = "realtime"
    """Wall clock: the master sends a frame every T; late replies are lost."""
