"""EtherCAT frames and datagrams as they travel on Ethernet (EtherType 0x88A4).

A frame is an Ethernet header, a 2-byte EtherCAT header (length of the datagrams in bits
0..10, type 1 in bits 12..15) and datagrams one after another. Each datagram is a 10-byte
header (command, index, address, length with the "more follow" bit 15 and the circulating
bit 14, interrupt), its data and a 2-byte working counter. Slaves change only data,
working counter, the position address of auto-increment and broadcast commands, and
the interrupt field, in place: :class:`Frame` keeps the received bytes and edits them.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from enum import IntEnum
from typing import Final

from contract.errors import WireError

ETHERTYPE: Final = 0x88A4
"""EtherType of EtherCAT."""
VLAN_ETHERTYPE: Final = 0x8100
"""EtherType of an IEEE 802.1Q tag, which may precede EtherCAT's."""
ETHERNET_HEADER_SIZE: Final = 14
ECAT_HEADER_SIZE: Final = 2
DATAGRAM_HEADER_SIZE: Final = 10
WORKING_COUNTER_SIZE: Final = 2
ECAT_TYPE_DATAGRAMS: Final = 1
"""EtherCAT header type of a frame of datagrams (the others are not slave business)."""
MAX_DATAGRAM_DATA: Final = 1486
"""Largest datagram data [bytes] in a 1500-byte payload."""
_LENGTH_MASK: Final = 0x07FF
_CIRCULATING: Final = 1 << 14
_MORE_FOLLOW: Final = 1 << 15
LOCALLY_ADMINISTERED: Final = 0x02
"""Bit an ESC sets in the first source MAC byte of a frame it forwards."""

_DATAGRAM_HEADER = struct.Struct("<BBHHHH")


class FrameError(WireError):
    """A frame does not follow the EtherCAT frame format; it is dropped."""


class Command(IntEnum):
    """Datagram commands (ETG.1000.4)."""

    NOP = 0
    APRD = 1
    APWR = 2
    APRW = 3
    FPRD = 4
    FPWR = 5
    FPRW = 6
    BRD = 7
    BWR = 8
    BRW = 9
    LRD = 10
    LWR = 11
    LRW = 12
    ARMW = 13
    FRMW = 14


AUTO_INCREMENT: Final = frozenset({Command.APRD, Command.APWR, Command.APRW, Command.ARMW})
CONFIGURED_ADDRESS: Final = frozenset({Command.FPRD, Command.FPWR, Command.FPRW, Command.FRMW})
BROADCAST: Final = frozenset({Command.BRD, Command.BWR, Command.BRW})
LOGICAL: Final = frozenset({Command.LRD, Command.LWR, Command.LRW})
READS: Final = frozenset(
    {Command.APRD, Command.FPRD, Command.BRD, Command.LRD, Command.APRW, Command.FPRW}
    | {Command.BRW, Command.LRW}
)
WRITES: Final = frozenset(
    {Command.APWR, Command.FPWR, Command.BWR, Command.LWR, Command.APRW, Command.FPRW}
    | {Command.BRW, Command.LRW}
)


@dataclass
class Datagram:
    """One datagram of a frame, decoded; :meth:`Frame.store` writes it back."""

    command: Command
    """What the slaves do."""
    index: int
    """Master's identifier (0..255), returned unchanged."""
    position: int
    """ADP: auto-increment position or configured station address (u16)."""
    offset: int
    """ADO: register or memory offset (u16)."""
    data: bytearray
    """Data, changed by the slaves."""
    working_counter: int
    """Working counter (u16), incremented by the slaves."""
    start: int
    """Where the datagram's header begins in the frame."""

    @property
    def logical_address(self) -> int:
        """Logical address of LRD, LWR and LRW (u32): ADP low, ADO high."""
        return self.position | self.offset << 16


class Frame:
    """A received EtherCAT frame: its datagrams, and the reply built from the same bytes."""

    def __init__(self, raw: bytes) -> None:
        """Decode ``raw`` (Ethernet header included); raises :class:`FrameError`."""
        if len(raw) < ETHERNET_HEADER_SIZE + ECAT_HEADER_SIZE:
            raise FrameError(f"frame of {len(raw)} bytes is shorter than the headers")
        self.buffer = bytearray(raw)
        header_end = ETHERNET_HEADER_SIZE
        ethertype = struct.unpack_from(">H", raw, 12)[0]
        if ethertype == VLAN_ETHERTYPE:
            ethertype = struct.unpack_from(">H", raw, 16)[0] if len(raw) >= 18 else 0
            header_end += 4
        if ethertype != ETHERTYPE:
            raise FrameError(f"EtherType 0x{ethertype:04X}, expected 0x{ETHERTYPE:04X}")
        if len(raw) < header_end + ECAT_HEADER_SIZE:
            raise FrameError(f"frame of {len(raw)} bytes is shorter than the headers")
        ecat_header = struct.unpack_from("<H", raw, header_end)[0]
        if ecat_header >> 12 != ECAT_TYPE_DATAGRAMS:
            raise FrameError(f"EtherCAT header type {ecat_header >> 12}, expected 1")
        body = header_end + ECAT_HEADER_SIZE
        end = body + (ecat_header & _LENGTH_MASK)
        if end > len(raw):
            raise FrameError(
                f"EtherCAT header says {ecat_header & _LENGTH_MASK} bytes of datagrams, "
                f"the frame has {len(raw) - body}"
            )
        self.datagrams = _datagrams(raw, body, end)

    def store(self, datagram: Datagram) -> None:
        """Write a processed datagram's position, data and working counter back."""
        struct.pack_into("<H", self.buffer, datagram.start + 2, datagram.position)
        data_start = datagram.start + DATAGRAM_HEADER_SIZE
        end = data_start + len(datagram.data)
        self.buffer[data_start:end] = datagram.data
        struct.pack_into("<H", self.buffer, end, datagram.working_counter)

    def reply(self) -> bytes:
        """The frame as the last slave sends it back (source MAC marked as forwarded)."""
        self.buffer[6] |= LOCALLY_ADMINISTERED
        return bytes(self.buffer)


def _datagrams(raw: bytes, start: int, end: int) -> list[Datagram]:
    datagrams = []
    position = start
    while True:
        if position + DATAGRAM_HEADER_SIZE + WORKING_COUNTER_SIZE > end:
            raise FrameError(f"datagram at byte {position} runs past the frame's end ({end})")
        command, index, adp, ado, length_field, _irq = _DATAGRAM_HEADER.unpack_from(raw, position)
        if length_field & _CIRCULATING:
            raise FrameError("circulating frame (C bit set): a frame that went round twice")
        try:
            kind = Command(command)
        except ValueError:
            raise FrameError(f"unknown datagram command {command}") from None
        length = length_field & _LENGTH_MASK
        data_start = position + DATAGRAM_HEADER_SIZE
        data_end = data_start + length
        if data_end + WORKING_COUNTER_SIZE > end:
            raise FrameError(
                f"datagram at byte {position} of {length} bytes runs past the frame's end"
            )
        working_counter = struct.unpack_from("<H", raw, data_end)[0]
        datagrams.append(
            Datagram(
                kind,
                index,
                adp,
                ado,
                bytearray(raw[data_start:data_end]),
                working_counter,
                position,
            )
        )
        position = data_end + WORKING_COUNTER_SIZE
        if not length_field & _MORE_FOLLOW:
            return datagrams


def build_frame(datagrams: list[tuple[Command, int, int, int, bytes]], source_mac: bytes) -> bytes:
    """A master's frame of ``(command, index, ADP, ADO, data)`` datagrams, working counters 0
    (for tests and benchmarks: what SOEM sends)."""
    body = bytearray()
    for number, (command, index, adp, ado, data) in enumerate(datagrams):
        more = _MORE_FOLLOW if number < len(datagrams) - 1 else 0
        body += _DATAGRAM_HEADER.pack(command, index, adp, ado, len(data) | more, 0)
        body += data + b"\0\0"
    header = struct.pack("<H", len(body) | ECAT_TYPE_DATAGRAMS << 12)
    return b"\xff" * 6 + source_mac + struct.pack(">H", ETHERTYPE) + header + bytes(body)
