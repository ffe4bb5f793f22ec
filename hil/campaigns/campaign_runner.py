"""Run a campaign on Dask: a ``LocalCluster`` here (one worker per core) by default, or a
running scheduler given by address, so that ten machines with ``dask worker`` share it.

Each run is a task whose key is its identity: submitted once, its outcome written by
this process as it comes back (:class:`~hil.campaigns.run_store.RunStore`), so a worker
that dies mid-run has its run started again elsewhere by Dask and the outcome is still
written once. Runs that already have a successful outcome are not submitted at all.
Progress is a line per finished run: done, failed, remaining, the estimated time left.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

from distributed import Client, LocalCluster, as_completed

from hil.campaigns.campaign_file import CampaignFile
from hil.campaigns.execute import execute_run
from hil.campaigns.run_store import RunStore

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

    @property
    def remaining(self) -> int:
        return self.total - self.cached - self.done - self.failed

    def line(self, campaign: str) -> str:
        finished = self.done + self.failed
        eta = ""
        if finished and self.remaining:
            left_s = self.elapsed_s / finished * self.remaining
            eta = (
                f", about {left_s / 60:.1f} min left"
                if left_s >= 60
                else f", about {left_s:.0f} s left"
            )
        return (
            f"campaign {campaign}: {self.cached + self.done}/{self.total} done "
            f"({self.cached} from before), {self.failed} failed, {self.remaining} remaining"
            f"{eta}"
        )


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
        LocalCluster(
            n_workers=count, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


def run_campaign(
    campaign: CampaignFile,
    store: RunStore,
    client: Client,
    report: Callable[[str], None] = print,
) -> CampaignProgress:
    """Run every run of ``campaign`` without a result in ``store`` on ``client``."""
    pending = [run for run in campaign.runs if not store.done(run)]
    cached = len(campaign.runs) - len(pending)
    started = time.monotonic()
    futures = {
        client.submit(
            execute_run,
            run.as_json(),
            str(store.directory(run)),
            key=f"run-{run.run_id()}",
            pure=False,
            retries=0,
        ): run
        for run in pending
    }
    done = failed = 0
    report(
        f"campaign {campaign.name}: {len(campaign.runs)} runs, {cached} with a result "
        f"already, {len(pending)} to run"
    )
    for future in as_completed(futures):
        run = futures[future]
        try:
            outcome = future.result()
        except Exception as error:  # e.g. KilledWorker: a finding of the run
            outcome = {"ok": False, "error": f"{type(error).__name__}: {error}", "wall_s": None}
        store.record(run, outcome)
        if outcome["ok"]:
            done += 1
        else:
            failed += 1
            report(f"campaign {campaign.name}: FAILED {run.describe()}: {outcome['error']}")
        progress = CampaignProgress(
            len(campaign.runs), cached, done, failed, time.monotonic() - started
        )
        report(progress.line(campaign.name))
    return CampaignProgress(len(campaign.runs), cached, done, failed, time.monotonic() - started)


@dataclass(frozen=True)
class BitCheck:
    """In-process runs of a campaign run again on the drive-host rig, compared."""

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
            f"bit check: {len(self.checked)} in-process run(s) run again on the drive-host "
            f"rig: {same} identical beyond timing, {len(self.differing)} different"
            + (f" ({', '.join(self.differing)})" if self.differing else "")
            + f", {len(self.failed)} without a result"
        )


def check_bits(
    campaign: CampaignFile,
    store: RunStore,
    client: Client,
    sample: int,
    report: Callable[[str], None] = print,
) -> BitCheck:
    """Run the first ``sample`` in-process runs (by identity, a fixed choice) on the
    drive-host rig too and compare every result key but the timing."""
    candidates = sorted(
        (run for run in campaign.runs if run.rig == "inprocess" and store.done(run)),
        key=lambda run: run.run_id(),
    )[:sample]
    twins = [replace(run, rig="drive-host") for run in candidates]
    check = CampaignFile(f"{campaign.name} (bit check)", tuple(twins), campaign.metrics, "")
    run_campaign(check, store, client, report)
    differing, failed = [], []
    for run, twin in zip(candidates, twins, strict=True):
        outcome = store.outcome(twin)
        if not (outcome and outcome.get("ok")):
            failed.append(run.run_id())
            continue
        first = store.outcome(run)["result"]
        second = outcome["result"]
        if _without_timing(first) != _without_timing(second):
            differing.append(run.run_id())
    return BitCheck(tuple(r.run_id() for r in candidates), tuple(differing), tuple(failed))


def _without_timing(result: dict) -> dict:
    return {key: value for key, value in result.items() if key != "timing"}
