"""Unit conversions of one slave, from the objects the master reads by SDO.

The master learns a drive's scaling as a real one does: rated torque (0x6076), peak
torque (0x6072), encoder resolution (0x608F) and gear ratio (0x6091).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from contract.errors import BringUpError

INT16_MAX = 32767
"""Largest target torque value (0x6071, int16) [per mille]."""


@dataclass(frozen=True)
class SlaveScaling:
    """How counts and per mille map to joint units for one slave."""

    slave: int
    """Slave number."""
    rated_torque_nm: float
    """Rated torque at the joint [N·m] (0x6076 × gear ratio)."""
    max_torque_per_mille: int
    """Peak torque [per mille of rated] (0x6072)."""
    counts_per_rad: float
    """Encoder counts per joint radian (0x608F, 0x6091)."""

    @classmethod
    def from_objects(
        cls,
        slave: int,
        motor_rated_torque_mnm: int,
        max_torque_per_mille: int,
        encoder_increments: int,
        encoder_motor_revolutions: int,
        gear_motor_revolutions: int,
        gear_shaft_revolutions: int,
    ) -> SlaveScaling:
        """Build from raw object values; refuse values a drive cannot have."""
        values = {
            "0x6076 motor rated torque": motor_rated_torque_mnm,
            "0x6072 max torque": max_torque_per_mille,
            "0x608F:01 encoder increments": encoder_increments,
            "0x608F:02 motor revolutions": encoder_motor_revolutions,
            "0x6091:01 motor revolutions": gear_motor_revolutions,
            "0x6091:02 shaft revolutions": gear_shaft_revolutions,
        }
        for name, value in values.items():
            if value <= 0:
                raise BringUpError(f"slave {slave}: object {name} must be > 0, got {value}")
        if max_torque_per_mille > INT16_MAX:
            # The target torque (0x6071) is an int16: a larger peak could not be commanded.
            raise BringUpError(
                f"slave {slave}: object 0x6072 max torque must be at most {INT16_MAX} per "
                f"mille (0x6071 is an int16), got {max_torque_per_mille}"
            )
        gear = gear_motor_revolutions / gear_shaft_revolutions
        return cls(
            slave=slave,
            rated_torque_nm=motor_rated_torque_mnm * 1e-3 * gear,
            max_torque_per_mille=max_torque_per_mille,
            counts_per_rad=encoder_increments / encoder_motor_revolutions * gear / (2 * math.pi),
        )


@dataclass(frozen=True, eq=False)
class BusScaling:
    """Every slave's scaling as arrays, made once after bring-up: the conversions below
    run every cycle, and building six-element arrays anew each time cost more than them."""

    counts_per_rad: np.ndarray
    """Encoder counts per joint radian, per slave."""
    rated_torque_nm: np.ndarray
    """Rated joint torque [N·m], per slave."""
    max_torque_per_mille: np.ndarray
    """Peak torque [per mille of rated], per slave."""

    @classmethod
    def of(cls, scalings: list[SlaveScaling]) -> BusScaling:
        return cls(
            np.array([s.counts_per_rad for s in scalings]),
            np.array([s.rated_torque_nm for s in scalings]),
            np.array([s.max_torque_per_mille for s in scalings]),
        )


def positions_rad(counts: np.ndarray, bus: BusScaling) -> np.ndarray:
    """Encoder counts → joint positions [rad]."""
    return counts / bus.counts_per_rad


def torques_nm(per_mille: np.ndarray, bus: BusScaling) -> np.ndarray:
    """Torque values (0x6077, per mille of rated) → joint torques [N·m]."""
    return per_mille * bus.rated_torque_nm / 1000.0


def torques_per_mille(torques: np.ndarray, bus: BusScaling) -> list[int]:
    """Joint torques [N·m] → target torque values (0x6071), rounded and clamped to peak."""
    limit = bus.max_torque_per_mille
    # np.clip's arithmetic without its dispatch (the limits are > 0).
    values = np.minimum(np.maximum(np.rint(torques / bus.rated_torque_nm * 1000.0), -limit), limit)
    return values.astype(np.int64).tolist()
