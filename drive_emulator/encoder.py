"""Encoder quantisation: what a 17-bit motor encoder behind a gear reports.

Pure functions of the true joint state; the drive calls them at its Sync0 instant.
:class:`EncoderConfig` adds what a real encoder does on top: noise of a count or two
(interpolation and electrical noise) and its own latency (the position it reports was
sampled that long before the latch: the encoder's conversion and serial transfer).
"""

from __future__ import annotations

from dataclasses import dataclass

from contract.errors import ConfigError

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


@dataclass(frozen=True)
class EncoderConfig:
    """A real encoder's imperfections (both 0: the ideal encoder, the default)."""

    noise_counts: float = 0.0
    """Standard deviation of a Gaussian noise on each reading [counts]."""
    latency_s: float = 0.0
    """How long before the latch the reported position was sampled [s]."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.noise_counts <= 1000.0:
            raise ConfigError(f"encoder noise must be in [0, 1000] counts, got {self.noise_counts}")
        if not 0.0 <= self.latency_s <= 0.01:
            raise ConfigError(
                f"encoder latency must be in [0, 10] ms, got {self.latency_s * 1e3:g} ms"
            )
