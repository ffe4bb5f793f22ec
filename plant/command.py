"""What a drive asks of one joint for one cycle (kept free of PyBullet to import)."""

from __future__ import annotations

from typing import NamedTuple


class JointCommand(NamedTuple):
    """What a drive asks of one joint for one cycle (a named tuple: six are made every
    cycle, and a tuple is made for a fraction of a frozen dataclass's cost)."""

    torque_nm: float
    """Motor torque from the switch instant on [N·m]."""
    offset_s: float
    """Switch instant after the cycle's start [s]; clipped to [0, T]."""
    brake_engaged: bool
    """Holding brake closed from the switch instant on."""


HOLD = JointCommand(0.0, 0.0, True)
"""The command of a joint whose drive is silent: no torque, brake closed."""
