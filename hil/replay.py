"""``hil replay RUN_DIR --out DIR``: a realtime run again, in lockstep, with exactly the
disturbances its wall clock made.

A realtime run differs from its lockstep twin only where the wall clock intervened, and
each process knows where, cycle by cycle (:mod:`contract.cycle_record`): the master which
replies were not there at its deadline; each drive host which plant state its Sync0
latched (the state's age) and whether a frame was absent or its wall-clock watchdog had
fired; the plant which joints' commands were late when it integrated (the previous torque
went on). ``hil run`` and ``hil soak`` in realtime have them write it in the run's
``disturbances/``, and the experiment itself in ``experiment.json``.

The replay runs that experiment in-process (:mod:`hil.local_rig`, the lockstep rig the
fingerprint tests hold to the processes' bits) over a
:class:`~hil.replay_bus.ReplayBus`, which imposes each recorded disturbance at its
cycle, and writes a run directory as ``hil run`` does. Everything else that differs
between the two modes is drawn the same: the Sync0 jitter and the injected faults come
from the same seeded streams, the fault timeline acts in the same cycles. So the replay
is bit-exact against itself, and what it does not reproduce of the realtime run is what
the records do not hold — :func:`hil.compare.compare_runs` says how much that is, in the
two measures of ``replay.json``: the MRMSE_J ratio and the RMS difference of the
joint-error traces as a share of the realtime run's MRMSE_J.

The processes also record each fault injection they applied and the cycle it acted
from: the timeline's (which real time may apply a cycle earlier than lockstep, when a
drive has not yet run the previous frame) and any from outside it (``hil inject``, the
dashboard). The replay applies them all at those cycles; its master still runs the
timeline, answered as the processes answered it but applied from the record.

Not replayed: runs on the EtherCAT segment (its wire has no such record), and ``hil up``'s
(its runs share processes).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from contract import cycle_record
from contract.arm import JOINT_COUNT
from contract.errors import ConfigError
from contract.json_file import read_json
from contract.pacing import Pacing

EXPERIMENT_FILE = "experiment.json"
"""The experiment of a run, in its directory: the resolved options it ran with."""

REPLAY_FILE = "replay.json"
"""What a replay explains of its realtime run, in the replay's directory."""

TARGET_SHARE = 0.10
"""The replay explains its run when the MRMSE_J ratio is within 1 ± this and the RMS
difference of the error traces at most this share of the run's MRMSE_J."""

_EXPERIMENT_KEYS = (
    "law",
    "gains",
    "observer_integration",
    "case",
    "trajectory",
    "repeatability",
    "duration",
    "model",
    "excitation",
    "faults",
    "following_error",
    "following_error_time_ms",
    "mode",
    "seed",
    "cycle_ms",
    "jitter",
    "payload_kg",
    "payload_offset_m",
    "profile",
    "layers",
    "layer_values",
    "warm_k",
    "max_consecutive_failures",
    "drive_host",
)
"""What of ``hil run``'s resolved options makes the experiment (nothing of where it ran)."""


def write_experiment(out: Path, args: argparse.Namespace) -> Path:
    """``experiment.json`` in ``out``: the options of ``args`` that make the experiment."""
    values = {}
    for key in _EXPERIMENT_KEYS:
        value = getattr(args, key, None)
        if isinstance(value, Path):
            value = str(value)
        elif isinstance(value, tuple):
            value = list(value)
        values[key] = value
    path = out / EXPERIMENT_FILE
    path.write_text(json.dumps(values, indent=2) + "\n")
    return path


def read_experiment(run: Path) -> argparse.Namespace:
    """The experiment :func:`write_experiment` left in ``run`` (raises ConfigError)."""
    path = run / EXPERIMENT_FILE
    values = read_json(
        path,
        f"no {EXPERIMENT_FILE} (not a run directory of hil run or hil soak, or one written "
        "before runs recorded their experiment)",
    )
    if not isinstance(values, dict):
        raise ConfigError(f"{path}: expected the run's options (an object), got {values!r:.40}")
    # Runs from before the observer's integration was a choice ran one Euler step.
    values.setdefault("observer_integration", None)
    missing = [key for key in _EXPERIMENT_KEYS if key not in values]
    if missing:
        raise ConfigError(f"{path}: lacks {missing}")
    values["faults"] = list(values["faults"] or [])
    values["payload_offset_m"] = tuple(values["payload_offset_m"])
    return argparse.Namespace(**values)


@dataclass(frozen=True)
class Disturbances:
    """A realtime run's record of each cycle, one row per bus cycle from ``first_cycle``
    (slaves and joints in columns, slave j driving joint j)."""

    first_cycle: int
    """The cycle of row 0."""
    reply_absent: np.ndarray
    """Per slave, its reply was not at the master by the deadline (bool, (N, slaves))."""
    state_age: np.ndarray
    """Per slave, the age of the plant state its Sync0 latched [cycles] ((N, slaves))."""
    frame_absent: np.ndarray
    """Per slave, Sync0 came without the master's frame (bool, (N, slaves))."""
    watchdog: np.ndarray
    """Per slave, its wall-clock watchdog had fired before the cycle (bool, (N, slaves))."""
    late: np.ndarray
    """Per joint, the plant integrated without its command (bool, (N, joints))."""
    behind_us: np.ndarray
    """How far behind the wall clock the plant ended each cycle [µs], shape (N,)."""
    unknown_rows: int
    """Rows some process has no record of (it did not run the cycle): left undisturbed."""
    injections: tuple[dict, ...] = ()
    """The fault injections the processes applied (the timeline's and any from outside),
    each ``{"cycle", "target", "request"}``, in the order of their cycles."""

    def row(self, cycle: int) -> int | None:
        """The row of ``cycle``, or None outside the record."""
        row = cycle - self.first_cycle
        return row if 0 <= row < len(self.state_age) else None

    def counts(self) -> dict:
        """How many of each disturbance the record holds (JSON-ready)."""
        ages = self.state_age
        return {
            "cycles": len(ages),
            "replies_absent": int(self.reply_absent.sum()),
            "sync0s_with_an_old_state": int((ages > 0).sum()),
            "sync0s_with_a_state_from_after": int((ages < 0).sum()),
            "oldest_state_cycles": int(ages.max()) if ages.size else 0,
            "frames_absent": int(self.frame_absent.sum()),
            "watchdog_expiries": int(self.watchdog.sum()),
            "late_commands": int(self.late.sum()),
            "plant_most_behind_ms": float(self.behind_us.max()) / 1e3 if ages.size else 0.0,
            "unknown_rows": self.unknown_rows,
            "injections": len(self.injections),
        }


def load_disturbances(run: Path, slave_count: int = JOINT_COUNT) -> Disturbances:
    """The records of ``run/disturbances/`` merged by cycle (raises ConfigError saying
    which record is missing, truncated or incomplete)."""
    directory = run / cycle_record.DIRECTORY
    if not directory.is_dir():
        raise ConfigError(
            f"{run}: no {cycle_record.DIRECTORY}/ (the record of a realtime run's "
            "disturbances, which hil run and hil soak write in realtime)"
        )
    master = _read(directory / cycle_record.MASTER_FILE)
    plant = _read(directory / cycle_record.PLANT_FILE)
    injections = cycle_record.read_injections(
        directory / cycle_record.injections_file(cycle_record.PLANT_FILE)
    )
    drive_records = []
    for path in sorted(directory.glob("drives-*.npz")):
        record = _read(path)
        drive_records.append((record, [int(s) for s in record.metadata.get("slaves", [])]))
        injections += cycle_record.read_injections(
            directory / cycle_record.injections_file(path.name)
        )
    hosted = sorted(slave for _, slaves in drive_records for slave in slaves)
    if hosted != list(range(1, slave_count + 1)):
        raise ConfigError(
            f"{directory}: the drives' records cover slaves {hosted}, expected "
            f"1 to {slave_count} once each (a drive process that did not end cleanly "
            "writes none)"
        )
    first = master.first_cycle
    last = max(master.last_cycle, *(record.last_cycle for record, _ in drive_records))
    rows = last - first + 1

    def spread(record: cycle_record.RecordedCycles, columns: list[str]) -> np.ndarray:
        """``columns`` of ``record`` on the master's rows (UNKNOWN where it has none)."""
        out = np.full((rows, len(columns)), cycle_record.UNKNOWN, dtype=np.int64)
        start = record.first_cycle - first
        values = np.stack([record.column(name) for name in columns], axis=1)
        lo, hi = max(0, start), min(rows, start + len(values))
        if hi > lo:
            out[lo:hi] = values[lo - start : hi - start]
        return out

    absent = spread(master, [f"reply_absent_{s}" for s in range(1, slave_count + 1)])
    late_and_behind = spread(
        plant, [*(f"late_{j}" for j in range(1, slave_count + 1)), "behind_us"]
    )
    drives = np.full((rows, slave_count, 3), cycle_record.UNKNOWN, dtype=np.int64)
    for record, slaves in drive_records:
        values = spread(record, ["state_age", "frame_absent", "watchdog"])
        for slave in slaves:
            drives[:, slave - 1] = values
    # The last frame's replies are never awaited, and a drive may run a cycle the plant
    # never integrates: rows at the ends that some process lacks are left undisturbed.
    unknown = (
        (absent == cycle_record.UNKNOWN).any(axis=1)
        | (late_and_behind == cycle_record.UNKNOWN).any(axis=1)
        | (drives == cycle_record.UNKNOWN).any(axis=(1, 2))
    )
    known = lambda values: np.where(values == cycle_record.UNKNOWN, 0, values)  # noqa: E731
    return Disturbances(
        first_cycle=first,
        reply_absent=known(absent).astype(bool),
        state_age=known(drives[:, :, 0]),
        frame_absent=known(drives[:, :, 1]).astype(bool),
        watchdog=known(drives[:, :, 2]).astype(bool),
        late=known(late_and_behind[:, :slave_count]).astype(bool),
        behind_us=known(late_and_behind[:, slave_count]),
        unknown_rows=int(unknown[1:-1].sum()) if rows > 2 else 0,
        injections=tuple(sorted(injections, key=lambda entry: entry["cycle"])),
    )


def _read(path: Path) -> cycle_record.RecordedCycles:
    if not path.is_file():
        raise ConfigError(
            f"{path.parent.parent}: the disturbance record lacks {path.name} (its process "
            "did not end cleanly, or the run was not realtime)"
        )
    record = cycle_record.read_cycle_record(path)
    if record.truncated:
        raise ConfigError(
            f"{path}: the record stopped after {len(record.values)} cycles (its capacity): "
            "the run is longer than a replay can follow"
        )
    return record


def replay(run: Path, out: Path) -> dict:
    """Replay ``run`` into ``out``; return what ``replay.json`` says (module docstring)."""
    from hil.compare import compare_runs, comparison_lines, load_run, write_comparison

    run_result = _realtime_result(run)
    experiment = read_experiment(run)
    disturbances = load_disturbances(run)
    if out.resolve() == run.resolve():
        raise ConfigError(f"--out must not be the run's own directory ({run})")
    out.mkdir(parents=True, exist_ok=True)
    from hil.replay_bus import ReplayBus

    result = lockstep_run(
        experiment,
        out=out,
        bus_factory=lambda drives, arm, profile: ReplayBus(drives, arm, profile, disturbances),
    )
    same_end = (run_result.get("error"), run_result.get("error_cycle")) == (
        result.get("error"),
        result.get("error_cycle"),
    )
    if run_result.get("cycles") and result.get("cycles"):
        comparison = compare_runs(load_run(run), load_run(out))
        write_comparison(comparison, out)
        figures = comparison.figures
        ratio, share = figures["mrmse_ratio"], figures["rms_difference_share"]
        lines = comparison_lines(figures)
        explained = (
            ratio is not None
            and share is not None
            and abs(ratio - 1) <= TARGET_SHARE
            and share <= TARGET_SHARE
        )
    else:
        # A run stopped before it tracked a cycle: nothing to compare but how it ended.
        ratio = share = None
        explained = same_end
        lines = [
            f"no tracked cycles to compare (the run: {run_result.get('cycles')}, the "
            f"replay: {result.get('cycles')}); both ended "
            + ("alike" if same_end else "differently")
        ]
    report = {
        "run": str(run),
        "disturbances": disturbances.counts(),
        "realtime_mrmse_joint_deg": run_result.get("mrmse_joint_deg"),
        "replay_mrmse_joint_deg": result.get("mrmse_joint_deg"),
        "mrmse_ratio": ratio,
        "rms_difference_share": share,
        "explained": explained,
        "realtime_error": run_result.get("error"),
        "replay_error": result.get("error"),
        "same_end": same_end,
        "comparison": lines,
    }
    (out / REPLAY_FILE).write_text(json.dumps(report, indent=2) + "\n")
    from controller.experiments.run_record import RESULT_FILE, write_json

    result["replay"] = {k: report[k] for k in ("run", "mrmse_ratio", "rms_difference_share")}
    write_json(out / RESULT_FILE, result)
    write_experiment(out, argparse.Namespace(**{**vars(experiment), "mode": "lockstep"}))
    return report


def _realtime_result(run: Path) -> dict:
    path = run / "result.json"
    result = read_json(path, "not there: not a run directory of hil run")
    if not isinstance(result, dict):
        raise ConfigError(f"{path}: expected a run's result (an object), got {result!r:.40}")
    if result.get("mode") != Pacing.REALTIME.value:
        raise ConfigError(
            f"{run}: a {result.get('mode')} run; only a realtime run has disturbances to "
            "replay (a lockstep run replays as itself: run it again)"
        )
    return result


def lockstep_run(
    run_args: argparse.Namespace,
    out: Path | None = None,
    bus_factory=None,
) -> dict:
    """The experiment of ``run_args`` (``hil run``'s resolved options) in lockstep,
    in-process, over ``bus_factory``'s bus (None: the plain in-process bus); its result,
    and with ``out`` its files."""
    from contract.jitter import parse_jitter
    from controller.master.bus_cycle import MasterConfig
    from controller.master.process import experiment_spec
    from hil.local_rig import LocalBus, local_experiment

    failures = run_args.max_consecutive_failures
    return local_experiment(
        MasterConfig(
            cycle_s=run_args.cycle_ms * 1e-3,
            duration_s=run_args.duration,
            seed=run_args.seed,
            max_consecutive_failures=failures or 2**31,
        ),
        experiment_spec(run_args),
        jitter=parse_jitter(run_args.jitter),
        payload_kg=run_args.payload_kg,
        profile=run_args.profile,
        layers=run_args.layer_values or None,
        payload_offset_m=tuple(run_args.payload_offset_m),
        out=out,
        warm_k=run_args.warm_k,
        bus_factory=bus_factory or LocalBus,
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``hil replay``'s options."""
    parser.add_argument("run", type=Path, help="a realtime run's directory (hil run --out)")
    parser.add_argument(
        "--out", type=Path, required=True, help="where the replay's run directory goes"
    )


def main(args: argparse.Namespace) -> int:
    """Replay, print what it explains, write the files."""
    print(f"hil replay: {args.run} in lockstep with its disturbances…", file=sys.stderr)
    report = replay(args.run, args.out)
    counts = report["disturbances"]
    print(
        f"hil replay: imposed over {counts['cycles']} cycles: {counts['replies_absent']} "
        f"replies absent, {counts['sync0s_with_an_old_state']} Sync0s on an old plant "
        f"state (oldest {counts['oldest_state_cycles']} cycles), {counts['late_commands']} "
        f"late commands, {counts['frames_absent']} frames absent, "
        f"{counts['watchdog_expiries']} watchdog expiries",
        file=sys.stderr,
    )
    for line in report["comparison"]:
        print(f"hil replay:   {line}", file=sys.stderr)
    verdict = "explains" if report["explained"] else "does not explain"
    print(
        f"hil replay: the replay {verdict} the run within {100 * TARGET_SHARE:g} % "
        f"(MRMSE_J ratio, RMS difference); {args.out / REPLAY_FILE}",
        file=sys.stderr,
    )
    return 0
