"""``hil compare A B``: two runs' joint errors side by side, cycle by cycle.

Each run directory holds ``trace.npz`` and ``result.json`` as ``hil run`` writes them.
The rows are matched by their time along the tracked trajectory (the same experiment at
the same cycle has the same times; two runs at different cycles share only some). On
the common rows, per joint, with e = q − q_r the error each run's master saw:

* each run's RMS and largest error, and B's RMS over A's (the growth);
* the RMS of e_B − e_A, also as a share of A's RMS (how far B's trace is from A's);
* the first row where any joint's errors part by more than the threshold, which joint,
  and what came before it in both runs: their events (injections, errors, phase changes)
  and their bus (replies missing, set-points missed, Sync0 offsets).

For a realtime run and its lockstep replay, for two laws, profiles or seeds. The figure
(``compare.png``) shows both runs' errors per joint and their difference, with the
parting marked; ``compare.json`` holds the figures.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from contract.errors import ConfigError
from controller.master.run_trace import BUS_FIELDS

DEFAULT_THRESHOLD_DEG = 0.01
"""How far the two runs' errors of one joint may differ before they have parted [deg]."""

EVENTS_BEFORE_S = 0.5
"""How far before the parting the runs' events are listed [s]."""

_TIME_RESOLUTION_S = 1e-6
"""Rows whose tracked times agree to this are the same instant [s]."""


@dataclass(frozen=True)
class RunErrors:
    """One run's joint errors, as its directory holds them."""

    name: str
    """The run's directory, as given."""
    time_s: np.ndarray
    """Time along the tracked trajectory of each row [s], shape (N,)."""
    cycles: np.ndarray
    """The plant cycle of each row, shape (N,)."""
    error_deg: np.ndarray
    """q − q_r the master saw [deg], shape (N, joints)."""
    cycle_s: float
    """The run's bus cycle [s]."""
    events: list[dict]
    """The run's events (cycle, kind, text), as its result lists them."""
    bus: dict[str, np.ndarray]
    """The bus's record per row, where the trace has it (:data:`BUS_FIELDS`, as
    :class:`controller.master.run_trace.TraceArrays` describes them)."""
    summary: str
    """Law, mode and error, in a few words."""


def load_run(directory: Path) -> RunErrors:
    """A run's errors from ``directory`` (raises ConfigError naming what is missing)."""
    trace_path, result_path = directory / "trace.npz", directory / "result.json"
    for path in (trace_path, result_path):
        if not path.is_file():
            raise ConfigError(f"{directory}: not a run directory of hil run (no {path.name})")
    try:
        result = json.loads(result_path.read_text())
        with np.load(trace_path) as trace:
            time_s = np.asarray(trace["time_s"], dtype=float)
            cycles = np.asarray(trace["plant_cycles"])
            error = np.degrees(trace["measured_rad"] - trace["reference_rad"])
            bus = {name: trace[name] for name in BUS_FIELDS if name in trace.files}
    except (OSError, ValueError, KeyError) as error_:
        raise ConfigError(f"{directory}: unreadable run ({error_})") from None
    if error.ndim != 2 or len(error) != len(time_s) or len(time_s) == 0:
        raise ConfigError(f"{directory}: trace.npz holds no tracked rows")
    mode = result.get("mode", "?")
    summary = f"{result.get('law', '?')}, {mode}" + (
        f", stopped: {result['error']}" if result.get("error") else ""
    )
    return RunErrors(
        str(directory),
        time_s,
        cycles,
        error,
        float(result.get("cycle_s", 1e-3)),
        list(result.get("events") or []),
        bus,
        summary,
    )


@dataclass(frozen=True)
class Comparison:
    """Two runs compared: the figures (JSON-ready) and the common rows' errors."""

    figures: dict
    """What ``compare.json`` holds (module docstring)."""
    time_s: np.ndarray
    """The common rows' tracked times [s]."""
    error_a_deg: np.ndarray
    """A's joint errors on them [deg], shape (N, joints)."""
    error_b_deg: np.ndarray
    """B's joint errors on them [deg]."""


def compare_runs(
    a: RunErrors, b: RunErrors, threshold_deg: float = DEFAULT_THRESHOLD_DEG
) -> Comparison:
    """The comparison of ``b`` against ``a`` on their common rows (module docstring)."""
    if not threshold_deg > 0:
        raise ConfigError(f"threshold: expected an angle > 0 [deg], got {threshold_deg}")
    if a.error_deg.shape[1] != b.error_deg.shape[1]:
        raise ConfigError(
            f"{a.name} has {a.error_deg.shape[1]} joints and {b.name} {b.error_deg.shape[1]}"
        )
    ticks_a = np.round(a.time_s / _TIME_RESOLUTION_S).astype(np.int64)
    ticks_b = np.round(b.time_s / _TIME_RESOLUTION_S).astype(np.int64)
    _, rows_a, rows_b = np.intersect1d(ticks_a, ticks_b, return_indices=True)
    if len(rows_a) == 0:
        raise ConfigError(f"{a.name} and {b.name} share no instant of their tracked runs")
    time_s, error_a, error_b = a.time_s[rows_a], a.error_deg[rows_a], b.error_deg[rows_b]
    difference = error_b - error_a
    rms_a, rms_b = _rms(error_a), _rms(error_b)
    rms_difference = _rms(difference)
    apart = np.abs(difference) > threshold_deg
    parted = np.flatnonzero(apart.any(axis=1))
    parting = None
    if len(parted):
        row = int(parted[0])
        joint = int(np.argmax(np.abs(difference[row]) * apart[row]))
        cycle_a, cycle_b = int(a.cycles[rows_a[row]]), int(b.cycles[rows_b[row]])
        parting = {
            "time_s": float(time_s[row]),
            "row": row,
            "cycle_a": cycle_a,
            "cycle_b": cycle_b,
            "joint": joint + 1,
            "difference_deg": float(difference[row, joint]),
            "events_before": {
                "a": _events_before(a, cycle_a),
                "b": _events_before(b, cycle_b),
            },
            "bus_before": {
                "a": _bus_before(a, int(rows_a[row])),
                "b": _bus_before(b, int(rows_b[row])),
            },
        }
    joints = []
    for j in range(error_a.shape[1]):
        first = np.flatnonzero(apart[:, j])
        joints.append(
            {
                "joint": j + 1,
                "rms_a_deg": float(rms_a[j]),
                "rms_b_deg": float(rms_b[j]),
                "growth": float(rms_b[j] / rms_a[j]) if rms_a[j] > 0 else None,
                "max_a_deg": float(np.max(np.abs(error_a[:, j]))),
                "max_b_deg": float(np.max(np.abs(error_b[:, j]))),
                "rms_difference_deg": float(rms_difference[j]),
                "parts_at_s": float(time_s[first[0]]) if len(first) else None,
            }
        )
    mrmse_a, mrmse_b = float(np.max(rms_a)), float(np.max(rms_b))
    figures = {
        "a": {"run": a.name, "summary": a.summary, "rows": len(a.time_s)},
        "b": {"run": b.name, "summary": b.summary, "rows": len(b.time_s)},
        "common_rows": len(rows_a),
        "threshold_deg": threshold_deg,
        "mrmse_joint_a_deg": mrmse_a,
        "mrmse_joint_b_deg": mrmse_b,
        "mrmse_ratio": mrmse_b / mrmse_a if mrmse_a > 0 else None,
        # The second measure: how far B's trace is from A's, as a share of A's
        # own error (the joint with the largest RMS difference).
        "rms_difference_share": (float(np.max(rms_difference) / mrmse_a) if mrmse_a > 0 else None),
        "parting": parting,
        "joints": joints,
    }
    return Comparison(figures, time_s, error_a, error_b)


def _rms(values: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(values**2, axis=0))


def _events_before(run: RunErrors, cycle: int) -> list[str]:
    """The run's events in the :data:`EVENTS_BEFORE_S` up to ``cycle``, as lines."""
    window = round(EVENTS_BEFORE_S / run.cycle_s)
    return [
        f"cycle {event.get('cycle')}: {event.get('kind')}: {event.get('text')}"
        for event in run.events
        if isinstance(event.get("cycle"), int) and cycle - window <= event["cycle"] <= cycle
    ]


def _bus_before(run: RunErrors, row: int) -> dict | None:
    """What the bus did in the :data:`EVENTS_BEFORE_S` up to trace row ``row``: per
    slave, the rows with its reply missing and the set-points it missed, and the largest
    Sync0 offset [µs]; None if the trace has no record of it."""
    if set(run.bus) != set(BUS_FIELDS):
        return None
    first = max(0, row - round(EVENTS_BEFORE_S / run.cycle_s))
    missing = run.bus["reply_missing"][first : row + 1]
    counts = run.bus["missed_set_points"][first : row + 1].astype(np.int64)
    missed = np.sum(np.diff(counts, axis=0) % 65536, axis=0) if len(counts) > 1 else None
    offsets = run.bus["sync0_offset_ns"][first : row + 1]
    return {
        "replies_missing": [int(v) for v in missing.sum(axis=0)],
        "set_points_missed": [int(v) for v in missed] if missed is not None else None,
        "largest_sync0_offset_us": float(np.max(np.abs(offsets)) / 1e3),
    }


def _bus_line(run: str, bus: dict) -> str | None:
    """One line of what the bus did before the parting, or None if it did nothing."""
    parts = []
    missing = [f"{n} on slave {s}" for s, n in enumerate(bus["replies_missing"], 1) if n]
    if missing:
        parts.append("replies missing " + ", ".join(missing))
    missed = [f"{n} on slave {s}" for s, n in enumerate(bus["set_points_missed"] or (), 1) if n]
    if missed:
        parts.append("set-points missed " + ", ".join(missed))
    if bus["largest_sync0_offset_us"]:
        parts.append(f"Sync0 offsets up to {bus['largest_sync0_offset_us']:.0f} µs")
    if not parts:
        return None
    return f"{run}'s bus in the {EVENTS_BEFORE_S:g} s before it: " + "; ".join(parts)


def comparison_lines(comparison: dict) -> list[str]:
    """A few lines of text for the terminal, from :attr:`Comparison.figures`."""
    lines = [
        f"A: {comparison['a']['run']} ({comparison['a']['summary']})",
        f"B: {comparison['b']['run']} ({comparison['b']['summary']})",
        f"{comparison['common_rows']} common rows; MRMSE_J "
        f"A {comparison['mrmse_joint_a_deg']:.4g}°, B {comparison['mrmse_joint_b_deg']:.4g}°"
        + (f" (B/A {comparison['mrmse_ratio']:.3g})" if comparison["mrmse_ratio"] else ""),
    ]
    share = comparison["rms_difference_share"]
    if share is not None:
        lines.append(f"RMS of e_B − e_A: {100 * share:.3g} % of A's MRMSE_J")
    parting = comparison["parting"]
    if parting is None:
        lines.append(f"the errors never part by more than {comparison['threshold_deg']:g}°")
    else:
        lines.append(
            f"the errors part at t = {parting['time_s']:.4f} s (A's cycle {parting['cycle_a']}, "
            f"B's {parting['cycle_b']}) on J{parting['joint']} by "
            f"{parting['difference_deg']:+.4g}° (threshold {comparison['threshold_deg']:g}°)"
        )
        for run in ("a", "b"):
            events = parting["events_before"][run]
            if events:
                lines.append(f"{run.upper()}'s events before it: " + "; ".join(events))
            bus = parting["bus_before"][run]
            line = _bus_line(run.upper(), bus) if bus is not None else None
            if line is not None:
                lines.append(line)
    grown = [
        f"J{j['joint']} ×{j['growth']:.3g}" for j in comparison["joints"] if j["growth"] is not None
    ]
    lines.append("per-joint RMS growth B/A: " + ", ".join(grown))
    return lines


def write_comparison(comparison: Comparison, out: Path) -> dict[str, Path]:
    """``compare.json`` and ``compare.png`` in ``out``."""
    from hil.figures import comparison_traces_figure

    out.mkdir(parents=True, exist_ok=True)
    figures = comparison.figures
    paths = {"json": out / "compare.json", "figure": out / "compare.png"}
    paths["json"].write_text(json.dumps(figures, indent=2) + "\n")
    parting = figures["parting"]
    comparison_traces_figure(
        paths["figure"],
        comparison.time_s,
        comparison.error_a_deg,
        comparison.error_b_deg,
        (figures["a"]["run"], figures["b"]["run"]),
        parting["time_s"] if parting else None,
    )
    return paths


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``hil compare``'s options."""
    parser.add_argument("a", type=Path, help="the first run's directory (hil run --out)")
    parser.add_argument("b", type=Path, help="the second run's directory")
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("compare"),
        help="where compare.png and compare.json go (default ./compare)",
    )
    parser.add_argument(
        "--threshold-deg",
        type=float,
        default=DEFAULT_THRESHOLD_DEG,
        help="how far one joint's errors may differ before the runs have parted [deg] "
        f"(default {DEFAULT_THRESHOLD_DEG:g})",
    )


def main(args: argparse.Namespace) -> int:
    """Compare, print the lines, write the files."""
    comparison = compare_runs(load_run(args.a), load_run(args.b), args.threshold_deg)
    for line in comparison_lines(comparison.figures):
        print(line)
    paths = write_comparison(comparison, args.out)
    print(f"figure {paths['figure']}, figures {paths['json']}")
    return 0
