"""One EtherCAT slave controller (ESC), as a master sees it through datagrams.

The ESC is the slave's hardware: 4 KiB of registers and 8 KiB of process data RAM that
datagrams read and write, with what the registers do when they are accessed — station
address, AL control handed to the slave's firmware, the SII EEPROM interface, FMMUs that
map logical addresses onto the memory, sync managers that make mailboxes and process
data buffers of it (full/empty handshakes, blocked accesses that add nothing to the working
counter), the sync manager watchdog and the distributed clock (local time, system time
offset and delay, SYNC0 start and cycle).

What the slave *does* (its AL state machine, mailbox protocols, the drive) is the
firmware's (:class:`Firmware`, :mod:`drive_emulator.ethercat.firmware`). The ESC calls it
when the master writes AL control, completes a mailbox message or a process data buffer.
Everything is deterministic for a given clock: the local time comes from ``clock``.
"""

from __future__ import annotations

import struct
from collections import deque
from collections.abc import Callable
from typing import Final, Protocol

from drive_emulator.ethercat import registers as reg
from drive_emulator.ethercat.frame import (
    AUTO_INCREMENT,
    BROADCAST,
    CONFIGURED_ADDRESS,
    LOGICAL,
    READS,
    WRITES,
    Command,
    Datagram,
)
from drive_emulator.ethercat.sync_managers import (
    ACTIVATE_ENABLE,
    ACTIVATE_REPEAT,
    CONTROL_ECAT_WRITES,
    CONTROL_MAILBOX,
    CONTROL_WATCHDOG,
    PDI_REPEAT_ACKNOWLEDGE,
    STATUS_MAILBOX_FULL,
)

ESC_TYPE: Final = 0x12
"""Register 0x0000: Beckhoff ET1200, the ESC whose resources these are: 3 FMMUs, 4 sync
managers, 1 KiB of process data RAM, 64-bit distributed clocks."""
FMMUS: Final = 3
SYNC_MANAGER_COUNT: Final = 4
RAM_KIB: Final = 1
"""Register 0x0006: process data RAM [KiB], at 0x1000 (the sync managers' buffers fit)."""
FEATURES: Final = 0x000D
"""Register 0x0008, only what is emulated: bit 0 FMMUs byte-oriented (no bit-wise
mapping), bit 2 distributed clocks, bit 3 64-bit DC."""
WATCHDOG_INCREMENT_NS: Final = 40
"""One watchdog divider step [ns] (25 MHz)."""
DEFAULT_WATCHDOG_DIVIDER: Final = 0x09C2
"""Reset value of 0x0400: 100 µs increments."""
DEFAULT_WATCHDOG_TIME: Final = 0x03E8
"""Reset value of 0x0410 and 0x0420: 1000 increments, 100 ms."""
PORT_HOP_NS: Final = 140
"""Time a frame takes through one ESC and its link [ns], for the DC receive times."""
DL_STATUS_THROUGH: Final = 0x5A31
"""DL status of a slave with a downstream neighbour: ports 0 and 1 open, linked,
communicating; ports 2 and 3 closed; PDI operational."""
DL_STATUS_LAST: Final = 0x5611
"""DL status of the last slave: port 0 open and communicating, port 1 closed."""


class Firmware(Protocol):
    """What the ESC hands to the slave's application."""

    def al_control(self, value: int) -> None:
        """The master wrote AL control (register 0x0120)."""

    def al_status(self) -> tuple[int, int]:
        """AL status register (0x0130) and AL status code (0x0134)."""

    def mailbox(self, message: bytes) -> list[bytes]:
        """A complete message in SM0; the replies to place in SM1, in order."""

    def outputs(self, data: bytes) -> None:
        """The master completed the process data outputs buffer (SM2)."""


class SlaveController:
    """The ESC of the slave at bus position ``position`` (1 = nearest the master)."""

    def __init__(
        self,
        position: int,
        last: bool,
        sii: bytes,
        clock: Callable[[], int],
        power_on_ns: int = 0,
    ) -> None:
        """``clock()`` is the segment's time [ns]; the ESC's local time started
        ``power_on_ns`` before the segment's zero."""
        self.position = position
        self.last = last
        self.memory = bytearray(reg.MEMORY_SIZE)
        self.sii = bytearray(sii)
        self._clock = clock
        self._power_on_ns = power_on_ns
        self.firmware: Firmware | None = None
        self._replies: deque[bytes] = deque()
        self._last_reply = b""
        self.outputs_written = 0
        """How many times the master completed the outputs buffer."""
        self._watchdog_trigger_ns = 0
        self.clock_writes = 0
        """Writes to the clock's offset, delay or SYNC0 registers so far: a SYNC0 schedule
        made from them is out of date when this has moved."""
        self.blocked = 0
        """Accesses refused (mailbox full or empty, sync manager off) without a count."""
        struct.pack_into("<BBH", self.memory, reg.TYPE, ESC_TYPE, 0, 0)
        struct.pack_into(
            "<BBBB", self.memory, reg.FMMU_COUNT, FMMUS, SYNC_MANAGER_COUNT, RAM_KIB, 0x0F
        )
        struct.pack_into("<H", self.memory, reg.FEATURES, FEATURES)
        struct.pack_into(
            "<H", self.memory, reg.DL_STATUS, DL_STATUS_LAST if last else DL_STATUS_THROUGH
        )
        struct.pack_into("<H", self.memory, reg.PDI_CONTROL, struct.unpack_from("<H", sii)[0])
        struct.pack_into("<H", self.memory, reg.STATION_ALIAS, struct.unpack_from("<H", sii, 8)[0])
        struct.pack_into("<H", self.memory, reg.WATCHDOG_DIVIDER, DEFAULT_WATCHDOG_DIVIDER)
        struct.pack_into("<H", self.memory, reg.WATCHDOG_TIME_PDI, DEFAULT_WATCHDOG_TIME)
        struct.pack_into("<H", self.memory, reg.WATCHDOG_TIME_PROCESS_DATA, DEFAULT_WATCHDOG_TIME)
        struct.pack_into("<H", self.memory, reg.WATCHDOG_STATUS_PROCESS_DATA, 1)
        struct.pack_into("<H", self.memory, reg.EEPROM_CONTROL, reg.EEPROM_READ_SIZE_8)
        struct.pack_into("<H", self.memory, reg.AL_STATUS, 1)
        self._fmmus: list[tuple[int, int, int, int, tuple[int, int, bool] | None]] = []
        """Active FMMUs: (logical start, length, physical start, type, buffer), decoded
        once per change of their registers, not per frame; ``buffer`` is (number, end,
        master writes) of the process data sync manager that holds the whole window."""
        self._sync_managers: list[tuple[int, int, int, int]] = []
        """Enabled sync managers: (number, start, length, control), likewise."""

    # ---------------------------------------------------------------- addressing

    def process(self, datagram: Datagram) -> None:
        """Process one datagram passing through this slave (it changes in place)."""
        command = datagram.command
        if command in AUTO_INCREMENT:
            addressed = datagram.position == 0
            datagram.position = (datagram.position + 1) & 0xFFFF
        elif command in CONFIGURED_ADDRESS:
            addressed = datagram.position == self.station_address or (
                self.memory[reg.DL_CONTROL_ALIAS] & 1
                and datagram.position == struct.unpack_from("<H", self.memory, reg.STATION_ALIAS)[0]
            )
        elif command in BROADCAST:
            datagram.position = (datagram.position + 1) & 0xFFFF
            self._physical(datagram, command)
            return
        elif command in LOGICAL:
            self._logical(datagram, command)
            return
        else:  # NOP
            return
        if command in (Command.ARMW, Command.FRMW):
            # The addressed slave reads, every other writes what it read.
            self._physical(datagram, Command.APRD if addressed else Command.APWR)
        elif addressed:
            self._physical(datagram, command)

    @property
    def station_address(self) -> int:
        """Configured station address (register 0x0010)."""
        return struct.unpack_from("<H", self.memory, reg.STATION_ADDRESS)[0]

    # ------------------------------------------------------------ physical access

    def _physical(self, datagram: Datagram, command: Command) -> None:
        address, length = datagram.offset, len(datagram.data)
        if address + length > reg.MEMORY_SIZE:
            self.blocked += 1
            return
        reads, writes = command in READS, command in WRITES
        if not self._allowed(address, length, reads, writes):
            self.blocked += 1
            return
        increment = 0
        if reads:
            data = self.read(address, length)
            if command is Command.BRD or command is Command.BRW:
                data = bytes(a | b for a, b in zip(data, datagram.data, strict=True))
            increment += 1
        if writes:
            self.write(address, bytes(datagram.data))
            increment += 2 if reads else 1
        if reads:
            datagram.data[:] = data
        datagram.working_counter = (datagram.working_counter + increment) & 0xFFFF

    # ------------------------------------------------------------- logical access

    def _logical(self, datagram: Datagram, command: Command) -> None:
        start = datagram.logical_address
        end = start + len(datagram.data)
        reads = command is not Command.LWR
        writes = command is not Command.LRD
        read = wrote = False
        data = datagram.data
        memory = self.memory
        for logical, length, physical, kind, buffer in self._fmmus:
            low = logical if logical > start else start
            high = logical + length if logical + length < end else end
            if low >= high:
                continue
            physical_start = physical + (low - logical)
            size = high - low
            frame_start = low - start
            if buffer is not None:
                # A process data buffer: its sync manager, unless the firmware switched
                # it off, takes the bytes; the buffer is complete with its last byte.
                number, buffer_end, direction_writes = buffer
                if memory[reg.SYNC_MANAGER_BASE + 8 * number + 7] & 1:
                    continue
                if kind & 1 and reads and not direction_writes:
                    data[frame_start : frame_start + size] = memory[
                        physical_start : physical_start + size
                    ]
                    read = True
                if kind & 2 and writes and direction_writes:
                    memory[physical_start : physical_start + size] = data[
                        frame_start : frame_start + size
                    ]
                    wrote = True
                    if physical_start <= buffer_end - 1 < physical_start + size:
                        self._outputs_complete(number)
                continue
            if kind & 1 and reads and self._allowed(physical_start, size, True, False):
                data[frame_start : frame_start + size] = self.read(physical_start, size)
                read = True
            if kind & 2 and writes and self._allowed(physical_start, size, False, True):
                self.write(physical_start, bytes(data[frame_start : frame_start + size]))
                wrote = True
        increment = (1 if read else 0) + ((2 if command is Command.LRW else 1) if wrote else 0)
        datagram.working_counter = (datagram.working_counter + increment) & 0xFFFF

    # ------------------------------------------------------------ sync managers

    def sync_manager(self, number: int) -> tuple[int, int, int, int, int]:
        """(start, length, control, status, activate) of SM ``number``."""
        base = reg.SYNC_MANAGER_BASE + number * reg.SYNC_MANAGER_SIZE
        return struct.unpack_from("<HHBBB", self.memory, base)

    def _sync_manager_at(self, address: int, length: int) -> list[int]:
        """Sync managers whose enabled window the access touches."""
        return [
            number
            for number, start, size, _control in self._sync_managers
            if address < start + size and start < address + length
        ]

    def _decode_configuration(self) -> None:
        """Decode the FMMU and sync manager registers after the master wrote them."""
        self._sync_managers = []
        for number in range(SYNC_MANAGER_COUNT):
            start, size, control, _status, activate = self.sync_manager(number)
            if activate & ACTIVATE_ENABLE and size:
                self._sync_managers.append((number, start, size, control))
        self._fmmus = []
        for number in range(FMMUS):
            base = reg.FMMU_BASE + number * reg.FMMU_SIZE
            logical, length, _sb, _eb, physical, _pb, kind, active = struct.unpack_from(
                "<IHBBHBBB", self.memory, base
            )
            if not (active & 1 and length) or physical + length > reg.MEMORY_SIZE:
                continue
            buffer = None
            for sm_number, start, size, control in self._sync_managers:
                inside = start <= physical and physical + length <= start + size
                if inside and control & 0x03 != CONTROL_MAILBOX:
                    buffer = (sm_number, start + size, control & 0x0C == CONTROL_ECAT_WRITES)
            self._fmmus.append((logical, length, physical, kind, buffer))

    def _allowed(self, address: int, length: int, reads: bool, writes: bool) -> bool:
        """Whether the sync managers let this access through (mailbox handshakes, and
        the firmware's switching process data off below SAFE-OP)."""
        if address < reg.REGISTER_SPACE_END:
            return True
        for number in self._sync_manager_at(address, length):
            _start, _size, control, status, _activate = self.sync_manager(number)
            if self._disabled_by_firmware(number):
                return False
            if control & 0x03 == CONTROL_MAILBOX:
                full = bool(status & STATUS_MAILBOX_FULL)
                if control & 0x0C == CONTROL_ECAT_WRITES:
                    if writes and full:
                        return False
                elif reads and not full:
                    return False
        return True

    def _disabled_by_firmware(self, number: int) -> bool:
        """PDI control bit 0 (register 0x0807 + 8n): the slave switched the SM off."""
        return bool(self.memory[reg.SYNC_MANAGER_BASE + number * reg.SYNC_MANAGER_SIZE + 7] & 1)

    def set_disabled_by_firmware(self, number: int, disabled: bool) -> None:
        """The firmware switches a sync manager off (process data below SAFE-OP)."""
        address = reg.SYNC_MANAGER_BASE + number * reg.SYNC_MANAGER_SIZE + 7
        self.memory[address] = (self.memory[address] & ~1) | int(disabled)

    def _set_status(self, number: int, full: bool) -> None:
        address = reg.SYNC_MANAGER_BASE + number * reg.SYNC_MANAGER_SIZE + 5
        if full:
            self.memory[address] |= STATUS_MAILBOX_FULL
        else:
            self.memory[address] &= ~STATUS_MAILBOX_FULL & 0xFF

    def _mailbox_in(self) -> int | None:
        """Number of the enabled mailbox sync manager the slave writes (SM1), if its window
        lies in the memory."""
        for number in range(SYNC_MANAGER_COUNT):
            start, size, control, _status, activate = self.sync_manager(number)
            inside = start + size <= reg.MEMORY_SIZE
            mailbox_in = control & 0x0F == CONTROL_MAILBOX
            if activate & ACTIVATE_ENABLE and size and inside and mailbox_in:
                return number
        return None

    def post(self, message: bytes) -> None:
        """The firmware puts a message in the slave → master mailbox (queued while full)."""
        self._replies.append(message)
        self._deliver()

    def _deliver(self) -> None:
        number = self._mailbox_in()
        if number is None or not self._replies:
            return
        start, size, _control, status, _activate = self.sync_manager(number)
        if status & STATUS_MAILBOX_FULL:
            return
        message = self._replies.popleft()[:size]
        self._last_reply = message
        self.memory[start : start + size] = message.ljust(size, b"\0")
        self._set_status(number, True)

    def clear_mailboxes(self) -> None:
        """Back to INIT: the mailboxes are emptied."""
        self._replies.clear()
        for number in range(SYNC_MANAGER_COUNT):
            self._set_status(number, False)

    # ---------------------------------------------------------------- memory

    def read(self, address: int, length: int) -> bytes:
        """What an ECAT read of ``length`` bytes at ``address`` returns, with its effects."""
        end = address + length
        if address < reg.REGISTER_SPACE_END:
            self._refresh(address, end)
        data = bytes(self.memory[address:end])
        if end > reg.REGISTER_SPACE_END:
            for number in self._sync_manager_at(address, length):
                start, size, control, _status, _activate = self.sync_manager(number)
                mailbox_in = control & 0x0F == CONTROL_MAILBOX
                if mailbox_in and address <= start + size - 1 < end:  # last byte read: empty
                    self._set_status(number, False)
                    self._deliver()
        return data

    def _refresh(self, start: int, end: int) -> None:
        """Registers whose value is the ESC's state at the time of the read."""
        if start < reg.AL_STATUS_CODE + 2 and end > reg.AL_STATUS and self.firmware:
            status, code = self.firmware.al_status()
            struct.pack_into("<HHH", self.memory, reg.AL_STATUS, status, 0, code)
        if start < reg.DC_SYSTEM_TIME + 8 and end > reg.DC_SYSTEM_TIME:
            struct.pack_into("<Q", self.memory, reg.DC_SYSTEM_TIME, self.system_time_ns())

    def write(self, address: int, data: bytes) -> None:
        """An ECAT write of ``data`` at ``address``, with its effects."""
        end = address + len(data)
        if address == reg.DC_SYSTEM_TIME and end <= reg.DC_SYSTEM_TIME + 8:
            self._time_control(address, data)  # the cyclic FRMW's: nothing else changes
            return
        if address >= reg.REGISTER_SPACE_END:
            self.memory[address:end] = data
            self._after_ram_write(address, end)
            return
        kept = [
            (low, bytes(self.memory[low:high]))
            for low, high in _READ_ONLY
            if low < end and address < high
        ]
        old_activate = [self.sync_manager(n)[4] for n in range(SYNC_MANAGER_COUNT)]
        self.memory[address:end] = data
        for low, value in kept:
            self.memory[low : low + len(value)] = value
        if address < reg.SYNC_MANAGER_BASE + SYNC_MANAGER_COUNT * reg.SYNC_MANAGER_SIZE and (
            end > reg.FMMU_BASE
        ):
            self._decode_configuration()
        self._after_register_write(address, end, data, old_activate)
        if end > reg.REGISTER_SPACE_END:
            self._after_ram_write(reg.REGISTER_SPACE_END, end)

    def _after_ram_write(self, address: int, end: int) -> None:
        for number in self._sync_manager_at(address, end - address):
            start, size, control, _status, _activate = self.sync_manager(number)
            if not address <= start + size - 1 < end:
                continue  # the buffer is complete when its last byte is written
            if control & 0x03 == CONTROL_MAILBOX:
                if control & 0x0C == CONTROL_ECAT_WRITES:
                    message = bytes(self.memory[start : start + size])
                    # The firmware takes the message at once: the mailbox is empty again.
                    for reply in self.firmware.mailbox(message) if self.firmware else ():
                        self.post(reply)
            elif control & 0x0C == CONTROL_ECAT_WRITES:
                self._outputs_complete(number)

    def _outputs_complete(self, number: int) -> None:
        """The master wrote the last byte of process data buffer ``number``."""
        start, size, control, _status, _activate = self.sync_manager(number)
        self.outputs_written += 1
        if control & CONTROL_WATCHDOG:
            self._watchdog_trigger_ns = self._clock()
        if self.firmware:
            self.firmware.outputs(bytes(self.memory[start : start + size]))

    def _after_register_write(
        self, address: int, end: int, data: bytes, old_activate: list[int]
    ) -> None:
        def touched(register: int, size: int = 1) -> bool:
            return address < register + size and register < end

        if touched(reg.AL_CONTROL, 2) and self.firmware:
            self.firmware.al_control(struct.unpack_from("<H", self.memory, reg.AL_CONTROL)[0])
        if touched(reg.EEPROM_CONTROL, 2):
            self._eeprom_command()
        if touched(reg.DC_RECEIVE_TIME_PORT0, 4):
            self._latch_receive_times()
        if (
            touched(reg.DC_SYSTEM_TIME_OFFSET, 12)
            or touched(reg.DC_ACTIVATION)
            or touched(reg.DC_SYNC0_START_TIME, 0x18)
        ):
            self.clock_writes += 1
        if touched(reg.DC_SYSTEM_TIME, 8):
            self._time_control(address, data)
        if touched(reg.WATCHDOG_TIME_PROCESS_DATA, 2):
            self._watchdog_trigger_ns = self._clock()
        for number in range(SYNC_MANAGER_COUNT):
            activate_address = reg.SYNC_MANAGER_BASE + number * reg.SYNC_MANAGER_SIZE + 6
            if not touched(activate_address):
                continue
            activate = self.memory[activate_address]
            if old_activate[number] & ACTIVATE_ENABLE and not activate & ACTIVATE_ENABLE:
                self._set_status(number, False)  # switched off: nothing in it any more
            if (activate ^ old_activate[number]) & ACTIVATE_REPEAT:
                self._repeat(number, activate & ACTIVATE_REPEAT)
            if activate & ACTIVATE_ENABLE and not old_activate[number] & ACTIVATE_ENABLE:
                self._deliver()

    def _repeat(self, number: int, requested: int) -> None:
        """Repeat request: place the last mailbox message again, then acknowledge."""
        start, size, control, _status, _activate = self.sync_manager(number)
        inside = start + size <= reg.MEMORY_SIZE
        if control & 0x0F == CONTROL_MAILBOX and self._last_reply and inside:
            self.memory[start : start + size] = self._last_reply.ljust(size, b"\0")
            self._set_status(number, True)
        pdi = reg.SYNC_MANAGER_BASE + number * reg.SYNC_MANAGER_SIZE + 7
        self.memory[pdi] = (self.memory[pdi] & ~PDI_REPEAT_ACKNOWLEDGE & 0xFF) | (
            PDI_REPEAT_ACKNOWLEDGE if requested else 0
        )

    # ------------------------------------------------------------------- EEPROM

    def _eeprom_command(self) -> None:
        """Execute an EEPROM command at once (never busy, as the master's first poll sees)."""
        control, word = struct.unpack_from("<HI", self.memory, reg.EEPROM_CONTROL)
        command = control & reg.EEPROM_COMMAND_MASK
        status = reg.EEPROM_READ_SIZE_8
        if command == reg.EEPROM_COMMAND_READ:
            start = 2 * word
            chunk = bytes(self.sii[start : start + 8]).ljust(8, b"\xff")
            self.memory[reg.EEPROM_DATA : reg.EEPROM_DATA + 8] = chunk
        elif command == reg.EEPROM_COMMAND_WRITE:
            if not control & 1:
                status |= reg.EEPROM_WRITE_ENABLE_ERROR
            elif 2 * word + 2 <= len(self.sii):
                data = self.memory[reg.EEPROM_DATA : reg.EEPROM_DATA + 2]
                self.sii[2 * word : 2 * word + 2] = data
            else:
                status |= reg.EEPROM_ERROR_ACKNOWLEDGE
        elif command not in (0, reg.EEPROM_COMMAND_RELOAD):
            status |= reg.EEPROM_ERROR_ACKNOWLEDGE
        struct.pack_into("<H", self.memory, reg.EEPROM_CONTROL, status)

    # ------------------------------------------------------------ distributed clock

    def local_time_ns(self) -> int:
        """The ESC's own clock [ns] (u64)."""
        return self.local_time_at(self._clock())

    def local_time_at(self, clock_ns: int) -> int:
        """The ESC's own clock [ns] (u64) when the segment's clock reads ``clock_ns``."""
        return (clock_ns + self._power_on_ns) & 0xFFFF_FFFF_FFFF_FFFF

    def system_time_ns(self, local_ns: int | None = None) -> int:
        """System time [ns]: local time + offset (0x0920) − delay (0x0928)."""
        offset = struct.unpack_from("<Q", self.memory, reg.DC_SYSTEM_TIME_OFFSET)[0]
        delay = struct.unpack_from("<I", self.memory, reg.DC_SYSTEM_TIME_DELAY)[0]
        local = self.local_time_ns() if local_ns is None else local_ns
        return (local + offset - delay) & 0xFFFF_FFFF_FFFF_FFFF

    def _latch_receive_times(self) -> None:
        """A write to 0x0900 latches when the frame passed each port."""
        local = self.local_time_ns()
        back = 0 if self.last else local + 2 * PORT_HOP_NS * (7 - self.position)
        struct.pack_into(
            "<IIII",
            self.memory,
            reg.DC_RECEIVE_TIME_PORT0,
            local & 0xFFFFFFFF,
            back & 0xFFFFFFFF,
            0,
            0,
        )
        struct.pack_into("<Q", self.memory, reg.DC_RECEIVE_TIME_PROCESSING_UNIT, local)

    def _time_control(self, address: int, data: bytes) -> None:
        """A write of the system time (the master's drift compensation, FRMW): keep
        the difference; the clock itself does not drift here."""
        if address == reg.DC_SYSTEM_TIME and len(data) >= 4:
            received = struct.unpack_from("<I", data)[0]
            own = self.system_time_ns() & 0xFFFFFFFF
            difference = (received - own) & 0xFFFFFFFF
            struct.pack_into("<I", self.memory, reg.DC_SYSTEM_TIME_DIFFERENCE, difference)

    @property
    def sync0(self) -> tuple[int, int] | None:
        """(start [ns of system time], cycle [ns]) of SYNC0 when it is active, else None."""
        activation = self.memory[reg.DC_ACTIVATION]
        wanted = reg.DC_ACTIVATION_CYCLIC | reg.DC_ACTIVATION_SYNC0
        if activation & wanted != wanted:
            return None
        start = struct.unpack_from("<Q", self.memory, reg.DC_SYNC0_START_TIME)[0]
        cycle = struct.unpack_from("<I", self.memory, reg.DC_SYNC0_CYCLE_TIME)[0]
        # Without a cycle time SYNC0 fires once, at the start: no cyclic operation.
        return (start, cycle) if cycle else None

    # ---------------------------------------------------------------- watchdog

    def watchdog_ns(self) -> int:
        """Sync manager watchdog time [ns]; 0 when disabled."""
        divider = struct.unpack_from("<H", self.memory, reg.WATCHDOG_DIVIDER)[0]
        time = struct.unpack_from("<H", self.memory, reg.WATCHDOG_TIME_PROCESS_DATA)[0]
        return (divider + 2) * WATCHDOG_INCREMENT_NS * time

    def watchdog_expired(self, now_ns: int) -> bool:
        """Whether the SM watchdog ran out (and, the first time, note it in 0x0440/0x0442)."""
        limit = self.watchdog_ns()
        if not limit or now_ns - self._watchdog_trigger_ns <= limit:
            if limit:
                self.memory[reg.WATCHDOG_STATUS_PROCESS_DATA] |= 1
            return False
        if self.memory[reg.WATCHDOG_STATUS_PROCESS_DATA] & 1:
            self.memory[reg.WATCHDOG_STATUS_PROCESS_DATA] &= 0xFE
            self.memory[reg.WATCHDOG_COUNTER_PROCESS_DATA] = (
                self.memory[reg.WATCHDOG_COUNTER_PROCESS_DATA] + 1
            ) & 0xFF
        return True

    def retrigger_watchdog(self) -> None:
        """Start the watchdog afresh (entering a state where it is watched)."""
        self._watchdog_trigger_ns = self._clock()
        self.memory[reg.WATCHDOG_STATUS_PROCESS_DATA] |= 1


_READ_ONLY: Final = (
    (reg.TYPE, reg.STATION_ADDRESS),
    (reg.STATION_ALIAS, reg.STATION_ALIAS + 2),
    (reg.DL_STATUS, reg.DL_STATUS + 2),
    (reg.AL_STATUS, reg.AL_STATUS_CODE + 2),
    (reg.PDI_CONTROL, reg.PDI_CONTROL + 2),
    (reg.WATCHDOG_STATUS_PROCESS_DATA, reg.WATCHDOG_STATUS_PROCESS_DATA + 4),
    (reg.EEPROM_DATA + 2, reg.EEPROM_DATA + 8),
    (reg.DC_RECEIVE_TIME_PORT0, reg.DC_SYSTEM_TIME + 16),
    *(
        (reg.SYNC_MANAGER_BASE + 8 * n + 5, reg.SYNC_MANAGER_BASE + 8 * n + 6)
        for n in range(SYNC_MANAGER_COUNT)
    ),
    *(
        (reg.SYNC_MANAGER_BASE + 8 * n + 7, reg.SYNC_MANAGER_BASE + 8 * n + 8)
        for n in range(SYNC_MANAGER_COUNT)
    ),
)
"""Registers an ECAT write does not change (the ESC's or the PDI's)."""
