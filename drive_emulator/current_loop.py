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
from drive_emulator import drive_state as layout
from drive_emulator.drive_state import StateRows
from drive_emulator.sync0 import lagged_cycle, load, loop_torque, ripple

__all__ = ["CurrentLoop", "CurrentLoopConfig", "lagged_cycle", "ripple"]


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


class CurrentLoop:
    """One drive's current loop, with the torque at the end of the last cycle as state (in
    ``rows``, :mod:`drive_emulator.drive_state`: its drive's when it has one; a new loop
    starts from 0)."""

    def __init__(
        self,
        config: CurrentLoopConfig,
        cycle_s: float,
        rated_torque_nm: float,
        rows: StateRows | None = None,
    ) -> None:
        load()
        self.config = config
        self.cycle_s = cycle_s
        self.rated_torque_nm = rated_torque_nm
        self._rows = StateRows() if rows is None else rows
        rows = self._rows
        rows.set(layout.LOOP_IDEAL, int(config.ideal))
        rows.set(layout.LOOP_HAS_LAG, int(config.bandwidth_hz is not None))
        rows.set(layout.RIPPLE_PERIODS, config.ripple_periods_per_motor_revolution)
        rows.set_float(layout.CYCLE_S, cycle_s)
        rows.set_float(layout.TORQUE_CONSTANT_ERROR, config.torque_constant_error)
        rows.set_float(
            layout.LOOP_TIME_CONSTANT_S,
            0.0 if config.bandwidth_hz is None else 1.0 / (2.0 * math.pi * config.bandwidth_hz),
        )
        rows.set_float(layout.RIPPLE_AMPLITUDE_NM, config.ripple_fraction * rated_torque_nm)
        rows.set_float(layout.LOOP_END_NM, 0.0)

    def torque(self, asked_nm: float, motor_angle_rad: float, enabled: bool) -> float:
        """The joint torque made over this cycle (mean) [N·m] for the torque asked; with
        the power stage off (not ``enabled``) there is none, and the loop starts from 0.

        The lag's exact mean over the held cycle (:func:`lagged_cycle`), then the ripple
        at the motor's angle (:func:`ripple`)."""
        rows = self._rows
        return loop_torque(
            rows.integers, rows.floats, rows.index, asked_nm, motor_angle_rad, enabled
        )
