"""A drive's cyclic state as one row of integers and one of floats.

The drive (:mod:`drive_emulator.drive`), its power state machine and its application
layer keep what changes from cycle to cycle here rather than in attributes, so that the
drives a host runs are cycled by one compiled call over the rows of two arrays
(:mod:`drive_emulator.sync0`): a drive's Sync0 is some sixty small steps, which cost
4–5 µs a drive as Python and well under one compiled. Everything else (the object
dictionary, the mailbox, the injected faults' bookkeeping, the random draws) stays
Python and reads or writes the rows where it needs to.

A drive starts with rows of its own; a :class:`~drive_emulator.drive_bank.DriveBank`
copies them into its arrays and points each drive at its row there (:meth:`StateRows.move`),
so that the bank and the drive's own methods see one state.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

# Integer row ------------------------------------------------------------------------
WATCHDOG_CYCLES = 0
"""Cycles without a frame after which the watchdog expires (constant)."""
SLAVE = 1
"""Bus position (constant)."""
FAULTS_ON_THE_WIRE = 2
"""1 when frame loss and latency are the transport's (constant)."""
CYCLES_WITHOUT_FRAME = 3
CONTROLWORD = 4
"""0x6040 in force."""
TARGET_TORQUE = 5
"""0x6071 in force [‰]."""
WAS_OP = 6
REQUESTED_MODE = 7
"""0x6060."""
MODE_DISPLAY = 8
"""0x6061."""
TORQUE_ACTUAL = 9
"""0x6077 [‰]."""
COUNTS = 10
"""0x6064 [counts], valid when HAS_COUNTS."""
HAS_COUNTS = 11
VELOCITY = 12
"""0x606C [counts/s]."""
MISSED_SYNC_EVENTS = 13
"""0x1C32:0B."""
MAX_TORQUE = 14
"""0x6072 [‰]."""
POWER_STATE = 15
"""The CiA 402 state (:class:`contract.cia402.PowerState` value)."""
PREVIOUS_CONTROLWORD = 16
"""The controlword of the last step (for bit 7's edge)."""
ERROR_CODE = 17
"""0x603F."""
FAULT_REACTION_STEPS_LEFT = 18
FAULT_REACTION_STEPS = 19
"""Steps a fault reaction lasts (constant)."""
LAST_TRANSITION = 20
"""The last transition's number, −1 for none."""
QUICK_STOP_OPTION = 21
"""0x605A (constant): which of the power state machine's tables applies."""
AL_STATE = 22
"""The ESM state (:class:`contract.ethercat.AlState` value)."""
AL_ERROR = 23
"""AL Status bit 4."""
AL_STATUS_CODE = 24
"""0x0134."""
OUTPUTS_VALID = 25
LOOP_IDEAL = 26
"""1 when the current loop passes the torque through (every term off)."""
LOOP_HAS_LAG = 27
RIPPLE_PERIODS = 28
"""Ripple periods per motor revolution."""
INTEGER_COUNT = 29

# Float row --------------------------------------------------------------------------
COUNTS_PER_RAD = 0
STANDSTILL_COUNTS_S = 1
"""Speed under which a quick stop counts as completed [counts/s]."""
RATED_TORQUE_NM = 2
GEAR_RATIO = 3
CYCLE_S = 4
BUS_LATENCY_S = 5
OUTPUT_LEAD_S = 6
ENCODER_LATENCY_S = 7
TORQUE_CONSTANT_ERROR = 8
LOOP_TIME_CONSTANT_S = 9
RIPPLE_AMPLITUDE_NM = 10
LOOP_END_NM = 11
"""The current loop's torque at the end of the last cycle [N·m]."""
FLOAT_COUNT = 12


class StateRows:
    """Where one drive's state lives: row ``index`` of ``integers`` and ``floats``."""

    def __init__(self) -> None:
        self.integers = np.zeros((1, INTEGER_COUNT), dtype=np.int64)
        """The integer rows (the drive's is row :attr:`index`)."""
        self.floats = np.zeros((1, FLOAT_COUNT))
        """The float rows."""
        self.index = 0
        """The drive's row."""
        self.selection = np.zeros(1, dtype=np.int64)
        """The drive's row as the compiled Sync0 takes which rows to run."""

    def move(self, integers: np.ndarray, floats: np.ndarray, index: int) -> None:
        """Copy the state into row ``index`` of a bank's arrays and live there from now."""
        integers[index] = self.integers[self.index]
        floats[index] = self.floats[self.index]
        self.integers, self.floats, self.index = integers, floats, index
        self.selection = np.array([index], dtype=np.int64)

    def get(self, field: int) -> int:
        """An integer field, as a Python int."""
        return int(self.integers[self.index, field])

    def set(self, field: int, value: int) -> None:
        """Set an integer field."""
        self.integers[self.index, field] = value

    def set_float(self, field: int, value: float) -> None:
        """Set a float field."""
        self.floats[self.index, field] = value


class RowField:
    """An attribute of an object with a ``_rows`` (:class:`StateRows`) that lives in an
    integer field of them, read back through ``kind`` (``bool``, an enum, ``int``)."""

    def __init__(self, field: int, kind: Callable[[int], Any] = int) -> None:
        self.field = field
        self.kind = kind

    def __get__(self, instance: Any, owner: type | None = None) -> Any:
        if instance is None:
            return self
        return self.kind(instance._rows.get(self.field))

    def __set__(self, instance: Any, value: Any) -> None:
        instance._rows.set(self.field, int(value))
