"""The drive's process data: which objects its RxPDO and TxPDO carry, in which order.

One table for everything that must agree on it: the PDO mapping objects of the object
dictionary (0x1600, 0x1A00, 0x1C12, 0x1C13), the SII image and the ESI file that describe
the slave, and the EtherCAT segment that packs the sync managers' bytes. Entries are
packed without padding, as a master's PDO mapping expects them.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from functools import cached_property
from typing import Final

from drive_emulator.object_dictionary import DataType


@dataclass(frozen=True)
class PdoEntry:
    """One mapped object."""

    index: int
    """Object index."""
    subindex: int
    """Object subindex."""
    name: str
    """Name as the ESI file shows it."""
    data_type: DataType
    """Type (its size gives the bit length)."""

    @property
    def bit_length(self) -> int:
        """Mapped length [bits]."""
        return 8 * self.data_type.size

    @property
    def mapping_value(self) -> int:
        """The entry as a PDO mapping object holds it: index << 16 | subindex << 8 | bits."""
        return self.index << 16 | self.subindex << 8 | self.bit_length


@dataclass(frozen=True)
class Pdo:
    """One PDO: its mapping object, the sync manager it goes through, its entries."""

    index: int
    """Mapping object (0x1600 receive, 0x1A00 transmit)."""
    name: str
    """Name as the ESI file shows it."""
    sync_manager: int
    """Sync manager it is assigned to (2 outputs, 3 inputs)."""
    entries: tuple[PdoEntry, ...]
    """Mapped objects, in order."""

    @cached_property
    def byte_length(self) -> int:
        """Size in the sync manager [bytes]."""
        return sum(entry.bit_length for entry in self.entries) // 8

    @cached_property
    def layout(self) -> struct.Struct:
        """Packing of the entries, little-endian and unpadded."""
        return struct.Struct("<" + "".join(entry.data_type.value[0] for entry in self.entries))


RECEIVE_PDO: Final = Pdo(
    0x1600,
    "Outputs (CST)",
    2,
    (
        PdoEntry(0x6040, 0, "Controlword", DataType.UNSIGNED16),
        PdoEntry(0x6060, 0, "Modes of operation", DataType.INTEGER8),
        PdoEntry(0x6071, 0, "Target torque", DataType.INTEGER16),
    ),
)
"""Master → drive: 5 bytes."""

TRANSMIT_PDO: Final = Pdo(
    0x1A00,
    "Inputs (CST)",
    3,
    (
        PdoEntry(0x6041, 0, "Statusword", DataType.UNSIGNED16),
        PdoEntry(0x6061, 0, "Modes of operation display", DataType.INTEGER8),
        PdoEntry(0x6064, 0, "Position actual value", DataType.INTEGER32),
        PdoEntry(0x606C, 0, "Velocity actual value", DataType.INTEGER32),
        PdoEntry(0x6077, 0, "Torque actual value", DataType.INTEGER16),
        PdoEntry(0x603F, 0, "Error code", DataType.UNSIGNED16),
    ),
)
"""Drive → master: 15 bytes."""

SYNC_MANAGER_ASSIGNMENT: Final = {2: 0x1C12, 3: 0x1C13}
"""Sync manager → its PDO assignment object."""
