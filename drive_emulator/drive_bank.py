"""The drives one host runs, cycled together: one call per cycle, one batch each way.

A drive host (:mod:`drive_emulator.process`, one drive or six) and the in-process rig
(:mod:`hil.local_rig`) run every drive they hold at Sync0 of the same cycle, from the
same plant state; the bank does it in one call and hands back the cycle's TxPDOs and
plant commands as the two batches the wire carries
(:class:`~contract.wire.InputBatch`, :class:`~contract.wire.PlantCommandBatch`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from contract.wire import (
    InputBatch,
    PlantCommandBatch,
    RxPdo,
    pack_input_batch,
    pack_input_frame,
    pack_plant_command,
    pack_plant_command_batch,
    trusted_builder,
)
from drive_emulator.drive import Drive, Sync0Buffers, bodies, messages, sync0
from drive_emulator.drive_state import FLOAT_COUNT, INTEGER_COUNT

_new_input_batch = trusted_builder(InputBatch)
_new_command_batch = trusted_builder(PlantCommandBatch)


class DriveBank:
    """Drives cycled together (slave j reads joint j of the plant's state), their state
    in the rows of one pair of arrays (:mod:`drive_emulator.drive_state`): one compiled
    call a cycle runs every drive's Sync0."""

    def __init__(self, drives: Sequence[Drive]) -> None:
        self.drives = list(drives)
        self._joints = [drive.config.slave - 1 for drive in self.drives]
        count = len(self.drives)
        self._integers = np.zeros((count, INTEGER_COUNT), dtype=np.int64)
        self._floats = np.zeros((count, FLOAT_COUNT))
        for index, drive in enumerate(self.drives):
            drive.rows.move(self._integers, self._floats, index)
        self._rows = np.arange(count, dtype=np.int64)
        self._buffers = Sync0Buffers(count)
        self._cycle = 0
        """The cycle of the last :meth:`run`."""

    def run(
        self,
        cycle: int,
        outputs: Sequence[RxPdo] | None,
        positions_rad: Sequence[float],
        velocities_rad_s: Sequence[float],
        age_s: float,
    ) -> None:
        """Run Sync0 of ``cycle`` on every drive: ``outputs`` the frame's RxPDOs, slave 1
        first (None: the frame never came); the plant's joint positions [rad] and
        velocities [rad/s], joint 1 first, taken ``age_s`` before k·T [s]. The replies
        are then :meth:`messages` or :meth:`payloads`."""
        joints = self._joints
        self._cycle = cycle
        sync0(
            self.drives,
            self._integers,
            self._floats,
            self._rows,
            self._buffers,
            cycle,
            [None] * len(joints) if outputs is None else [outputs[joint] for joint in joints],
            [positions_rad[joint] for joint in joints],
            [velocities_rad_s[joint] for joint in joints],
            [age_s] * len(joints),
        )

    def messages(self) -> tuple[InputBatch, PlantCommandBatch]:
        """The last :meth:`run`'s TxPDOs and plant commands as the two batches."""
        inputs, commands = messages(self._buffers, self._cycle)
        return _new_input_batch(self._cycle, tuple(inputs)), _new_command_batch(
            self._cycle, tuple(commands)
        )

    def payloads(self, batch: bool) -> tuple[list[bytes], list[bytes]]:
        """The last :meth:`run`'s TxPDOs and plant commands as the payloads the wire
        carries, without making the messages: one batch each (``batch``) or one message
        per slave."""
        cycle = self._cycle
        inputs, commands = bodies(self._buffers)
        if batch:
            return [pack_input_batch(cycle, inputs)], [pack_plant_command_batch(cycle, commands)]
        return (
            [pack_input_frame(cycle, body) for body in inputs],
            [pack_plant_command(cycle, body) for body in commands],
        )

    def cycle(
        self,
        cycle: int,
        outputs: Sequence[RxPdo] | None,
        positions_rad: Sequence[float],
        velocities_rad_s: Sequence[float],
        age_s: float,
    ) -> tuple[InputBatch, PlantCommandBatch]:
        """:meth:`run`, then its :meth:`messages`."""
        self.run(cycle, outputs, positions_rad, velocities_rad_s, age_s)
        return self.messages()
