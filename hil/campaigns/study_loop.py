"""An Optuna study whose trials are campaign runs: asked, run on the campaign's executor,
told in the order they were asked (``hil tune``, ``hil calibrate``).

Each trial is drawn by a sampler seeded from the study's seed and the trial's number
(:func:`seeded_sampler`), and told in the order it was asked whatever order its runs
finish in, so that for a sampler seed, the runs and a number of trials in flight the
study is the same every time, at one go or stopped and started again. A trial the caller
refuses (its parameters are not worth a run) is pruned with the reason and does not
count, up to :data:`MAX_REFUSED_PER_TRIAL` per trial asked for.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import optuna
from optuna.storages import JournalStorage
from optuna.storages.journal import JournalFileBackend
from optuna.trial import TrialState

from contract.errors import ConfigError
from hil.campaigns.campaign_runner import RunExecutor, time_left
from hil.campaigns.run_config import RunConfig
from hil.campaigns.run_store import RunStore

SAMPLER_SEED = "sampler_seed"
"""The study's attribute holding the seed its trials are drawn from."""

MAX_REFUSED_PER_TRIAL = 20
"""How many refused trials a study may have per trial asked for before it gives up
asking (a search space where almost nothing passes is not worth searching)."""

Ask = Callable[[optuna.Trial], "tuple[RunConfig, ...] | str"]
"""A trial's runs from its suggested parameters, or why it is not run."""
Score = Callable[[list], float]
"""A trial's score from its runs' results (None for a run without one)."""


@dataclass(frozen=True)
class StudyProgress:
    """Where a study's trials ended."""

    finished: int
    """Trials with a score, in the study."""
    refused: int
    """Trials refused without a run."""
    stopped: bool
    """Whether a stop cut the study short."""
    best_value: float | None = None
    """The best trial's score (None: no trial finished)."""
    best_number: int | None = None
    """Its number in the study."""
    best_parameters: dict | None = None
    """Its parameters."""
    first_value: float | None = None
    """The score of the study's first trial (the caller's starting point)."""


def open_journal_study(path, name: str, sampler_seed: int, first: dict | None) -> optuna.Study:
    """The study in the journal file ``path`` (made if new, with ``first`` as its first
    trial and ``sampler_seed`` kept in it); trials a stop left running are failed and
    asked again."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    path.parent.mkdir(parents=True, exist_ok=True)
    study = optuna.create_study(
        storage=JournalStorage(JournalFileBackend(str(path))),
        study_name=name,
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
    if not study.trials and first is not None:
        study.enqueue_trial(first)
    return study


def run_trials(
    study: optuna.Study,
    trials: int,
    executor: RunExecutor,
    in_flight: int,
    ask: Ask,
    score: Score,
    label: str,
    report: Callable[[str], None] = print,
) -> StudyProgress:
    """Run trials until the study has ``trials`` scored ones (or the executor's stop),
    ``in_flight`` at a time; progress lines start with ``label``."""
    store: RunStore = executor.store
    open_trials: list[tuple[optuna.Trial, tuple[RunConfig, ...]]] = []
    waiting: set[str] = set()
    finished = count_trials(study, TrialState.COMPLETE)
    refused = count_trials(study, TrialState.PRUNED)
    started, finished_before = time.monotonic(), finished

    def progress(line: str) -> None:
        best = best_trial(study)
        best_text = "" if best is None else f"; best {best.value:.4g} (trial {best.number})"
        told = finished - finished_before
        left = ""
        if told and finished < trials:
            left = ", " + time_left((time.monotonic() - started) / told * (trials - finished))
        report(f"{label}: {finished}/{trials} trials, {refused} refused{left}: {line}{best_text}")

    def refill() -> None:
        nonlocal refused
        while (
            len(open_trials) < in_flight
            and finished + len(open_trials) < trials
            and refused < MAX_REFUSED_PER_TRIAL * trials
        ):
            study.sampler = seeded_sampler(study)
            trial = study.ask()
            runs = ask(trial)
            if isinstance(runs, str):
                trial.set_user_attr("refused", runs)
                study.tell(trial, state=TrialState.PRUNED)
                refused += 1
                progress(f"trial {trial.number} not run ({runs.split(';')[0]})")
                continue
            waiting.update(run.run_id() for run in executor.submit(runs))
            open_trials.append((trial, runs))

    def tell_ready() -> None:
        nonlocal finished
        while open_trials and not any(run.run_id() in waiting for run in open_trials[0][1]):
            trial, runs = open_trials.pop(0)
            value = score([store.result(run) for run in runs])
            trial.set_user_attr("runs", [run.run_id() for run in runs])
            study.tell(trial, value)
            finished += 1
            progress(f"trial {trial.number} scored {value:.4g}")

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
    best = best_trial(study)
    first = study.trials[0] if study.trials else None
    return StudyProgress(
        finished,
        refused,
        executor.stopped,
        best_value=None if best is None else best.value,
        best_number=None if best is None else best.number,
        best_parameters=None if best is None else dict(best.params),
        first_value=first.value if first and first.state == TrialState.COMPLETE else None,
    )


def count_trials(study: optuna.Study, state: TrialState) -> int:
    """The study's trials in ``state``."""
    return len(study.get_trials(deepcopy=False, states=(state,)))


def seeded_sampler(study: optuna.Study) -> optuna.samplers.TPESampler:
    """TPE seeded from the study's seed and the trial's number: the trial is drawn the same
    whether the study ran at one go or was stopped and started again."""
    number = len(study.get_trials(deepcopy=False))
    seed = np.random.SeedSequence([study.user_attrs[SAMPLER_SEED], number]).generate_state(1)
    return optuna.samplers.TPESampler(seed=int(seed[0]))


def best_trial(study: optuna.Study):
    """The complete trial with the lowest score (None: none)."""
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    return min(complete, key=lambda trial: trial.value) if complete else None
