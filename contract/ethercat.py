"""EtherCAT application-layer vocabulary (ETG.1000.6) shared by the master and the slaves.

Values are those of the EtherCAT slave controller (ESC) registers: AL Control (0x0120),
AL Status (0x0130) and AL Status Code (0x0134); and the working-counter rule of the LRW
datagram the master uses for the cyclic process data. The slave's state machine that
acts on these lives in :mod:`drive_emulator.application_layer`.
"""

from __future__ import annotations

from enum import IntEnum
from typing import Final


class AlState(IntEnum):
    """EtherCAT state machine (ESM) state, as coded in bits 0..3 of AL Control/Status."""

    INIT = 1
    """No mailbox, no process data; the master configures the sync managers."""
    PRE_OP = 2
    """Mailbox (CoE/SDO) works; no process data."""
    BOOT = 3
    """Bootstrap: firmware download over the FoE mailbox only; entered from INIT only."""
    SAFE_OP = 4
    """Inputs are valid and sent; outputs are received but ignored (kept safe)."""
    OP = 8
    """Inputs and outputs are processed."""


AL_STATUS_ERROR_FLAG: Final = 0x10
"""AL Status bit 4, error indication: the slave refused or left a state; see the code."""
AL_CONTROL_ERROR_ACKNOWLEDGE: Final = 0x10
"""AL Control bit 4, error acknowledge: the master clears the error indication."""
AL_STATE_MASK: Final = 0x0F
"""AL Control/Status bits 0..3: the state."""

# --- AL status codes (register 0x0134), ETG.1000.6 ----------------------------------------
# Only the codes this rig can produce or must recognise; values are the standard's.

AL_STATUS_NO_ERROR: Final = 0x0000
"""No error."""
AL_STATUS_UNSPECIFIED_ERROR: Final = 0x0001
"""Unspecified error."""
AL_STATUS_INVALID_STATE_CHANGE: Final = 0x0011
"""Invalid requested state change: the transition is not one the ESM allows."""
AL_STATUS_UNKNOWN_STATE: Final = 0x0012
"""Unknown requested state: the AL Control value codes no state."""
AL_STATUS_BOOTSTRAP_NOT_SUPPORTED: Final = 0x0013
"""Bootstrap not supported."""
AL_STATUS_INVALID_MAILBOX_CONFIGURATION: Final = 0x0016
"""Invalid mailbox configuration (INIT -> PRE-OP)."""
AL_STATUS_INVALID_SYNC_MANAGER_CONFIGURATION: Final = 0x0017
"""Invalid sync manager configuration (PRE-OP -> SAFE-OP)."""
AL_STATUS_NO_VALID_INPUTS: Final = 0x0018
"""No valid inputs available."""
AL_STATUS_NO_VALID_OUTPUTS: Final = 0x0019
"""No valid outputs: refused SAFE-OP -> OP, no valid process data output received yet."""
AL_STATUS_SYNCHRONIZATION_ERROR: Final = 0x001A
"""Synchronisation error (e.g. Sync0 events missed)."""
AL_STATUS_SYNC_MANAGER_WATCHDOG: Final = 0x001B
"""Sync manager watchdog: no valid outputs for the watchdog time; OP -> SAFE-OP + error."""
AL_STATUS_INVALID_OUTPUT_CONFIGURATION: Final = 0x001D
"""Invalid output configuration (RxPDO mapping or its sync manager)."""
AL_STATUS_INVALID_INPUT_CONFIGURATION: Final = 0x001E
"""Invalid input configuration (TxPDO mapping or its sync manager)."""
AL_STATUS_INVALID_WATCHDOG_CONFIGURATION: Final = 0x001F
"""Invalid watchdog configuration."""
AL_STATUS_INVALID_DC_SYNC_CONFIGURATION: Final = 0x0030
"""Invalid DC SYNC configuration (e.g. a Sync0 cycle time the slave cannot do)."""

# --- Working counter of the LRW (logical read/write) datagram -----------------------------
# Each slave adds to the datagram's working counter: +1 if it had data read from it into
# the frame (its inputs, the TxPDO), +2 if it took data written from the frame (its
# outputs, the RxPDO), so +3 for a slave doing both. A master exchanging all process data
# in one LRW expects 3 per slave; a short count tells it which direction failed.

LRW_WORKING_COUNTER_READ: Final = 1
"""LRW working-counter increment for a successful read (slave inputs into the frame)."""
LRW_WORKING_COUNTER_WRITE: Final = 2
"""LRW working-counter increment for a successful write (frame into slave outputs)."""
