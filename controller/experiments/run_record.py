"""What the master leaves of a run: its result, its trace, and what it scored against.

A :class:`RunRecord` is everything a referee needs besides the plant's truth
(:mod:`hil.referee`): the master's own result
(:func:`controller.experiments.master_report.master_report`), the per-cycle trace, the
desired flange path of every trace row, and the stop times of the repeatability test. In
a run directory it is two files: ``master_result.json`` and ``trace.npz`` (the trace's
arrays, ``desired_flange_m`` and ``stop_times_s``). The referee adds ``result.json``
(the master's result and the truth's scores) and the truth to ``trace.npz``.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from controller.master.run_trace import TraceArrays

MASTER_RESULT_FILE = "master_result.json"
"""The master's own result, in a run directory."""

RESULT_FILE = "result.json"
"""The refereed result, in a run directory."""

TRACE_FILE = "trace.npz"
"""The trace, in a run directory."""


@dataclass(frozen=True)
class RunRecord:
    """One finished run, as the master saw it."""

    result: dict
    """The master's result (JSON-ready)."""
    trace: TraceArrays
    """The tracked cycles."""
    desired_flange_m: np.ndarray
    """The desired flange position of every trace row [m], shape (N, 3)."""
    stop_times_s: tuple[float, ...] | None = None
    """When the repeatability test's stops are read [s along the reference], or None."""


def trace_arrays(record: RunRecord) -> dict[str, np.ndarray]:
    """The arrays ``trace.npz`` holds for ``record`` (without the truth)."""
    arrays = {name: value for name, value in vars(record.trace).items() if value is not None}
    arrays["desired_flange_m"] = record.desired_flange_m
    if record.stop_times_s is not None:
        arrays["stop_times_s"] = np.asarray(record.stop_times_s, dtype=float)
    return arrays


def write_json(path: Path, content: dict) -> None:
    """``content`` as indented JSON, replacing ``path`` at once: a reader never sees half."""
    partial = path.with_name(path.name + ".partial")
    partial.write_text(json.dumps(content, indent=2) + "\n")
    os.replace(partial, path)


def write_trace(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """``arrays`` as a compressed ``.npz``, replacing ``path`` at once."""
    partial = path.with_name(path.name + ".partial.npz")
    np.savez_compressed(partial, **arrays)
    os.replace(partial, path)


def write_record(directory: Path, record: RunRecord) -> None:
    """The master's files of ``record`` in ``directory``: the trace, then its result
    (whose appearance says the run's files are complete)."""
    directory.mkdir(parents=True, exist_ok=True)
    write_trace(directory / TRACE_FILE, trace_arrays(record))
    write_json(directory / MASTER_RESULT_FILE, record.result)


def read_record(directory: Path) -> RunRecord:
    """The record :func:`write_record` left in ``directory`` (raises OSError, ValueError)."""
    result = json.loads((directory / MASTER_RESULT_FILE).read_text())
    with np.load(directory / TRACE_FILE) as stored:
        arrays = {name: stored[name] for name in stored.files}
    trace = TraceArrays(**{f.name: arrays.get(f.name) for f in fields(TraceArrays)})
    stop_times = arrays.get("stop_times_s")
    return RunRecord(
        result,
        trace,
        arrays["desired_flange_m"],
        None if stop_times is None else tuple(float(t) for t in stop_times),
    )
