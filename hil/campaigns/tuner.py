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

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import optuna
from optuna.storages import JournalStorage
from optuna.storages.journal import JournalFileBackend
from optuna.trial import TrialState

from contract.errors import ConfigError
from controller.laws.gains import Gains
from hil.campaigns.campaign_file import CampaignFile
from hil.campaigns.campaign_runner import RunExecutor, time_left
from hil.campaigns.gain_search import (
    default_parameters,
    refusal,
    search_space,
    trial_gains,
    trial_score,
)
from hil.campaigns.run_config import RunConfig, frozen_pairs
from hil.campaigns.run_store import RunStore

SAMPLER_SEED = "sampler_seed"
"""The study's attribute holding the seed its trials are drawn from."""

MAX_REFUSED_PER_TRIAL = 20
"""How many refused trials a study may have per trial asked for before it gives up
asking (a search space where almost nothing passes the check is not worth searching)."""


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
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    path.parent.mkdir(parents=True, exist_ok=True)
    study = optuna.create_study(
        storage=JournalStorage(JournalFileBackend(str(path))),
        study_name=f"tune-{law}",
        direction="minimize",
        load_if_exists=True,
    )
    kept = study.user_attrs.get(SAMPLER_SEED)
    if kept is None:
        study.set_user_attr(SAMPLER_SEED, sampler_seed)
    elif kept != sampler_seed:
        raise ConfigError(
            f"the study in {path} was made with sampler seed {kept}; {sampler_seed} is "
            "another study (give it another --study)"
        )
    for trial in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        study.tell(trial.number, state=TrialState.FAIL)
        study.enqueue_trial(trial.params)
    if not study.trials:
        study.enqueue_trial(default_parameters(law))
    return study


def trial_runs(mix: CampaignFile, law: str, gains: Gains) -> tuple[RunConfig, ...]:
    """The mix's runs with ``law`` and ``gains``."""
    pairs = frozen_pairs(gains.as_dict())
    return tuple(replace(run, law=law, gains=pairs) for run in mix.runs)


def _count(study: optuna.Study, state: TrialState) -> int:
    return len(study.get_trials(deepcopy=False, states=(state,)))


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
    count, up to :data:`MAX_REFUSED_PER_TRIAL` per trial asked for."""
    store: RunStore = executor.store
    space = search_space(law)
    open_trials: list[tuple[optuna.Trial, tuple[RunConfig, ...]]] = []
    waiting: set[str] = set()
    finished = _count(study, TrialState.COMPLETE)
    refused = _count(study, TrialState.PRUNED)

    started, finished_before = time.monotonic(), finished

    def progress(line: str) -> None:
        best = _best(study)
        best_text = "" if best is None else f"; best {best.value:.4g} (trial {best.number})"
        told = finished - finished_before
        left = ""
        if told and finished < trials:
            left = ", " + time_left((time.monotonic() - started) / told * (trials - finished))
        report(
            f"tune {law}: {finished}/{trials} trials, {refused} refused{left}: {line}{best_text}"
        )

    def refill() -> None:
        nonlocal refused
        while (
            len(open_trials) < in_flight
            and finished + len(open_trials) < trials
            and refused < MAX_REFUSED_PER_TRIAL * trials
        ):
            study.sampler = _sampler(study)
            trial = study.ask()
            parameters = {
                value.name: trial.suggest_float(value.name, value.low, value.high, log=value.log)
                for value in space
            }
            gains = trial_gains(law, parameters)
            why = refusal(gains)
            if why is not None:
                trial.set_user_attr("refused", why)
                study.tell(trial, state=TrialState.PRUNED)
                refused += 1
                progress(f"trial {trial.number} not run ({why.split(';')[0]})")
                continue
            runs = trial_runs(mix, law, gains)
            waiting.update(run.run_id() for run in executor.submit(runs))
            open_trials.append((trial, runs))

    def tell_ready() -> None:
        nonlocal finished
        while open_trials and not any(run.run_id() in waiting for run in open_trials[0][1]):
            trial, runs = open_trials.pop(0)
            score = trial_score([store.result(run) for run in runs], metric)
            trial.set_user_attr("runs", [run.run_id() for run in runs])
            study.tell(trial, score)
            finished += 1
            progress(f"trial {trial.number} scored {score:.4g}")

    refill()
    tell_ready()
    while open_trials:
        for run, _ in executor.finished():
            waiting.discard(run.run_id())
            break
        if executor.stopped:
            break
        tell_ready()
        refill()
        tell_ready()
    best = _best(study)
    first = study.trials[0] if study.trials else None
    return TuneResult(
        best_value=None if best is None else best.value,
        best_number=None if best is None else best.number,
        best_gains=None if best is None else trial_gains(law, best.params),
        default_value=first.value if first and first.state == TrialState.COMPLETE else None,
        finished=finished,
        refused=refused,
        stopped=executor.stopped,
    )


def _sampler(study: optuna.Study) -> optuna.samplers.TPESampler:
    """TPE seeded from the study's seed and the trial's number: the trial is drawn the same
    whether the study ran at one go or was stopped and started again."""
    number = len(study.get_trials(deepcopy=False))
    seed = np.random.SeedSequence([study.user_attrs[SAMPLER_SEED], number]).generate_state(1)
    return optuna.samplers.TPESampler(seed=int(seed[0]))


def _best(study: optuna.Study):
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    return min(complete, key=lambda trial: trial.value) if complete else None
