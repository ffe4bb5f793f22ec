"""Faults on a run's timeline: parsing (scenario tables, the command line), order, and
what an in-process run does with them: each injected at its time, as an event, the
same bits every run."""

from __future__ import annotations

import numpy as np
import pytest

from contract.errors import ConfigError, FaultRequestError
from contract.fault_request import PLANT, DriveFaultRequest, FrameLossRequest
from contract.fault_timeline import (
    FaultTimeline,
    TimedFault,
    parse_timed_fault,
    timed_fault_from_table,
)
from contract.scenario import case_from_table
from controller.experiments.spec import ExperimentSpec
from controller.master.bus_cycle import MasterConfig
from hil.local_rig import local_experiment

CASE = {"curve": "figure_eight", "payload_kg": 0.0, "speed": 1.0, "loops": 1, "seed": 0}


def test_a_command_line_fault_names_time_target_and_request():
    fault = parse_timed_fault("2.0 slave 3 frame_loss probability=0.2 duration_s=0.5")
    assert fault == TimedFault(2.0, 3, FrameLossRequest(probability=0.2, duration_s=0.5))
    assert fault.describe() == "at 2 s, slave 3: frame_loss probability=0.2 for 0.5 s"
    push = parse_timed_fault("0 plant push torques_nm=0,5,0,0,0,0 duration_s=0.1")
    assert push.target == PLANT and push.at_s == 0.0


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("slave 3 drive_fault", "starts with its time"),
        ("2.0 slave", "a timed fault is"),
        ("-1 slave 3 drive_fault", "at_s must be in"),
        ("nan slave 3 drive_fault", "at_s must be a number"),
        ("1 slave 9 drive_fault", "slave must be a number 1..6"),
        ("1 plant drive_fault", "send it to a slave"),
        ("1 slave 2 frame_loss probability=2", "probability must be in [0, 1]"),
    ],
)
def test_a_bad_command_line_fault_says_why(text, why):
    with pytest.raises(FaultRequestError, match=None) as error:
        parse_timed_fault(text)
    assert why in str(error.value), str(error.value)


def test_a_scenario_lists_its_faults_as_tables_and_refuses_bad_ones():
    case = case_from_table(
        {
            **CASE,
            "faults": [
                {"at_s": 1, "target": "slave 2", "fault": "drive_fault", "error_code": 0x5530},
                {"at_s": 0.5, "target": 4, "fault": "jitter", "model": "uniform:half_width=50us"},
                {"at_s": 0.2, "target": "plant", "fault": "payload", "mass_kg": 1.0},
            ],
        },
        source="test.toml",
        default_name="test",
    )
    assert [fault.target for fault in case.faults] == [2, 4, PLANT]
    assert case.faults[0].request == DriveFaultRequest(error_code=0x5530)
    for entry, why in (
        ({"target": "slave 1", "fault": "clear"}, "needs 'at_s'"),
        ({"at_s": 1, "target": "robot", "fault": "clear"}, "target must be"),
        ({"at_s": 1, "target": "slave 1", "fault": "clear", "speed": 2}, "unknown key"),
    ):
        with pytest.raises(ConfigError) as error:
            case_from_table({**CASE, "faults": [entry]}, source="test.toml", default_name="t")
        assert "test.toml" in str(error.value) and why in str(error.value), str(error.value)
    with pytest.raises(ConfigError, match="faults"):
        case_from_table({**CASE, "faults": {"at_s": 1}}, source="test.toml", default_name="t")


def test_the_timeline_hands_out_each_fault_once_in_time_order():
    late = timed_fault_from_table({"at_s": 2, "target": 1, "fault": "clear"}, "t")
    early = timed_fault_from_table({"at_s": 1, "target": 2, "fault": "clear"}, "t")
    also_early = timed_fault_from_table({"at_s": 1, "target": 3, "fault": "clear"}, "t")
    timeline = FaultTimeline([late, early, also_early])
    assert timeline.due(0.5) == []
    assert timeline.due(1.0 - 1e-12) == [early, also_early]
    assert timeline.due(1.5) == []
    assert timeline.due(10.0) == [late]
    assert timeline.due(20.0) == []


def _run(faults: tuple[TimedFault, ...]) -> dict:
    spec = ExperimentSpec(trajectory="joint_test", duration_s=1.5, model="nominal", faults=faults)
    return local_experiment(MasterConfig(duration_s=1.5, seed=5), spec)


def test_an_in_process_run_injects_at_the_time_and_logs_the_cycle():
    faults = (
        parse_timed_fault("0.3 slave 2 frame_loss burst_cycles=3"),
        parse_timed_fault("0.6 plant push torques_nm=0,30,0,0,0,0 duration_s=0.1"),
        parse_timed_fault("1.0 slave 4 drive_fault"),
    )
    result = _run(faults)
    injections = [e for e in result["events"] if e["kind"] == "injection"]
    assert [e["text"] for e in injections] == [f.describe() for f in faults]
    assert [e["time_s"] for e in injections] == [0.3, 0.6, 1.0]
    # The burst of three lost frames: exactly three short working counters.
    assert result["slave_wkc_errors"][1] == 3
    # The drive fault stops the run in the cycle after it acts, with the error logged.
    assert result["error"].startswith("a drive left Operation enabled: slave 4 FAULT")
    fault_cycle = injections[2]["cycle"]
    errors = [e for e in result["events"] if e["kind"] == "error"]
    assert errors and errors[0]["cycle"] == fault_cycle + 1
    assert result["faults"] == [f.describe() for f in faults]


def test_the_same_timeline_and_seed_give_the_same_bits():
    faults = (
        parse_timed_fault("0.2 slave 1 frame_loss probability=0.3 duration_s=0.3"),
        parse_timed_fault("0.4 slave 3 encoder_noise std_counts=40 duration_s=0.5"),
        parse_timed_fault("0.5 slave 5 jitter model=gaussian:std=200us duration_s=0.5"),
    )
    first, second = _run(faults), _run(faults)
    for result in (first, second):
        result.pop("timing")
    assert first == second
    assert first["error"] is None and first["wkc_errors"] > 0
    clean = _run(())
    assert clean["mrmse_joint_deg"] != first["mrmse_joint_deg"]
    assert np.isfinite(first["mrmse_joint_deg"])
