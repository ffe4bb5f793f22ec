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


def from_wire(torque_nm: float, offset_ns: int, brake_engaged: bool) -> JointCommand:
    """A drive's plant command (:class:`contract.wire.PlantCommand`'s values) for the arm."""
    return JointCommand(torque_nm, offset_ns * 1e-9, brake_engaged)


def held_over(previous: JointCommand) -> JointCommand:
    """The command of a joint whose own came too late for its cycle (realtime): the
    previous torque and brake go on, from the start of the cycle."""
    return JointCommand(previous.torque_nm, 0.0, previous.brake_engaged)
