"""``hil calibrate``: a profile's uncertain values fitted with Optuna to measured figures,
each trial a set of campaign runs (:mod:`hil.campaigns.study_loop`), as ``hil tune``
searches gains. The study lives in a journal file: a calibration stopped and started
again goes on from the trials it has, and reuses the runs of the run store."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import optuna

from contract.errors import ConfigError
from contract.profile_file import ProfileFile
from hil.campaigns.calibration import (
    Targets,
    calibration_runs,
    first_parameters,
    fit_score,
    trial_values,
)
from hil.campaigns.campaign_runner import RunExecutor
from hil.campaigns.run_config import RunConfig
from hil.campaigns.study_loop import open_journal_study, run_trials


@dataclass(frozen=True)
class CalibrationResult:
    """Where a calibration ended."""

    best_value: float | None
    """The best trial's score (None: no trial finished)."""
    best_number: int | None
    """Its number in the study."""
    best_values: dict | None
    """The profile values it stands for."""
    first_value: float | None
    """The score of the file's own values (the study's first trial)."""
    finished: int
    """Trials with a score."""
    stopped: bool
    """Whether a stop cut it short."""


def open_calibration_study(path: Path, file: ProfileFile, sampler_seed: int) -> optuna.Study:
    """The study in ``path``, its first trial the file's own values."""
    if not file.uncertain:
        raise ConfigError(f"{file.path}: no [uncertain] values to calibrate (see docs/profiles.md)")
    return open_journal_study(
        path, f"calibrate-{file.profile.name}", sampler_seed, first_parameters(file)
    )


def calibrate(
    study: optuna.Study,
    file: ProfileFile,
    targets: Targets,
    trials: int,
    executor: RunExecutor,
    in_flight: int,
    report: Callable[[str], None] = print,
) -> CalibrationResult:
    """Run trials until the study has ``trials`` scored ones (or the executor's stop)."""

    def ask(trial: optuna.Trial) -> tuple[RunConfig, ...]:
        parameters = {
            value.key: trial.suggest_float(value.key, value.low, value.high, log=value.log)
            for value in file.uncertain
        }
        return calibration_runs(file, targets, trial_values(file, parameters))

    progress = run_trials(
        study,
        trials,
        executor,
        in_flight,
        ask,
        lambda results: fit_score(targets, results),
        f"calibrate {file.profile.name}",
        report,
    )
    best = progress.best_parameters
    return CalibrationResult(
        best_value=progress.best_value,
        best_number=progress.best_number,
        best_values=None if best is None else trial_values(file, best),
        first_value=progress.first_value,
        finished=progress.finished,
        stopped=progress.stopped,
    )
