"""How the arm came to rest after a stop, from true states; and a run that stops
keeps its bus running until the encoders stand still."""

from __future__ import annotations

import numpy as np

from contract.fault_timeline import parse_timed_fault
from controller.experiments.spec import ExperimentSpec
from controller.master.bus_cycle import STANDSTILL_CYCLES, MasterConfig
from hil.local_rig import local_experiment
from hil.referee.stop_report import STANDSTILL_RAD_S, stop_report


def rows(speeds: list[float], start_cycle: int = 100) -> np.ndarray:
    """Rows [c, q…, q̇…, τ…] of a 2-joint arm; joint 1 moves at ``speeds``, joint 2 still."""
    out = []
    position = 0.0
    for index, speed in enumerate(speeds):
        out.append([start_cycle + index, position, 0.5, speed, 0.0, 0.0, 0.0])
        position += speed * 1e-3
    return np.array(out)


def test_the_arm_stands_still_when_every_speed_stays_below_the_threshold():
    truth = rows([0.5, 0.4, 0.2, 0.0, 0.01, 0.0, 0.0, 0.0])
    report = stop_report(truth, stop_cycle=101, cycle_s=1e-3)
    # From the stop command (cycle 101) to cycle 105, the last one still moving + 1.
    assert report["time_to_standstill_s"] == 0.004
    assert report["peak_speed_after_stop_rad_s"] == 0.4
    assert report["travel_deg"][1] == 0.0
    assert report["max_travel_deg"] == report["travel_deg"][0] > 0.0


def test_an_arm_still_moving_at_the_end_has_no_standstill_time():
    report = stop_report(rows([0.3] * 5), stop_cycle=100, cycle_s=1e-3)
    assert report["time_to_standstill_s"] is None and report["peak_speed_after_stop_rad_s"] == 0.3
    empty = stop_report(rows([0.3] * 5), stop_cycle=1000, cycle_s=1e-3)
    assert empty["time_to_standstill_s"] is None and empty["travel_deg"] is None
    assert STANDSTILL_RAD_S > 0


def test_a_quick_stop_in_a_run_is_scored_from_the_plant_and_the_arm_is_at_rest():
    spec = ExperimentSpec(
        trajectory="joint_test",
        duration_s=2.0,
        model="nominal",
        faults=(parse_timed_fault("1.0 slave 2 drive_fault"),),
    )
    result = local_experiment(MasterConfig(duration_s=2.0, seed=2), spec)
    stop = result["stop"]
    assert result["error"] is not None and result["stop_cycle"] is not None
    assert stop["time_to_standstill_s"] is not None and stop["time_to_standstill_s"] < 0.5
    # The master left OP only after the encoders stood still for a while.
    assert result["standstill_cycle"] is not None
    assert result["last_cycle"] >= result["standstill_cycle"] + STANDSTILL_CYCLES - 1
    assert stop["max_travel_deg"] < 5.0
