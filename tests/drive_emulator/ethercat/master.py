"""The master's side of the emulated segment, for the tests of drive_emulator/ethercat.

A :class:`FakeClock` the tests advance by hand (so the local times, the SM watchdog and the
SYNC0 schedule are deterministic), six drives on a :class:`Segment`, and the frames a SOEM
master sends while it configures the slaves (hil/ethercat_frames.py builds the cyclic ones).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from drive_emulator.drive import Drive, DriveConfig
from drive_emulator.ethercat import registers as reg
from drive_emulator.ethercat.frame import Command, Datagram, Frame, build_frame
from drive_emulator.ethercat.segment import Segment
from drive_emulator.ethercat.sync_managers import SYNC_MANAGERS, SyncManagerSetting
from drive_emulator.pdo_mapping import RECEIVE_PDO, TRANSMIT_PDO
from hil.ethercat_frames import FIRST_STATION, MASTER_MAC, send

SLAVES = 6
STATIONS = tuple(FIRST_STATION + number for number in range(SLAVES))
"""Station addresses SOEM gives slaves 1..6."""
MILLISECOND = 1_000_000
"""[ns]"""


class FakeClock:
    """The segment's clock [ns]: it moves only when a test advances it."""

    def __init__(self, now_ns: int = 0) -> None:
        self.now_ns = now_ns

    def __call__(self) -> int:
        return self.now_ns

    def advance(self, ns: int) -> None:
        self.now_ns += ns


def make_segment(clock: FakeClock, cycle_s: float = 1e-3, count: int = SLAVES) -> Segment:
    return Segment(
        [Drive(DriveConfig(slave=number, cycle_s=cycle_s)) for number in range(1, count + 1)],
        clock,
    )


def one(segment: Segment, command: Command, adp: int, ado: int, data: bytes) -> tuple[bytes, int]:
    """One datagram in its own frame: (data, working counter) as it came back."""
    return send(segment, (command, adp, ado, data))[0]


def exchange(segment: Segment, command: Command, adp: int, ado: int, data: bytes) -> Datagram:
    """One datagram through the segment, decoded from the reply (ADP included)."""
    reply = segment.handle(build_frame([(command, 0, adp, ado, data)], MASTER_MAC))
    assert reply is not None
    return Frame(reply).datagrams[0]


def read(segment: Segment, station: int, address: int, length: int) -> tuple[bytes, int]:
    return one(segment, Command.FPRD, station, address, bytes(length))


def write(segment: Segment, station: int, address: int, data: bytes) -> int:
    return one(segment, Command.FPWR, station, address, data)[1]


def broadcast_write(segment: Segment, address: int, data: bytes) -> int:
    return one(segment, Command.BWR, 0, address, data)[1]


def assign_stations(segment: Segment) -> None:
    """APWR 0x0010 = 0x1001 + k to slave k (ADP = −k), as config_init does."""
    for number in range(len(segment.slaves)):
        data = struct.pack("<H", FIRST_STATION + number)
        one(segment, Command.APWR, -number & 0xFFFF, reg.STATION_ADDRESS, data)


def sync_manager_bytes(
    setting: SyncManagerSetting,
    *,
    start: int | None = None,
    length: int | None = None,
    control: int | None = None,
    activate: int = 1,
) -> bytes:
    """The 8 bytes of 0x0800 + 8n for ``setting``, with any field changed."""
    return struct.pack(
        "<HHBBBB",
        setting.start if start is None else start,
        setting.length if length is None else length,
        setting.control if control is None else control,
        0,
        activate,
        0,
    )


def program_mailboxes(segment: Segment, sm0: bytes | None = None, sm1: bytes | None = None) -> None:
    """FPWR 0x0800 16 B = SM0 + SM1 on every slave (as the SII says, unless given)."""
    data = (sm0 or sync_manager_bytes(SYNC_MANAGERS[0])) + (
        sm1 or sync_manager_bytes(SYNC_MANAGERS[1])
    )
    for station in STATIONS[: len(segment.slaves)]:
        write(segment, station, reg.SYNC_MANAGER_BASE, data)


def map_process_data(
    segment: Segment,
    outputs_length: int = RECEIVE_PDO.byte_length,
    inputs_length: int = TRANSMIT_PDO.byte_length,
) -> None:
    """SM2/SM3 and FMMU0/FMMU1 of every slave, as config_map does: all outputs first in
    the logical image, then all inputs."""
    count = len(segment.slaves)
    outputs, inputs = RECEIVE_PDO.byte_length, TRANSMIT_PDO.byte_length
    for number, station in enumerate(STATIONS[:count]):
        data = sync_manager_bytes(SYNC_MANAGERS[2], length=outputs_length)
        data += sync_manager_bytes(SYNC_MANAGERS[3], length=inputs_length)
        write(segment, station, reg.SYNC_MANAGER_BASE + 16, data)
        fmmus = fmmu_bytes(number * outputs, outputs, SYNC_MANAGERS[2].start, 2)
        fmmus += fmmu_bytes(count * outputs + number * inputs, inputs, SYNC_MANAGERS[3].start, 1)
        write(segment, station, reg.FMMU_BASE, fmmus)


def fmmu_bytes(logical: int, length: int, physical: int, kind: int) -> bytes:
    """16 bytes of an active FMMU, bits 0..7."""
    return struct.pack("<IHBBHBBBxxx", logical, length, 0, 7, physical, 0, kind, 1)


def system_time(segment: Segment, station: int) -> int:
    return struct.unpack("<Q", read(segment, station, reg.DC_SYSTEM_TIME, 8)[0])[0]


def activate_sync0(segment: Segment, station: int, start_ns: int, cycle_ns: int) -> None:
    """What ecx_dcsync0 writes: start time, cycle, then activation 0x03."""
    write(segment, station, reg.DC_ACTIVATION, b"\x00")
    write(segment, station, reg.DC_SYNC0_START_TIME, struct.pack("<Q", start_ns))
    write(segment, station, reg.DC_SYNC0_CYCLE_TIME, struct.pack("<I", cycle_ns))
    write(segment, station, reg.DC_ACTIVATION, b"\x03")


def request_state(segment: Segment, value: int) -> None:
    """BWR AL control."""
    broadcast_write(segment, reg.AL_CONTROL, struct.pack("<H", value))


def al_status(segment: Segment, station: int) -> tuple[int, int]:
    """(AL status, AL status code), read as SOEM does: 6 bytes from 0x0130."""
    data, working_counter = read(segment, station, reg.AL_STATUS, 6)
    assert working_counter == 1
    status, _pad, code = struct.unpack("<HHH", data)
    return status, code


# ------------------------------------------------------------------------ mailbox


def coe_request(sdo: bytes, *, service: int = 2, kind: int = 3, counter: int = 1) -> bytes:
    """A mailbox message: header, CoE header of ``service``, then ``sdo``."""
    body = struct.pack("<H", service << 12) + sdo
    return struct.pack("<HHBB", len(body), 0, 0, kind | counter << 4) + body


def upload_request(index: int, subindex: int, command: int = 0x40) -> bytes:
    return coe_request(struct.pack("<BHBI", command, index, subindex, 0))


def download_request(index: int, subindex: int, data: bytes) -> bytes:
    """Expedited download of 1..4 bytes (0x2F, 0x2B, 0x27, 0x23)."""
    command = 0x23 | (4 - len(data)) << 2
    return coe_request(struct.pack("<BHB", command, index, subindex) + data.ljust(4, b"\0"))


@dataclass(frozen=True)
class Reply:
    """A mailbox message from the slave, decoded."""

    length: int
    kind: int
    counter: int
    data: bytes
    """What follows the 6-byte header (``length`` bytes)."""

    @property
    def service(self) -> int:
        return struct.unpack_from("<H", self.data)[0] >> 12

    @property
    def sdo(self) -> bytes:
        return self.data[2:]

    @property
    def command(self) -> int:
        return self.sdo[0]

    @property
    def index(self) -> tuple[int, int]:
        return struct.unpack_from("<HB", self.sdo, 1)

    @property
    def abort_code(self) -> int:
        return struct.unpack_from("<I", self.sdo, 4)[0]


def decode(message: bytes) -> Reply:
    length, _address, _channel, type_counter = struct.unpack_from("<HHBB", message)
    return Reply(length, type_counter & 0x0F, type_counter >> 4 & 0x07, message[6 : 6 + length])


def mailbox_exchange(segment: Segment, station: int, message: bytes) -> Reply | None:
    """Write ``message`` into SM0 (the whole mailbox), then read the whole SM1 (None if it
    was empty)."""
    out, into = SYNC_MANAGERS[0], SYNC_MANAGERS[1]
    assert write(segment, station, out.start, message.ljust(out.length, b"\0")) == 1
    data, working_counter = read(segment, station, into.start, into.length)
    return decode(data) if working_counter == 1 else None
