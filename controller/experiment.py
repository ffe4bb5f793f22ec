"""One experiment: which law on which reference, and its full result afterwards.

The master process and the in-process rig both go through here, so a result means
the same whichever bus ran it. Before a run, :func:`prepare` turns an
:class:`ExperimentSpec` into a law and a trajectory (a tracking case, the
repeatability test, or a named joint trajectory). After it, :func:`complete_result`
adds to the master's result the Cartesian scores, the truth-against-estimate scores
from the plant's history and, for the repeatability test, the stops; :func:`write`
puts the result, the trace and a figure in a directory.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from controller.law import ControlLaw
from controller.law_registry import GAIN_PRESETS, load_law
from controller.model import DynamicsModel
from controller.report import flange_positions, tracking_report, truth_window
from controller.run_trace import TraceArrays
from controller.stop_report import stop_report
from controller.trajectory import TRAJECTORIES, Trajectory
from hil.errors import ConfigError, HilError
from hil.fault_timeline import TimedFault

HISTORY_TIMEOUT_S = 10.0
"""How long to wait for the plant's history after a run [s]."""

DEFAULT_MODEL_PATH = Path("identified_model.json")
"""Where ``hil identify`` writes the identified model and ``--model auto`` looks for it
(relative to the working directory)."""

MODEL_CHOICES = ("auto", "nominal", "identified")
"""``--model``: the identified model if its file exists (auto), the nominal CAD model,
the identified model (an error if there is none), or else the path of a model file."""


@dataclass(frozen=True)
class ExperimentSpec:
    """What to run, as the CLI and scenario files say it."""

    law: str = "idc"
    """A built-in law's name or ``package.module:Class``."""
    gains: str = "default"
    """Gain preset of a built-in law: default, paper or stable."""
    case: str | None = None
    """Tracking case (1–4, I–IV or a scenario file); overrides ``trajectory``."""
    trajectory: str = "joint_test"
    """Named joint-space trajectory when there is no case."""
    repeatability: int | None = None
    """Run experiment 2 with this many stops instead of tracking."""
    duration_s: float | None = None
    """Cut the run after this long [s]; None runs the reference to its end."""
    model: str = "auto"
    """The controller's model: one of :data:`MODEL_CHOICES` or a model file's path."""
    excitation: str | None = None
    """An excitation file (:mod:`controller.excitation_file`) to follow instead."""
    faults: tuple[TimedFault, ...] = ()
    """Faults on the run's timeline beyond the case's own (``--fault``)."""

    def __post_init__(self) -> None:
        if self.gains not in GAIN_PRESETS:
            raise ConfigError(f"gains must be one of {list(GAIN_PRESETS)}, got {self.gains!r}")
        if self.repeatability is not None and not 1 <= self.repeatability <= 1000:
            raise ConfigError(f"repeatability stops must be 1..1000, got {self.repeatability}")
        chosen = [self.case is not None, self.repeatability is not None, bool(self.excitation)]
        if sum(chosen) > 1:
            raise ConfigError("choose one of a case, the repeatability test or an excitation")
        if not any(chosen) and self.trajectory not in TRAJECTORIES:
            raise ConfigError(
                f"trajectory must be one of {sorted(TRAJECTORIES)}, got {self.trajectory!r}"
            )
        if self.duration_s is not None and not 0 < self.duration_s <= 86400:
            raise ConfigError(f"duration must be in (0, 86400] s, got {self.duration_s}")


@dataclass(frozen=True)
class Prepared:
    """A spec made concrete."""

    law: ControlLaw
    """The law, freshly built."""
    model: DynamicsModel
    """The controller's model (nominal or identified; its ``name`` says which)."""
    trajectory: Trajectory
    """The reference the master follows."""
    name: str
    """The trajectory's name in results."""
    extras: dict
    """Keys the result gains from the spec (case, payload_kg, …)."""
    faults: tuple[TimedFault, ...] = ()
    """The run's fault timeline: the case's, then the spec's."""


def prepare(spec: ExperimentSpec, cycle_s: float) -> Prepared:
    """Build the law and the trajectory; reject an infeasible reference up front."""
    law = load_law(spec.law, spec.gains)
    extras: dict = {"case": None, "payload_kg": None}
    case_faults: tuple[TimedFault, ...] = ()
    if spec.excitation:
        from controller.excitation_file import load_excitation

        trajectory = load_excitation(Path(spec.excitation))
    elif spec.repeatability is not None:
        from controller.cartesian_trajectory import RepeatabilityTrajectory

        trajectory = RepeatabilityTrajectory(repetitions=spec.repeatability)
        extras["repeatability_stops"] = spec.repeatability
    elif spec.case is not None:
        from controller.cartesian_trajectory import case_trajectory
        from hil.scenario import load_case

        case = load_case(spec.case)
        trajectory = case_trajectory(case, cycle_s=cycle_s)
        extras.update(
            case=case.name, payload_kg=case.payload_kg, payload_offset_m=list(case.payload_offset_m)
        )
        case_faults = case.faults
    else:
        trajectory = TRAJECTORIES[spec.trajectory](spec.duration_s)
    model = load_model(spec.model)
    if model.name != "nominal":
        extras["model_file"] = str(model_path(spec.model))
    faults = (*case_faults, *spec.faults)
    extras["faults"] = [fault.describe() for fault in faults]
    return Prepared(law, model, trajectory, trajectory.name, extras, faults)


def model_path(choice: str) -> Path:
    """The model file ``choice`` refers to (not for "nominal")."""
    return DEFAULT_MODEL_PATH if choice in ("auto", "identified") else Path(choice)


def load_model(choice: str) -> DynamicsModel:
    """The controller's model for ``--model`` (see :data:`MODEL_CHOICES`)."""
    if choice == "nominal" or (choice == "auto" and not DEFAULT_MODEL_PATH.exists()):
        return DynamicsModel()
    path = model_path(choice)
    if not path.exists():
        raise ConfigError(
            f"model file {path} does not exist (run 'hil identify --out {path}', or use "
            f"--model nominal)"
        )
    from controller.identified_model import IdentifiedModel

    return IdentifiedModel.from_file(path)


def _stops(trace: TraceArrays, stop_times_s, rows_positions: np.ndarray, model) -> np.ndarray:
    """Flange positions [m] at the trace rows nearest to each stop time."""
    indices = [int(np.argmin(np.abs(trace.time_s - t))) for t in stop_times_s]
    return flange_positions(model, rows_positions[indices])


def _repeatability(trace, trajectory, model, truth) -> dict:
    from controller.metrics import iso_pose_repeatability, smallest_enclosing_circle

    if len(trace) == 0 or trace.time_s[-1] < max(trajectory.stop_times_s) - 1e-9:
        return {"repeatability_error": "the run ended before its last stop"}
    target = np.asarray(trajectory.target_position_m, dtype=float)
    result: dict = {"target_mm": (target * 1e3).tolist()}
    sources = {"encoders": trace.measured_rad}
    if truth is not None:
        n = trace.measured_rad.shape[1]
        sources["truth"] = truth[trace.plant_cycles - int(trace.plant_cycles[0]), 1 : 1 + n]
    for source, positions in sources.items():
        stops = _stops(trace, trajectory.stop_times_s, positions, model) * 1e3
        centre, radius = smallest_enclosing_circle(stops[:, :2])
        suffix = "" if source == "encoders" else "_true"
        result.update(
            {
                f"stops{suffix}_mm": stops.tolist(),
                f"enclosing_circle_centre{suffix}_mm": [float(v) for v in centre],
                f"enclosing_circle_radius{suffix}_mm": float(radius),
                f"iso_rp{suffix}_mm": float(iso_pose_repeatability(stops)),
                f"mean_offset_from_target{suffix}_mm": float(
                    np.linalg.norm(stops.mean(axis=0) - target * 1e3)
                ),
            }
        )
    return result


def complete_result(
    result: dict,
    trace: TraceArrays,
    prepared: Prepared,
    model: DynamicsModel,
    cycle_s: float,
    fetch_history,
) -> tuple[dict, np.ndarray | None]:
    """The master's result plus Cartesian, truth and repeatability scores.

    ``fetch_history(first, last)`` returns the plant's rows (:mod:`plant.history`).
    Returns the result and the truth rows (None when the plant could not give them,
    with the reason in ``truth_error``).
    """
    result = {**result, **prepared.extras}
    truth = None
    window = truth_window(trace)
    result["truth_error"] = None
    # The Cartesian and truth scores cover the trace, which keeps the latest cycles only.
    result["trace_cycles"] = len(trace)
    if window is not None:
        try:
            truth = fetch_history(*window)
        except HilError as error:
            result["truth_error"] = str(error)
    cartesian = getattr(prepared.trajectory, "cartesian_position", None)
    result.update(tracking_report(trace, model, cycle_s, cartesian, truth))
    result["stop"] = _stop(result, cycle_s, fetch_history)
    if prepared.extras.get("repeatability_stops"):
        result.update(_repeatability(trace, prepared.trajectory, model, truth))
    return result, truth


def _stop(result: dict, cycle_s: float, fetch_history) -> dict | None:
    """The stop's figures (:mod:`controller.stop_report`); None if the run never stopped
    the drives (a failed bring-up), with the reason if the plant could not say."""
    first, last = result.get("stop_cycle"), result.get("last_cycle")
    if first is None or last is None:
        return None
    try:
        # The plant's state after the last frame is that of cycle last + 1.
        rows = fetch_history(first, last + 1)
    except HilError as error:
        return {"error": str(error)}
    return stop_report(rows, first, cycle_s)


def error_series(
    trace: TraceArrays, model: DynamicsModel, prepared: Prepared
) -> tuple[np.ndarray, np.ndarray]:
    """Joint errors [deg] and flange errors [mm] per row, for figures."""
    from controller.report import desired_flange_positions

    cartesian = getattr(prepared.trajectory, "cartesian_position", None)
    joint = np.degrees(trace.measured_rad - trace.reference_rad)
    desired = desired_flange_positions(trace, model, cartesian)
    flange = (flange_positions(model, trace.measured_rad) - desired) * 1e3
    return joint, flange


def write(
    out: Path,
    result: dict,
    trace: TraceArrays,
    truth: np.ndarray | None,
    prepared: Prepared,
    model: DynamicsModel,
) -> None:
    """``result.json``, ``trace.npz`` (every tracked cycle, and the truth) and a figure."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "result.json").write_text(json.dumps(result, indent=2) + "\n")
    arrays = {name: value for name, value in vars(trace).items() if value is not None}
    if truth is not None:
        arrays["truth"] = truth
    np.savez_compressed(out / "trace.npz", **arrays)
    if len(trace) == 0:
        return
    from hil.figures import repeatability_figure, tracking_figure

    joint, flange = error_series(trace, model, prepared)
    on = f"case {result['case']}" if result.get("case") else result["trajectory"]
    title = (
        f"{result['law'].upper()} on {on}: "
        f"MRMSE_J {result['mrmse_joint_deg']:.3f}° MRMSE_C {result['mrmse_cart_mm']:.3f} mm"
    )
    tracking_figure(out / "tracking.png", trace.time_s, joint, flange, title)
    stops = result
    if "stops_mm" in stops:
        repeatability_figure(
            out / "repeatability.png",
            stops["target_mm"],
            np.asarray(stops["stops_mm"]),
            np.asarray(stops["stops_true_mm"]) if "stops_true_mm" in stops else None,
            stops["enclosing_circle_centre_mm"],
            stops["enclosing_circle_radius_mm"],
            f"{result['law'].upper()}: {len(stops['stops_mm'])} stops at the target",
        )
