"""Faults injected into the arm at run time: pushes and payload changes, in plant cycles.

:class:`InjectedPlantFaults` holds what fault-injection requests
(:mod:`contract.fault_request`) asked of the plant; the plant asks it once per cycle, before
integrating, what they do to that cycle (:meth:`InjectedPlantFaults.next_cycle`):

* ``push``: external joint torques [N·m] for its duration; pushes that overlap add up;
* ``payload``: the flange payload changes at the start of the cycle (mass, centre of
  mass; :meth:`plant.arm.ArmPlant.set_payload`); with a duration, the payload the plant
  started with comes back when it ends; a new payload replaces an active one;
* ``clear``: every push ends and the starting payload comes back.

Durations count the plant's cycles, round(duration_s / T) and at least one, from the
first cycle integrated after the request. Nothing here is random, so in lockstep the
same requests taking effect at the same cycles give the same bits.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from contract.arm import JOINT_COUNT
from contract.fault_request import (
    PLANT,
    ClearRequest,
    FaultRequest,
    PayloadRequest,
    PushRequest,
    check_target,
)

if TYPE_CHECKING:  # the arm imports PyBullet, which prints a banner on import
    from plant.arm import ArmPlant, CycleResult, JointCommand


@dataclass(frozen=True)
class Payload:
    """A payload on the flange."""

    mass_kg: float
    """Mass [kg]."""
    offset_m: tuple[float, float, float]
    """Centre of mass in the flange frame [m]."""


@dataclass(frozen=True)
class PlantCycleFaults:
    """What the injected faults do to one plant cycle."""

    external_torques_nm: np.ndarray | None
    """External torque per joint over the cycle [N·m]; None: none."""
    payload: Payload | None
    """Payload to put on the flange before the cycle; None: no change."""


NO_PLANT_FAULTS = PlantCycleFaults(None, None)
"""A cycle without injected faults."""


@dataclass
class _Push:
    request: PushRequest
    """What was asked (for :meth:`InjectedPlantFaults.describe`)."""
    torques_nm: np.ndarray
    """External joint torques [N·m]."""
    cycles_left: int
    """Cycles it still acts in, this one included."""


class InjectedPlantFaults:
    """The faults injected into the arm (see the module docstring)."""

    def __init__(
        self, cycle_s: float, payload_kg: float, payload_offset_m: Sequence[float]
    ) -> None:
        self.cycle_s = cycle_s
        """Plant cycle T [s], to count durations in cycles."""
        self.starting_payload = Payload(float(payload_kg), _triple(payload_offset_m))
        """The payload the plant started with: what ``clear`` and an expiry restore."""
        self.payload = self.starting_payload
        """The payload on the flange, or about to be at the next cycle."""
        self._pushes: list[_Push] = []
        self._payload_cycles_left: int | None = None
        self._payload_change: Payload | None = None
        self._payload_duration_s: float | None = None

    @property
    def active(self) -> bool:
        """Whether a push acts, a payload change waits, or an injected payload stays."""
        return (
            bool(self._pushes)
            or self._payload_change is not None
            or (self.payload != self.starting_payload)
        )

    def describe(self) -> list[str]:
        """The active faults, one text each, as requested (for status, logs, displays).

        The texts change when a fault starts or ends, not as its time runs down, so that
        a change of the list is an event.
        """
        texts = [push.request.describe() for push in self._pushes]
        if self.payload != self.starting_payload:
            offset = ",".join(f"{v:g}" for v in self.payload.offset_m)
            until = (
                "until cleared"
                if self._payload_duration_s is None
                else (f"for {self._payload_duration_s:g} s")
            )
            texts.append(f"payload mass_kg={self.payload.mass_kg:g} offset_m={offset} {until}")
        return texts

    def cycles(self, duration_s: float | None) -> int | None:
        """A duration in plant cycles (at least one); None stays None."""
        return None if duration_s is None else max(1, round(duration_s / self.cycle_s))

    def apply(self, request: FaultRequest) -> None:
        """Take a request from the next cycle on; FaultRequestError if it is not a plant's."""
        check_target(request, PLANT)
        if isinstance(request, ClearRequest):
            self._pushes.clear()
            self._change_payload(self.starting_payload, None)
        elif isinstance(request, PushRequest):
            cycles = self.cycles(request.duration_s)
            assert cycles is not None  # a push's duration is required
            self._pushes.append(_Push(request, np.array(request.torques_nm, dtype=float), cycles))
        elif isinstance(request, PayloadRequest):
            offset = self.payload.offset_m if request.offset_m is None else request.offset_m
            self._change_payload(
                Payload(request.mass_kg, _triple(offset)), self.cycles(request.duration_s)
            )
            self._payload_duration_s = request.duration_s
        else:  # check_target refuses every other kind; this guards a new one forgotten here
            raise TypeError(f"no plant behaviour for {type(request).__name__}")

    def _change_payload(self, payload: Payload, cycles: int | None) -> None:
        if payload != self.payload:
            self._payload_change = payload
            self.payload = payload
        self._payload_cycles_left = cycles

    def next_cycle(self) -> PlantCycleFaults:
        """What the faults do to the next cycle (call once per cycle); counts them down."""
        if not (self._pushes or self._payload_change is not None or self._payload_cycles_left):
            return NO_PLANT_FAULTS
        change, self._payload_change = self._payload_change, None
        torques = None
        if self._pushes:
            torques = np.zeros(JOINT_COUNT)
            for push in self._pushes:
                torques += push.torques_nm
                push.cycles_left -= 1
            self._pushes = [push for push in self._pushes if push.cycles_left > 0]
        if self._payload_cycles_left is not None:
            self._payload_cycles_left -= 1
            if self._payload_cycles_left <= 0:
                # The payload's time is over: the starting one is back from the next cycle.
                self._change_payload(self.starting_payload, None)
        return PlantCycleFaults(torques, change)


def step_with_faults(
    arm: ArmPlant, faults: InjectedPlantFaults, commands: Sequence[JointCommand]
) -> CycleResult:
    """Integrate one cycle of ``arm`` with what the injected faults do to it: the plant
    process and the in-process rig (:mod:`hil.local_rig`) alike."""
    cycle = faults.next_cycle()
    if cycle.payload is not None:
        arm.set_payload(cycle.payload.mass_kg, cycle.payload.offset_m)
    return arm.step(commands, cycle.external_torques_nm)


def _triple(values: Sequence[float]) -> tuple[float, float, float]:
    x, y, z = (float(v) for v in values)
    return (x, y, z)
