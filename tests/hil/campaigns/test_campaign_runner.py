"""A campaign on a real Dask LocalCluster (hil/campaigns/campaign_runner.py): a worker
killed in the middle, every run's result all the same and none done twice; a second
start runs nothing; the Dask path gives the in-process rig's bits."""

from __future__ import annotations

import os
import signal

import pytest

from controller.experiments.spec import ExperimentSpec
from controller.master.bus_cycle import MasterConfig
from hil.campaigns.campaign_file import campaign_from_table
from hil.campaigns.campaign_runner import dask_client, run_campaign
from hil.campaigns.campaign_table import write_tables
from hil.campaigns.execute import ATTEMPTS_FILE
from hil.campaigns.run_store import RunStore
from hil.local_rig import local_experiment

pytestmark = pytest.mark.integration

CAMPAIGN = {
    "name": "kill",
    "rig": "inprocess",
    "metrics": ["mrmse_joint_deg", "cycles", "error"],
    "base": {"duration_s": 1.5},
    "grid": {"law": ["idc", "nsc"], "seed": {"first": 0, "count": 3}},
}


def test_a_worker_killed_mid_campaign_loses_no_run_and_repeats_none(tmp_path) -> None:
    campaign = campaign_from_table(CAMPAIGN, "kill.toml")
    store = RunStore(tmp_path / "kill")
    lines: list[str] = []
    killed: list[int] = []
    with dask_client(None, 2) as client:
        pids = client.run(os.getpid)

        def report(line: str) -> None:
            lines.append(line)
            if "1/6 done" in line and not killed:
                # A worker with a run in flight, killed as a crashed machine would be.
                busy = [address for address, keys in client.processing().items() if keys]
                killed.append(pids[busy[0]])
                os.kill(killed[0], signal.SIGKILL)

        progress = run_campaign(campaign, store, client, report)
        client.wait_for_workers(2, timeout=60)
        after = client.run(os.getpid)
    assert killed and killed[0] not in after.values()  # it died; its nanny started another
    assert (progress.done, progress.failed, progress.cached) == (6, 0, 0), lines
    restarts = 0
    for run in campaign.runs:
        outcome = store.outcome(run)
        assert outcome["ok"] and outcome["result"]["cycles"] == 1501, outcome
        attempts = (store.directory(run) / ATTEMPTS_FILE).read_text().splitlines()
        assert sum(line.startswith("finished") for line in attempts) == 1, attempts
        # A second attempt: the run again (killed mid-run), or the outcome found where it
        # was left (killed after the run, before its result got back).
        restarts += sum(line.startswith(("started", "reused")) for line in attempts) - 1
    assert restarts >= 1  # the killed worker's run was taken up again elsewhere

    # Started again: nothing left to run, nothing run again.
    with dask_client(None, 1) as client:
        again = run_campaign(campaign, store, client, lines.append)
    assert (again.cached, again.done, again.failed) == (6, 0, 0)

    # The Dask path is the in-process rig, bit for bit.
    run = campaign.runs[-1]
    local = local_experiment(
        MasterConfig(duration_s=1.5, seed=run.seed),
        ExperimentSpec(law=run.law, duration_s=1.5, model="nominal"),
    )
    result = store.outcome(run)["result"]
    assert result["mrmse_joint_deg"] == local["mrmse_joint_deg"]
    assert {k: v for k, v in result.items() if k != "timing"} == {
        k: v for k, v in local.items() if k != "timing"
    }

    paths = write_tables(campaign, store)
    import pandas as pd

    table = pd.read_parquet(paths["parquet"])
    assert len(table) == 6 and table["ok"].all()
    assert set(table["law"]) == {"idc", "nsc"} and sorted(set(table["seed"])) == [0, 1, 2]
    assert "| idc |" in paths["summary"].read_text()


def test_a_stopped_campaign_keeps_what_finished_and_runs_the_rest_when_started_again(
    tmp_path,
) -> None:
    from contract.stop_signal import StopSignal

    campaign = campaign_from_table(
        {
            "name": "stop",
            "rig": "inprocess",
            "run_files": True,
            "base": {"duration_s": 0.5},
            "grid": {"seed": {"first": 0, "count": 4}},
        },
        "stop.toml",
    )
    store = RunStore(tmp_path / "stop")
    stop = StopSignal()

    def report(line: str) -> None:
        if "1/4 done" in line:
            stop.set("SIGINT")  # as Ctrl-C does

    with dask_client(None, 1) as client:
        first = run_campaign(campaign, store, client, report, stop)
        assert first.stopped and first.done >= 1 and first.remaining >= 1, first
        again = run_campaign(campaign, store, client, lambda line: None)
    assert not again.stopped and again.cached == first.done
    assert again.cached + again.done == 4 and again.failed == 0
    for run in campaign.runs:
        directory = store.directory(run)
        attempts = (directory / ATTEMPTS_FILE).read_text().splitlines()
        assert sum(line.startswith("finished") for line in attempts) == 1, attempts
        # run_files: an in-process run's own files, as hil run writes them.
        assert (directory / "tracking.png").stat().st_size > 10_000
        assert (directory / "trace.npz").exists() and (directory / "result.json").exists()


def test_runs_that_come_back_together_are_each_handed_out_once(tmp_path) -> None:
    import threading

    from distributed import wait

    from contract.stop_signal import StopSignal
    from hil.campaigns.campaign_runner import RunExecutor

    campaign = campaign_from_table(
        {
            "rig": "inprocess",
            "base": {"duration_s": 0.2},
            "grid": {"seed": {"first": 0, "count": 4}},
        },
        "x.toml",
    )
    stop = StopSignal()
    guard = threading.Timer(90, stop.set, args=("the test's time limit",))
    guard.start()  # a run lost between batches would keep finished() waiting for ever
    with dask_client(None, 2) as client:
        executor = RunExecutor(client, RunStore(tmp_path / "x"), stop=stop)
        assert len(executor.submit(campaign.runs)) == 4
        assert executor.submit(campaign.runs) == []  # in flight: not submitted twice
        wait(list(executor._futures), timeout=120)  # all back: one batch of four
        handed = []
        while executor.in_flight:
            for run, outcome in executor.finished():
                handed.append((run.run_id(), outcome["ok"]))
                break  # as hil tune does, to tell a trial and ask the next
    guard.cancel()
    assert not executor.stopped
    assert sorted(handed) == sorted((run.run_id(), True) for run in campaign.runs)
