"""The emulated drive's four sync managers: where they sit in the ESC's memory, and how.

One table for the SII image, the ESI file and the firmware's checks of what a master
programmed (a master copies these values from the SII into registers 0x0800..0x081F).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import Final

from drive_emulator.pdo_mapping import RECEIVE_PDO, TRANSMIT_PDO


class SyncManagerType(IntEnum):
    """Use of a sync manager, as the SII's category 41 and object 0x1C00 code it."""

    MAILBOX_OUT = 1
    """Master → slave mailbox (SM0)."""
    MAILBOX_IN = 2
    """Slave → master mailbox (SM1)."""
    OUTPUTS = 3
    """Process data outputs, the RxPDO (SM2)."""
    INPUTS = 4
    """Process data inputs, the TxPDO (SM3)."""


CONTROL_MAILBOX: Final = 0x02
"""Control bits 0..1: mailbox mode (one buffer, full/empty handshake)."""
CONTROL_ECAT_WRITES: Final = 0x04
"""Control bits 2..3 = 01: the master writes, the slave reads."""
CONTROL_WATCHDOG: Final = 0x40
"""Control bit 6: writes to this sync manager retrigger the SM watchdog."""
STATUS_MAILBOX_FULL: Final = 0x08
"""Status bit 3: the mailbox holds a message."""
ACTIVATE_ENABLE: Final = 0x01
"""Activate bit 0: sync manager enabled."""
ACTIVATE_REPEAT: Final = 0x02
"""Activate bit 1: repeat request (the master asks for the last mailbox message again)."""
PDI_REPEAT_ACKNOWLEDGE: Final = 0x02
"""PDI control bit 1: the slave placed the repeated message (mirrors the request)."""


@dataclass(frozen=True)
class SyncManagerSetting:
    """One sync manager as the slave expects a master to program it."""

    number: int
    """Sync manager number (0..3)."""
    start: int
    """Physical start address in the ESC's memory."""
    length: int
    """Length [bytes]."""
    control: int
    """Control byte (register 0x0804 + 8n)."""
    kind: SyncManagerType
    """Use."""


MAILBOX_SIZE: Final = 128
"""Length of each mailbox [bytes]: a 6-byte header and 122 bytes of CoE."""

SYNC_MANAGERS: Final = (
    SyncManagerSetting(0, 0x1000, MAILBOX_SIZE, 0x26, SyncManagerType.MAILBOX_OUT),
    SyncManagerSetting(1, 0x1080, MAILBOX_SIZE, 0x22, SyncManagerType.MAILBOX_IN),
    SyncManagerSetting(2, 0x1100, RECEIVE_PDO.byte_length, 0x64, SyncManagerType.OUTPUTS),
    SyncManagerSetting(3, 0x1180, TRANSMIT_PDO.byte_length, 0x20, SyncManagerType.INPUTS),
)
"""SM0..SM3: the mailboxes and the process data (SM2 retriggers the watchdog)."""
