"""The slave firmware behind each ESC (drive_emulator/ethercat/firmware.py): AL control with
its configuration checks, process data through SM2/SM3, the SYNC0 ticks.

AL status and code are read as SOEM reads them (6 bytes from 0x0130); the codes are
ETG.1000.6's as the wire reference lists them (§4): 0x0013 bootstrap not supported, 0x0016
invalid mailbox configuration, 0x001B SM watchdog, 0x001D/0x001E invalid output/input
configuration, 0x0030 invalid DC SYNC configuration.
"""

from __future__ import annotations

import struct

import pytest

from contract.cia402 import PowerState
from contract.ethercat import AlState
from drive_emulator.drive import SyncInput
from drive_emulator.ethercat import registers as reg
from drive_emulator.ethercat.frame import Command
from drive_emulator.ethercat.sync_managers import SYNC_MANAGERS
from drive_emulator.pdo_mapping import RECEIVE_PDO, TRANSMIT_PDO
from hil.ethercat_frames import bring_to_operational, process_data_exchange, set_state
from tests.drive_emulator.ethercat.master import (
    MILLISECOND,
    STATIONS,
    FakeClock,
    activate_sync0,
    al_status,
    assign_stations,
    download_request,
    mailbox_exchange,
    make_segment,
    map_process_data,
    one,
    program_mailboxes,
    read,
    request_state,
    sync_manager_bytes,
    system_time,
    upload_request,
    write,
)

ERROR = 0x10
ACKNOWLEDGE = 0x10
BOOTSTRAP_NOT_SUPPORTED = 0x0013
INVALID_MAILBOX_CONFIGURATION = 0x0016
SYNC_MANAGER_WATCHDOG = 0x001B
INVALID_OUTPUT_CONFIGURATION = 0x001D
INVALID_INPUT_CONFIGURATION = 0x001E
INVALID_DC_SYNC_CONFIGURATION = 0x0030
DEVICE_STATE = 0x08000022  # CiA 301 abort code
CST = 10
REST = [SyncInput(0.0, 0.0, 0.0)] * 6
OUTPUTS, INPUTS = RECEIVE_PDO.byte_length, TRANSMIT_PDO.byte_length


@pytest.fixture
def clock() -> FakeClock:
    return FakeClock(2 * MILLISECOND)


@pytest.fixture
def safe_op(pre_op):
    map_process_data(pre_op)
    set_state(pre_op, AlState.SAFE_OP)
    assert states(pre_op) == [AlState.SAFE_OP] * 6
    return pre_op


@pytest.fixture
def operational(clock):
    segment = make_segment(clock)
    bring_to_operational(segment, MILLISECOND)
    assert states(segment) == [AlState.OP] * 6
    return segment


def states(segment) -> list[AlState]:
    return [drive.application_layer.state for drive in segment.drives]


def all_status(segment) -> set[tuple[int, int]]:
    return {al_status(segment, station) for station in STATIONS}


def outputs(controlword: int, mode: int = CST, torque: int = 0) -> list[bytes]:
    return [RECEIVE_PDO.layout.pack(controlword, mode, torque)] * 6


def unpack_inputs(inputs: bytes) -> list[tuple]:
    return [
        TRANSMIT_PDO.layout.unpack(inputs[INPUTS * number : INPUTS * (number + 1)])
        for number in range(6)
    ]


def sdo_write(segment, station: int, index: int, subindex: int, data: bytes):
    reply = mailbox_exchange(segment, station, download_request(index, subindex, data))
    assert reply is not None
    return reply


# --------------------------------------------------------------------- INIT → PRE-OP


def test_pre_op_refused_when_the_mailboxes_are_not_programmed(segment) -> None:
    request_state(segment, AlState.PRE_OP | ACKNOWLEDGE)
    assert all_status(segment) == {(AlState.INIT | ERROR, INVALID_MAILBOX_CONFIGURATION)}
    assert states(segment) == [AlState.INIT] * 6


@pytest.mark.parametrize(
    ("sm0", "sm1"),
    [
        (sync_manager_bytes(SYNC_MANAGERS[0], length=64), None),
        (sync_manager_bytes(SYNC_MANAGERS[0], start=0x1200), None),
        (sync_manager_bytes(SYNC_MANAGERS[0], control=0x22), None),
        (None, sync_manager_bytes(SYNC_MANAGERS[1], activate=0)),
        (None, sync_manager_bytes(SYNC_MANAGERS[1], length=32)),
        (None, sync_manager_bytes(SYNC_MANAGERS[1], start=0x1000)),
    ],
    ids=["SM0 length", "SM0 start", "SM0 control", "SM1 off", "SM1 length", "SM1 start"],
)
def test_pre_op_refused_when_a_mailbox_differs_from_the_sii(segment, sm0, sm1) -> None:
    program_mailboxes(segment, sm0=sm0, sm1=sm1)
    request_state(segment, AlState.PRE_OP)
    assert all_status(segment) == {(AlState.INIT | ERROR, INVALID_MAILBOX_CONFIGURATION)}


def test_pre_op_with_the_mailboxes_of_the_sii(segment) -> None:
    program_mailboxes(segment)
    write(segment, STATIONS[0], reg.AL_CONTROL, struct.pack("<H", 0x0012))  # as config_init
    assert al_status(segment, STATIONS[0]) == (AlState.PRE_OP, 0)
    assert al_status(segment, STATIONS[1]) == (AlState.INIT, 0)


def test_a_refusal_stays_until_acknowledged(segment) -> None:
    request_state(segment, AlState.PRE_OP)
    program_mailboxes(segment)
    request_state(segment, AlState.PRE_OP)
    assert all_status(segment) == {(AlState.INIT | ERROR, INVALID_MAILBOX_CONFIGURATION)}
    request_state(segment, AlState.PRE_OP | ACKNOWLEDGE)
    assert all_status(segment) == {(AlState.PRE_OP, 0)}


def test_init_with_acknowledge_clears_the_error(segment) -> None:
    request_state(segment, AlState.PRE_OP)
    request_state(segment, AlState.INIT | ACKNOWLEDGE)
    assert all_status(segment) == {(AlState.INIT, 0)}


def test_boot_is_refused(segment) -> None:
    program_mailboxes(segment)
    request_state(segment, AlState.BOOT)
    assert all_status(segment) == {(AlState.INIT | ERROR, BOOTSTRAP_NOT_SUPPORTED)}
    assert states(segment) == [AlState.INIT] * 6


def test_back_to_init_empties_the_mailbox(pre_op) -> None:
    sm1 = SYNC_MANAGERS[1]
    write(pre_op, STATIONS[0], SYNC_MANAGERS[0].start, upload_request(0x1000, 0).ljust(128, b"\0"))
    assert read(pre_op, STATIONS[0], reg.SYNC_MANAGER_BASE + 13, 1)[0][0] & 0x08
    request_state(pre_op, AlState.INIT)
    assert not read(pre_op, STATIONS[0], reg.SYNC_MANAGER_BASE + 13, 1)[0][0] & 0x08
    assert read(pre_op, STATIONS[0], sm1.start, sm1.length)[1] == 0


# ------------------------------------------------------------------ PRE-OP → SAFE-OP


def test_safe_op_refused_for_a_wrong_output_length(pre_op) -> None:
    map_process_data(pre_op, outputs_length=OUTPUTS - 1)
    request_state(pre_op, AlState.SAFE_OP)
    assert all_status(pre_op) == {(AlState.PRE_OP | ERROR, INVALID_OUTPUT_CONFIGURATION)}
    assert states(pre_op) == [AlState.PRE_OP] * 6


def test_safe_op_refused_for_a_wrong_input_length(pre_op) -> None:
    map_process_data(pre_op, inputs_length=INPUTS - 1)
    request_state(pre_op, AlState.SAFE_OP)
    assert all_status(pre_op) == {(AlState.PRE_OP | ERROR, INVALID_INPUT_CONFIGURATION)}


def test_safe_op_refused_without_process_data_sync_managers(pre_op) -> None:
    request_state(pre_op, AlState.SAFE_OP)
    assert all_status(pre_op) == {(AlState.PRE_OP | ERROR, INVALID_OUTPUT_CONFIGURATION)}


def test_safe_op_refused_for_a_moved_output_buffer(pre_op) -> None:
    map_process_data(pre_op)
    for station in STATIONS:
        write(
            pre_op,
            station,
            reg.SYNC_MANAGER_BASE + 16,
            sync_manager_bytes(SYNC_MANAGERS[2], start=0x1200),
        )
    request_state(pre_op, AlState.SAFE_OP)
    assert all_status(pre_op) == {(AlState.PRE_OP | ERROR, INVALID_OUTPUT_CONFIGURATION)}


def test_safe_op_with_the_pdo_lengths(pre_op) -> None:
    map_process_data(pre_op)
    request_state(pre_op, AlState.SAFE_OP)
    assert all_status(pre_op) == {(AlState.SAFE_OP, 0)}


def sync0_everywhere(segment, cycle_ns: int) -> None:
    for station in STATIONS:
        start = (system_time(segment, station) // cycle_ns + 100) * cycle_ns
        activate_sync0(segment, station, start, cycle_ns)


def test_safe_op_refused_for_a_sync0_cycle_other_than_the_drives(pre_op) -> None:
    map_process_data(pre_op)
    sync0_everywhere(pre_op, 2 * MILLISECOND)
    request_state(pre_op, AlState.SAFE_OP)
    assert all_status(pre_op) == {(AlState.PRE_OP | ERROR, INVALID_DC_SYNC_CONFIGURATION)}


def test_safe_op_with_the_drives_sync0_cycle(pre_op) -> None:
    map_process_data(pre_op)
    sync0_everywhere(pre_op, MILLISECOND)
    request_state(pre_op, AlState.SAFE_OP)
    assert all_status(pre_op) == {(AlState.SAFE_OP, 0)}


def test_a_two_millisecond_drive_takes_a_two_millisecond_sync0(clock) -> None:
    segment = make_segment(clock, cycle_s=2e-3)
    assign_stations(segment)
    program_mailboxes(segment)
    set_state(segment, AlState.PRE_OP)
    map_process_data(segment)
    sync0_everywhere(segment, 2 * MILLISECOND)
    request_state(segment, AlState.SAFE_OP)
    assert all_status(segment) == {(AlState.SAFE_OP, 0)}


def test_pdo_assignment_writable_in_pre_op(pre_op) -> None:
    reply = sdo_write(pre_op, STATIONS[0], 0x1C12, 0, b"\x01")
    assert reply.service == 3
    assert reply.command == 0x60
    assert reply.index == (0x1C12, 0)


def test_pdo_assignment_not_writable_in_safe_op(safe_op) -> None:
    reply = sdo_write(safe_op, STATIONS[0], 0x1C12, 0, b"\x00")
    assert reply.service == 2
    assert reply.command == 0x80
    assert reply.abort_code == DEVICE_STATE
    assert safe_op.drives[0].pdo_assigned[2] is True


def test_unassigned_outputs_need_their_sync_manager_off(pre_op) -> None:
    for station in STATIONS:
        assert sdo_write(pre_op, station, 0x1C12, 0, b"\x00").command == 0x60
    map_process_data(pre_op)
    request_state(pre_op, AlState.SAFE_OP)
    assert all_status(pre_op) == {(AlState.PRE_OP | ERROR, INVALID_OUTPUT_CONFIGURATION)}
    map_process_data(pre_op, outputs_length=0)
    request_state(pre_op, AlState.SAFE_OP | ACKNOWLEDGE)
    assert all_status(pre_op) == {(AlState.SAFE_OP, 0)}


# --------------------------------------------------------------------- SAFE-OP → OP


def test_op_requested_before_any_outputs_waits_for_them(safe_op) -> None:
    request_state(safe_op, AlState.OP)
    assert all_status(safe_op) == {(AlState.SAFE_OP, 0)}
    assert states(safe_op) == [AlState.SAFE_OP] * 6
    _inputs, working_counter = process_data_exchange(safe_op, outputs(0))
    assert working_counter == 18
    assert all_status(safe_op) == {(AlState.OP, 0)}


def test_op_after_outputs_is_entered_at_once(safe_op) -> None:
    process_data_exchange(safe_op, outputs(0))
    request_state(safe_op, AlState.OP)
    assert all_status(safe_op) == {(AlState.OP, 0)}


def test_op_from_pre_op_is_an_invalid_state_change(pre_op) -> None:
    map_process_data(pre_op)
    request_state(pre_op, AlState.OP)
    assert all_status(pre_op) == {(AlState.PRE_OP | ERROR, 0x0011)}


# ---------------------------------------------------------------------- process data


def test_process_data_counts_nothing_in_pre_op(pre_op) -> None:
    map_process_data(pre_op)
    inputs, working_counter = process_data_exchange(pre_op, outputs(0x0F))
    assert working_counter == 0
    assert inputs == bytes(6 * INPUTS)
    assert [esc.outputs_written for esc in pre_op.slaves] == [0] * 6


def test_process_data_counts_three_per_slave_in_safe_op(safe_op) -> None:
    assert process_data_exchange(safe_op, outputs(0))[1] == 18


def test_process_data_counts_three_per_slave_in_op(operational) -> None:
    assert process_data_exchange(operational, outputs(0))[1] == 18


def test_process_data_leaves_bytes_outside_the_windows_alone(operational) -> None:
    image = b"".join(outputs(0x0F)) + bytes(6 * INPUTS) + b"\x5a" * 10
    data, working_counter = one(operational, Command.LRW, 0, 0, image)
    assert working_counter == 18
    assert data[: 6 * OUTPUTS] == image[: 6 * OUTPUTS]
    assert data[-10:] == b"\x5a" * 10


def test_each_slave_takes_its_own_outputs(operational) -> None:
    frames = [RECEIVE_PDO.layout.pack(0, CST, 10 * number) for number in range(6)]
    process_data_exchange(operational, frames)
    for esc, frame in zip(operational.slaves, frames, strict=True):
        start = SYNC_MANAGERS[2].start
        assert bytes(esc.memory[start : start + OUTPUTS]) == frame


def test_outputs_are_ignored_in_safe_op(safe_op) -> None:
    for cycle in range(10):
        process_data_exchange(safe_op, outputs(0x06))
        safe_op.tick(cycle, REST)
    assert {drive.power.state for drive in safe_op.drives} == {PowerState.SWITCH_ON_DISABLED}


def test_inputs_are_sent_in_safe_op(safe_op) -> None:
    for cycle in range(2):
        process_data_exchange(safe_op, outputs(0))
        safe_op.tick(cycle, REST)
    inputs, _working_counter = process_data_exchange(safe_op, outputs(0))
    statuswords = [values[0] for values in unpack_inputs(inputs)]
    assert statuswords == [drive.power.statusword for drive in safe_op.drives]
    assert all(statusword & 0x4F == 0x40 for statusword in statuswords)  # switch on disabled


def test_ticks_walk_the_drives_to_operation_enabled(operational) -> None:
    cycle = 0
    for controlword in (0x06, 0x07, 0x0F):
        for _ in range(3):
            process_data_exchange(operational, outputs(controlword))
            operational.tick(cycle, REST)
            cycle += 1
    assert {drive.power.state for drive in operational.drives} == {PowerState.OPERATION_ENABLED}
    inputs, working_counter = process_data_exchange(operational, outputs(0x0F))
    assert working_counter == 18
    for values, drive in zip(unpack_inputs(inputs), operational.drives, strict=True):
        statusword, mode_display, position, velocity, torque, error_code = values
        assert statusword & 0x6F == 0x27  # operation enabled
        assert statusword == drive.power.statusword
        assert mode_display == CST
        assert (torque, error_code) == (0, 0)
        assert drive.od.upload(0x6064, 0)[1] == struct.pack("<i", position)
        assert drive.od.upload(0x606C, 0)[1] == struct.pack("<i", velocity)


def test_target_torque_reaches_the_drive_in_operation_enabled(operational) -> None:
    cycle = 0
    for controlword in (0x06, 0x07, 0x0F):
        for _ in range(3):
            process_data_exchange(operational, outputs(controlword))
            operational.tick(cycle, REST)
            cycle += 1
    process_data_exchange(operational, outputs(0x0F, torque=25))
    answers = operational.tick(cycle, REST)
    assert [inputs.torque_per_mille for inputs, _command in answers] == [25] * 6
    inputs, _working_counter = process_data_exchange(operational, outputs(0x0F, torque=25))
    assert [values[4] for values in unpack_inputs(inputs)] == [25] * 6


def missed_sync_events(segment, station: int) -> int:
    reply = mailbox_exchange(segment, station, upload_request(0x1C32, 0x0B))
    assert reply is not None
    assert reply.command == 0x4B
    return struct.unpack_from("<H", reply.sdo, 4)[0]


def test_a_tick_without_fresh_outputs_counts_a_missed_sm_event(operational) -> None:
    process_data_exchange(operational, outputs(0))
    operational.tick(0, REST)
    before = missed_sync_events(operational, STATIONS[0])
    operational.tick(1, REST)
    assert missed_sync_events(operational, STATIONS[0]) == before + 1
    process_data_exchange(operational, outputs(0))
    operational.tick(2, REST)
    assert missed_sync_events(operational, STATIONS[0]) == before + 1
    assert [drive.od.upload(0x1C32, 0x0B)[1] for drive in operational.drives] == [
        struct.pack("<H", before + 1)
    ] * 6


def test_recovery_after_the_watchdog(clock, operational) -> None:
    clock.advance(200 * MILLISECOND)
    assert len(operational.check_watchdogs()) == 6
    assert all_status(operational) == {(AlState.SAFE_OP | ERROR, SYNC_MANAGER_WATCHDOG)}
    request_state(operational, AlState.SAFE_OP | ACKNOWLEDGE)
    assert all_status(operational) == {(AlState.SAFE_OP, 0)}
    request_state(operational, AlState.OP)
    assert all_status(operational) == {(AlState.SAFE_OP, 0)}
    process_data_exchange(operational, outputs(0))
    assert all_status(operational) == {(AlState.OP, 0)}


def test_op_with_acknowledge_after_the_watchdog_waits_for_outputs(clock, operational) -> None:
    clock.advance(200 * MILLISECOND)
    assert len(operational.check_watchdogs()) == 6
    request_state(operational, AlState.OP | ACKNOWLEDGE)
    assert all_status(operational) == {(AlState.SAFE_OP, 0)}
    process_data_exchange(operational, outputs(0))
    assert all_status(operational) == {(AlState.OP, 0)}


def test_a_tick_places_the_inputs_inside_the_esc_memory(segment) -> None:
    end = reg.MEMORY_SIZE - 4
    sm3 = sync_manager_bytes(SYNC_MANAGERS[3], start=end)
    write(segment, STATIONS[0], reg.SYNC_MANAGER_BASE + 24, sm3)
    segment.tick(0, REST)
    size = len(segment.slaves[0].memory)
    assert size == reg.MEMORY_SIZE
