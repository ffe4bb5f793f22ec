"""The emulated ESC (drive_emulator/ethercat/slave_controller.py), as a master sees it.

Most tests pass frames through the six-slave segment, the way the slaves sit on a bus:
addressing and working counters (wire reference §1), the EEPROM interface (§3), the
mailbox sync managers (§5), the distributed clock (§7) and the SM watchdog (§8). The clock
is a fake one the tests advance.
"""

from __future__ import annotations

import struct

import pytest

from contract.ethercat import AlState
from drive_emulator.ethercat import registers as reg
from drive_emulator.ethercat.frame import Command, Datagram
from drive_emulator.ethercat.segment import POWER_ON_SPREAD_NS, drive_identity
from drive_emulator.ethercat.sii import build_image
from drive_emulator.ethercat.slave_controller import SlaveController
from drive_emulator.ethercat.sync_managers import SYNC_MANAGERS
from drive_emulator.pdo_mapping import RECEIVE_PDO, TRANSMIT_PDO
from hil.ethercat_frames import bring_to_operational, process_data_exchange, set_state
from tests.drive_emulator.ethercat.master import (
    MILLISECOND,
    STATIONS,
    FakeClock,
    al_status,
    broadcast_write,
    decode,
    exchange,
    mailbox_exchange,
    make_segment,
    one,
    program_mailboxes,
    read,
    sync_manager_bytes,
    system_time,
    upload_request,
    write,
)

SM1 = SYNC_MANAGERS[1]
SM0 = SYNC_MANAGERS[0]
SM1_STATUS = reg.SYNC_MANAGER_BASE + 8 + 5  # 0x080D
SM1_ACTIVATE = reg.SYNC_MANAGER_BASE + 8 + 6  # 0x080E
SM1_PDI_CONTROL = reg.SYNC_MANAGER_BASE + 8 + 7  # 0x080F
MAILBOX_FULL = 0x08
EEPROM_BUSY = 0x8000
EEPROM_ERRORS = 0x7800
EEPROM_WRITE_ENABLE_ERROR = 0x4000  # 0x0502 bit 14: write command without write enable
EEPROM_COMMAND_ERROR = 0x2000  # 0x0502 bit 13: missing acknowledge or invalid command
EIGHT_BYTE_READS = 0x0040
DEVICE_TYPE_REPLY_COMMAND = 0x43


@pytest.fixture
def clock() -> FakeClock:
    return FakeClock(5 * MILLISECOND)


@pytest.fixture
def operational(clock):
    segment = make_segment(clock)
    bring_to_operational(segment, None)
    assert all(d.application_layer.state is AlState.OP for d in segment.drives)
    return segment


def u16(data: bytes) -> int:
    return struct.unpack("<H", data[:2])[0]


def u32(data: bytes) -> int:
    return struct.unpack("<I", data[:4])[0]


def u64(data: bytes) -> int:
    return struct.unpack("<Q", data[:8])[0]


def local_time(clock: FakeClock, slave: int) -> int:
    """Slave ``slave``'s local clock: started (6 − slave) power-on spreads before zero."""
    return clock() + (6 - slave) * POWER_ON_SPREAD_NS


# ------------------------------------------------------------- addressing and WKC


def test_broadcast_read_of_the_esc_type_counts_every_slave(clock) -> None:
    segment = make_segment(clock)
    data, working_counter = one(segment, Command.BRD, 0, reg.TYPE, bytes(2))
    assert working_counter == 6
    assert data == b"\x12\x00"  # ET1200


def test_broadcast_increments_the_position_at_every_slave(clock) -> None:
    datagram = exchange(make_segment(clock), Command.BRD, 0, reg.TYPE, bytes(2))
    assert datagram.position == 6


def test_station_addresses_written_by_position_read_back(segment) -> None:
    for station in STATIONS:
        data, working_counter = read(segment, station, reg.STATION_ADDRESS, 2)
        assert working_counter == 1
        assert u16(data) == station


def test_auto_increment_read_of_each_position(segment) -> None:
    for number, station in enumerate(STATIONS):
        datagram = exchange(segment, Command.APRD, -number & 0xFFFF, reg.STATION_ADDRESS, bytes(2))
        assert datagram.working_counter == 1
        assert u16(datagram.data) == station
        assert datagram.position == (-number + 6) & 0xFFFF


def test_auto_increment_address_arithmetic(segment) -> None:
    datagram = exchange(segment, Command.APRD, 0xFFFD, reg.STATION_ADDRESS, bytes(2))
    assert u16(datagram.data) == STATIONS[3]
    assert datagram.position == 0x0003


@pytest.mark.parametrize("adp", [1, 0xFFFA, 0x8000])
def test_auto_increment_beyond_the_line_addresses_nobody(segment, adp) -> None:
    datagram = exchange(segment, Command.APRD, adp, reg.STATION_ADDRESS, b"\x77\x77")
    assert datagram.working_counter == 0
    assert bytes(datagram.data) == b"\x77\x77"
    assert datagram.position == (adp + 6) & 0xFFFF


@pytest.mark.parametrize("command", [Command.FPRD, Command.FPWR, Command.FPRW, Command.FRMW])
def test_configured_address_commands_leave_the_position_alone(segment, command) -> None:
    datagram = exchange(segment, command, STATIONS[1], reg.DC_CYCLE_UNIT_CONTROL, b"\x00")
    assert datagram.position == STATIONS[1]
    assert datagram.working_counter > 0


def test_auto_increment_read_modify_write_increments_the_position(segment) -> None:
    datagram = exchange(segment, Command.ARMW, 0, reg.DC_SYSTEM_TIME, bytes(8))
    assert datagram.position == 6


def test_configured_address_of_nobody_counts_nothing(segment) -> None:
    assert read(segment, 0x2000, reg.STATION_ADDRESS, 2)[1] == 0


def test_broadcast_read_ors_the_slaves_data(segment) -> None:
    expected = 0
    for station in STATIONS:
        expected |= station
    data, working_counter = one(segment, Command.BRD, 0, reg.STATION_ADDRESS, bytes(2))
    assert working_counter == 6
    assert u16(data) == expected == 0x1007


def test_broadcast_read_ors_into_what_the_master_sent(segment) -> None:
    data, _working_counter = one(segment, Command.BRD, 0, reg.STATION_ADDRESS, b"\x00\x80")
    assert u16(data) == 0x9007


def test_dl_status_of_a_line_of_six(segment) -> None:
    def active(status: int, port: int) -> bool:
        return (status >> (8 + 2 * port)) & 3 == 0b10

    for number, station in enumerate(STATIONS, start=1):
        status = u16(read(segment, station, reg.DL_STATUS, 2)[0])
        assert active(status, 0)
        assert active(status, 1) is (number < 6)
        assert not active(status, 2)
        assert not active(status, 3)


def test_features_say_distributed_clocks(segment) -> None:
    assert u16(read(segment, STATIONS[0], reg.FEATURES, 2)[0]) & 0x04


def test_auto_increment_read_write_counts_three(segment) -> None:
    datagram = exchange(segment, Command.APRW, 0xFFFF, reg.STATION_ADDRESS, b"\x02\x20")
    assert datagram.working_counter == 3
    assert u16(datagram.data) == STATIONS[1]  # the value before the write
    assert read(segment, 0x2002, reg.STATION_ADDRESS, 2)[1] == 1


def test_configured_address_read_write_counts_three(segment) -> None:
    data, working_counter = one(
        segment, Command.FPRW, STATIONS[2], reg.STATION_ADDRESS, b"\x03\x30"
    )
    assert working_counter == 3
    assert u16(data) == STATIONS[2]
    assert u16(read(segment, 0x3003, reg.STATION_ADDRESS, 2)[0]) == 0x3003


def test_broadcast_read_write_counts_three_per_slave(segment) -> None:
    _data, working_counter = one(segment, Command.BRW, 0, reg.DC_CYCLE_UNIT_CONTROL, b"\x00")
    assert working_counter == 18


def test_broadcast_write_counts_one_per_slave(segment) -> None:
    assert broadcast_write(segment, reg.DL_CONTROL_ALIAS, b"\x00") == 6


def test_nop_does_nothing(segment) -> None:
    datagram = exchange(segment, Command.NOP, 0, reg.STATION_ADDRESS, b"\x55\x55")
    assert datagram.working_counter == 0
    assert bytes(datagram.data) == b"\x55\x55"
    assert datagram.position == 0


def test_writes_to_read_only_registers_change_nothing(segment) -> None:
    broadcast_write(segment, reg.TYPE, b"\xff\xff")
    broadcast_write(segment, reg.AL_STATUS, b"\x08\x00")
    broadcast_write(segment, reg.DL_STATUS, b"\x00\x00")
    assert one(segment, Command.BRD, 0, reg.TYPE, bytes(2))[0] == b"\x12\x00"
    assert al_status(segment, STATIONS[0]) == (AlState.INIT, 0)
    assert u16(read(segment, STATIONS[0], reg.DL_STATUS, 2)[0]) != 0


def test_armw_the_addressed_slave_reads_the_others_write(clock, segment) -> None:
    datagram = exchange(segment, Command.ARMW, 0xFFFE, reg.DC_SYSTEM_TIME, bytes(8))
    assert datagram.working_counter == 6
    assert u64(datagram.data) == local_time(clock, 3)


def test_frmw_reference_reads_its_system_time_and_the_others_write(clock, segment) -> None:
    data, working_counter = one(segment, Command.FRMW, STATIONS[0], reg.DC_SYSTEM_TIME, bytes(8))
    assert working_counter == 6
    assert u64(data) == local_time(clock, 1)
    assert [system_time(segment, station) for station in STATIONS] == [
        local_time(clock, slave) for slave in range(1, 7)
    ]


def test_fp_commands_ignore_the_alias_unless_enabled() -> None:
    image = bytearray(build_image(drive_identity(1)))
    image[8:10] = struct.pack("<H", 0x0ABC)  # word 4: station alias
    esc = SlaveController(1, True, bytes(image), FakeClock())

    def fprd_alias() -> Datagram:
        datagram = Datagram(Command.FPRD, 0, 0x0ABC, reg.STATION_ALIAS, bytearray(2), 0, 0)
        esc.process(datagram)
        return datagram

    assert fprd_alias().working_counter == 0
    esc.memory[reg.DL_CONTROL_ALIAS] = 1
    datagram = fprd_alias()
    assert datagram.working_counter == 1
    assert u16(datagram.data) == 0x0ABC


def test_pdi_control_comes_from_sii_word_0(segment) -> None:
    image = segment.slaves[0].sii
    assert read(segment, STATIONS[0], reg.PDI_CONTROL, 2)[0] == bytes(image[0:2])


# ----------------------------------------------------------------------- memory


def test_read_past_the_memory_end_counts_nothing(segment) -> None:
    for address, length in ((reg.MEMORY_SIZE - 2, 4), (0xFFFF, 2), (reg.MEMORY_SIZE, 1)):
        data, working_counter = one(segment, Command.FPRD, STATIONS[0], address, b"\x55" * length)
        assert working_counter == 0
        assert data == b"\x55" * length


def test_write_past_the_memory_end_changes_nothing(segment) -> None:
    before = [bytes(esc.memory) for esc in segment.slaves]
    for address, length in ((reg.MEMORY_SIZE - 2, 4), (0xFFFF, 2), (reg.MEMORY_SIZE, 1)):
        assert one(segment, Command.BWR, 0, address, b"\xaa" * length)[1] == 0
        assert write(segment, STATIONS[0], address, b"\xaa" * length) == 0
    assert [bytes(esc.memory) for esc in segment.slaves] == before


def test_access_up_to_the_memory_end_counts(segment) -> None:
    assert write(segment, STATIONS[0], reg.MEMORY_SIZE - 2, b"\x12\x34") == 1
    assert read(segment, STATIONS[0], reg.MEMORY_SIZE - 2, 2) == (b"\x12\x34", 1)


def test_a_mailbox_past_the_memory_end_does_not_grow_the_memory(segment) -> None:
    sm1 = sync_manager_bytes(SM1, start=reg.MEMORY_SIZE - 16)
    program_mailboxes(segment, sm1=sm1)
    write(segment, STATIONS[0], SM0.start, upload_request(0x1000, 0).ljust(SM0.length, b"\0"))
    size = len(segment.slaves[0].memory)
    assert size == reg.MEMORY_SIZE


# ----------------------------------------------------------------------- EEPROM


def eeprom_read(segment, station: int, word: int, length: int = 8) -> tuple[int, bytes]:
    """ecx_readeepromFP: command, status, data."""
    assert write(segment, station, reg.EEPROM_CONTROL, struct.pack("<HI", 0x0100, word)) == 1
    status = u16(read(segment, station, reg.EEPROM_CONTROL, 2)[0])
    data, working_counter = read(segment, station, reg.EEPROM_DATA, length)
    assert working_counter == 1
    return status, data


@pytest.mark.parametrize("word", [0x00, 0x08, 0x0A, 0x0C, 0x0E, 0x18, 0x1A, 0x1C, 0x40, 0x41])
def test_eeprom_read_returns_the_sii_words(segment, word) -> None:
    for number, station in enumerate(STATIONS, start=1):
        image = build_image(drive_identity(number))
        status, data = eeprom_read(segment, station, word)
        assert data == image[2 * word : 2 * word + 8]
        assert status & EIGHT_BYTE_READS
        assert not status & EEPROM_BUSY
        assert not status & EEPROM_ERRORS


def test_eeprom_status_offers_eight_byte_reads_before_any_command(segment) -> None:
    status = u16(read(segment, STATIONS[0], reg.EEPROM_CONTROL, 2)[0])
    assert status & EIGHT_BYTE_READS
    assert not status & (EEPROM_BUSY | EEPROM_ERRORS)


def test_eeprom_four_byte_read(segment) -> None:
    _status, data = eeprom_read(segment, STATIONS[2], 0x0A, length=4)
    assert u32(data) == u32(build_image(drive_identity(3))[0x14:])


def test_eeprom_data_is_kept_until_the_next_command(segment) -> None:
    _status, first = eeprom_read(segment, STATIONS[0], 0x08)
    assert read(segment, STATIONS[0], reg.EEPROM_DATA, 8) == (first, 1)
    one(segment, Command.FPRD, STATIONS[0], reg.STATION_ADDRESS, bytes(2))
    assert read(segment, STATIONS[0], reg.EEPROM_DATA, 8) == (first, 1)


def test_eeprom_data_is_per_slave(segment) -> None:
    eeprom_read(segment, STATIONS[0], 0x0E)
    eeprom_read(segment, STATIONS[1], 0x0E)
    assert u32(read(segment, STATIONS[0], reg.EEPROM_DATA, 4)[0]) == 1
    assert u32(read(segment, STATIONS[1], reg.EEPROM_DATA, 4)[0]) == 2


def test_eeprom_read_past_the_image_gives_ff(segment) -> None:
    words = len(segment.slaves[0].sii) // 2
    _status, data = eeprom_read(segment, STATIONS[0], words + 10)
    assert data == b"\xff" * 8


def test_eeprom_write_without_enable_sets_the_write_enable_error(segment) -> None:
    before = bytes(segment.slaves[0].sii)
    write(segment, STATIONS[0], reg.EEPROM_DATA, b"\x34\x12")
    write(segment, STATIONS[0], reg.EEPROM_CONTROL, struct.pack("<HI", 0x0200, 0x0E))
    status = u16(read(segment, STATIONS[0], reg.EEPROM_CONTROL, 2)[0])
    assert status & EEPROM_WRITE_ENABLE_ERROR
    assert not status & EEPROM_BUSY
    assert bytes(segment.slaves[0].sii) == before


def test_eeprom_write_without_enable_changes_no_word(segment) -> None:
    before = bytes(segment.slaves[0].sii)
    write(segment, STATIONS[0], reg.EEPROM_DATA, b"\x34\x12")
    write(segment, STATIONS[0], reg.EEPROM_CONTROL, struct.pack("<HI", 0x0200, 0x0E))
    status = u16(read(segment, STATIONS[0], reg.EEPROM_CONTROL, 2)[0])
    assert status & EEPROM_ERRORS
    assert bytes(segment.slaves[0].sii) == before


def test_eeprom_error_bits_clear_when_the_master_writes_zero(segment) -> None:
    write(segment, STATIONS[0], reg.EEPROM_CONTROL, struct.pack("<HI", 0x0200, 0x0E))
    write(segment, STATIONS[0], reg.EEPROM_CONTROL, b"\x00\x00")
    status = u16(read(segment, STATIONS[0], reg.EEPROM_CONTROL, 2)[0])
    assert not status & EEPROM_ERRORS


def test_eeprom_write_with_enable_changes_the_word(segment) -> None:
    write(segment, STATIONS[0], reg.EEPROM_DATA, b"\x34\x12")
    write(segment, STATIONS[0], reg.EEPROM_CONTROL, struct.pack("<HI", 0x0201, 0x0E))
    status = u16(read(segment, STATIONS[0], reg.EEPROM_CONTROL, 2)[0])
    assert not status & (EEPROM_ERRORS | EEPROM_BUSY)
    assert eeprom_read(segment, STATIONS[0], 0x0E, length=2)[1] == b"\x34\x12"
    assert eeprom_read(segment, STATIONS[1], 0x0E, length=2)[1] == b"\x02\x00"


def test_eeprom_invalid_command_sets_the_command_error(segment) -> None:
    write(segment, STATIONS[0], reg.EEPROM_CONTROL, struct.pack("<HI", 0x0300, 0x08))
    status = u16(read(segment, STATIONS[0], reg.EEPROM_CONTROL, 2)[0])
    assert status & EEPROM_COMMAND_ERROR


# ----------------------------------------------------------------- mailboxes


def sm1_status(segment, station: int = STATIONS[0]) -> int:
    return read(segment, station, SM1_STATUS, 2)[0][0]


def write_sm0(segment, message: bytes, station: int = STATIONS[0]) -> int:
    return write(segment, station, SM0.start, message.ljust(SM0.length, b"\0"))


def test_sm0_write_places_a_coe_reply_in_sm1(pre_op) -> None:
    assert not sm1_status(pre_op) & MAILBOX_FULL
    assert write_sm0(pre_op, upload_request(0x1000, 0)) == 1
    assert sm1_status(pre_op) & MAILBOX_FULL
    data, working_counter = read(pre_op, STATIONS[0], SM1.start, SM1.length)
    assert working_counter == 1
    reply = decode(data)
    assert reply.service == 3
    assert reply.command == DEVICE_TYPE_REPLY_COMMAND
    assert reply.index == (0x1000, 0)


def test_reply_is_in_the_slave_that_was_asked(pre_op) -> None:
    write_sm0(pre_op, upload_request(0x1018, 4), station=STATIONS[4])
    assert [sm1_status(pre_op, station) & MAILBOX_FULL for station in STATIONS] == [
        0,
        0,
        0,
        0,
        MAILBOX_FULL,
        0,
    ]
    reply = decode(read(pre_op, STATIONS[4], SM1.start, SM1.length)[0])
    assert u32(reply.sdo[4:]) == 5


def test_reading_sm1_status_does_not_empty_it(pre_op) -> None:
    write_sm0(pre_op, upload_request(0x1000, 0))
    for _ in range(3):
        assert sm1_status(pre_op) & MAILBOX_FULL


def test_reading_part_of_sm1_keeps_it_full(pre_op) -> None:
    write_sm0(pre_op, upload_request(0x1000, 0))
    assert read(pre_op, STATIONS[0], SM1.start, 16)[1] == 1
    assert sm1_status(pre_op) & MAILBOX_FULL


def test_reading_the_last_byte_of_sm1_empties_it(pre_op) -> None:
    write_sm0(pre_op, upload_request(0x1000, 0))
    assert read(pre_op, STATIONS[0], SM1.start + SM1.length - 1, 1)[1] == 1
    assert not sm1_status(pre_op) & MAILBOX_FULL
    assert read(pre_op, STATIONS[0], SM1.start, SM1.length)[1] == 0


def test_reading_an_empty_sm1_counts_nothing_and_returns_the_data_sent(pre_op) -> None:
    data, working_counter = one(pre_op, Command.FPRD, STATIONS[0], SM1.start, b"\xaa" * SM1.length)
    assert working_counter == 0
    assert data == b"\xaa" * SM1.length


def test_sm0_is_taken_when_its_last_byte_is_written(pre_op) -> None:
    message = upload_request(0x1000, 0).ljust(SM0.length, b"\0")
    assert write(pre_op, STATIONS[0], SM0.start, message[:64]) == 1
    assert not sm1_status(pre_op) & MAILBOX_FULL
    assert write(pre_op, STATIONS[0], SM0.start + 64, message[64:]) == 1
    assert sm1_status(pre_op) & MAILBOX_FULL


def test_sm0_is_empty_again_for_the_next_message(pre_op) -> None:
    write_sm0(pre_op, upload_request(0x1000, 0))
    assert read(pre_op, STATIONS[0], reg.SYNC_MANAGER_BASE + 5, 1)[0][0] & MAILBOX_FULL == 0
    assert write_sm0(pre_op, upload_request(0x1000, 0)) == 1


def test_replies_wait_while_sm1_is_full(pre_op) -> None:
    write_sm0(pre_op, upload_request(0x1018, 1))
    write_sm0(pre_op, upload_request(0x1018, 2))
    first = decode(read(pre_op, STATIONS[0], SM1.start, SM1.length)[0])
    assert first.index == (0x1018, 1)
    assert sm1_status(pre_op) & MAILBOX_FULL
    second = decode(read(pre_op, STATIONS[0], SM1.start, SM1.length)[0])
    assert second.index == (0x1018, 2)
    assert not sm1_status(pre_op) & MAILBOX_FULL


def test_a_reply_waits_for_sm1_to_be_enabled(segment) -> None:
    program_mailboxes(segment, sm1=sync_manager_bytes(SM1, activate=0))
    set_state(segment, AlState.PRE_OP)
    write_sm0(segment, upload_request(0x1000, 0))
    assert not sm1_status(segment) & MAILBOX_FULL
    write(segment, STATIONS[0], SM1_ACTIVATE, b"\x01")
    assert sm1_status(segment) & MAILBOX_FULL
    reply = decode(read(segment, STATIONS[0], SM1.start, SM1.length)[0])
    assert reply.index == (0x1000, 0)


def repeat_request(segment, station: int = STATIONS[0]) -> None:
    """ecx_mbxreceive after a lost read: flip 0x080E bit 1, write 0x080D..0x080E."""
    status, activate = read(segment, station, SM1_STATUS, 2)[0]
    write(segment, station, SM1_STATUS, bytes([status, activate ^ 0x02]))


def test_repeat_request_places_the_last_reply_again(pre_op) -> None:
    write_sm0(pre_op, upload_request(0x1018, 2))
    first = read(pre_op, STATIONS[0], SM1.start, SM1.length)[0]
    assert not sm1_status(pre_op) & MAILBOX_FULL
    repeat_request(pre_op)
    assert read(pre_op, STATIONS[0], SM1_PDI_CONTROL, 1)[0][0] & 0x02
    assert sm1_status(pre_op) & MAILBOX_FULL
    assert read(pre_op, STATIONS[0], SM1.start, SM1.length) == (first, 1)


def test_repeat_acknowledge_mirrors_the_request_both_ways(pre_op) -> None:
    write_sm0(pre_op, upload_request(0x1018, 2))
    first = read(pre_op, STATIONS[0], SM1.start, SM1.length)[0]
    for expected in (0x02, 0x00, 0x02):
        repeat_request(pre_op)
        assert read(pre_op, STATIONS[0], SM1_PDI_CONTROL, 1)[0][0] & 0x02 == expected
        assert read(pre_op, STATIONS[0], SM1.start, SM1.length) == (first, 1)


def test_sm1_status_write_is_ignored(pre_op) -> None:
    write(pre_op, STATIONS[0], SM1_STATUS, bytes([MAILBOX_FULL]))
    assert not sm1_status(pre_op) & MAILBOX_FULL


def test_mailbox_exchange_with_every_slave(pre_op) -> None:
    for number, station in enumerate(STATIONS, start=1):
        reply = mailbox_exchange(pre_op, station, upload_request(0x1018, 4))
        assert reply is not None
        assert u32(reply.sdo[4:]) == number


# ----------------------------------------------------------- distributed clock


def test_broadcast_write_of_0x0900_latches_the_receive_times(clock, segment) -> None:
    clock.advance(3_333)
    assert broadcast_write(segment, reg.DC_RECEIVE_TIME_PORT0, bytes(4)) == 6
    for slave, station in enumerate(STATIONS, start=1):
        local = local_time(clock, slave)
        assert u64(read(segment, station, reg.DC_RECEIVE_TIME_PROCESSING_UNIT, 8)[0]) == local
        port0 = u32(read(segment, station, reg.DC_RECEIVE_TIME_PORT0, 4)[0])
        assert port0 == local & 0xFFFFFFFF


def test_latched_times_stay_until_the_next_latch(clock, segment) -> None:
    broadcast_write(segment, reg.DC_RECEIVE_TIME_PORT0, bytes(4))
    first = read(segment, STATIONS[0], reg.DC_RECEIVE_TIME_PROCESSING_UNIT, 8)[0]
    clock.advance(MILLISECOND)
    assert read(segment, STATIONS[0], reg.DC_RECEIVE_TIME_PROCESSING_UNIT, 8)[0] == first
    broadcast_write(segment, reg.DC_RECEIVE_TIME_PORT0, bytes(4))
    later = u64(read(segment, STATIONS[0], reg.DC_RECEIVE_TIME_PROCESSING_UNIT, 8)[0])
    assert later == u64(first) + MILLISECOND


def test_system_time_is_local_time_plus_offset_minus_delay(clock, segment) -> None:
    station = STATIONS[1]
    assert system_time(segment, station) == local_time(clock, 2)
    write(segment, station, reg.DC_SYSTEM_TIME_OFFSET, struct.pack("<Q", 10**15))
    assert system_time(segment, station) == local_time(clock, 2) + 10**15
    write(segment, station, reg.DC_SYSTEM_TIME_DELAY, struct.pack("<I", 420))
    assert system_time(segment, station) == local_time(clock, 2) + 10**15 - 420
    clock.advance(12_345)
    assert system_time(segment, station) == local_time(clock, 2) + 10**15 - 420
    assert system_time(segment, STATIONS[0]) == local_time(clock, 1)


def test_offsets_from_the_latched_times_align_every_system_time(clock, segment) -> None:
    master_time = 789 * 10**15
    broadcast_write(segment, reg.DC_RECEIVE_TIME_PORT0, bytes(4))
    for station in STATIONS:
        latched = u64(read(segment, station, reg.DC_RECEIVE_TIME_PROCESSING_UNIT, 8)[0])
        offset = (master_time - latched) & 0xFFFF_FFFF_FFFF_FFFF
        write(segment, station, reg.DC_SYSTEM_TIME_OFFSET, struct.pack("<Q", offset))
    clock.advance(2 * MILLISECOND)
    assert {system_time(segment, station) for station in STATIONS} == {
        master_time + 2 * MILLISECOND
    }


def test_writing_the_system_time_does_not_change_the_clock(clock, segment) -> None:
    write(segment, STATIONS[0], reg.DC_SYSTEM_TIME, struct.pack("<Q", 123))
    assert system_time(segment, STATIONS[0]) == local_time(clock, 1)


def test_sync0_from_start_cycle_and_activation(segment) -> None:
    esc = segment.slaves[2]
    write(segment, STATIONS[2], reg.DC_SYNC0_START_TIME, struct.pack("<Q", 50 * MILLISECOND))
    write(segment, STATIONS[2], reg.DC_SYNC0_CYCLE_TIME, struct.pack("<I", MILLISECOND))
    assert esc.sync0 is None
    write(segment, STATIONS[2], reg.DC_ACTIVATION, b"\x03")
    assert esc.sync0 == (50 * MILLISECOND, MILLISECOND)
    assert segment.slaves[1].sync0 is None
    write(segment, STATIONS[2], reg.DC_ACTIVATION, b"\x00")
    assert esc.sync0 is None


# --------------------------------------------------------------- SM watchdog


def test_watchdog_registers_have_their_reset_values(segment) -> None:
    assert u16(read(segment, STATIONS[0], reg.WATCHDOG_DIVIDER, 2)[0]) == 0x09C2
    assert u16(read(segment, STATIONS[0], reg.WATCHDOG_TIME_PDI, 2)[0]) == 0x03E8
    assert u16(read(segment, STATIONS[0], reg.WATCHDOG_TIME_PROCESS_DATA, 2)[0]) == 0x03E8
    assert read(segment, STATIONS[0], reg.WATCHDOG_STATUS_PROCESS_DATA, 1)[0][0] & 1
    assert segment.slaves[0].watchdog_ns() == 100 * MILLISECOND


def test_watchdog_expires_100_ms_after_the_last_process_data(clock, operational) -> None:
    clock.advance(100 * MILLISECOND + 1)
    assert operational.check_watchdogs() == operational.drives
    for station in STATIONS:
        assert al_status(operational, station) == (AlState.SAFE_OP | 0x10, 0x001B)
        status = read(operational, station, reg.WATCHDOG_STATUS_PROCESS_DATA, 2)[0]
        assert not status[0] & 1
        assert read(operational, station, reg.WATCHDOG_COUNTER_PROCESS_DATA, 1)[0] == b"\x01"


def test_watchdog_does_not_expire_before_100_ms(clock, operational) -> None:
    clock.advance(99 * MILLISECOND)
    assert operational.check_watchdogs() == []
    assert al_status(operational, STATIONS[0]) == (AlState.OP, 0)


def test_process_data_retriggers_the_watchdog(clock, operational) -> None:
    outputs = [bytes(RECEIVE_PDO.byte_length)] * 6
    for _ in range(6):
        clock.advance(60 * MILLISECOND)
        process_data_exchange(operational, outputs)
        assert operational.check_watchdogs() == []
    assert all(d.application_layer.state is AlState.OP for d in operational.drives)


def test_watchdog_expiry_is_counted_once(clock, operational) -> None:
    clock.advance(150 * MILLISECOND)
    assert len(operational.check_watchdogs()) == 6
    clock.advance(150 * MILLISECOND)
    assert operational.check_watchdogs() == []
    assert read(operational, STATIONS[0], reg.WATCHDOG_COUNTER_PROCESS_DATA, 1)[0] == b"\x01"


def test_writing_0x0420_zero_disables_the_watchdog(clock, operational) -> None:
    assert broadcast_write(operational, reg.WATCHDOG_TIME_PROCESS_DATA, b"\x00\x00") == 6
    clock.advance(10_000 * MILLISECOND)
    assert operational.check_watchdogs() == []
    assert all(d.application_layer.state is AlState.OP for d in operational.drives)
    assert read(operational, STATIONS[0], reg.WATCHDOG_STATUS_PROCESS_DATA, 1)[0][0] & 1


def test_watchdog_time_follows_0x0420(clock, operational) -> None:
    broadcast_write(operational, reg.WATCHDOG_TIME_PROCESS_DATA, struct.pack("<H", 100))
    clock.advance(10 * MILLISECOND)
    assert operational.check_watchdogs() == []
    clock.advance(1)
    assert len(operational.check_watchdogs()) == 6


def test_watchdog_is_not_enforced_below_op(clock, pre_op) -> None:
    clock.advance(1_000 * MILLISECOND)
    assert pre_op.check_watchdogs() == []
    assert al_status(pre_op, STATIONS[0]) == (AlState.PRE_OP, 0)


def test_logical_read_and_write_count_one_per_slave(operational) -> None:
    outputs, inputs = 6 * RECEIVE_PDO.byte_length, 6 * TRANSMIT_PDO.byte_length
    assert one(operational, Command.LRD, 0, 0, bytes(outputs + inputs))[1] == 6
    assert one(operational, Command.LWR, 0, 0, bytes(outputs + inputs))[1] == 6
    assert one(operational, Command.LRW, 0, 0, bytes(outputs + inputs))[1] == 18


def test_logical_access_outside_every_fmmu_counts_nothing(operational) -> None:
    data, working_counter = one(operational, Command.LRW, 0x0000, 0x0010, b"\x33" * 8)
    assert working_counter == 0
    assert data == b"\x33" * 8


def test_inputs_are_read_back_through_the_input_fmmu(operational) -> None:
    inputs, working_counter = process_data_exchange(
        operational, [bytes(RECEIVE_PDO.byte_length)] * 6
    )
    assert working_counter == 18
    assert len(inputs) == 6 * TRANSMIT_PDO.byte_length
