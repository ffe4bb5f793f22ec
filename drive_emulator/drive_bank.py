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

from contract.wire import InputBatch, PlantCommandBatch, RxPdo, trusted_builder
from drive_emulator.drive import Drive, Sync0Buffers, sync0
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

    def cycle(
        self,
        cycle: int,
        outputs: Sequence[RxPdo] | None,
        positions_rad: Sequence[float],
        velocities_rad_s: Sequence[float],
        age_s: float,
    ) -> tuple[InputBatch, PlantCommandBatch]:
        """Run Sync0 of ``cycle`` on every drive: ``outputs`` the frame's RxPDOs, slave 1
        first (None: the frame never came); the plant's joint positions [rad] and
        velocities [rad/s], joint 1 first, taken ``age_s`` before k·T [s]."""
        joints = self._joints
        inputs, commands = sync0(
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
        return _new_input_batch(cycle, tuple(inputs)), _new_command_batch(cycle, tuple(commands))
