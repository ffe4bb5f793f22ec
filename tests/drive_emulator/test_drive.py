"""The pure CST drive (drive_emulator/drive.py), driven as a master would drive it.

A :class:`Bench` plays the master's side: AL requests through the mailbox, one output
frame per cycle, the CiA 402 enabling sequence of :func:`contract.cia402.next_enabling_controlword`.
The Sync0 rules come from the module docstring: a frame leaves the master
``output_lead_s`` before k·T, reaches the slave ``bus_latency_s`` later, and is applied only
if that is no later than Sync0 (k·T + j_k); ``watchdog_s`` without frames drops the slave
out of OP with a fault.
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from contract.arm import ENCODER_COUNTS_PER_MOTOR_REV, JOINTS
from contract.cia402 import (
    STATUSWORD_FOLLOWS_COMMAND,
    STATUSWORD_INTERNAL_LIMIT_ACTIVE,
    PowerState,
    next_enabling_controlword,
    power_state_from_statusword,
)
from contract.errors import ConfigError
from contract.ethercat import (
    AL_STATUS_ERROR_FLAG,
    AL_STATUS_INVALID_STATE_CHANGE,
    AL_STATUS_NO_VALID_OUTPUTS,
    AL_STATUS_SYNC_MANAGER_WATCHDOG,
    AlState,
)
from contract.jitter import GaussianJitter
from contract.wire import InputFrame, MailboxRequest, MailboxResponse, MailboxService, RxPdo
from drive_emulator.current_loop import CurrentLoopConfig
from drive_emulator.drive import (
    MODE_CYCLIC_SYNCHRONOUS_TORQUE,
    WATCHDOG_ERROR_CODE,
    Drive,
    DriveConfig,
    SyncInput,
)
from drive_emulator.encoder import EncoderConfig
from drive_emulator.object_dictionary import SdoAbort

CST = 10  # CiA 402 modes of operation: cyclic synchronous torque
REST = SyncInput(0.0, 0.0, 0.0)
ABORT_DEVICE_STATE = 0x08000022  # CiA 301


class FixedJitter:
    """A jitter model whose Sync0 offset the test sets (and may change between cycles)."""

    def __init__(self, offset_s: float = 0.0) -> None:
        self.offset_s = offset_s

    def draw(self, rng: np.random.Generator, cycle: int) -> float:
        return self.offset_s


class Bench:
    """One drive and the master's side of the conversation."""

    def __init__(self, config: DriveConfig) -> None:
        self.drive = Drive(config)
        self.cycle_number = 0
        self.controlword = 0
        self.inputs: InputFrame | None = None
        self.command = None

    # --- mailbox
    def al(self, state: AlState | int, acknowledge: bool = False) -> MailboxResponse:
        return self.drive.mailbox(
            MailboxRequest(MailboxService.AL_CONTROL, int(state), int(acknowledge))
        )

    def upload(self, index: int, subindex: int) -> MailboxResponse:
        return self.drive.mailbox(MailboxRequest(MailboxService.SDO_UPLOAD, index, subindex))

    def download(self, index: int, subindex: int, data: bytes) -> MailboxResponse:
        return self.drive.mailbox(
            MailboxRequest(MailboxService.SDO_DOWNLOAD, index, subindex, data)
        )

    # --- process data
    def cycle(self, output: RxPdo | None, sync: SyncInput = REST):
        self.inputs, self.command = self.drive.cycle(self.cycle_number, output, sync)
        self.cycle_number += 1
        return self.inputs, self.command

    def send(self, controlword: int, torque: int = 0, mode: int = CST, sync: SyncInput = REST):
        self.controlword = controlword
        return self.cycle(RxPdo(controlword, mode, torque), sync)

    @property
    def power_state(self) -> PowerState:
        assert self.inputs is not None
        return power_state_from_statusword(self.inputs.statusword)

    def to_op(self) -> None:
        """INIT -> PRE-OP -> SAFE-OP, one frame, -> OP (the master's bring-up)."""
        assert self.al(AlState.PRE_OP).index == AlState.PRE_OP
        assert self.al(AlState.SAFE_OP).index == AlState.SAFE_OP
        self.send(0)
        response = self.al(AlState.OP)
        assert response.index == AlState.OP, response
        assert response.abort_code == 0

    def enable(self, torque: int = 0, mode: int = CST, max_cycles: int = 20) -> list:
        """Walk the power state machine to Operation enabled; the cycles' (inputs, command)."""
        history = []
        if self.inputs is None:
            history.append(self.send(0, torque, mode))
        for _ in range(max_cycles):
            if self.power_state is PowerState.OPERATION_ENABLED:
                return history
            word = next_enabling_controlword(self.inputs.statusword, self.controlword)
            history.append(self.send(word, torque, mode))
        raise AssertionError(f"not enabled after {max_cycles} cycles: {self.power_state}")


def running(slave: int = 2, **config) -> Bench:
    bench = Bench(DriveConfig(slave=slave, **config))
    bench.to_op()
    bench.enable()
    return bench


def u32(response: MailboxResponse) -> int:
    assert response.abort_code == 0, hex(response.abort_code)
    assert len(response.data) == 4
    return struct.unpack("<I", response.data)[0]


# ---------------------------------------------------------------- configuration


@pytest.mark.parametrize(
    "config",
    [
        dict(slave=0),
        dict(slave=7),
        dict(slave=1, cycle_s=5e-5),
        dict(slave=1, cycle_s=0.2),
        dict(slave=1, output_lead_s=2e-3),
        dict(slave=1, output_lead_s=-1e-6),
        dict(slave=1, bus_latency_s=-1e-6),
        dict(slave=1, watchdog_s=0.5e-3),
        dict(slave=1, watchdog_s=61.0),
        dict(slave=1, standstill_rad_s=0.0),
    ],
)
def test_config_rejects_bad_values(config) -> None:
    with pytest.raises(ConfigError):
        DriveConfig(**config)


# ------------------------------------------------------------ application layer


def test_starts_in_init_and_walks_to_op_only_after_a_frame() -> None:
    bench = Bench(DriveConfig(slave=3))
    status = bench.drive.mailbox(MailboxRequest(MailboxService.AL_STATUS, 0, 0))
    assert status.index == AlState.INIT
    assert status.abort_code == 0

    refused = bench.al(AlState.OP)  # INIT -> OP is no ESM transition
    assert refused.index == AlState.INIT | AL_STATUS_ERROR_FLAG
    assert refused.abort_code == AL_STATUS_INVALID_STATE_CHANGE

    assert bench.al(AlState.PRE_OP, acknowledge=True).index == AlState.PRE_OP
    assert bench.al(AlState.SAFE_OP).index == AlState.SAFE_OP

    no_outputs = bench.al(AlState.OP)
    assert no_outputs.index == AlState.SAFE_OP | AL_STATUS_ERROR_FLAG
    assert no_outputs.abort_code == AL_STATUS_NO_VALID_OUTPUTS

    inputs, _ = bench.send(0)
    assert inputs.al_state == AlState.SAFE_OP | AL_STATUS_ERROR_FLAG
    assert inputs.al_status_code == AL_STATUS_NO_VALID_OUTPUTS

    accepted = bench.al(AlState.OP, acknowledge=True)
    assert accepted.index == AlState.OP
    assert accepted.abort_code == 0
    inputs, _ = bench.send(0)
    assert inputs.al_state == AlState.OP
    assert inputs.al_status_code == 0


def test_frames_before_safe_op_do_not_count_as_valid_outputs() -> None:
    bench = Bench(DriveConfig(slave=1))
    bench.al(AlState.PRE_OP)
    inputs, _ = bench.send(0)
    assert inputs.working_counter == 0  # the drive did not take the outputs...
    bench.al(AlState.SAFE_OP)
    response = bench.al(AlState.OP)  # ...so OP must wait for a frame in SAFE-OP
    assert response.abort_code == AL_STATUS_NO_VALID_OUTPUTS


def test_outputs_are_ignored_in_safe_op() -> None:
    """In SAFE-OP the enabling sequence has no effect: the drive sees controlword 0."""
    bench = Bench(DriveConfig(slave=2))
    bench.al(AlState.PRE_OP)
    bench.al(AlState.SAFE_OP)
    bench.send(0)
    for _ in range(10):
        word = next_enabling_controlword(bench.inputs.statusword, bench.controlword)
        _, command = bench.send(word, torque=500)
        assert bench.power_state is PowerState.SWITCH_ON_DISABLED
        assert command.brake_engaged
        assert command.torque_nm == 0.0


# --------------------------------------------------------------------- mailbox


def test_sdo_is_refused_in_init() -> None:
    bench = Bench(DriveConfig(slave=1))
    upload = bench.upload(0x1000, 0)
    assert upload.abort_code == ABORT_DEVICE_STATE
    assert upload.data == b""
    download = bench.download(0x6072, 0, (1000).to_bytes(2, "little"))
    assert download.abort_code == ABORT_DEVICE_STATE
    bench.al(AlState.PRE_OP)
    assert bench.upload(0x1000, 0).abort_code == 0
    # The refused download changed nothing.
    assert bench.upload(0x6072, 0).data == JOINTS[0].max_torque_per_mille.to_bytes(2, "little")


def test_mailbox_echoes_the_request() -> None:
    bench = Bench(DriveConfig(slave=4))
    bench.al(AlState.PRE_OP)
    request = MailboxRequest(MailboxService.SDO_UPLOAD, 0x6076, 0, cycle=1234)
    response = bench.drive.mailbox(request)
    assert (response.service, response.index, response.subindex, response.cycle) == (
        MailboxService.SDO_UPLOAD,
        0x6076,
        0,
        1234,
    )
    missing = bench.upload(0x6076, 1)
    assert missing.abort_code == SdoAbort.NO_SUBINDEX
    assert bench.upload(0x5FFF, 0).abort_code == SdoAbort.NO_OBJECT
    assert bench.download(0x6076, 0, bytes(4)).abort_code == SdoAbort.READ_ONLY


@pytest.mark.parametrize("slave", range(1, 7))
def test_sdo_drive_train_objects_match_the_arm(slave: int) -> None:
    joint = JOINTS[slave - 1]
    bench = Bench(DriveConfig(slave=slave))
    bench.al(AlState.PRE_OP)
    # 0x6076 motor rated torque, in mN·m (CiA 402), at the motor.
    rated_mnm = u32(bench.upload(0x6076, 0))
    assert abs(rated_mnm - joint.motor_rated_torque_nm * 1000) <= 0.5
    # 0x608F position encoder resolution: increments per motor revolutions.
    increments, motor_revolutions = u32(bench.upload(0x608F, 1)), u32(bench.upload(0x608F, 2))
    assert increments / motor_revolutions == ENCODER_COUNTS_PER_MOTOR_REV
    # 0x6091 gear ratio: motor revolutions per shaft revolutions, whole numbers.
    motor, shaft = u32(bench.upload(0x6091, 1)), u32(bench.upload(0x6091, 2))
    assert motor > 0
    assert shaft > 0
    assert motor / shaft == pytest.approx(joint.gear_ratio, rel=1e-12)
    # Together they give the counts per radian the encoder uses.
    counts_per_rad = increments / motor_revolutions * motor / shaft / (2 * math.pi)
    assert counts_per_rad == pytest.approx(joint.counts_per_rad, rel=1e-12)
    # 0x6072 max torque [per mille of rated], at most the joint's peak.
    max_torque = bench.upload(0x6072, 0)
    assert struct.unpack("<H", max_torque.data)[0] == joint.max_torque_per_mille
    assert (
        bench.download(0x6072, 0, (joint.max_torque_per_mille + 1).to_bytes(2, "little")).abort_code
        == SdoAbort.VALUE_TOO_HIGH
    )


def test_identity_objects() -> None:
    bench = Bench(DriveConfig(slave=5))
    bench.al(AlState.PRE_OP)
    device_type = u32(bench.upload(0x1000, 0))
    assert device_type & 0xFFFF == 402  # CiA 402 profile
    assert u32(bench.upload(0x1018, 4)) == 5  # serial number: the slave
    assert u32(bench.upload(0x6502, 0)) & (1 << 9)  # supported modes: CST
    assert struct.unpack("<I", bench.upload(0x1C32, 2).data)[0] == 1_000_000  # 1 ms [ns]


# ---------------------------------------------------------- torque and brake


def test_torque_reaches_the_plant_only_in_operation_enabled() -> None:
    joint = JOINTS[1]
    bench = Bench(DriveConfig(slave=2))
    bench.to_op()
    for inputs, command in bench.enable(torque=500):
        if power_state_from_statusword(inputs.statusword) is PowerState.OPERATION_ENABLED:
            continue
        assert command.brake_engaged
        assert command.torque_nm == 0.0
        assert inputs.torque_per_mille == 0
    inputs, command = bench.send(0x0F, torque=500)
    assert bench.power_state is PowerState.OPERATION_ENABLED
    assert not command.brake_engaged
    assert inputs.torque_per_mille == 500
    assert inputs.mode_display == CST
    assert inputs.statusword & STATUSWORD_FOLLOWS_COMMAND
    assert command.torque_nm == pytest.approx(0.5 * joint.motor_rated_torque_nm * joint.gear_ratio)
    assert command.joint == 2
    assert command.cycle == inputs.cycle == bench.cycle_number - 1

    # Disable operation (transition 5): brake on, torque off at once.
    inputs, command = bench.send(0x07, torque=500)
    assert bench.power_state is PowerState.SWITCHED_ON
    assert command.brake_engaged
    assert command.torque_nm == 0.0
    assert inputs.torque_per_mille == 0
    assert not inputs.statusword & STATUSWORD_FOLLOWS_COMMAND


@pytest.mark.parametrize("mode", [0, 8, 9, -1])
def test_no_torque_without_the_cst_mode(mode: int) -> None:
    bench = Bench(DriveConfig(slave=3))
    bench.to_op()
    bench.enable(torque=800, mode=mode)
    for _ in range(3):
        inputs, command = bench.send(0x0F, torque=800, mode=mode)
        assert bench.power_state is PowerState.OPERATION_ENABLED
        assert inputs.mode_display != CST
        assert inputs.torque_per_mille == 0
        assert command.torque_nm == 0.0
    assert MODE_CYCLIC_SYNCHRONOUS_TORQUE == CST


@pytest.mark.parametrize("mode", [0, 8])
def test_brake_stays_engaged_when_no_torque_is_applied(mode: int) -> None:
    bench = Bench(DriveConfig(slave=2))
    bench.to_op()
    bench.enable(torque=800, mode=mode)
    _, command = bench.send(0x0F, torque=800, mode=mode)
    assert command.torque_nm == 0.0
    assert command.brake_engaged


@settings(max_examples=60, deadline=None)
@given(
    slave=st.integers(1, 6),
    max_torque=st.integers(0, 3000),
    target=st.integers(-32768, 32767),
)
def test_torque_is_clamped_to_max_torque(slave: int, max_torque: int, target: int) -> None:
    joint = JOINTS[slave - 1]
    bench = running(slave)
    response = bench.download(0x6072, 0, max_torque.to_bytes(2, "little"))
    assert response.abort_code == 0
    inputs, command = bench.send(0x0F, torque=target)
    expected = max(-max_torque, min(max_torque, target))
    assert inputs.torque_per_mille == expected
    limited = bool(inputs.statusword & STATUSWORD_INTERNAL_LIMIT_ACTIVE)
    assert limited == (abs(target) > max_torque)
    assert command.torque_nm == pytest.approx(expected / 1000 * joint.rated_torque_nm, rel=1e-12)
    assert abs(command.torque_nm) <= joint.rated_torque_nm * max_torque / 1000 * (1 + 1e-12)
    # The internal-limit bit comes on top of the state coding.
    assert power_state_from_statusword(inputs.statusword) is PowerState.OPERATION_ENABLED


def test_default_max_torque_is_the_joints_peak() -> None:
    joint = JOINTS[0]
    bench = running(1)
    inputs, command = bench.send(0x0F, torque=32767)
    assert inputs.torque_per_mille == joint.max_torque_per_mille
    assert inputs.statusword & STATUSWORD_INTERNAL_LIMIT_ACTIVE
    assert command.torque_nm == pytest.approx(joint.max_torque_nm, rel=1e-12)
    inputs, command = bench.send(0x0F, torque=-joint.max_torque_per_mille)
    assert inputs.torque_per_mille == -joint.max_torque_per_mille
    assert not inputs.statusword & STATUSWORD_INTERNAL_LIMIT_ACTIVE


# ----------------------------------------------------------------------- Sync0

LEAD_S = 50e-6
LATENCY_S = 5e-6
ARRIVAL_S = -LEAD_S + LATENCY_S  # the frame reaches the slave 45 µs before k·T


def test_a_frame_after_sync0_is_not_applied_and_counted() -> None:
    jitter = FixedJitter(0.0)
    bench = running(2, jitter=jitter, output_lead_s=LEAD_S, bus_latency_s=LATENCY_S)
    inputs, command = bench.send(0x0F, torque=100)
    assert inputs.torque_per_mille == 100
    assert inputs.missed_sync_events == 0
    applied_nm = command.torque_nm

    jitter.offset_s = -100e-6  # Sync0 fires 55 µs before the frame arrives
    for missed in (1, 2, 3):
        inputs, command = bench.send(0x0F, torque=700)
        assert inputs.torque_per_mille == 100
        assert command.torque_nm == applied_nm
        assert not command.brake_engaged
        assert inputs.missed_sync_events == missed
        assert inputs.sync0_offset_ns == -100_000
        assert command.offset_ns == -100_000
        assert inputs.working_counter == 3  # the frame itself did arrive
    assert bench.upload(0x1C32, 0x0B).data == (3).to_bytes(2, "little")

    jitter.offset_s = ARRIVAL_S + 5e-6  # Sync0 5 µs after the frame: in time again
    inputs, command = bench.send(0x0F, torque=700)
    assert inputs.torque_per_mille == 700
    assert command.torque_nm > applied_nm
    assert inputs.missed_sync_events == 3


def test_late_frames_keep_the_previous_controlword() -> None:
    """A disable sent in a late frame does not reach the drive; the next in-time one does."""
    jitter = FixedJitter(0.0)
    bench = running(2, jitter=jitter, output_lead_s=LEAD_S, bus_latency_s=LATENCY_S)
    jitter.offset_s = ARRIVAL_S - 5e-6
    bench.send(0x07, torque=0)
    assert bench.power_state is PowerState.OPERATION_ENABLED
    jitter.offset_s = ARRIVAL_S + 5e-6
    bench.send(0x07, torque=0)
    assert bench.power_state is PowerState.SWITCHED_ON


def test_always_early_sync0_never_enables() -> None:
    bench = Bench(
        DriveConfig(
            slave=1, jitter=FixedJitter(-200e-6), output_lead_s=LEAD_S, bus_latency_s=LATENCY_S
        )
    )
    bench.to_op()
    for cycle in range(1, 11):
        word = next_enabling_controlword(bench.inputs.statusword, bench.controlword)
        inputs, command = bench.send(word, torque=500)
        assert inputs.missed_sync_events == cycle
        assert bench.power_state is PowerState.SWITCH_ON_DISABLED
        assert command.brake_engaged


def test_missed_events_are_only_counted_in_op() -> None:
    bench = Bench(
        DriveConfig(
            slave=1, jitter=FixedJitter(-200e-6), output_lead_s=LEAD_S, bus_latency_s=LATENCY_S
        )
    )
    bench.al(AlState.PRE_OP)
    bench.al(AlState.SAFE_OP)
    for _ in range(5):
        inputs, _ = bench.send(0)
        assert inputs.missed_sync_events == 0


def test_default_timing_applies_frames_under_small_jitter() -> None:
    """Default lead 0.5 ms: a ±20 µs Gaussian Sync0 never misses its frame."""
    bench = running(4, jitter=GaussianJitter(20e-6), seed=3)
    for torque in range(-100, 100, 7):
        inputs, _ = bench.send(0x0F, torque=torque)
        assert inputs.torque_per_mille == torque
        assert inputs.missed_sync_events == 0
        assert abs(inputs.sync0_offset_ns) < 200_000


@given(
    position=st.floats(-1.0, 1.0),
    velocity=st.floats(-3.0, 3.0),
    age=st.floats(0.0, 2e-3),
    offset=st.floats(-100e-6, 100e-6),
)
@settings(max_examples=50, deadline=None)
def test_encoder_is_latched_at_sync0(position, velocity, age, offset) -> None:
    """Position actual: the state extrapolated by its age plus the Sync0 offset, quantised."""
    joint = JOINTS[1]
    bench = Bench(DriveConfig(slave=2, jitter=FixedJitter(offset)))
    inputs, _ = bench.cycle(None, SyncInput(position, velocity, age))
    latched = (position + velocity * (age + offset)) * joint.counts_per_rad
    assert abs(inputs.position_counts - latched) <= 0.5 + 1e-6
    assert inputs.velocity_counts_s == 0  # no previous latch to difference with
    assert inputs.sync0_offset_ns == round(offset * 1e9)
    later, _ = bench.cycle(None, SyncInput(position + 1e-3, velocity, age))
    assert later.velocity_counts_s == round((later.position_counts - inputs.position_counts) / 1e-3)


# -------------------------------------------------------------------- watchdog

WATCHDOG_CYCLES = 10  # watchdog_s / cycle_s below


def _lose_frames(bench: Bench, count: int) -> None:
    for _ in range(count):
        bench.cycle(None)


def test_watchdog_drops_to_safe_op_with_a_fault() -> None:
    bench = running(2, watchdog_s=10e-3)
    inputs, command = bench.send(0x0F, torque=400)
    held_nm = command.torque_nm
    assert held_nm != 0.0

    for _ in range(WATCHDOG_CYCLES - 1):
        inputs, command = bench.cycle(None)
        assert inputs.working_counter == 0
        assert inputs.al_state == AlState.OP
        assert bench.power_state is PowerState.OPERATION_ENABLED
        assert command.torque_nm == held_nm  # the last set-point stays
        assert not command.brake_engaged

    inputs, command = bench.cycle(None)  # watchdog_s without a frame
    assert inputs.working_counter == 0
    assert inputs.al_state == AlState.SAFE_OP | AL_STATUS_ERROR_FLAG
    assert inputs.al_status_code == AL_STATUS_SYNC_MANAGER_WATCHDOG
    assert inputs.error_code == WATCHDOG_ERROR_CODE
    assert bench.power_state in (PowerState.FAULT_REACTION_ACTIVE, PowerState.FAULT)
    assert command.brake_engaged
    assert command.torque_nm == 0.0
    assert inputs.torque_per_mille == 0

    for _ in range(5):
        inputs, command = bench.cycle(None)
        assert command.brake_engaged
        assert command.torque_nm == 0.0
    assert bench.power_state is PowerState.FAULT
    assert inputs.error_code == WATCHDOG_ERROR_CODE
    assert inputs.al_state == AlState.SAFE_OP | AL_STATUS_ERROR_FLAG
    assert bench.upload(0x603F, 0).data == WATCHDOG_ERROR_CODE.to_bytes(2, "little")
    assert bench.upload(0x1001, 0).data == b"\x01"
    assert WATCHDOG_ERROR_CODE == 0x8130  # CiA 301: life guard / heartbeat error


def test_a_frame_resets_the_watchdog() -> None:
    bench = running(2, watchdog_s=10e-3)
    for _ in range(3):
        _lose_frames(bench, WATCHDOG_CYCLES - 1)
        inputs, _ = bench.send(0x0F, torque=10)
        assert inputs.al_state == AlState.OP
        assert inputs.working_counter == 3
    assert bench.power_state is PowerState.OPERATION_ENABLED


def test_recovery_after_a_watchdog_without_a_new_drive() -> None:
    bench = running(3, watchdog_s=10e-3)
    _lose_frames(bench, WATCHDOG_CYCLES + 3)
    assert bench.power_state is PowerState.FAULT

    # OP needs a valid frame first, even with the acknowledge.
    refused = bench.al(AlState.OP, acknowledge=True)
    assert refused.abort_code == AL_STATUS_NO_VALID_OUTPUTS
    bench.send(0)
    accepted = bench.al(AlState.OP, acknowledge=True)
    assert accepted.index == AlState.OP
    assert accepted.abort_code == 0

    history = bench.enable(torque=250)
    states = [power_state_from_statusword(inputs.statusword) for inputs, _ in history]
    assert PowerState.SWITCH_ON_DISABLED in states  # through fault reset
    inputs, command = bench.send(0x0F, torque=250)
    assert bench.power_state is PowerState.OPERATION_ENABLED
    assert inputs.error_code == 0
    assert inputs.al_state == AlState.OP
    assert inputs.torque_per_mille == 250
    assert not command.brake_engaged
    assert command.torque_nm == pytest.approx(0.25 * JOINTS[2].rated_torque_nm)


def test_watchdog_outside_op_raises_no_fault() -> None:
    bench = Bench(DriveConfig(slave=1, watchdog_s=5e-3))
    bench.al(AlState.PRE_OP)
    bench.al(AlState.SAFE_OP)
    bench.send(0)
    _lose_frames(bench, 20)
    assert bench.inputs.al_state == AlState.SAFE_OP
    assert bench.inputs.error_code == 0
    assert bench.power_state is PowerState.SWITCH_ON_DISABLED


# ------------------------------------------------------------- working counter


def test_working_counter_by_state_and_loss() -> None:
    bench = Bench(DriveConfig(slave=6))
    inputs, _ = bench.send(0)
    assert inputs.working_counter == 0  # INIT
    bench.al(AlState.PRE_OP)
    inputs, _ = bench.send(0)
    assert inputs.working_counter == 0
    bench.al(AlState.SAFE_OP)
    inputs, _ = bench.send(0)
    assert inputs.working_counter == 3
    assert bench.al(AlState.OP).index == AlState.OP
    inputs, _ = bench.send(0)
    assert inputs.working_counter == 3
    inputs, _ = bench.cycle(None)
    assert inputs.working_counter == 0
    inputs, _ = bench.send(0)
    assert inputs.working_counter == 3


def test_inputs_identify_the_slave_and_echo_the_cycle() -> None:
    bench = running(5)
    for _ in range(3):
        inputs, command = bench.send(0x0F)
        assert inputs.slave == 5
        assert command.joint == 5
        assert inputs.cycle == command.cycle == bench.cycle_number - 1


# ---------------------------------------------------------------- determinism


def _session(seed: int, lose: frozenset[int] = frozenset()) -> list[InputFrame]:
    """A scripted session under Gaussian jitter; cycles in ``lose`` have no frame."""
    config = DriveConfig(
        slave=4,
        jitter=GaussianJitter(150e-6),
        output_lead_s=100e-6,
        bus_latency_s=10e-6,
        seed=seed,
    )
    bench = Bench(config)
    bench.al(AlState.PRE_OP)
    bench.al(AlState.SAFE_OP)
    frames = []
    rng = np.random.default_rng(99)  # the scripted torques and states, same for every run
    for k in range(200):
        if k == 2:
            bench.al(AlState.OP)
        word = next_enabling_controlword(bench.inputs.statusword, bench.controlword) if k else 0
        sync = SyncInput(float(rng.uniform(-1, 1)), float(rng.uniform(-2, 2)), 0.0)
        output = RxPdo(word, CST, int(rng.integers(-1000, 1000)))
        bench.controlword = word
        inputs, _ = bench.cycle(None if k in lose else output, sync)
        frames.append(inputs)
    return frames


def test_same_seed_and_jitter_give_identical_inputs() -> None:
    first, second = _session(7), _session(7)
    assert first == second
    assert [f.encode() for f in first] == [f.encode() for f in second]
    # The script exercises what it should: enabled at some point, and some missed Sync0s.
    assert any(f.statusword & STATUSWORD_FOLLOWS_COMMAND for f in first)
    assert 0 < first[-1].missed_sync_events < 200


def test_a_different_seed_gives_different_offsets() -> None:
    first, other = _session(7), _session(8)
    assert [f.sync0_offset_ns for f in first] != [f.sync0_offset_ns for f in other]


def test_the_jitter_stream_does_not_depend_on_lost_frames() -> None:
    """The offset is drawn every cycle, so losing frames leaves the sequence unchanged."""
    full = _session(7)
    lossy = _session(7, lose=frozenset(range(50, 200, 9)))
    assert [f.sync0_offset_ns for f in full] == [f.sync0_offset_ns for f in lossy]
    assert full != lossy


def test_slaves_draw_different_streams_from_one_seed() -> None:
    offsets = []
    for slave in (1, 2):
        bench = Bench(DriveConfig(slave=slave, jitter=GaussianJitter(20e-6), seed=1))
        offsets.append([bench.cycle(None)[0].sync0_offset_ns for _ in range(20)])
    assert offsets[0] != offsets[1]


def test_a_slow_current_loop_lags_the_torque_the_plant_gets() -> None:
    joint = JOINTS[1]
    bench = running(current_loop=CurrentLoopConfig(bandwidth_hz=50.0))
    asked = 0.5 * joint.rated_torque_nm
    made = [bench.send(0x0F, torque=500)[1].torque_nm for _ in range(30)]
    # The drive reports what it asked (0x6077); the joint gets the loop's lagged torque.
    assert bench.inputs.torque_per_mille == 500
    assert 0.0 < made[0] < 0.5 * asked
    assert made == sorted(made) and made[-1] == pytest.approx(asked, rel=1e-3)


@pytest.mark.parametrize(
    ("arguments", "message"),
    [({"noise_counts": -1.0}, "noise"), ({"latency_s": 0.02}, "latency")],
)
def test_bad_encoder_values_are_refused(arguments, message) -> None:
    with pytest.raises(ConfigError, match=message):
        EncoderConfig(**arguments)


def test_encoder_noise_has_its_standard_deviation_and_is_seeded() -> None:
    def readings(seed: int) -> list[int]:
        bench = Bench(DriveConfig(slave=3, seed=seed, encoder=EncoderConfig(noise_counts=2.0)))
        return [bench.cycle(None)[0].position_counts for _ in range(4000)]

    truth = Bench(DriveConfig(slave=3)).cycle(None)[0].position_counts
    noisy = np.array(readings(7)) - truth
    assert abs(noisy.mean()) < 0.15
    assert noisy.std() == pytest.approx(2.0, rel=0.08)
    assert readings(7)[:50] == list(noisy[:50] + truth)
    assert readings(8)[:50] != readings(7)[:50]


def test_encoder_latency_reports_where_the_joint_was() -> None:
    joint = JOINTS[0]
    moving = SyncInput(0.5, 2.0, 0.0)  # 2 rad/s
    ideal = Bench(DriveConfig(slave=1)).cycle(None, moving)[0].position_counts
    late = Bench(DriveConfig(slave=1, encoder=EncoderConfig(latency_s=250e-6)))
    counts = late.cycle(None, moving)[0].position_counts
    assert ideal - counts == pytest.approx(2.0 * 250e-6 * joint.counts_per_rad, abs=1)


# ---------------------------------------------------------------- profile (0x2000)


def test_writing_the_profile_object_gives_the_drive_that_profiles_layers() -> None:
    from contract.profile import PROFILE_OBJECT, REALISTIC

    bench = Bench(DriveConfig(slave=3))
    assert bench.al(AlState.PRE_OP).index == AlState.PRE_OP
    assert bench.upload(PROFILE_OBJECT, 0).data == b"\x00"
    assert bench.download(PROFILE_OBJECT, 0, b"\x01").abort_code == 0
    assert bench.upload(PROFILE_OBJECT, 0).data == b"\x01"
    config = bench.drive.config
    assert config.current_loop.bandwidth_hz == REALISTIC.current_loop_hz
    assert config.current_loop.torque_constant_error == REALISTIC.torque_constant_error[2]
    assert config.encoder.noise_counts == REALISTIC.encoder_noise_counts
    assert bench.download(PROFILE_OBJECT, 0, b"\x00").abort_code == 0
    assert bench.drive.config.current_loop.ideal
    assert bench.drive.config.encoder.noise_counts == bench.drive.config.encoder.latency_s == 0


def test_the_profile_cannot_change_in_motion_or_to_a_profile_that_is_not() -> None:
    from contract.profile import PROFILE_OBJECT

    bench = running(slave=2)
    assert bench.download(PROFILE_OBJECT, 0, b"\x01").abort_code == ABORT_DEVICE_STATE
    assert bench.drive.config.current_loop.ideal
    idle = Bench(DriveConfig(slave=2))
    idle.al(AlState.PRE_OP)
    assert idle.download(PROFILE_OBJECT, 0, b"\x64").abort_code == SdoAbort.VALUE_RANGE
    assert idle.upload(PROFILE_OBJECT, 0).data == b"\x00"


def test_a_drive_started_with_a_profile_file_reports_it_and_returns_to_it() -> None:
    """A profile of the user's own has no number every process knows: the drive reports
    255 ("as started"), may be switched to a named one and back to its own."""
    from contract.profile import LAUNCH_PROFILE_NUMBER, PROFILE_OBJECT, REALISTIC
    from drive_emulator.layers import current_loop_for, encoder_for

    own = CurrentLoopConfig(bandwidth_hz=700.0)
    bench = Bench(
        DriveConfig(
            slave=4,
            profile_number=LAUNCH_PROFILE_NUMBER,
            current_loop=own,
            encoder=encoder_for(REALISTIC),
        )
    )
    bench.al(AlState.PRE_OP)
    assert bench.upload(PROFILE_OBJECT, 0).data == bytes([LAUNCH_PROFILE_NUMBER])
    assert bench.download(PROFILE_OBJECT, 0, b"\x00").abort_code == 0
    assert bench.drive.config.current_loop.ideal
    assert bench.download(PROFILE_OBJECT, 0, bytes([LAUNCH_PROFILE_NUMBER])).abort_code == 0
    assert bench.drive.config.current_loop == own
    assert bench.drive.config.current_loop != current_loop_for(REALISTIC, 4)


# ------------------------------------------------- CiA 402 objects written by SDO


def i16(value: int) -> bytes:
    return struct.pack("<h", value)


def test_a_mode_written_in_pre_op_is_the_drives_until_the_first_rxpdo() -> None:
    """A start-up SDO list's 0x6060 = 10 in PRE-OP (IgH, ros2_control, TwinCAT InitCmds)."""
    bench = Bench(DriveConfig(slave=3))
    bench.al(AlState.PRE_OP)
    assert bench.download(0x6060, 0, bytes([CST])).abort_code == 0
    assert bench.upload(0x6060, 0).data == bytes([CST])
    bench.cycle(None)
    assert bench.inputs.mode_display == CST
    # In OP the RxPDO's mode is in force: the master's PDO says 0 (no mode) and wins.
    bench.al(AlState.SAFE_OP)
    bench.send(0, mode=0)
    bench.al(AlState.OP)
    bench.send(0, mode=0)
    assert bench.upload(0x6060, 0).data == bytes([0])


@pytest.mark.parametrize("mode", [8, 9, -1, 1])
def test_only_the_modes_the_drive_has_may_be_written(mode: int) -> None:
    bench = Bench(DriveConfig(slave=1))
    bench.al(AlState.PRE_OP)
    response = bench.download(0x6060, 0, struct.pack("<b", mode))
    assert response.abort_code == SdoAbort.VALUE_RANGE
    assert bench.upload(0x6060, 0).data == bytes([0])


def test_a_drive_enabled_by_sdo_outside_op_drives_its_sdo_torque() -> None:
    """CiA 402 by SDO alone: controlword and target torque written in PRE-OP act."""
    joint = JOINTS[0]
    bench = Bench(DriveConfig(slave=1))
    bench.al(AlState.PRE_OP)
    bench.download(0x6060, 0, bytes([CST]))
    assert bench.download(0x6071, 0, i16(300)).abort_code == 0
    bench.cycle(None)
    word = 0
    for _ in range(6):
        word = next_enabling_controlword(bench.inputs.statusword, word)
        assert bench.download(0x6040, 0, struct.pack("<H", word)).abort_code == 0
        _, command = bench.cycle(None)
    assert bench.power_state is PowerState.OPERATION_ENABLED
    assert bench.inputs.torque_per_mille == 300
    assert command.torque_nm == pytest.approx(0.3 * joint.motor_rated_torque_nm * joint.gear_ratio)


def test_in_op_the_rxpdo_is_in_force_and_leaving_op_clears_every_command() -> None:
    bench = running(slave=2)
    bench.download(0x6040, 0, struct.pack("<H", 0x0F))  # in force until the next RxPDO
    bench.send(0x0F, torque=400)
    assert bench.upload(0x6071, 0).data == i16(400)
    assert bench.upload(0x6040, 0).data == struct.pack("<H", 0x0F)
    assert bench.al(AlState.SAFE_OP).index == AlState.SAFE_OP
    _, command = bench.cycle(None)
    # Out of OP: the SDO controlword written in OP does not keep the drive enabled.
    assert bench.power_state is PowerState.SWITCH_ON_DISABLED
    assert command.brake_engaged and command.torque_nm == 0.0
    assert bench.upload(0x6040, 0).data == struct.pack("<H", 0)
    assert bench.upload(0x6071, 0).data == i16(0)


def test_the_rigs_drive_reports_dc_sync0_and_refuses_free_run() -> None:
    bench = Bench(DriveConfig(slave=4))
    bench.al(AlState.PRE_OP)
    for index in (0x1C32, 0x1C33):
        assert bench.upload(index, 1).data == struct.pack("<H", 2)
        assert bench.download(index, 1, struct.pack("<H", 0)).abort_code == SdoAbort.VALUE_RANGE
        assert bench.download(index, 1, struct.pack("<H", 2)).abort_code == 0
        assert u32(bench.upload(index, 2)) == 1_000_000
        assert bench.upload(index, 4).data == struct.pack("<H", 0b100)  # DC SYNC0 only
    bench.al(AlState.SAFE_OP)
    response = bench.download(0x1C32, 1, struct.pack("<H", 2))
    assert response.abort_code == SdoAbort.DEVICE_STATE


def test_into_op_the_sdo_values_hold_until_the_first_rxpdo_is_applied() -> None:
    """A drive back in OP does not take the controlword of its previous stay there."""
    bench = running(slave=5)
    bench.send(0x0F, torque=300)
    assert bench.al(AlState.SAFE_OP).index == AlState.SAFE_OP
    bench.send(0)  # outputs valid again in SAFE-OP, so that OP may be asked
    assert bench.al(AlState.OP).index == AlState.OP
    _, command = bench.cycle(None)  # OP's first Sync0 without a frame
    assert bench.upload(0x6040, 0).data == struct.pack("<H", 0)  # not the old 0x0F
    assert bench.upload(0x6071, 0).data == i16(0)
    assert command.brake_engaged and command.torque_nm == 0.0
