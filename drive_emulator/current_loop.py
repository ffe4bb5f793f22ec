"""What the drive's current loop makes of a torque set-point: lag, ripple, gain error.

A servo drive turns the torque it is asked for into motor current with a current loop
of finite bandwidth (servo drives' current loops close at 1–4 kHz), through a torque
constant known to a few per cent, and the motor adds cogging and ripple at multiples of
its electrical revolution (a few per cent of rated torque). Each effect is a separate
term of :class:`CurrentLoop`; the ideal loop (the default) passes the set-point through
unchanged, bit for bit. Pure functions with dt explicit; the state is the torque at the
end of the last cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from contract.errors import ConfigError


@dataclass(frozen=True)
class CurrentLoopConfig:
    """The drive's current loop and motor (every term off: the ideal drive)."""

    bandwidth_hz: float | None = None
    """−3 dB bandwidth of the current loop, a first-order lag [Hz]; None: no lag."""
    torque_constant_error: float = 0.0
    """Relative error of the torque constant: the torque made is (1 + this) × asked."""
    ripple_fraction: float = 0.0
    """Torque ripple amplitude, a fraction of the joint's rated torque."""
    ripple_periods_per_motor_revolution: int = 24
    """Ripple periods per mechanical motor revolution (e.g. 6 per electrical × 4 pole
    pairs)."""

    def __post_init__(self) -> None:
        if self.bandwidth_hz is not None and not 10.0 <= self.bandwidth_hz <= 1e5:
            raise ConfigError(
                f"current-loop bandwidth must be in [10, 100000] Hz, got {self.bandwidth_hz}"
            )
        if not -0.5 <= self.torque_constant_error <= 0.5:
            raise ConfigError(
                f"torque-constant error must be in [-0.5, 0.5], got {self.torque_constant_error}"
            )
        if not 0.0 <= self.ripple_fraction <= 0.5:
            raise ConfigError(f"torque ripple must be in [0, 0.5], got {self.ripple_fraction}")
        if not 1 <= self.ripple_periods_per_motor_revolution <= 1000:
            raise ConfigError(
                "ripple periods per motor revolution must be in [1, 1000], got "
                f"{self.ripple_periods_per_motor_revolution}"
            )

    @property
    def ideal(self) -> bool:
        """Whether every term is off."""
        return (
            self.bandwidth_hz is None
            and self.torque_constant_error == 0.0
            and self.ripple_fraction == 0.0
        )


def lagged_cycle(
    asked: float, previous_end: float, cycle_s: float, time_constant_s: float
) -> tuple[float, float]:
    """A first-order lag driven by a set-point held over one cycle: (the cycle's mean
    torque, the torque at its end), from the torque at the end of the previous one.

    Exact for a held input: y(t) = u + (y₀ − u)·e^(−t/τ), averaged over [0, T].
    """
    decay = math.exp(-cycle_s / time_constant_s)
    end = asked + (previous_end - asked) * decay
    mean = asked + (previous_end - asked) * (time_constant_s / cycle_s) * (1.0 - decay)
    return mean, end


def ripple(motor_angle_rad: float, amplitude_nm: float, periods_per_revolution: int) -> float:
    """Cogging and ripple torque at a motor angle [N·m]."""
    return amplitude_nm * math.sin(periods_per_revolution * motor_angle_rad)


class CurrentLoop:
    """One drive's current loop, with the torque at the end of the last cycle as state."""

    def __init__(self, config: CurrentLoopConfig, cycle_s: float, rated_torque_nm: float) -> None:
        self.config = config
        self.cycle_s = cycle_s
        self.rated_torque_nm = rated_torque_nm
        self._time_constant_s = (
            None if config.bandwidth_hz is None else 1.0 / (2.0 * math.pi * config.bandwidth_hz)
        )
        self._end_nm = 0.0

    def torque(self, asked_nm: float, motor_angle_rad: float, enabled: bool) -> float:
        """The joint torque made over this cycle (mean) [N·m] for the torque asked; with
        the power stage off (not ``enabled``) there is none, and the loop starts from 0."""
        config = self.config
        if config.ideal:
            return asked_nm
        if not enabled:
            self._end_nm = 0.0
            return 0.0
        made = asked_nm * (1.0 + config.torque_constant_error)
        if self._time_constant_s is not None:
            made, self._end_nm = lagged_cycle(
                made, self._end_nm, self.cycle_s, self._time_constant_s
            )
        else:
            self._end_nm = made
        if config.ripple_fraction:
            made += ripple(
                motor_angle_rad,
                config.ripple_fraction * self.rated_torque_nm,
                config.ripple_periods_per_motor_revolution,
            )
        return made
