"""The slave's EtherCAT application-layer state machine (ESM, ETG.1000.6).

What the ESC and the slave firmware together do with AL Control writes: allowed and
refused state changes, the error indication flag and its acknowledge, the AL status code,
and leaving OP when the sync manager watchdog expires.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Final

from contract.ethercat import (
    AL_STATUS_ERROR_FLAG,
    AL_STATUS_INVALID_STATE_CHANGE,
    AL_STATUS_NO_ERROR,
    AL_STATUS_NO_VALID_OUTPUTS,
    AL_STATUS_UNKNOWN_STATE,
    LRW_WORKING_COUNTER_READ,
    LRW_WORKING_COUNTER_WRITE,
    AlState,
)
from drive_emulator import drive_state as layout
from drive_emulator import sync0
from drive_emulator.drive_state import RowField, StateRows

ALLOWED_TRANSITIONS: Final[frozenset[tuple[AlState, AlState]]] = frozenset(
    {
        (AlState.INIT, AlState.PRE_OP),
        (AlState.PRE_OP, AlState.SAFE_OP),
        (AlState.SAFE_OP, AlState.OP),
        (AlState.OP, AlState.SAFE_OP),
        (AlState.OP, AlState.PRE_OP),
        (AlState.SAFE_OP, AlState.PRE_OP),
        (AlState.PRE_OP, AlState.INIT),
        (AlState.SAFE_OP, AlState.INIT),
        (AlState.OP, AlState.INIT),
        (AlState.INIT, AlState.BOOT),
        (AlState.BOOT, AlState.INIT),
    }
)
"""The ESM's state changes (from, to); requesting the current state is a no-op, any other
pair is refused with AL status code 0x0011."""


class ApplicationLayer:
    """One slave's AL state machine, starting in INIT without error.

    ``outputs_valid`` is set by the slave when it has received a valid process data frame
    recently; SAFE-OP -> OP needs it, and a watchdog expiry clears it. The state lives in
    ``rows`` (:mod:`drive_emulator.drive_state`), its drive's when it has one.
    """

    _state = RowField(layout.AL_STATE, AlState)
    _error = RowField(layout.AL_ERROR, bool)
    _status_code = RowField(layout.AL_STATUS_CODE)
    outputs_valid = RowField(layout.OUTPUTS_VALID, bool)
    """Whether a valid process data frame came since the outputs were last invalid."""

    def __init__(self, rows: StateRows | None = None) -> None:
        """Create the state machine of a slave just powered on."""
        sync0.load()
        self._rows = StateRows() if rows is None else rows
        self._state = AlState.INIT
        self._error = False
        self._status_code = AL_STATUS_NO_ERROR
        self.outputs_valid = False

    @property
    def state(self) -> AlState:
        """Current AL state."""
        return self._state

    @property
    def error(self) -> bool:
        """Error indication flag (AL Status bit 4), set until the master acknowledges."""
        return self._error

    @property
    def status_code(self) -> int:
        """AL status code (0x0134) of the pending error; 0 when the error flag is clear."""
        return self._status_code

    @property
    def al_status_register(self) -> int:
        """AL Status register (0x0130) value: state in bits 0..3, error flag in bit 4."""
        return int(self._state) | (AL_STATUS_ERROR_FLAG if self._error else 0)

    @property
    def processes_outputs(self) -> bool:
        """Whether received outputs (RxPDO) are applied: OP only."""
        return self._state is AlState.OP

    @property
    def sends_inputs(self) -> bool:
        """Whether inputs (TxPDO) are valid and sent: SAFE-OP and OP."""
        return self._state in (AlState.SAFE_OP, AlState.OP)

    @property
    def mailbox_available(self) -> bool:
        """Whether a mailbox is configured: every state but INIT."""
        return self._state is not AlState.INIT

    @property
    def sdo_available(self) -> bool:
        """Whether CoE SDO access works: PRE-OP and above (BOOT's mailbox is FoE only)."""
        return self.mailbox_available and self._state is not AlState.BOOT

    @property
    def working_counter_increment(self) -> int:
        """What this slave adds to the cyclic LRW's working counter.

        Read + write in SAFE-OP and OP (the ESC exchanges the process data in both; in
        SAFE-OP the application ignores the outputs), nothing in states whose process data
        sync managers are disabled.
        """
        if self.sends_inputs:
            return LRW_WORKING_COUNTER_READ + LRW_WORKING_COUNTER_WRITE
        return 0

    def request(
        self,
        requested: AlState | int,
        acknowledge_error: bool = False,
        condition: Callable[[AlState, AlState], int] | None = None,
    ) -> bool:
        """Apply an AL Control write requesting state ``requested``; True if now in it.

        ``acknowledge_error`` (AL Control bit 4) first clears the error flag and status
        code. While the flag stays set, a request for a higher state is ignored (no new
        error); lower or equal states are served. A refused request leaves the state,
        sets the error flag and the status code: 0x0012 for a value coding no state, 0x0011
        for a change the ESM does not allow, 0x0019 for SAFE-OP -> OP without valid outputs.
        ``condition(current, target)`` is the slave's own check of an allowed change (its
        sync manager and clock configuration): the AL status code refusing it, or 0.
        """
        if acknowledge_error:
            self._error = False
            self._status_code = AL_STATUS_NO_ERROR
        try:
            target = AlState(requested)
        except ValueError:
            return self._refuse(AL_STATUS_UNKNOWN_STATE)
        # The ESC register values order INIT < PRE-OP < SAFE-OP < OP, BOOT being reachable
        # from INIT only, so "higher" is a numeric comparison.
        if self._error and target > self._state:
            return False
        if target is self._state:
            return True
        if (self._state, target) not in ALLOWED_TRANSITIONS:
            return self._refuse(AL_STATUS_INVALID_STATE_CHANGE)
        if condition is not None and (code := condition(self._state, target)):
            return self._refuse(code)
        if target is AlState.OP and not self.outputs_valid:
            return self._refuse(AL_STATUS_NO_VALID_OUTPUTS)
        self._state = target
        return True

    def watchdog_expired(self) -> None:
        """The sync manager watchdog expired: OP drops to SAFE-OP with error 0x001B.

        In any state the outputs stop being valid, so OP needs a new valid frame first.
        """
        sync0.al_watchdog_expired(self._rows.integers, self._rows.index)

    def _refuse(self, status_code: int) -> bool:
        """Refuse a request: keep the state, raise the error flag with ``status_code``."""
        self._error = True
        self._status_code = status_code
        return False
