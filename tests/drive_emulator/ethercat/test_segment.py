"""The line of six slaves (drive_emulator/ethercat/segment.py): frames through slaves 1..6 in
order, malformed frames dropped and counted, the SYNC0 schedule (due_ns), a start-up as
SOEM's config_init, config_map, config_dc and write_state do it (wire reference §2..§7),
and fuzzing: no frame whatsoever makes the segment raise, and a dropped frame changes
nothing.
"""

from __future__ import annotations

import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from contract.ethercat import AlState
from contract.fault_request import ClearRequest, FrameLossRequest, LatencyRequest
from drive_emulator.drive import Drive, DriveConfig, SyncInput
from drive_emulator.ethercat import registers as reg
from drive_emulator.ethercat.frame import Command, Frame, build_frame
from drive_emulator.ethercat.segment import Segment
from drive_emulator.ethercat.sync_managers import SYNC_MANAGERS
from drive_emulator.pdo_mapping import RECEIVE_PDO, TRANSMIT_PDO
from hil.ethercat_frames import (
    MASTER_MAC,
    bring_to_operational,
    process_data_exchange,
    process_data_frame,
    send,
    set_state,
)
from tests.drive_emulator.ethercat.master import (
    MILLISECOND,
    STATIONS,
    FakeClock,
    activate_sync0,
    al_status,
    assign_stations,
    broadcast_write,
    download_request,
    exchange,
    fmmu_bytes,
    mailbox_exchange,
    make_segment,
    map_process_data,
    one,
    program_mailboxes,
    read,
    request_state,
    system_time,
    upload_request,
    write,
)

REST = [SyncInput(0.0, 0.0, 0.0)] * 6


@pytest.fixture
def clock() -> FakeClock:
    return FakeClock(3 * MILLISECOND)


def u16(data: bytes) -> int:
    return struct.unpack("<H", data[:2])[0]


# -------------------------------------------------------------------- frames


def test_reply_comes_from_the_last_slave(segment) -> None:
    raw = build_frame([(Command.BRD, 7, 0, reg.TYPE, bytes(2))], MASTER_MAC)
    frames = segment.frames
    reply = segment.handle(raw)
    assert reply is not None
    assert len(reply) == len(raw)
    assert reply[6] == MASTER_MAC[0] | 0x02
    datagram = Frame(reply).datagrams[0]
    assert (datagram.command, datagram.index, datagram.working_counter) == (Command.BRD, 7, 6)
    assert segment.frames == frames + 1


def test_datagrams_of_a_frame_pass_the_slaves_in_order(clock) -> None:
    segment = make_segment(clock)
    answers = send(
        segment,
        (Command.APWR, 0xFFFE, reg.STATION_ADDRESS, struct.pack("<H", 0x4003)),
        (Command.FPRD, 0x4003, reg.STATION_ADDRESS, bytes(2)),
        (Command.BRD, 0, reg.STATION_ADDRESS, bytes(2)),
    )
    assert answers == [(b"\x03\x40", 1), (b"\x03\x40", 1), (b"\x03\x40", 6)]


def test_multi_fprd_of_the_al_status(segment) -> None:
    answers = send(
        segment, *[(Command.FPRD, station, reg.AL_STATUS, bytes(6)) for station in STATIONS]
    )
    assert answers == [(struct.pack("<HHH", AlState.INIT, 0, 0), 1)] * 6


def test_malformed_frame_is_dropped_and_counted(segment) -> None:
    frames = segment.frames
    assert segment.handle(b"\x00" * 20) is None
    assert segment.handle(b"") is None
    assert sum(segment.dropped.values()) == 2
    assert segment.dropped["frame"] == 2
    assert segment.frames == frames


def test_a_well_formed_frame_is_not_counted_as_dropped(segment) -> None:
    one(segment, Command.BRD, 0, reg.TYPE, bytes(2))
    assert sum(segment.dropped.values()) == 0


def test_cyclic_frame_of_the_frame_helpers(clock) -> None:
    segment = make_segment(clock)
    bring_to_operational(segment, MILLISECOND)
    reply = segment.handle(process_data_frame(segment, [bytes(RECEIVE_PDO.byte_length)] * 6))
    assert reply is not None
    lrw, frmw = Frame(reply).datagrams
    assert lrw.command is Command.LRW
    assert lrw.working_counter == 18
    assert frmw.command is Command.FRMW
    assert frmw.working_counter == 6
    assert struct.unpack("<Q", frmw.data)[0] == segment.slaves[0].system_time_ns()


# ------------------------------------------------------------------- schedule


def test_free_run_ticks_every_drive_cycle(clock) -> None:
    segment = make_segment(clock)
    assert segment.due_ns == clock()
    segment.tick(0, REST)
    assert segment.due_ns == clock() + MILLISECOND
    clock.now_ns = segment.due_ns
    segment.tick(1, REST)
    assert segment.due_ns == clock() + MILLISECOND
    assert segment.late_ticks == 0


def test_due_ns_follows_sync0_once_activated(clock, segment) -> None:
    before = segment.due_ns
    station = STATIONS[0]
    write(segment, station, reg.DC_SYSTEM_TIME_OFFSET, struct.pack("<Q", 10**12))
    start = system_time(segment, station) + 3_500_000
    write(segment, station, reg.DC_SYNC0_START_TIME, struct.pack("<Q", start))
    write(segment, station, reg.DC_SYNC0_CYCLE_TIME, struct.pack("<I", MILLISECOND))
    assert segment.due_ns == before
    write(segment, station, reg.DC_ACTIVATION, b"\x03")
    assert segment.due_ns == clock() + 3_500_000


def test_ticks_stay_on_the_sync0_grid(clock, segment) -> None:
    station = STATIONS[0]
    start = system_time(segment, station) + 2_250_000
    activate_sync0(segment, station, start, MILLISECOND)
    first = segment.due_ns
    for cycle in range(5):
        clock.now_ns = segment.due_ns + 20_000  # the process wakes up a little late
        segment.tick(cycle, REST)
        assert segment.due_ns == first + (cycle + 1) * MILLISECOND
    assert segment.late_ticks == 0


def test_sync0_of_the_first_active_slave_paces_the_ticks(clock, segment) -> None:
    third = STATIONS[2]
    start = system_time(segment, third) + 5 * MILLISECOND
    activate_sync0(segment, third, start, MILLISECOND)
    assert segment.reference is segment.slaves[2]
    assert segment.due_ns == clock() + 5 * MILLISECOND
    first = STATIONS[0]
    activate_sync0(segment, first, system_time(segment, first) + 7 * MILLISECOND, MILLISECOND)
    assert segment.reference is segment.slaves[0]
    assert segment.due_ns == clock() + 7 * MILLISECOND


def test_sync0_in_the_past_schedules_the_next_one_on_its_grid(clock, segment) -> None:
    station = STATIONS[0]
    start = system_time(segment, station) - 2_300_000
    activate_sync0(segment, station, start, MILLISECOND)
    assert segment.due_ns == clock() + 700_000


def test_switching_sync0_off_returns_to_free_run(clock, segment) -> None:
    station = STATIONS[0]
    activate_sync0(segment, station, system_time(segment, station) + 5_500_000, MILLISECOND)
    write(segment, station, reg.DC_ACTIVATION, b"\x00")
    assert segment.reference is None
    assert segment.due_ns == clock() + MILLISECOND


def test_late_ticks_are_skipped_and_counted(clock) -> None:
    segment = make_segment(clock)
    segment.tick(0, REST)
    clock.now_ns = segment.due_ns + 3 * MILLISECOND + 500_000
    segment.tick(1, REST)
    assert segment.late_ticks == 3
    assert segment.due_ns > clock()


def test_sync0_activated_before_its_cycle_is_written_does_not_raise(segment) -> None:
    _data, working_counter = one(segment, Command.FPWR, STATIONS[0], reg.DC_ACTIVATION, b"\x03")
    assert working_counter == 1
    assert one(segment, Command.BRD, 0, reg.TYPE, bytes(2))[1] == 6


def test_tick_returns_one_answer_per_drive(clock) -> None:
    segment = make_segment(clock)
    bring_to_operational(segment, MILLISECOND)
    answers = segment.tick(0, REST)
    assert [inputs.slave for inputs, _command in answers] == [1, 2, 3, 4, 5, 6]
    assert [command.joint for _inputs, command in answers] == [1, 2, 3, 4, 5, 6]


# ------------------------------------------------------------ a SOEM start-up


def eeprom_words(segment, station: int, word: int) -> bytes:
    """ecx_readeepromFP: 8 bytes from ``word``."""
    write(segment, station, reg.EEPROM_CONTROL, struct.pack("<HI", 0x0100, word))
    status = u16(read(segment, station, reg.EEPROM_CONTROL, 2)[0])
    assert status & 0x0040 and not status & 0xF800
    return read(segment, station, reg.EEPROM_DATA, 8)[0]


def read_sii(segment, station: int) -> bytes:
    """The whole SII, 8 bytes at a time, until the end category."""
    image = bytearray()
    while len(image) < 4096:
        image += eeprom_words(segment, station, len(image) // 2)
        address = 0x40
        while 2 * address + 4 <= len(image):
            kind, length = struct.unpack_from("<HH", image, 2 * address)
            if kind == 0xFFFF:
                return bytes(image)
            address += 2 + length
    raise AssertionError("no end category within 4 KiB")


def sii_category(image: bytes, wanted: int) -> bytes:
    address = 0x40
    while True:
        kind, length = struct.unpack_from("<HH", image, 2 * address)
        assert kind != 0xFFFF, f"no category {wanted}"
        if kind == wanted:
            return image[2 * address + 4 : 2 * address + 4 + 2 * length]
        address += 2 + length


def sdo_read(segment, station: int, index: int, subindex: int, size: int) -> int:
    """ecx_SDOread into a ``size``-byte buffer: an expedited reply of at most that size."""
    reply = mailbox_exchange(segment, station, upload_request(index, subindex))
    assert reply is not None
    assert reply.service == 3, f"0x{index:04X}:{subindex:02X} aborted"
    assert reply.index == (index, subindex)
    assert reply.command & 0x02
    length = 4 - ((reply.command >> 2) & 3)
    assert length <= size, f"0x{index:04X}:{subindex:02X}: {length} bytes for a {size}-byte buffer"
    return int.from_bytes(reply.sdo[4 : 4 + length], "little")


def pdo_bits(segment, station: int, sync_manager: int) -> int:
    assignment = 0x1C10 + sync_manager
    bits = 0
    for number in range(1, sdo_read(segment, station, assignment, 0, 2) + 1):
        pdo = sdo_read(segment, station, assignment, number, 2)
        for entry in range(1, sdo_read(segment, station, pdo, 0, 1) + 1):
            bits += sdo_read(segment, station, pdo, entry, 4) & 0xFF
    return bits


def test_soem_start_up_reaches_op(clock) -> None:
    segment = make_segment(clock)
    # ecx_detect_slaves
    broadcast_write(segment, reg.DL_CONTROL_ALIAS, b"\x00")
    for _ in range(2):
        broadcast_write(segment, reg.AL_CONTROL, b"\x11")
    assert one(segment, Command.BRD, 0, reg.TYPE, bytes(2))[1] == 6
    # ecx_set_slaves_to_default
    for address, data in (
        (0x0101, b"\x00"),
        (0x0200, b"\x04\x00"),
        (0x0300, bytes(8)),
        (reg.FMMU_BASE, bytes(48)),
        (reg.SYNC_MANAGER_BASE, bytes(32)),
        (reg.DC_ACTIVATION, b"\x00"),
        (reg.DC_SYSTEM_TIME, bytes(4)),
        (reg.DC_SPEED_COUNTER_START, b"\x00\x10"),
        (0x0934, b"\x00\x0c"),
        (reg.DL_CONTROL_ALIAS, b"\x00"),
        (reg.AL_CONTROL, b"\x11"),
        (reg.EEPROM_CONFIGURATION, b"\x02"),
        (reg.EEPROM_CONFIGURATION, b"\x00"),
    ):
        assert broadcast_write(segment, address, data) == 6
    # station addresses and identity
    for number, station in enumerate(STATIONS):
        adp = -number & 0xFFFF
        assert one(segment, Command.APRD, adp, reg.PDI_CONTROL, bytes(1))[1] == 1
        one(segment, Command.APWR, adp, reg.STATION_ADDRESS, struct.pack("<H", station))
        one(segment, Command.APWR, adp, reg.DL_CONTROL, struct.pack("<H", int(number == 0)))
        assert one(segment, Command.APRD, adp, reg.STATION_ADDRESS, bytes(2))[0] == struct.pack(
            "<H", station
        )
        assert u16(read(segment, station, reg.EEPROM_CONTROL, 2)[0]) & 0x0040
    identities = set()
    for station in STATIONS:
        vendor, product = struct.unpack("<II", eeprom_words(segment, station, 0x08))
        revision = struct.unpack_from("<I", eeprom_words(segment, station, 0x0C))[0]
        identities.add((vendor, product, revision))
        mailbox = struct.unpack("<4H", eeprom_words(segment, station, 0x18))
        assert mailbox == (0x1000, 128, 0x1080, 128)
        assert u16(eeprom_words(segment, station, 0x1C)) & 0x0004
        assert u16(read(segment, station, reg.FEATURES, 2)[0]) & 0x04
    assert len(identities) == 1
    # SII categories of slave 1, used for every slave
    image = read_sii(segment, STATIONS[0])
    sync_managers = sii_category(image, 41)
    layout = [struct.unpack_from("<HHBBBB", sync_managers, 8 * n) for n in range(4)]
    assert [(start, control) for start, _len, control, *_ in layout] == [
        (sm.start, sm.control) for sm in SYNC_MANAGERS
    ]
    for station in STATIONS:
        mailboxes = b"".join(
            struct.pack("<HHBBBB", start, length, control, 0, enable, 0)
            for start, length, control, _status, enable, _kind in layout[:2]
        )
        write(segment, station, reg.SYNC_MANAGER_BASE, mailboxes)
        write(segment, station, reg.EEPROM_CONFIGURATION, b"\x01")
        write(segment, station, reg.AL_CONTROL, struct.pack("<H", 0x0012))
    assert one(segment, Command.BRD, 0, reg.AL_STATUS, bytes(2)) == (b"\x02\x00", 6)
    # ecx_config_map_group: PDO discovery over CoE, SM2/SM3 from category 41, FMMUs
    outputs = inputs = 0
    for station in STATIONS:
        assert sdo_read(segment, station, 0x1C00, 0, 1) > 2
        assert sdo_read(segment, station, 0x1C00, 3, 1) == 3
        assert sdo_read(segment, station, 0x1C00, 4, 1) == 4
        output_bytes = (pdo_bits(segment, station, 2) + 7) // 8
        input_bytes = (pdo_bits(segment, station, 3) + 7) // 8
        assert (output_bytes, input_bytes) == (RECEIVE_PDO.byte_length, TRANSMIT_PDO.byte_length)
        (sm2_start, _l, sm2_control, *_), (sm3_start, _l3, sm3_control, *_) = layout[2:]
        process_data = struct.pack("<HHBBBB", sm2_start, output_bytes, sm2_control, 0, 1, 0)
        process_data += struct.pack("<HHBBBB", sm3_start, input_bytes, sm3_control, 0, 1, 0)
        write(segment, station, reg.SYNC_MANAGER_BASE + 16, process_data)
        outputs += output_bytes
        inputs += input_bytes
    for number, station in enumerate(STATIONS):
        fmmus = fmmu_bytes(number * RECEIVE_PDO.byte_length, RECEIVE_PDO.byte_length, 0x1100, 2)
        fmmus += fmmu_bytes(
            outputs + number * TRANSMIT_PDO.byte_length, TRANSMIT_PDO.byte_length, 0x1180, 1
        )
        write(segment, station, reg.FMMU_BASE, fmmus)
        write(segment, station, reg.EEPROM_CONFIGURATION, b"\x01")
        write(segment, station, reg.AL_CONTROL, struct.pack("<H", 0x0004))
    # ecx_configdc and dc_sync0
    broadcast_write(segment, reg.DC_RECEIVE_TIME_PORT0, bytes(4))
    master_time = 800_000_000 * 10**9
    for station in STATIONS:
        latched = struct.unpack("<Q", read(segment, station, 0x0918, 8)[0])[0]
        offset = (master_time - latched) & 0xFFFF_FFFF_FFFF_FFFF
        write(segment, station, reg.DC_SYSTEM_TIME_OFFSET, struct.pack("<Q", offset))
    for station in STATIONS:
        write(segment, station, reg.DC_ACTIVATION, b"\x00")
        write(segment, station, reg.DC_CYCLE_UNIT_CONTROL, b"\x00")
        now = system_time(segment, station)
        start = (now + 100 * MILLISECOND) // MILLISECOND * MILLISECOND + MILLISECOND
        activate_sync0(segment, station, start, MILLISECOND)
    assert one(segment, Command.BRD, 0, reg.AL_STATUS, bytes(2)) == (b"\x04\x00", 6)
    # write_state(OP) and cyclic exchange
    _inputs, working_counter = process_data_exchange(segment, [bytes(outputs // 6)] * 6)
    assert working_counter == 18
    set_state(segment, AlState.OP)
    process_data_exchange(segment, [bytes(outputs // 6)] * 6)
    assert one(segment, Command.BRD, 0, reg.AL_STATUS, bytes(2)) == (b"\x08\x00", 6)
    assert segment.due_ns == clock() + 100 * MILLISECOND + MILLISECOND - (
        system_time(segment, STATIONS[0]) % MILLISECOND
    )


def test_every_drive_answers_its_own_identity_over_coe(segment) -> None:
    program_mailboxes(segment)
    set_state(segment, AlState.PRE_OP)
    for number, station in enumerate(STATIONS, start=1):
        assert sdo_read(segment, station, 0x1018, 4, 4) == number


# ---------------------------------------------------------------------- fuzzing

INTERESTING = [
    reg.TYPE,
    reg.STATION_ADDRESS,
    reg.DL_CONTROL_ALIAS,
    reg.AL_CONTROL,
    reg.AL_STATUS,
    reg.WATCHDOG_DIVIDER,
    reg.WATCHDOG_TIME_PROCESS_DATA,
    reg.EEPROM_CONTROL,
    reg.EEPROM_ADDRESS,
    reg.EEPROM_DATA,
    reg.FMMU_BASE,
    reg.FMMU_BASE + 16,
    reg.SYNC_MANAGER_BASE,
    reg.SYNC_MANAGER_BASE + 8,
    reg.SYNC_MANAGER_BASE + 13,
    reg.SYNC_MANAGER_BASE + 14,
    reg.SYNC_MANAGER_BASE + 16,
    reg.SYNC_MANAGER_BASE + 24,
    reg.DC_RECEIVE_TIME_PORT0,
    reg.DC_SYSTEM_TIME,
    reg.DC_SYSTEM_TIME_OFFSET,
    reg.DC_SYSTEM_TIME_DELAY,
    reg.DC_ACTIVATION,
    reg.DC_SYNC0_START_TIME,
    reg.DC_SYNC0_CYCLE_TIME,
    0x1000,
    0x1080,
    0x10FF,
    0x1100,
    0x1180,
    reg.MEMORY_SIZE - 1,
    0xFFFF,
]
"""Registers and buffers where a datagram does something."""

datagrams = st.tuples(
    st.sampled_from(list(Command)),
    st.integers(0, 255),
    st.one_of(st.sampled_from([0, 0xFFFF, 0xFFFE, 0xFFFA, *STATIONS]), st.integers(0, 0xFFFF)),
    st.one_of(st.sampled_from(INTERESTING), st.integers(0, 0xFFFF)),
    st.one_of(
        st.binary(max_size=48),
        st.sampled_from([b"\x03", b"\x01", b"\x02\x00", b"\x04\x00", b"\x08\x00", b"\x12\x00"]),
        st.integers(1, 130).map(bytes),
    ),
)


@st.composite
def damaged_frames(draw) -> bytes:
    """A well-formed frame, then perhaps truncated, a length or command byte changed."""
    raw = bytearray(build_frame(draw(st.lists(datagrams, min_size=1, max_size=4)), MASTER_MAC))
    damage = draw(
        st.sampled_from(["none", "truncate", "frame length", "datagram length", "command"])
    )
    if damage == "truncate":
        raw = raw[: draw(st.integers(0, len(raw) - 1))]
    elif damage == "frame length":
        struct.pack_into("<H", raw, 14, draw(st.integers(0, 0xFFFF)))
    elif damage in ("datagram length", "command"):
        starts, position = [], 16
        while position + 10 <= len(raw):
            starts.append(position)
            field = struct.unpack_from("<H", raw, position + 6)[0]
            position += 12 + (field & 0x07FF)
        start = draw(st.sampled_from(starts))
        if damage == "command":
            raw[start] = draw(st.integers(0, 255))
        else:
            struct.pack_into("<H", raw, start + 6, draw(st.integers(0, 0xFFFF)))
    return bytes(raw)


def state_of(segment) -> tuple:
    """Everything a frame could change: every ESC's memory and SII, every drive's AL and
    CiA 402 state."""
    return (
        tuple((bytes(esc.memory), bytes(esc.sii)) for esc in segment.slaves),
        tuple(
            (
                drive.application_layer.state,
                drive.application_layer.error,
                drive.application_layer.status_code,
                drive.application_layer.outputs_valid,
                drive.power.state,
                drive.power.statusword,
            )
            for drive in segment.drives
        ),
        segment.frames,
    )


def fuzzed_segment(operational: bool):
    clock = FakeClock(4 * MILLISECOND)
    segment = make_segment(clock)
    if operational:
        bring_to_operational(segment, MILLISECOND)
    return segment


def check_handle(segment, raw: bytes) -> None:
    before = state_of(segment)
    dropped = sum(segment.dropped.values())
    reply = segment.handle(raw)
    if reply is None:
        assert state_of(segment) == before
        assert sum(segment.dropped.values()) == dropped + 1
    else:
        assert len(reply) == len(raw)
        assert sum(segment.dropped.values()) == dropped


@settings(max_examples=150, deadline=None)
@given(st.booleans(), st.binary(max_size=200))
def test_arbitrary_bytes_never_raise(operational, raw) -> None:
    check_handle(fuzzed_segment(operational), raw)


@settings(max_examples=150, deadline=None)
@given(st.booleans(), st.lists(damaged_frames(), min_size=1, max_size=5))
def test_damaged_frames_never_raise_and_dropped_ones_change_nothing(operational, frames) -> None:
    segment = fuzzed_segment(operational)
    for raw in frames:
        check_handle(segment, raw)


@settings(max_examples=60, deadline=None)
@given(st.lists(damaged_frames(), min_size=1, max_size=5))
def test_frames_between_ticks_never_raise(frames) -> None:
    clock = FakeClock(4 * MILLISECOND)
    segment = make_segment(clock)
    bring_to_operational(segment, MILLISECOND)
    for cycle, raw in enumerate(frames):
        check_handle(segment, raw)
        clock.advance(MILLISECOND)
        segment.tick(cycle, REST)
        segment.check_watchdogs()


def test_a_dropped_frame_leaves_a_running_segment_unchanged(clock) -> None:
    segment = make_segment(clock)
    bring_to_operational(segment, MILLISECOND)
    raw = bytearray(process_data_frame(segment, [b"\x0f\x00\x0a\x00\x00"] * 6))
    raw[16 + 7] |= 0x40  # length field bit 14, circulating: dropped
    before = state_of(segment)
    assert segment.handle(bytes(raw)) is None
    assert state_of(segment) == before
    assert segment.dropped["frame"] == 1


def test_garbage_does_not_disturb_the_mailbox(clock) -> None:
    segment = make_segment(clock)
    assign_stations(segment)
    program_mailboxes(segment)
    set_state(segment, AlState.PRE_OP)
    segment.handle(b"\xff" * 64)
    reply = mailbox_exchange(segment, STATIONS[0], upload_request(0x1000, 0))
    assert reply is not None
    assert reply.index == (0x1000, 0)
    assert exchange(segment, Command.BRD, 0, reg.TYPE, bytes(2)).working_counter == 6


# ----------------------------------------------------- faults on the wire


def wire_segment(clock: FakeClock):
    """Six drives whose injected frame loss and latency the segment applies on the wire."""
    drives = [
        Drive(DriveConfig(slave=n, output_lead_s=0, bus_latency_s=0, faults_on_the_wire=True))
        for n in range(1, 7)
    ]
    segment = Segment(drives, clock)
    bring_to_operational(segment, MILLISECOND)
    return segment


def test_an_injected_frame_loss_cuts_the_next_frame_at_that_slave(clock) -> None:
    segment = wire_segment(clock)
    segment.drives[3].injected.apply(FrameLossRequest(burst_cycles=1))
    segment.tick(0, REST)
    assert segment.drives[3].cycle_faults.frame_lost
    written = [esc.outputs_written for esc in segment.slaves]
    frame = process_data_frame(segment, [bytes(RECEIVE_PDO.byte_length)] * 6)
    assert segment.handle(frame) is None  # it never comes back
    after = [esc.outputs_written for esc in segment.slaves]
    # Slaves 1..3 saw the frame before it was cut; slaves 4..6 never did.
    assert [a - b for a, b in zip(after, written, strict=True)] == [1, 1, 1, 0, 0, 0]
    assert segment.frames_lost == 1
    # One frame only: the next one is answered whole.
    assert segment.handle(frame) is not None
    segment.tick(1, REST)
    assert segment.handle(frame) is not None


def test_the_drive_itself_ignores_a_loss_the_wire_applies(clock) -> None:
    segment = wire_segment(clock)
    drive = segment.drives[1]
    process_data_exchange(segment, [bytes(RECEIVE_PDO.byte_length)] * 6)
    missed = drive.od.upload(0x1C32, 0x0B)[1]
    drive.injected.apply(FrameLossRequest(burst_cycles=1))
    segment.tick(0, REST)
    # The outputs written before the tick were taken: no missed SM event for the loss.
    assert drive.od.upload(0x1C32, 0x0B)[1] == missed


def test_an_injected_latency_holds_the_replies_back(clock) -> None:
    segment = wire_segment(clock)
    segment.tick(0, REST)
    assert segment.reply_delay_ns == 0
    segment.drives[4].injected.apply(LatencyRequest(latency_us=2500.0, duration_s=None))
    segment.tick(1, REST)
    assert segment.reply_delay_ns == 2_500_000
    segment.drives[4].injected.apply(ClearRequest())
    segment.tick(2, REST)
    assert segment.reply_delay_ns == 0


def test_without_faults_on_the_wire_the_segment_cuts_nothing(clock) -> None:
    segment = make_segment(clock)
    bring_to_operational(segment, MILLISECOND)
    segment.drives[0].injected.apply(FrameLossRequest(burst_cycles=1))
    segment.tick(0, REST)
    frame = process_data_frame(segment, [bytes(RECEIVE_PDO.byte_length)] * 6)
    assert segment.handle(frame) is not None


# ------------------------------------------- synchronisation: in force and chosen


def sdo_write(segment, station: int, index: int, subindex: int, data: bytes) -> int:
    """An expedited download: 0 when taken, else the abort code."""
    reply = mailbox_exchange(segment, station, download_request(index, subindex, data))
    assert reply is not None
    return 0 if reply.service == 3 and reply.command == 0x60 else reply.abort_code


def to_pre_op_with_process_data(segment) -> None:
    assign_stations(segment)
    program_mailboxes(segment)
    request_state(segment, AlState.PRE_OP)
    map_process_data(segment)


def test_the_sync_type_in_force_follows_the_escs_sync0(clock, segment) -> None:
    to_pre_op_with_process_data(segment)
    for index in (0x1C32, 0x1C33):
        assert sdo_read(segment, STATIONS[0], index, 1, 2) == 0  # free run
        assert sdo_read(segment, STATIONS[0], index, 4, 2) == 0b101  # free run and DC SYNC0
    activate_sync0(segment, STATIONS[0], system_time(segment, STATIONS[0]), MILLISECOND)
    for index in (0x1C32, 0x1C33):
        assert sdo_read(segment, STATIONS[0], index, 1, 2) == 2  # DC SYNC0
        assert sdo_read(segment, STATIONS[1], index, 1, 2) == 0  # its own ESC runs free


@pytest.mark.parametrize("chosen, sync0", [(2, False), (0, True)])
def test_a_chosen_sync_type_the_master_did_not_configure_refuses_safe_op(
    clock, segment, chosen, sync0
) -> None:
    to_pre_op_with_process_data(segment)
    station = STATIONS[2]
    assert sdo_write(segment, station, 0x1C32, 1, struct.pack("<H", chosen)) == 0
    if sync0:
        activate_sync0(segment, station, system_time(segment, station), MILLISECOND)
    request_state(segment, AlState.SAFE_OP)
    status, code = al_status(segment, station)
    assert status == AlState.PRE_OP | 0x10 and code == 0x0030  # invalid DC SYNC configuration
    assert al_status(segment, STATIONS[0]) == (AlState.SAFE_OP, 0)


@pytest.mark.parametrize("chosen, sync0", [(2, True), (0, False)])
def test_a_chosen_sync_type_the_master_configured_reaches_safe_op(
    clock, segment, chosen, sync0
) -> None:
    to_pre_op_with_process_data(segment)
    station = STATIONS[2]
    assert sdo_write(segment, station, 0x1C33, 1, struct.pack("<H", chosen)) == 0
    if sync0:
        activate_sync0(segment, station, system_time(segment, station), MILLISECOND)
    request_state(segment, AlState.SAFE_OP)
    assert al_status(segment, station) == (AlState.SAFE_OP, 0)
    assert sdo_read(segment, station, 0x1C32, 1, 2) == chosen


def test_an_unsupported_sync_type_is_refused(segment) -> None:
    to_pre_op_with_process_data(segment)
    assert sdo_write(segment, STATIONS[0], 0x1C32, 1, struct.pack("<H", 1)) == 0x06090030


def test_the_esc_is_an_et1200_with_what_it_emulates(segment) -> None:
    kind, _revision, _build = struct.unpack("<BBH", read(segment, STATIONS[0], reg.TYPE, 4)[0])
    fmmus, sync_managers, ram_kib, _ports = read(segment, STATIONS[0], reg.FMMU_COUNT, 4)[0]
    assert (kind, fmmus, sync_managers, ram_kib) == (0x12, 3, 4, 1)
    assert all(sm.start + 3 * sm.length <= 0x1000 + 1024 for sm in SYNC_MANAGERS)
    features = u16(read(segment, STATIONS[0], reg.FEATURES, 2)[0])
    assert features == 0b1101  # byte-oriented FMMUs (no bit-wise mapping), DC, 64-bit DC
