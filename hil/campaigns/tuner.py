"""``hil tune``: a law's gains searched with Optuna, each trial a set of campaign runs.

Each trial is the runs of a mix (a campaign file's runs, e.g. a case under jitter and
frame loss; by default the case alone) with the law and the trial's gains
(:mod:`hil.campaigns.gain_search`), run on the campaign's Dask executor and kept in its
run store, so that a trial asked again (after a stop) reuses the runs it had finished.
The study lives in a journal file (Optuna's ``JournalFileBackend``): a tuning stopped
and started again goes on from the trials it has; trials a stop left open are marked
failed and asked again.

Trials are told in the order they were asked, whatever order their runs finish in, and
each is drawn by a sampler seeded from the study's seed and the trial's number, so that
for a sampler seed, a mix and a number of trials in flight the study is the same every
time, at one go or stopped and started again (in lockstep the runs are). The first
trial is the law's default gains.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import optuna

from controller.laws.gains import Gains
from hil.campaigns.campaign_file import CampaignFile
from hil.campaigns.campaign_runner import RunExecutor
from hil.campaigns.gain_search import (
    default_parameters,
    refusal,
    search_space,
    trial_gains,
    trial_score,
)
from hil.campaigns.run_config import RunConfig, frozen_pairs
from hil.campaigns.study_loop import open_journal_study, run_trials


@dataclass(frozen=True)
class TuneResult:
    """Where a tuning ended."""

    best_value: float | None
    """The best trial's score (None: no trial finished)."""
    best_number: int | None
    """Its number in the study."""
    best_gains: Gains | None
    """Its gains."""
    default_value: float | None
    """The score of the law's default gains (the study's first trial)."""
    finished: int
    """Trials with a score, in the study."""
    refused: int
    """Trials whose gains were refused without a run."""
    stopped: bool
    """Whether a stop cut the tuning short."""


def open_study(path: Path, law: str, sampler_seed: int) -> optuna.Study:
    """The study in ``path`` (made if new, with the default gains as its first trial and
    ``sampler_seed`` kept in it); trials a stop left running are failed and asked again."""
    return open_journal_study(path, f"tune-{law}", sampler_seed, default_parameters(law))


def trial_runs(mix: CampaignFile, law: str, gains: Gains) -> tuple[RunConfig, ...]:
    """The mix's runs with ``law`` and ``gains``."""
    pairs = frozen_pairs(gains.as_dict())
    return tuple(replace(run, law=law, gains=pairs) for run in mix.runs)


def tune(
    study: optuna.Study,
    law: str,
    mix: CampaignFile,
    trials: int,
    metric: str,
    executor: RunExecutor,
    in_flight: int,
    report: Callable[[str], None] = print,
) -> TuneResult:
    """Run trials until the study has ``trials`` scored ones (or the executor's stop).

    Refused gains (:func:`~hil.campaigns.gain_search.refusal`) cost no run and do not
    count (:func:`~hil.campaigns.study_loop.run_trials`)."""
    space = search_space(law)

    def ask(trial: optuna.Trial) -> tuple[RunConfig, ...] | str:
        parameters = {
            value.name: trial.suggest_float(value.name, value.low, value.high, log=value.log)
            for value in space
        }
        gains = trial_gains(law, parameters)
        why = refusal(gains)
        return why if why is not None else trial_runs(mix, law, gains)

    progress = run_trials(
        study,
        trials,
        executor,
        in_flight,
        ask,
        lambda results: trial_score(results, metric),
        f"tune {law}",
        report,
    )
    best = progress.best_parameters
    return TuneResult(
        best_value=progress.best_value,
        best_number=progress.best_number,
        best_gains=None if best is None else trial_gains(law, best),
        default_value=progress.first_value,
        finished=progress.finished,
        refused=progress.refused,
        stopped=progress.stopped,
    )
