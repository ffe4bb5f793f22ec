"""Encoder quantisation: what a 17-bit motor encoder behind a gear reports.

Pure functions of the true joint state; the drive calls them at its Sync0 instant.
"""

from __future__ import annotations

INT32_MIN = -(1 << 31)
INT32_MAX = (1 << 31) - 1


def position_counts(position_rad: float, counts_per_rad: float) -> int:
    """Position actual value (0x6064) [counts] for a true joint position [rad].

    Rounds to the nearest count, so the quantisation error is at most half a count,
    and saturates at the int32 range (a real multi-turn encoder would wrap; the arm's
    joint limits keep it far from either end: J6 at 360° is 6.6·10⁶ counts).
    """
    counts = round(position_rad * counts_per_rad)
    return max(INT32_MIN, min(INT32_MAX, counts))


def velocity_counts_per_s(previous_counts: int, counts: int, cycle_s: float) -> int:
    """Velocity actual value (0x606C) [counts/s]: the backward difference over one cycle.

    This is what a drive computes from its own encoder; it is quantised to one count
    per cycle (1000 counts/s at 1 ms).
    """
    velocity = round((counts - previous_counts) / cycle_s)
    return max(INT32_MIN, min(INT32_MAX, velocity))


def latch_position(position_rad: float, velocity_rad_s: float, offset_s: float) -> float:
    """True position at ``offset_s`` after the state's instant [rad].

    The plant reports its state at the cycle boundary k·T; a Sync0 that fires at
    k·T + offset latches the encoder then. The first-order extrapolation errs by
    ½·q̈·offset²: a few counts at the arm's acceleration limits and 0.5 ms, far
    below the tracking errors of interest, and exact at constant velocity.
    """
    return position_rad + velocity_rad_s * offset_s
