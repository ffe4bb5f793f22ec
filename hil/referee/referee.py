"""The experiment's referee: a run scored against the plant's ground truth.

A real master never sees the truth, and neither does this one: it leaves a
:class:`~controller.experiments.run_record.RunRecord` (its own result and trace). The
referee, on the application's side, fetches the plant's true states of the run's cycles
(:mod:`hil.referee.plant_history`, or in-process the plant's own history) and adds to the
master's result: ``truth_error`` (why the truth was unavailable, or None), the truth's
scores (:mod:`hil.referee.truth_scores`), ``stop`` (:mod:`hil.referee.stop_report`) and,
for the repeatability test, the true stops. :func:`referee_directory` does it for a run
directory and writes ``result.json``, the truth into ``trace.npz`` and the figures.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from contract.errors import HilError
from controller.experiments.repeatability import stop_scores
from controller.experiments.run_record import (
    MASTER_RESULT_FILE,
    RESULT_FILE,
    TRACE_FILE,
    RunRecord,
    read_record,
    trace_arrays,
    write_json,
    write_trace,
)
from controller.experiments.tracking_scores import error_series
from controller.model.dynamics_model import DynamicsModel
from controller.model.model_choice import load_model
from hil.referee.stop_report import stop_report
from hil.referee.truth_scores import truth_scores, truth_window

FetchHistory = Callable[[int, int], np.ndarray]
"""``fetch_history(first, last)``: the plant's rows ``[c, q…, q̇…, τ…]`` of cycles
``first``..``last`` (:mod:`plant.history`); raises HilError when it cannot."""


def referee(
    record: RunRecord, model: DynamicsModel, fetch_history: FetchHistory
) -> tuple[dict, np.ndarray | None]:
    """The refereed result, and the truth rows (None when the plant could not give them,
    with the reason in ``truth_error``). ``model`` is the controller's: the true
    disturbance is measured against what the controller believes."""
    result = dict(record.result)
    trace = record.trace
    cycle_s = result["cycle_s"]
    truth = None
    result["truth_error"] = None
    window = truth_window(trace)
    if window is not None:
        try:
            truth = fetch_history(*window)
        except HilError as error:
            result["truth_error"] = str(error)
    if truth is not None:
        result.update(truth_scores(trace, model, record.desired_flange_m, truth, cycle_s))
    result["stop"] = _stop(result, cycle_s, fetch_history)
    if record.stop_times_s is not None and "stops_mm" in result and truth is not None:
        n = trace.measured_rad.shape[1]
        true_positions = truth[trace.plant_cycles - int(trace.plant_cycles[0]), 1 : 1 + n]
        target_mm = np.asarray(result["target_mm"], dtype=float)
        result.update(
            stop_scores(
                trace.time_s, true_positions, record.stop_times_s, target_mm, model, "_true"
            )
        )
    return result, truth


def _stop(result: dict, cycle_s: float, fetch_history: FetchHistory) -> dict | None:
    """The stop's figures; None if the run never stopped the drives (a failed bring-up),
    with the reason if the plant could not say."""
    first, last = result.get("stop_cycle"), result.get("last_cycle")
    if first is None or last is None:
        return None
    try:
        # The plant's state after the last frame is that of cycle last + 1.
        rows = fetch_history(first, last + 1)
    except HilError as error:
        return {"error": str(error)}
    return stop_report(rows, first, cycle_s)


def run_model(result: dict) -> DynamicsModel:
    """The controller's model of a run, from its result (``model_file`` if it had one)."""
    return load_model(result.get("model_file") or "nominal")


def referee_directory(directory: Path, fetch_history: FetchHistory) -> dict:
    """Referee the run whose master's files are in ``directory``; write ``result.json``,
    the truth into ``trace.npz``, ``tracking.png`` and, for the repeatability test,
    ``repeatability.png``. Returns the refereed result."""
    record = read_record(directory)
    model = run_model(record.result)
    result, truth = referee(record, model, fetch_history)
    write_refereed(directory, record, result, truth, model)
    return result


def write_refereed(
    directory: Path,
    record: RunRecord,
    result: dict,
    truth: np.ndarray | None,
    model: DynamicsModel,
) -> None:
    """A refereed run's files: the trace with the truth, the figures, then ``result.json``
    (last, so that its appearance says the run's files are complete)."""
    arrays = trace_arrays(record)
    if truth is not None:
        arrays["truth"] = truth
    write_trace(directory / TRACE_FILE, arrays)
    if len(record.trace) > 0:
        _figures(directory, record, result, model)
    write_json(directory / RESULT_FILE, result)


def _figures(directory: Path, record: RunRecord, result: dict, model: DynamicsModel) -> None:
    from hil.figures import repeatability_figure, tracking_figure

    trace = record.trace
    joint, flange = error_series(trace, model, record.desired_flange_m)
    on = f"case {result['case']}" if result.get("case") else result["trajectory"]
    title = (
        f"{result['law'].upper()} on {on}: "
        f"MRMSE_J {result['mrmse_joint_deg']:.3f}° MRMSE_C {result['mrmse_cart_mm']:.3f} mm"
    )
    tracking_figure(directory / "tracking.png", trace.time_s, joint, flange, title)
    if "stops_mm" in result:
        repeatability_figure(
            directory / "repeatability.png",
            result["target_mm"],
            np.asarray(result["stops_mm"]),
            np.asarray(result["stops_true_mm"]) if "stops_true_mm" in result else None,
            result["enclosing_circle_centre_mm"],
            result["enclosing_circle_radius_mm"],
            f"{result['law'].upper()}: {len(result['stops_mm'])} stops at the target",
        )


def awaiting_referee(out: Path) -> list[Path]:
    """Run directories in ``out`` (``out`` itself, or its subdirectories: a serving master
    writes one per run) whose master's record is there and whose result is not yet."""
    candidates = [out, *sorted(p for p in out.iterdir() if p.is_dir())] if out.is_dir() else []
    return [
        directory
        for directory in candidates
        if (directory / MASTER_RESULT_FILE).exists() and not (directory / RESULT_FILE).exists()
    ]
