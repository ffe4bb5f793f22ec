"""The master's trace of a run, through the in-process rig."""

import numpy as np

from contract.arm import JOINTS
from controller.laws.law import Reference
from controller.master.bus_cycle import MasterConfig
from controller.master.run_trace import RunTrace
from hil.local_rig import local_master


def test_the_trace_holds_every_tracked_cycle_and_the_drives_torque_values():
    master, bus = local_master(MasterConfig(duration_s=0.5, seed=1))
    try:
        result = master.run()
    finally:
        bus.arm.close()
    trace = master.trace.arrays()
    assert len(trace) == result["cycles"] == 501
    assert np.array_equal(np.diff(trace.plant_cycles), np.ones(len(trace) - 1))
    assert np.allclose(np.diff(trace.time_s), 1e-3)
    # Each reply carries the torque the drive applies from its Sync0: the previous cycle's
    # command, rounded to 1 ‰ of rated torque.
    step = np.array([joint.rated_torque_nm for joint in JOINTS]) / 1000.0
    error = trace.torque_actual_nm[1:] - trace.torque_nm[:-1]
    assert np.all(np.abs(error) <= step / 2 + 1e-12)
    rms = np.degrees(np.sqrt(np.mean((trace.measured_rad - trace.reference_rad) ** 2, axis=0)))
    assert np.allclose(rms, result["rms_joint_deg"])


def test_a_long_run_keeps_its_latest_cycles_in_bounded_memory():
    trace = RunTrace(capacity=5)
    for cycle in range(8):
        value = np.full(6, float(cycle))
        reference = Reference(value, value, value)
        estimates = {"velocity_rad_s": value} if cycle != 1 else None
        trace.append(cycle, cycle * 1e-3, reference, value, value, estimates, value)
    arrays = trace.arrays()
    assert len(arrays) == 5 and arrays.plant_cycles.tolist() == [3, 4, 5, 6, 7]
    assert arrays.measured_rad[:, 0].tolist() == [3.0, 4.0, 5.0, 6.0, 7.0]
    assert np.allclose(arrays.time_s, [0.003, 0.004, 0.005, 0.006, 0.007])
    # Cycle 1 gave no estimate: the series is incomplete, so it is left out.
    assert arrays.velocity_estimate_rad_s is None and arrays.disturbance_estimate_rad_s2 is None


def test_the_trace_records_which_replies_were_missing_and_the_drives_sync0_offsets():
    from contract.fault_timeline import parse_timed_fault
    from contract.jitter import parse_jitter
    from controller.experiments.spec import ExperimentSpec, prepare
    from controller.master.bus_cycle import MasterConfig
    from hil.local_rig import local_master

    def bus_record():
        spec = ExperimentSpec(
            duration_s=1.0,
            model="nominal",
            faults=(parse_timed_fault("0.3 slave 3 frame_loss probability=0.3 duration_s=0.4"),),
        )
        prepared = prepare(spec, 1e-3)
        master, bus = local_master(
            MasterConfig(duration_s=1.0, seed=5),
            jitter=parse_jitter("gaussian:std=50us"),
            faults=prepared.faults,
        )
        try:
            master.run()
        finally:
            bus.arm.close()
        arrays = master.trace.arrays()
        return arrays.time_s, arrays.reply_missing, arrays.sync0_offset_ns

    time_s, missing, offsets = bus_record()
    assert missing.shape == offsets.shape == (len(time_s), 6)
    lost = time_s[missing[:, 2]]
    assert len(lost) > 50 and lost.min() >= 0.3 and lost.max() <= 0.75
    assert not missing[:, [0, 1, 3, 4, 5]].any()
    assert 20_000 < offsets.std() < 80_000  # 50 µs of Gaussian jitter, in ns
    again = bus_record()
    assert all((x == y).all() for x, y in zip(again, (time_s, missing, offsets), strict=True))
