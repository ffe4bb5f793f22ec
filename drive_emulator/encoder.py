"""Encoder quantisation: what a 17-bit motor encoder behind a gear reports.

Pure functions of the true joint state; the drive calls them at its Sync0 instant.
:class:`EncoderConfig` adds what a real encoder does on top: noise of a count or two
(interpolation and electrical noise) and its own latency (the position it reports was
sampled that long before the latch: the encoder's conversion and serial transfer).
"""

from __future__ import annotations

from dataclasses import dataclass

from contract.errors import ConfigError

# Compiled, beside the drives' Sync0 that calls them (numba's cache sees edits per file).
from drive_emulator.sync0 import (
    INT32_MAX,
    INT32_MIN,
    latch_position,
    position_counts,
    velocity_counts_per_s,
)

__all__ = [
    "INT32_MAX",
    "INT32_MIN",
    "EncoderConfig",
    "latch_position",
    "position_counts",
    "velocity_counts_per_s",
]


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
