"""Drives cycled as a bank (drive_emulator/drive_bank.py) and alone give the same messages.

The bank runs every drive's Sync0 in one compiled call over its rows; a drive alone runs
the same call over its own. Six drives with jitter, noisy encoders and every kind of
injected drive fault, enabled and driven by a master's words, cycled both ways from the
same inputs: every TxPDO and plant command equal, the payloads a drive host packs
without making them those messages' bytes, and each drive's object dictionary reads
the same afterwards.
"""

from __future__ import annotations

import math

import pytest

from contract.cia402 import next_enabling_controlword
from contract.ethercat import AlState
from contract.fault_request import (
    DriveFaultRequest,
    EncoderGlitchRequest,
    EncoderNoiseRequest,
    EncoderResolutionRequest,
    FrameLossRequest,
    JitterRequest,
    LatencyRequest,
    TorqueLimitRequest,
)
from contract.jitter import GaussianJitter
from contract.wire import MailboxRequest, MailboxService, RxPdo
from drive_emulator.current_loop import CurrentLoopConfig
from drive_emulator.drive import Drive, DriveConfig
from drive_emulator.drive_bank import DriveBank
from drive_emulator.encoder import EncoderConfig

CST = 10
CYCLES = 400

FAULTS_AT = {
    60: (1, FrameLossRequest(probability=0.3, duration_s=0.05)),
    70: (2, TorqueLimitRequest(per_mille=40, duration_s=0.08)),
    80: (3, JitterRequest(model="gaussian:std=200e-6", duration_s=0.05)),
    90: (4, EncoderNoiseRequest(std_counts=3.0, duration_s=0.05)),
    100: (5, EncoderResolutionRequest(counts_per_step=64, duration_s=0.05)),
    110: (6, LatencyRequest(latency_us=600.0, duration_s=0.03)),
    120: (1, EncoderGlitchRequest(counts=5000)),
    250: (2, DriveFaultRequest(error_code=0x5530)),
}


def _drives() -> list[Drive]:
    drives = []
    for slave in range(1, 7):
        config = DriveConfig(
            slave=slave,
            seed=3,
            jitter=GaussianJitter(80e-6),
            encoder=EncoderConfig(noise_counts=1.5 if slave % 2 else 0.0, latency_s=20e-6),
            current_loop=CurrentLoopConfig(
                bandwidth_hz=800.0, torque_constant_error=0.03, ripple_fraction=0.01
            )
            if slave > 3
            else CurrentLoopConfig(),
        )
        drive = Drive(config)
        for state in (AlState.PRE_OP, AlState.SAFE_OP):
            drive.mailbox(MailboxRequest(MailboxService.AL_CONTROL, int(state), 0))
        drives.append(drive)
    return drives


def _to_op(drives: list[Drive]) -> None:
    for drive in drives:
        drive.mailbox(MailboxRequest(MailboxService.AL_CONTROL, int(AlState.OP), 0))


def _master_side(drives: list[Drive], cycle: int) -> None:
    """What the master does besides the frame: OP at cycle 1, the faults of FAULTS_AT."""
    if cycle == 1:
        _to_op(drives)
    if cycle in FAULTS_AT:
        slave, request = FAULTS_AT[cycle]
        drives[slave - 1].injected.apply(request)


def _run(step) -> list[tuple]:
    """400 cycles of a master's words through ``step(cycle, outputs, q, dq, age)``."""
    history = []
    words = [0] * 6
    for cycle in range(CYCLES):
        positions = [0.3 * math.sin(0.01 * cycle + joint) for joint in range(6)]
        velocities = [3.0 * math.cos(0.01 * cycle + joint) for joint in range(6)]
        torques = [round(300 * math.sin(0.02 * cycle + joint)) for joint in range(6)]
        outputs = (
            None
            if cycle % 37 == 36
            else [RxPdo(w, CST, t) for w, t in zip(words, torques, strict=True)]
        )
        frames, commands = step(cycle, outputs, positions, velocities, 0.0 if cycle % 5 else 1e-3)
        history.append((frames, commands))
        words = [
            next_enabling_controlword(f.statusword, w) for f, w in zip(frames, words, strict=True)
        ]
    return history


@pytest.fixture
def pair() -> tuple[list[Drive], list[Drive]]:
    return _drives(), _drives()


def test_a_bank_and_drives_alone_send_the_same_messages(pair) -> None:
    banked, alone = pair
    bank = DriveBank(banked)

    def on_bank(cycle, outputs, positions, velocities, age):
        _master_side(banked, cycle)
        inputs, commands = bank.cycle(cycle, outputs, positions, velocities, age)
        # What a drive host sends, packed from the drives' values, is the messages' bytes.
        assert bank.payloads(batch=True) == ([inputs.encode()], [commands.encode()])
        assert bank.payloads(batch=False) == (
            [frame.encode() for frame in inputs.frames],
            [command.encode() for command in commands.commands],
        )
        return list(inputs.frames), list(commands.commands)

    def one_by_one(cycle, outputs, positions, velocities, age):
        _master_side(alone, cycle)
        frames, commands = [], []
        for index, drive in enumerate(alone):
            output = None if outputs is None else outputs[index]
            frame, command = drive.cycle_at(cycle, output, positions[index], velocities[index], age)
            frames.append(frame)
            commands.append(command)
        return frames, commands

    banked_history, alone_history = _run(on_bank), _run(one_by_one)
    assert banked_history == alone_history
    # The run did what it was meant to: enabled, driving, faulted, limited.
    frames = [frame for frames, _ in banked_history for frame in frames]
    assert any(frame.statusword & (1 << 11) for frame in frames)  # a torque limit clamped
    assert any(frame.error_code == 0x5530 for frame in frames)  # the drive fault
    assert any(frame.working_counter == 0 for frame in frames if frame.cycle > 2)  # lost
    assert any(frame.missed_sync_events for frame in frames)  # the latency, the jitter
    assert any(command.torque_nm != 0.0 for _, commands in banked_history for command in commands)
    for mine, theirs in zip(banked, alone, strict=True):
        for index, subindex in ((0x6041, 0), (0x6064, 0), (0x606C, 0), (0x6077, 0), (0x1C32, 0x0B)):
            assert mine.od.upload(index, subindex) == theirs.od.upload(index, subindex)


def test_a_drive_keeps_its_state_when_it_joins_a_bank() -> None:
    """The rows move with their values: a drive cycled alone, then in a bank, goes on
    from where it was."""
    drives = _drives()
    _to_op(drives[:1])
    before = drives[0].od.upload(0x6041, 0), drives[0].application_layer.state
    DriveBank(drives)
    assert (drives[0].od.upload(0x6041, 0), drives[0].application_layer.state) == before
