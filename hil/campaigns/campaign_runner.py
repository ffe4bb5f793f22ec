"""Run a campaign on Dask: a ``LocalCluster`` here (one worker per core) by default, or a
running scheduler given by address, so that ten machines with ``dask worker`` share it.

Each run is a task whose key is its identity: submitted once, its outcome written by
this process as it comes back (:class:`~hil.campaigns.run_store.RunStore`), so a worker
that dies mid-run has its run started again elsewhere by Dask and the outcome is still
written once. Runs that already have a successful outcome are not submitted at all.
Progress is a line per finished run: done, failed, remaining, the estimated time left.
"""

from __future__ import annotations

import collections
import contextlib
import itertools
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace

import dask
from distributed import Client, LocalCluster, as_completed

from contract.stop_signal import StopSignal
from hil.campaigns.campaign_file import CampaignFile
from hil.campaigns.execute import execute_run
from hil.campaigns.run_config import RunConfig
from hil.campaigns.run_store import RunStore

STOP_POLL_S = 0.1
"""How often the executor looks for finished runs and a stop [s]."""

ALLOWED_WORKER_DEATHS = 3
"""How many workers may die under one run before the run counts as failed."""


@dataclass(frozen=True)
class CampaignProgress:
    """Where a campaign stands."""

    total: int
    """Runs in the campaign."""
    cached: int
    """Runs that already had a result when it started."""
    done: int
    """Runs finished with a result in this session."""
    failed: int
    """Runs finished without one in this session."""
    elapsed_s: float
    """Since the first run was submitted [s]."""
    stopped: bool = False
    """Whether a stop cut the campaign short."""

    @property
    def remaining(self) -> int:
        return self.total - self.cached - self.done - self.failed

    def line(self, campaign: str) -> str:
        finished = self.done + self.failed
        eta = ""
        if finished and self.remaining:
            eta = ", " + time_left(self.elapsed_s / finished * self.remaining)
        return (
            f"campaign {campaign}: {self.cached + self.done}/{self.total} done "
            f"({self.cached} from before), {self.failed} failed, {self.remaining} remaining"
            f"{eta}"
        )


def time_left(seconds: float) -> str:
    """``about 3.5 min left`` or ``about 40 s left``."""
    return f"about {seconds / 60:.1f} min left" if seconds >= 60 else f"about {seconds:.0f} s left"


@contextlib.contextmanager
def dask_client(scheduler: str | None, workers: int | None):
    """A client of ``scheduler`` (an address), or of a LocalCluster of ``workers``
    processes with one thread each (default: one per core)."""
    if scheduler:
        with Client(scheduler) as client:
            yield client
        return
    count = workers or os.cpu_count() or 1
    with (
        dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_WORKER_DEATHS}),
        LocalCluster(
            n_workers=count, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


_submissions = itertools.count()
"""Numbers the submissions of this process."""


class RunExecutor:
    """Runs on a Dask client, each submitted once under its identity, each outcome kept in
    the store as it comes back; polled, so that a stop (Ctrl-C) is seen within
    :data:`STOP_POLL_S` and cancels what has not finished."""

    def __init__(
        self,
        client: Client,
        store: RunStore,
        run_files: bool = False,
        stop: StopSignal | None = None,
    ) -> None:
        self.client = client
        self.store = store
        self.run_files = run_files
        """Whether in-process runs keep their trace and figures."""
        self.stop = stop
        self.stopped = False
        """Whether a stop cancelled runs that had not finished."""
        self._futures: dict = {}
        self._completed = as_completed()
        self._ready: collections.deque = collections.deque()

    @property
    def in_flight(self) -> int:
        """Runs submitted and not yet come back."""
        return len(self._futures)

    def submit(self, runs) -> list[RunConfig]:
        """Submit each of ``runs`` without a result and not in flight; return those."""
        flying = {run.run_id() for run in self._futures.values()}
        submitted = []
        for run in runs:
            if self.store.done(run) or run.run_id() in flying:
                continue
            future = self.client.submit(
                execute_run,
                run.as_json(),
                str(self.store.directory(run)),
                self.run_files,
                # The identity, and a submission's own number: a key cancelled by a stop
                # is not taken again while the scheduler forgets it.
                key=f"run-{run.run_id()}-{next(_submissions)}",
                pure=False,
                retries=0,
            )
            self._futures[future] = run
            self._completed.add(future)
            flying.add(run.run_id())
            submitted.append(run)
        return submitted

    def finished(self) -> Iterator[tuple[RunConfig, dict]]:
        """Each run and its outcome as it finishes, until none is in flight or the stop
        is set (then the rest are cancelled and :attr:`stopped` set). A caller may stop
        iterating at any point: what came back and was not yet handed out is kept for
        the next call."""
        while self._futures:
            if self.stop is not None and self.stop.is_set():
                self.client.cancel(list(self._futures))
                self._futures.clear()
                self._ready.clear()
                self.stopped = True
                return
            if not self._ready:
                self._ready.extend(self._completed.next_batch(block=False))
            if not self._ready:
                time.sleep(STOP_POLL_S)
                continue
            future = self._ready.popleft()
            run = self._futures.pop(future, None)
            if run is None:
                continue
            try:
                outcome = future.result()
            except Exception as error:  # e.g. KilledWorker: a finding of the run
                outcome = {"ok": False, "error": f"{type(error).__name__}: {error}", "wall_s": None}
            self.store.record(run, outcome)
            yield run, outcome


def run_campaign(
    campaign: CampaignFile,
    store: RunStore,
    client: Client,
    report: Callable[[str], None] = print,
    stop: StopSignal | None = None,
) -> CampaignProgress:
    """Run every run of ``campaign`` without a result in ``store`` on ``client`` (with
    the campaign's ``run_files``, every run's trace and figures); a stop cancels what is
    left, and the campaign started again runs it."""
    executor = RunExecutor(client, store, campaign.run_files, stop)
    pending = executor.submit(campaign.runs)
    cached = len(campaign.runs) - len(pending)
    started = time.monotonic()
    done = failed = 0
    report(
        f"campaign {campaign.name}: {len(campaign.runs)} runs, {cached} with a result "
        f"already, {len(pending)} to run"
    )
    for run, outcome in executor.finished():
        if outcome["ok"]:
            done += 1
        else:
            failed += 1
            report(f"campaign {campaign.name}: FAILED {run.describe()}: {outcome['error']}")
        progress = CampaignProgress(
            len(campaign.runs), cached, done, failed, time.monotonic() - started
        )
        report(progress.line(campaign.name))
    progress = CampaignProgress(
        len(campaign.runs), cached, done, failed, time.monotonic() - started, executor.stopped
    )
    if executor.stopped:
        report(
            f"campaign {campaign.name}: stopped with {progress.remaining} runs left "
            "(the same command runs only those)"
        )
    return progress


@dataclass(frozen=True)
class BitCheck:
    """In-process runs of a campaign also run on the drive-host rig, compared."""

    checked: tuple[str, ...]
    """The run identities checked (the in-process ones)."""
    differing: tuple[str, ...]
    """Those whose results differ beyond timing (none, in lockstep)."""
    failed: tuple[str, ...]
    """Those the second rig gave no result for."""

    def line(self) -> str:
        if not self.checked:
            return "bit check: no in-process run to check"
        same = len(self.checked) - len(self.differing) - len(self.failed)
        return (
            f"bit check: {len(self.checked)} in-process run(s) also run on the drive-host "
            f"rig: {same} identical beyond timing, {len(self.differing)} different"
            + (f" ({', '.join(self.differing)})" if self.differing else "")
            + f", {len(self.failed)} without a result"
        )


def bit_check_twins(campaign: CampaignFile, sample: int) -> tuple[RunConfig, ...]:
    """The drive-host twins of the first ``sample`` in-process runs (by identity: a
    fixed choice, the same when the campaign is started again)."""
    candidates = sorted(
        (run for run in campaign.runs if run.rig == "inprocess"), key=lambda run: run.run_id()
    )[:sample]
    return tuple(replace(run, rig="drive-host") for run in candidates)


def compare_bits(twins: tuple[RunConfig, ...], store: RunStore) -> BitCheck:
    """Each twin's result against its in-process run's, every key but the timing."""
    differing, failed = [], []
    for twin in twins:
        run = replace(twin, rig="inprocess")
        first, second = store.result(run), store.result(twin)
        if first is None or second is None:
            failed.append(run.run_id())
        elif _without_timing(first) != _without_timing(second):
            differing.append(run.run_id())
    checked = tuple(replace(twin, rig="inprocess").run_id() for twin in twins)
    return BitCheck(checked, tuple(differing), tuple(failed))


def run_checked(
    campaign: CampaignFile,
    store: RunStore,
    client: Client,
    sample: int,
    report: Callable[[str], None] = print,
    stop: StopSignal | None = None,
) -> tuple[CampaignProgress, BitCheck]:
    """The campaign and the drive-host twins of ``sample`` of its in-process runs, in
    one go (the twins first: the slowest runs start while the workers are free), then
    the twins compared (:func:`compare_bits`)."""
    twins = bit_check_twins(campaign, sample)
    both = replace(campaign, runs=(*twins, *campaign.runs))
    progress = run_campaign(both, store, client, report, stop)
    return progress, compare_bits(twins, store)


def _without_timing(result: dict) -> dict:
    return {key: value for key, value in result.items() if key != "timing"}
