"""Unit conversions of one slave, from the objects the master reads by SDO.

The master learns a drive's scaling as a real one does: rated torque (0x6076), peak
torque (0x6072), encoder resolution (0x608F) and gear ratio (0x6091).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from contract.errors import BringUpError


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
        gear = gear_motor_revolutions / gear_shaft_revolutions
        return cls(
            slave=slave,
            rated_torque_nm=motor_rated_torque_mnm * 1e-3 * gear,
            max_torque_per_mille=max_torque_per_mille,
            counts_per_rad=encoder_increments / encoder_motor_revolutions * gear / (2 * math.pi),
        )


def positions_rad(counts: np.ndarray, scalings: list[SlaveScaling]) -> np.ndarray:
    """Encoder counts → joint positions [rad]."""
    return counts / np.array([s.counts_per_rad for s in scalings])


def torques_per_mille(torques_nm: np.ndarray, scalings: list[SlaveScaling]) -> list[int]:
    """Joint torques [N·m] → target torque values (0x6071), rounded and clamped to peak."""
    rated = np.array([s.rated_torque_nm for s in scalings])
    limit = np.array([s.max_torque_per_mille for s in scalings])
    values = np.clip(np.rint(torques_nm / rated * 1000.0), -limit, limit)
    return [int(v) for v in values]
