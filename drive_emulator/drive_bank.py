"""The drives one host runs, cycled together: one call per cycle, one batch each way.

A drive host (:mod:`drive_emulator.process`, one drive or six) and the in-process rig
(:mod:`hil.local_rig`) run every drive they hold at Sync0 of the same cycle, from the
same plant state; the bank does it in one call and hands back the cycle's TxPDOs and
plant commands as the two batches the wire carries
(:class:`~contract.wire.InputBatch`, :class:`~contract.wire.PlantCommandBatch`).
"""

from __future__ import annotations

from collections.abc import Sequence

from contract.wire import InputBatch, PlantCommandBatch, RxPdo, trusted_builder
from drive_emulator.drive import Drive

_new_input_batch = trusted_builder(InputBatch)
_new_command_batch = trusted_builder(PlantCommandBatch)


class DriveBank:
    """Drives cycled together (slave j reads joint j of the plant's state)."""

    def __init__(self, drives: Sequence[Drive]) -> None:
        self.drives = list(drives)
        self._joints = [drive.config.slave - 1 for drive in self.drives]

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
        inputs, commands = [], []
        for drive, joint in zip(self.drives, self._joints, strict=True):
            frame, command = drive.cycle_at(
                cycle,
                outputs[joint] if outputs is not None else None,
                positions_rad[joint],
                velocities_rad_s[joint],
                age_s,
            )
            inputs.append(frame)
            commands.append(command)
        return _new_input_batch(cycle, tuple(inputs)), _new_command_batch(cycle, tuple(commands))
