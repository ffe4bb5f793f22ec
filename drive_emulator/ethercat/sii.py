"""The SII EEPROM image of the emulated drive (ETG.2010), as a master reads it.

The image holds the ESC configuration area (with its CRC), the identity (vendor, product,
revision, serial), the standard mailbox configuration and the categories a master looks
at: strings, general (CoE details), FMMU use, sync managers and the PDOs. A master reads
it word by word through registers 0x0502..0x050F (:mod:`~drive_emulator.ethercat.slave_controller`).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Final

from drive_emulator.ethercat.sync_managers import SYNC_MANAGERS
from drive_emulator.pdo_mapping import RECEIVE_PDO, TRANSMIT_PDO, Pdo

CATEGORY_STRINGS: Final = 10
CATEGORY_GENERAL: Final = 30
CATEGORY_FMMU: Final = 40
CATEGORY_SYNC_MANAGER: Final = 41
CATEGORY_TRANSMIT_PDO: Final = 50
CATEGORY_RECEIVE_PDO: Final = 51
CATEGORY_END: Final = 0xFFFF

MAILBOX_PROTOCOL_COE: Final = 0x0004
"""Word 0x1C bit 2: CoE."""
COE_DETAILS: Final = 0x01 | 0x02 | 0x04
"""General category byte 5: SDO (bit 0), SDO information (bit 1) and PDO assignment
(bit 2); no PDO configuration (the mapping is fixed), no complete access."""
FMMU_OUTPUTS, FMMU_INPUTS, FMMU_MAILBOX_STATE = 1, 2, 3
"""FMMU category: the use of each FMMU."""
EEPROM_SIZE_KIBIT: Final = 32
"""Declared EEPROM size (a 4 KiB device; the image is far smaller)."""
PDI_CONTROL: Final = 0x0008
"""Word 0 (loaded into register 0x0140): 8/16-bit asynchronous microcontroller."""


@dataclass(frozen=True)
class Identity:
    """What words 0x08..0x0F and the strings say the slave is."""

    vendor_id: int
    product_code: int
    revision: int
    serial: int
    name: str
    """Device name (string 1), at most 40 characters as SOEM keeps it."""
    group: str = "Servo drives"
    order: str = "XB4-CST"


def build_image(identity: Identity) -> bytes:
    """The whole SII image, words 0x00..end, ending with the end category."""
    configuration = struct.pack("<7H", PDI_CONTROL, 0, 0, 0, 0, 0, 0)
    configuration += struct.pack("<H", crc8(configuration))
    words = bytearray(configuration)
    words += struct.pack(
        "<4I", identity.vendor_id, identity.product_code, identity.revision, identity.serial
    )
    words += bytes(8)  # execution delay, port delays, reserved: 0x10..0x13
    words += bytes(8)  # bootstrap mailbox: 0x14..0x17
    out, into = SYNC_MANAGERS[0], SYNC_MANAGERS[1]
    words += struct.pack(
        "<5H", out.start, out.length, into.start, into.length, MAILBOX_PROTOCOL_COE
    )
    words += bytes(2 * (0x3E - 0x1D))
    words += struct.pack("<2H", EEPROM_SIZE_KIBIT - 1, 1)
    assert len(words) == 0x40 * 2
    strings = [identity.name, identity.group, identity.order]
    words += _category(CATEGORY_STRINGS, _strings(strings))
    words += _category(CATEGORY_GENERAL, _general())
    words += _category(CATEGORY_FMMU, bytes([FMMU_OUTPUTS, FMMU_INPUTS, FMMU_MAILBOX_STATE, 0]))
    words += _category(CATEGORY_SYNC_MANAGER, _sync_managers())
    words += _category(CATEGORY_TRANSMIT_PDO, _pdo(TRANSMIT_PDO))
    words += _category(CATEGORY_RECEIVE_PDO, _pdo(RECEIVE_PDO))
    words += struct.pack("<H", CATEGORY_END)
    return bytes(words)


def crc8(data: bytes) -> int:
    """CRC of the ESC configuration area (words 0..6): polynomial x⁸+x²+x+1, start 0xFF."""
    crc = 0xFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc << 1 ^ 0x07) & 0xFF if crc & 0x80 else crc << 1 & 0xFF
    return crc


def _category(kind: int, data: bytes) -> bytes:
    if len(data) % 2:
        data += b"\0"
    return struct.pack("<2H", kind, len(data) // 2) + data


def _strings(strings: list[str]) -> bytes:
    data = bytearray([len(strings)])
    for text in strings:
        encoded = text.encode("ascii")
        data += bytes([len(encoded)]) + encoded
    return bytes(data)


def _general() -> bytes:
    """Group string 2, image none, order string 3, name string 1; CoE details."""
    general = bytearray(32)
    general[0:4] = bytes([2, 0, 3, 1])
    general[5] = COE_DETAILS
    general[9] = 1  # one CiA 402 axis
    return bytes(general)


def _sync_managers() -> bytes:
    return b"".join(
        struct.pack("<HHBBBB", sm.start, sm.length, sm.control, 0, 1, int(sm.kind))
        for sm in SYNC_MANAGERS
    )


def _pdo(pdo: Pdo) -> bytes:
    """One PDO: index, entry count, sync manager, DC sync, name, flags; entries of 8 bytes."""
    data = struct.pack("<HBBBBH", pdo.index, len(pdo.entries), pdo.sync_manager, 0, 0, 0)
    for entry in pdo.entries:
        data += struct.pack(
            "<HBBBBH", entry.index, entry.subindex, 0, entry.data_type.code, entry.bit_length, 0
        )
    return data
