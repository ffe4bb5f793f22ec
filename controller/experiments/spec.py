"""One experiment: which law on which reference.

The master process and the in-process rig both go through here, so a run means the same
whichever bus runs it. Before a run, :func:`prepare` turns an :class:`ExperimentSpec`
into a law, the controller's model and a trajectory (a tracking case, the repeatability
test, an excitation file, or a named joint trajectory), and rejects a reference that
would leave the arm's limits.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from contract.errors import ConfigError
from contract.fault_timeline import TimedFault
from contract.following_error import DEFAULT_WINDOW, FollowingErrorWindow, resolve_window
from contract.profile import PROFILE_NAMES
from controller.laws.law import ControlLaw
from controller.laws.observer_integration import parse_integration
from controller.laws.registry import GAIN_PRESETS, load_law
from controller.model.dynamics_model import DynamicsModel
from controller.model.model_choice import load_model, model_path
from controller.references.trajectory import TRAJECTORIES, Trajectory


@dataclass(frozen=True)
class ExperimentSpec:
    """What to run, as the CLI and scenario files say it."""

    law: str = "idc"
    """A built-in law's name or ``package.module:Class``."""
    gains: str = "default"
    """Gain preset of a built-in law (default, paper or stable) or a gain file's path
    (:mod:`controller.laws.gain_file`)."""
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
    """An excitation file (:mod:`controller.references.excitation_file`) to follow instead."""
    faults: tuple[TimedFault, ...] = ()
    """Faults on the run's timeline beyond the case's own (``--fault``)."""
    profile: str | None = None
    """Switch the plant and drives to this profile before the run (:mod:`contract.profile`);
    None: leave them as they are."""
    following_error: str | None = None
    """The following-error window as ``--following-error`` gives it (``10``,
    ``10,10,8,8,5,5``, ``off``; :mod:`contract.following_error`); None: the case's, else
    the default."""
    following_error_time_ms: float | None = None
    """Its time-out [ms]; None: the case's, else the default."""
    observer_integration: str | None = None
    """How NSC's observer is integrated over a cycle (``euler``, ``euler:N``, ``rk4``,
    ``rk4:N``; :mod:`controller.laws.observer_integration`), in place of what its gains
    say; None: theirs (Euler unless a gain file names another)."""

    def __post_init__(self) -> None:
        if self.profile is not None and self.profile not in PROFILE_NAMES:
            raise ConfigError(f"profile must be one of {list(PROFILE_NAMES)}, got {self.profile!r}")
        if not isinstance(self.gains, str) or (
            self.gains not in GAIN_PRESETS and not Path(self.gains).is_file()
        ):
            raise ConfigError(
                f"gains must be one of {list(GAIN_PRESETS)} or a gain file, got {self.gains!r}"
            )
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
        resolve_window(self.following_error, self.following_error_time_ms)
        if self.observer_integration is not None:
            parse_integration(self.observer_integration)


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
    profile: str | None = None
    """The profile the master switches the rig to before the run (None: none)."""
    following_error: FollowingErrorWindow | None = DEFAULT_WINDOW
    """The master's following-error window for the run (None: not supervised)."""


def prepare(spec: ExperimentSpec, cycle_s: float) -> Prepared:
    """Build the law and the trajectory; reject an infeasible reference up front."""
    law = load_law(spec.law, spec.gains, spec.observer_integration)
    extras: dict = {"case": None, "payload_kg": None}
    case_faults: tuple[TimedFault, ...] = ()
    case_window: tuple = (None, None)
    if spec.excitation:
        from controller.references.excitation_file import load_excitation

        trajectory = load_excitation(Path(spec.excitation))
    elif spec.repeatability is not None:
        from controller.references.cartesian_trajectory import RepeatabilityTrajectory

        trajectory = RepeatabilityTrajectory(repetitions=spec.repeatability)
        extras["repeatability_stops"] = spec.repeatability
    elif spec.case is not None:
        from contract.scenario import load_case
        from controller.references.cartesian_trajectory import case_trajectory

        case = load_case(spec.case)
        trajectory = case_trajectory(case, cycle_s=cycle_s)
        extras.update(
            case=case.name, payload_kg=case.payload_kg, payload_offset_m=list(case.payload_offset_m)
        )
        case_faults = case.faults
        case_window = (case.following_error_window_deg, case.following_error_time_ms)
    else:
        trajectory = TRAJECTORIES[spec.trajectory](spec.duration_s)
    model = load_model(spec.model)
    if model.name != "nominal":
        extras["model_file"] = str(model_path(spec.model))
    faults = (*case_faults, *spec.faults)
    extras["faults"] = [fault.describe() for fault in faults]
    if spec.profile is not None:
        extras["profile"] = spec.profile
    window = resolve_window(spec.following_error, spec.following_error_time_ms, *case_window)
    return Prepared(law, model, trajectory, trajectory.name, extras, faults, spec.profile, window)
