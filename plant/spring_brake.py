"""The holding brakes' own timing: spring-applied, released by a coil.

A servo joint's holding brake is closed by springs and opened by a coil. When the drive
drops the coil's voltage (a stop, a fault, a lost bus), the armature needs tens of
milliseconds to travel and the friction lining to bite: the joint coasts meanwhile, with
no motor torque. Opening takes its time too: the drive has the torque on, the brake still
holds. Manufacturers give both times (e.g. for permanent-magnet brakes of servo motors:
engagement 10–50 ms, release 20–100 ms). This layer turns the brake a drive commands into
the brake the joint has, cycle by cycle; with both delays 0 (the ideal default) it is the
identity. The holding torque is the plant's (:attr:`plant.arm.ArmPlant.brake_torque_nm`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from contract.errors import ConfigError
from plant.command import JointCommand

MAX_DELAY_S = 0.5
"""Longest brake delay accepted [s]: beyond any servo brake's datasheet."""


@dataclass(frozen=True)
class BrakeTiming:
    """How long a brake takes to act on a command (both 0: at once, the ideal brake)."""

    engage_delay_s: float = 0.0
    """From the command to close to the brake holding [s]."""
    release_delay_s: float = 0.0
    """From the command to open to the brake free [s]."""

    def __post_init__(self) -> None:
        for name, value in (("engage", self.engage_delay_s), ("release", self.release_delay_s)):
            if not 0.0 <= value <= MAX_DELAY_S:
                raise ConfigError(
                    f"brake {name} delay must be in [0, {MAX_DELAY_S * 1e3:g}] ms, "
                    f"got {value * 1e3:g} ms"
                )

    @property
    def ideal(self) -> bool:
        """Whether the brake acts at once."""
        return self.engage_delay_s == 0.0 and self.release_delay_s == 0.0


class SpringBrakes:
    """Every joint's brake between the drives' commands and the arm, with explicit state.

    A changed command starts the brake moving; it acts once the delay (in whole cycles,
    rounded) has passed, at the command's own switch instant within that cycle. A command
    that changes back before then cancels the move.
    """

    def __init__(self, timing: BrakeTiming, cycle_s: float, joint_count: int) -> None:
        self.timing = timing
        self._engage_cycles = round(timing.engage_delay_s / cycle_s)
        self._release_cycles = round(timing.release_delay_s / cycle_s)
        self._commanded = [True] * joint_count
        self._actual = [True] * joint_count
        self._left = [0] * joint_count

    def reset(self) -> None:
        """Every brake closed and at rest (the arm reset with its brakes on)."""
        count = len(self._actual)
        self._commanded, self._actual, self._left = [True] * count, [True] * count, [0] * count

    @property
    def closed(self) -> list[bool]:
        """Whether each joint's brake holds now."""
        return list(self._actual)

    def apply(self, commands: Sequence[JointCommand]) -> list[JointCommand]:
        """The commands with the brake each joint actually has this cycle."""
        out = []
        for joint, command in enumerate(commands):
            wanted = command.brake_engaged
            if wanted != self._commanded[joint]:
                self._commanded[joint] = wanted
                self._left[joint] = self._engage_cycles if wanted else self._release_cycles
            if self._actual[joint] != wanted:
                if self._left[joint] <= 0:
                    self._actual[joint] = wanted
                else:
                    self._left[joint] -= 1
            actual = self._actual[joint]
            out.append(command if actual == wanted else command._replace(brake_engaged=actual))
        return out
