"""Faults injected into a drive at run time (drive_emulator/fault_injection.py), seen
from the master's side of :class:`~tests.test_drive.Bench`: frames lost for exactly
their cycles and the watchdog tripping after its own, seeded loss and noise, torque
limits, a CiA 402 fault with its code, durations counted in cycles, and clear."""

from __future__ import annotations

import numpy as np
import pytest

from contract.arm import JOINTS
from contract.cia402 import STATUSWORD_INTERNAL_LIMIT_ACTIVE, PowerState
from contract.errors import FaultRequestError
from contract.ethercat import AL_STATUS_ERROR_FLAG, AL_STATUS_SYNC_MANAGER_WATCHDOG, AlState
from contract.fault_request import (
    ClearRequest,
    DriveFaultRequest,
    EncoderGlitchRequest,
    EncoderNoiseRequest,
    EncoderResolutionRequest,
    FrameLossRequest,
    JitterRequest,
    LatencyRequest,
    PayloadRequest,
    PushRequest,
    TorqueLimitRequest,
)
from contract.jitter import GaussianJitter
from drive_emulator.drive import WATCHDOG_ERROR_CODE, DriveConfig, SyncInput
from drive_emulator.fault_injection import NO_FAULTS, InjectedFaults
from tests.drive_emulator.test_drive import REST, Bench, running

OP_WORKING_COUNTER = 3  # a slave in OP: inputs read (1) + outputs written (2)
ENABLE_OPERATION = 0x0F


def run(bench: Bench, cycles: int, torque: int = 0, sync=REST) -> list:
    """``cycles`` frames of Enable operation at ``torque``; the inputs of each."""
    return [bench.send(ENABLE_OPERATION, torque, sync=sync)[0] for _ in range(cycles)]


# ------------------------------------------------------------------ frame loss


@pytest.mark.parametrize("burst", [1, 5, 40])
def test_a_burst_loses_exactly_its_cycles(burst: int) -> None:
    bench = running(2)
    bench.drive.injected.apply(FrameLossRequest(burst_cycles=1000))
    bench.drive.injected.apply(FrameLossRequest(burst_cycles=burst))  # replaces the first
    inputs = run(bench, burst + 5, torque=100)
    counters = [i.working_counter for i in inputs]
    assert counters == [0] * burst + [OP_WORKING_COUNTER] * 5
    # Lost frames are SM events missed (0x1C32:0B) and keep the last set-point.
    assert inputs[burst - 1].missed_sync_events - inputs[0].missed_sync_events == burst - 1
    assert all(i.al_state == AlState.OP for i in inputs)
    assert not bench.drive.injected.active


def test_a_burst_longer_than_the_watchdog_trips_it_after_its_cycles() -> None:
    watchdog_cycles = 10
    bench = running(2, watchdog_s=watchdog_cycles * 1e-3)
    bench.drive.injected.apply(FrameLossRequest(burst_cycles=50))
    inputs = run(bench, watchdog_cycles)
    assert all(i.al_state == AlState.OP for i in inputs[:-1])
    tripped = inputs[-1]
    assert tripped.al_state == AlState.SAFE_OP | AL_STATUS_ERROR_FLAG
    assert tripped.al_status_code == AL_STATUS_SYNC_MANAGER_WATCHDOG
    assert tripped.error_code == WATCHDOG_ERROR_CODE
    assert bench.command.brake_engaged and bench.command.torque_nm == 0.0
    run(bench, 3)
    assert bench.power_state is PowerState.FAULT


def test_a_burst_shorter_than_the_watchdog_leaves_the_drive_enabled() -> None:
    bench = running(2, watchdog_s=10e-3)
    bench.drive.injected.apply(FrameLossRequest(burst_cycles=9))
    inputs = run(bench, 12)
    assert all(i.al_state == AlState.OP for i in inputs)
    assert bench.power_state is PowerState.OPERATION_ENABLED


def _loss_pattern(seed: int, probability: float = 0.3, cycles: int = 400) -> list[int]:
    bench = running(4, seed=seed, watchdog_s=1.0)
    bench.drive.injected.apply(FrameLossRequest(probability=probability))
    return [i.working_counter for i in run(bench, cycles)]


def test_random_loss_is_reproducible_with_a_seed_and_differs_across_seeds() -> None:
    first = _loss_pattern(seed=11)
    assert _loss_pattern(seed=11) == first
    assert _loss_pattern(seed=12) != first
    lost = first.count(0) / len(first)
    assert 0.22 < lost < 0.38  # 0.3 within about 3.5 standard deviations
    assert set(first) == {0, OP_WORKING_COUNTER}


def test_a_duration_counts_the_drives_cycles() -> None:
    bench = running(2, watchdog_s=1.0)
    bench.drive.injected.apply(FrameLossRequest(probability=1.0, duration_s=7e-3))
    counters = [i.working_counter for i in run(bench, 10)]
    assert counters == [0] * 7 + [OP_WORKING_COUNTER] * 3


def test_an_injection_does_not_shift_the_jitter_sequence() -> None:
    """The drive's own jitter is drawn every cycle, faults or not."""
    config = dict(slave=5, seed=4, jitter=GaussianJitter(20e-6), watchdog_s=1.0)
    clean, faulted = running(**config), running(**config)
    faulted.drive.injected.apply(FrameLossRequest(probability=0.5, duration_s=0.02))
    faulted.drive.injected.apply(EncoderNoiseRequest(5.0, duration_s=0.02))
    offsets_clean = [i.sync0_offset_ns for i in run(clean, 60)]
    offsets_faulted = [i.sync0_offset_ns for i in run(faulted, 60)]
    assert offsets_faulted == offsets_clean


# ---------------------------------------------------------------------- jitter


def test_an_injected_jitter_model_replaces_the_drives_own_while_active() -> None:
    config = dict(slave=1, seed=2, jitter=GaussianJitter(10e-6))
    clean, jittered = running(**config), running(**config)
    jittered.drive.injected.apply(JitterRequest("spike:period=1,spike=300us", duration_s=5e-3))
    offsets_clean = [i.sync0_offset_ns for i in run(clean, 10)]
    offsets = [i.sync0_offset_ns for i in run(jittered, 10)]
    assert offsets[:5] == [300_000] * 5
    assert offsets[5:] == offsets_clean[5:]


# ---------------------------------------------------------------- encoder noise


def test_encoder_noise_adds_seeded_whole_counts() -> None:
    def positions(seed: int) -> np.ndarray:
        bench = running(6, seed=seed)
        bench.drive.injected.apply(EncoderNoiseRequest(50.0))
        return np.array([i.position_counts for i in run(bench, 500)])

    noisy = positions(3)
    np.testing.assert_array_equal(positions(3), noisy)
    assert not np.array_equal(positions(4), noisy)
    assert abs(noisy.mean()) < 10  # the arm is at rest at 0 counts
    assert 45 < noisy.std() < 55


def test_an_encoder_glitch_is_one_wrong_reading():
    bench = running(2)
    bench.drive.injected.apply(EncoderGlitchRequest(-7000))
    positions = [i.position_counts for i in run(bench, 3)]
    assert positions == [-7000, 0, 0]  # the arm is at rest at 0 counts
    assert not bench.drive.injected.active


def test_a_coarser_encoder_rounds_the_position_down_to_its_steps():
    position = SyncInput(0.01, 0.0, 0.0)
    bench = running(2)
    exact = run(bench, 1, sync=position)[0].position_counts
    bench.drive.injected.apply(EncoderResolutionRequest(1000, duration_s=2e-3))
    coarse = [i.position_counts for i in run(bench, 3, sync=position)]
    assert coarse[:2] == [exact // 1000 * 1000] * 2 and coarse[2] == exact
    assert exact % 1000 != 0


def test_added_latency_past_the_output_lead_makes_every_set_point_miss_its_sync0():
    bench = running(2)
    bench.drive.injected.apply(LatencyRequest(400.0))  # 405 µs < 500 µs lead: in time
    before = run(bench, 3, torque=100)
    assert [i.torque_per_mille for i in before] == [100] * 3
    bench.drive.injected.apply(LatencyRequest(600.0))  # replaces it: too late now
    late = run(bench, 4, torque=300)
    # The last set-point in time stays; every cycle counts a missed SM event.
    assert [i.torque_per_mille for i in late] == [100] * 4
    assert late[-1].missed_sync_events - before[-1].missed_sync_events == 4
    bench.drive.injected.apply(ClearRequest())
    assert run(bench, 1, torque=300)[0].torque_per_mille == 300


# ----------------------------------------------------------------- torque limit


def test_a_torque_limit_clamps_like_max_torque_and_expires() -> None:
    bench = running(3)
    rated_nm = JOINTS[2].rated_torque_nm
    bench.drive.injected.apply(TorqueLimitRequest(500, duration_s=3e-3))
    for torque in (2000, -2000, 300):
        inputs, command = bench.send(ENABLE_OPERATION, torque)
        expected = max(-500, min(500, torque))
        assert inputs.torque_per_mille == expected
        assert command.torque_nm == pytest.approx(expected * rated_nm / 1000)
        assert bool(inputs.statusword & STATUSWORD_INTERNAL_LIMIT_ACTIVE) == (abs(torque) > 500)
    inputs, _ = bench.send(ENABLE_OPERATION, 2000)
    assert inputs.torque_per_mille == 2000
    assert not inputs.statusword & STATUSWORD_INTERNAL_LIMIT_ACTIVE


def test_the_lower_of_max_torque_and_the_injected_limit_applies() -> None:
    bench = running(3)
    bench.download(0x6072, 0, (400).to_bytes(2, "little"))
    bench.drive.injected.apply(TorqueLimitRequest(900))
    assert run(bench, 1, torque=2000)[0].torque_per_mille == 400


# ------------------------------------------------------------------ drive fault


def test_a_drive_fault_goes_to_fault_with_its_code_once() -> None:
    bench = running(2)
    bench.drive.injected.apply(DriveFaultRequest(0x5530))
    inputs = run(bench, 3, torque=500)
    assert [bench.power_state] == [PowerState.FAULT]
    assert all(i.error_code == 0x5530 for i in inputs)
    assert inputs[0].torque_per_mille == 0
    assert bench.command.brake_engaged and bench.command.torque_nm == 0.0
    assert bench.upload(0x603F, 0).data == (0x5530).to_bytes(2, "little")
    # The master's fault reset recovers it, and the injected fault does not come back.
    bench.enable(torque=100)
    inputs = run(bench, 5, torque=100)
    assert bench.power_state is PowerState.OPERATION_ENABLED
    assert inputs[-1].error_code == 0
    assert inputs[-1].torque_per_mille == 100


def test_the_default_drive_fault_code() -> None:
    bench = running(1)
    bench.drive.injected.apply(DriveFaultRequest())
    assert run(bench, 1)[0].error_code == 0x2310


# ------------------------------------------------------------------------ clear


def test_clear_removes_every_injected_fault_at_once() -> None:
    bench = running(4, watchdog_s=1.0)
    injected = bench.drive.injected
    for request in (
        FrameLossRequest(probability=1.0),
        EncoderNoiseRequest(1000.0),
        TorqueLimitRequest(10),
        JitterRequest("spike:period=1,spike=100us"),
    ):
        injected.apply(request)
    faulted = run(bench, 3, torque=800)[-1]
    assert faulted.working_counter == 0 and faulted.sync0_offset_ns == 100_000
    injected.apply(ClearRequest())
    assert not injected.active
    assert injected.next_cycle(0) is NO_FAULTS
    inputs = run(bench, 2, torque=800)[-1]
    assert inputs.working_counter == OP_WORKING_COUNTER
    assert inputs.position_counts == 0
    assert inputs.sync0_offset_ns == 0
    assert inputs.torque_per_mille == 800


def test_clear_does_not_reset_a_cia402_fault() -> None:
    bench = running(2)
    bench.drive.injected.apply(DriveFaultRequest())
    run(bench, 3)
    bench.drive.injected.apply(ClearRequest())
    run(bench, 3)
    assert bench.power_state is PowerState.FAULT


def test_a_cleared_drive_fault_never_raised_is_dropped() -> None:
    bench = running(2)
    bench.drive.injected.apply(DriveFaultRequest())
    bench.drive.injected.apply(ClearRequest())
    run(bench, 3)
    assert bench.power_state is PowerState.OPERATION_ENABLED


# ----------------------------------------------------------------- bad requests


@pytest.mark.parametrize(
    "request_", [PushRequest([0] * 6, 1.0), PayloadRequest(1.0)], ids=["push", "payload"]
)
def test_a_drive_refuses_plant_faults(request_) -> None:
    injected = InjectedFaults(slave=3, cycle_s=1e-3, seed=0)
    with pytest.raises(FaultRequestError, match="send it to the plant"):
        injected.apply(request_)
    assert not injected.active


def test_nothing_injected_draws_nothing() -> None:
    injected = InjectedFaults(slave=3, cycle_s=1e-3, seed=0)
    assert injected.next_cycle(0) is NO_FAULTS
    assert injected.describe() == []
    injected.apply(TorqueLimitRequest(100, duration_s=2e-3))
    assert injected.describe() == ["torque_limit per_mille=100 for 0.002 s"]


def test_durations_are_at_least_one_cycle() -> None:
    injected = InjectedFaults(slave=1, cycle_s=1e-3, seed=0)
    assert injected.cycles(1e-5) == 1
    assert injected.cycles(0.0504) == 50
    assert injected.cycles(None) is None
    assert DriveConfig(slave=1).cycle_s == injected.cycle_s
