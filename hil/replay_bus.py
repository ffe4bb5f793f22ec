"""The in-process bus of ``hil replay``: a realtime run's disturbances imposed at their
cycles (:class:`ReplayBus`; :mod:`hil.replay` says what a replay is and reads the
records). Apart from :mod:`hil.replay` so that the ``hil`` command's parser does not load
the plant (PyBullet, the compiled sub-step) to learn ``hil replay``'s options."""

from __future__ import annotations

import copy
import json
from typing import TYPE_CHECKING

from contract.errors import HilError
from contract.fault_request import (
    PLANT,
    FaultRequest,
    Target,
    accepted_reply,
    parse_fault_request,
    refused_reply,
)
from contract.wire import InputFrame, OutputFrame, PlantCommand
from drive_emulator.drive import Drive
from hil.local_rig import LocalBus
from plant.arm import ArmPlant
from plant.command import HOLD, from_wire, held_over

if TYPE_CHECKING:
    from hil.replay import Disturbances

_KEPT_STATES = 256
"""Plant states the replay keeps for drives that latched an old one [cycles]; older
ones are far past the drives' stale-state limit."""


class ReplayBus(LocalBus):
    """The in-process bus with a realtime run's disturbances imposed at their cycles.

    At cycle k, in the order the processes would have met them: each drive whose
    watchdog had fired leaves OP; each drive latches the state its record names (k − age;
    a state older than the drives' stale limit faults it, as in its process); a frame
    recorded absent is a Sync0 without a set-point; the plant integrates with the late
    joints' previous commands (offset 0); a drive that latched the state after k (eight
    processes, its frame late) runs after the plant; the master gets only the replies
    that were there at its deadline.
    """

    def __init__(
        self, drives: list[Drive], arm: ArmPlant, profile: str, disturbances: Disturbances
    ) -> None:
        super().__init__(drives, arm, profile)
        self.disturbances = disturbances
        self._states: dict[int, tuple[list[float], list[float]]] = {
            0: (self._positions, self._velocities)
        }
        self._last_commands = [HOLD] * len(drives)
        self._said_stale: set[int] = set()
        self._injections = [
            (entry["cycle"], entry["target"], parse_fault_request(entry["request"]))
            for entry in disturbances.injections
        ]
        """The recorded injections still to apply, the earliest first."""

    def inject(self, target: Target, request: FaultRequest, timeout_s: float) -> dict:
        """Answer the master's timeline as its process did, without applying: every
        injection the run's processes applied, the timeline's among them, is applied at
        the cycle they applied it (:meth:`send`)."""
        request = parse_fault_request(json.loads(json.dumps(request.to_json())))
        try:
            faults = self.plant_faults if target == PLANT else self.drives[int(target) - 1].injected
            copy.deepcopy(faults).apply(request)  # refused as the process would refuse it
        except HilError as error:
            return refused_reply(str(error))
        return accepted_reply(request, None)

    def _apply_injections(self, cycle: int) -> None:
        """The recorded injections that acted from ``cycle`` (or before: none is lost)."""
        while self._injections and self._injections[0][0] <= cycle:
            _, target, request = self._injections.pop(0)
            if target == PLANT:
                self.plant_faults.apply(request)
            else:
                self.drives[int(target) - 1].injected.apply(request)

    def sync_plant(self, cycle: int, timeout_s: float, profile: str | None = None) -> None:
        super().sync_plant(cycle, timeout_s, profile)
        self._states = {cycle: (self._positions, self._velocities)}

    def send(self, frame: OutputFrame) -> None:
        from drive_emulator.process import STALE_STATE_S, fault_on_stale_state

        cycle = frame.cycle
        self._apply_injections(cycle)
        row = self.disturbances.row(cycle)
        cycle_s = self.arm.cycle_s
        inputs: list[InputFrame | None] = [None] * len(self.drives)
        commands: list[PlantCommand | None] = [None] * len(self.drives)
        after = []

        def run(index: int, age: int, absent: bool) -> None:
            drive = self.drives[index]
            positions, velocities = self._states[cycle - age]
            inputs[index], commands[index] = drive.cycle_at(
                cycle,
                None if absent else frame.outputs[index],
                positions[index],
                velocities[index],
                age * cycle_s,
            )

        d = self.disturbances
        for index, drive in enumerate(self.drives):
            if row is None:
                run(index, 0, False)
                continue
            if d.watchdog[row, index]:
                drive.communication_lost()
            age = int(d.state_age[row, index])
            if age < 0:
                after.append(index)
                continue
            age = min(age, cycle - min(self._states))
            if age * cycle_s > STALE_STATE_S:
                fault_on_stale_state([drive], age, age * cycle_s, self._said_stale)
            run(index, age, bool(d.frame_absent[row, index]))
        joint_commands = [
            held_over(last)
            if command is None or (row is not None and self.disturbances.late[row, index])
            else from_wire(command.torque_nm, command.offset_ns, command.brake_engaged)
            for index, (command, last) in enumerate(zip(commands, self._last_commands, strict=True))
        ]
        self._last_commands = joint_commands
        self._step_plant(cycle, joint_commands)
        self._states[cycle + 1] = (self._positions, self._velocities)
        self._states.pop(cycle + 1 - _KEPT_STATES, None)
        for index in after:
            run(index, -1, bool(d.frame_absent[row, index]))
        replies = {}
        for index, reply in enumerate(inputs):
            if row is None or not d.reply_absent[row, index]:
                replies[reply.slave] = reply
        self._replies = {cycle: replies}
