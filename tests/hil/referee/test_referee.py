"""The referee: a master's record of a run, read back exactly and scored against the
plant's truth, or with the reason why the truth was unavailable."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from contract.errors import RigTimeoutError
from controller.experiments.master_report import master_report
from controller.experiments.run_record import (
    MASTER_RESULT_FILE,
    RESULT_FILE,
    read_record,
    write_record,
)
from controller.experiments.spec import ExperimentSpec, prepare
from controller.master.run_trace import RunTrace
from controller.model.dynamics_model import DynamicsModel
from hil.referee.referee import awaiting_referee, referee, referee_directory
from tests.run_samples import CYCLE_S, model_truth, trace_of

BASE = {"law": "idc", "trajectory": "joint_test", "cycle_s": CYCLE_S, "mrmse_joint_deg": 0.0}


@pytest.fixture(scope="module")
def prepared():
    return prepare(ExperimentSpec(duration_s=1.0, model="nominal"), cycle_s=CYCLE_S)


def never(first: int, last: int) -> np.ndarray:
    raise AssertionError(f"the plant was asked for {first}..{last}")


def test_a_run_that_never_tracked_still_gets_a_result(tmp_path, prepared):
    trace = RunTrace().arrays()
    record = master_report({**BASE, "error": "bring-up: failed"}, trace, prepared, prepared.model)
    assert record.result["mrmse_cart_mm"] is None
    write_record(tmp_path, record)
    assert awaiting_referee(tmp_path) == [tmp_path]
    result = referee_directory(tmp_path, never)
    assert result["truth_error"] is None and result["stop"] is None
    assert (tmp_path / RESULT_FILE).exists() and not (tmp_path / "tracking.png").exists()
    assert awaiting_referee(tmp_path) == []


def test_a_record_reads_back_bit_for_bit(tmp_path, prepared):
    model = DynamicsModel()
    truth = model_truth(model, 30, np.array([1.0, 30.0, 10.0, 0.5, 0.5, 0.1]))
    trace = trace_of(truth, offset_rad=1e-3)
    rows, slaves = trace.measured_rad.shape
    bus = np.random.default_rng(3).integers(0, 2**15, (3, rows, slaves))
    trace = dataclasses.replace(
        trace, reply_missing=bus[0] % 2 == 1, sync0_offset_ns=bus[1], missed_set_points=bus[2]
    )
    record = master_report(BASE, trace, prepared, model)
    write_record(tmp_path, record)
    back = read_record(tmp_path)
    assert back.trace.reply_missing.dtype == bool and back.trace.reply_missing.any()
    assert back.result == json.loads(json.dumps(record.result))
    assert np.array_equal(back.desired_flange_m, record.desired_flange_m)
    for name, value in vars(record.trace).items():
        if value is None:  # a field the trace did not record stays unrecorded
            assert getattr(back.trace, name) is None, name
            continue
        assert np.array_equal(getattr(back.trace, name), value, equal_nan=True), name
    assert back.stop_times_s is None


def test_the_truth_is_fetched_for_the_trace_and_the_stop(tmp_path, prepared):
    model = DynamicsModel()
    truth = model_truth(model, 60, np.array([1.0, 30.0, 10.0, 0.5, 0.5, 0.1]))
    base = {**BASE, "stop_cycle": 40, "last_cycle": 58}
    record = master_report(base, trace_of(truth[:41]), prepared, model)
    asked = []

    def history(first: int, last: int) -> np.ndarray:
        asked.append((first, last))
        return truth[first : last + 1]

    result, rows = referee(record, model, history)
    assert asked == [(0, 40), (40, 59)]
    assert rows is not None and result["truth_error"] is None
    assert result["mrmse_cart_true_mm"] == pytest.approx(0.0, abs=1e-12)
    assert result["stop"]["travel_deg"] is not None


def test_an_unavailable_truth_is_said_and_scored_without(prepared):
    model = DynamicsModel()
    truth = model_truth(model, 20, np.zeros(6))
    record = master_report(
        {**BASE, "stop_cycle": 10, "last_cycle": 19}, trace_of(truth), prepared, model
    )

    def gone(first: int, last: int) -> np.ndarray:
        raise RigTimeoutError(f"the plant did not send its history of cycles {first}..{last}")

    result, rows = referee(record, model, gone)
    assert rows is None and "did not send its history of cycles 0..20" in result["truth_error"]
    assert "mrmse_cart_true_mm" not in result
    assert "did not send" in result["stop"]["error"]


def test_only_runs_with_a_record_and_no_result_await_the_referee(tmp_path, prepared):
    for name in ("run-001", "run-002", "empty"):
        (tmp_path / name).mkdir()
    for name in ("run-001", "run-002"):
        (tmp_path / name / MASTER_RESULT_FILE).write_text("{}")
    (tmp_path / "run-001" / RESULT_FILE).write_text("{}")
    assert awaiting_referee(tmp_path) == [tmp_path / "run-002"]
    assert awaiting_referee(tmp_path / "missing") == []
