"""hil tune's study on a real Dask LocalCluster (hil/campaigns/tuner.py): it resumes from
its journal, repeats no run, asks again what a stop left open, and is the same for a
sampler seed."""

from __future__ import annotations

from pathlib import Path

import pytest
from optuna.trial import TrialState

from hil.campaigns.campaign_file import campaign_from_table
from hil.campaigns.campaign_runner import RunExecutor, dask_client
from hil.campaigns.gain_search import default_parameters
from hil.campaigns.run_store import RunStore
from hil.campaigns.tuner import open_study, tune

pytestmark = pytest.mark.integration

MIX = campaign_from_table(
    {"name": "mix", "rig": "inprocess", "base": {"trajectory": "joint_test", "duration_s": 0.3}},
    "mix.toml",
)


def _runs(directory: Path) -> int:
    return len(list((directory / "runs").iterdir()))


def _trials(study) -> list[tuple]:
    return [(t.state, t.params, t.value) for t in study.trials]


def test_a_study_resumes_repeats_no_run_and_is_the_same_for_a_seed(tmp_path: Path) -> None:
    lines: list[str] = []
    with dask_client(None, 1) as client:
        first = open_study(tmp_path / "a.journal", "idc", 0)
        store = RunStore(tmp_path / "a")
        result = tune(
            first, "idc", MIX, 3, "mrmse_joint_deg", RunExecutor(client, store), 2, lines.append
        )
        assert (result.finished, result.refused, result.stopped) == (3, 0, False), lines
        # The first trial is the default gains, and the best is no worse.
        assert first.trials[0].params == default_parameters("idc")
        assert result.default_value == first.trials[0].value
        assert result.best_value <= result.default_value
        assert _runs(tmp_path / "a") == 3
        assert lines[-1].startswith("tune idc: 3/3 trials, 0 refused: trial 2 scored")

        # Started again with one more trial: the study's three kept, one run more.
        resumed = open_study(tmp_path / "a.journal", "idc", 0)
        assert _trials(resumed) == _trials(first)
        tune(resumed, "idc", MIX, 4, "mrmse_joint_deg", RunExecutor(client, store), 2)
        assert len(resumed.trials) == 4 and _runs(tmp_path / "a") == 4
        four = _trials(resumed)

        # A trial a stop left open is failed and asked again; its run is not repeated.
        open_trial = resumed.ask()
        for name in ("kp_factor", "kd_factor"):
            open_trial.suggest_float(name, 0.1, 10.0, log=True)
        params = open_trial.params
        reopened = open_study(tmp_path / "a.journal", "idc", 0)
        assert reopened.trials[4].state == TrialState.FAIL
        tune(reopened, "idc", MIX, 5, "mrmse_joint_deg", RunExecutor(client, store), 2)
        assert reopened.trials[5].params == params
        assert reopened.trials[5].state == TrialState.COMPLETE

        # Another study with the same seed and trials in flight: the same trials.
        twin = open_study(tmp_path / "b.journal", "idc", 0)
        tune(
            twin, "idc", MIX, 4, "mrmse_joint_deg", RunExecutor(client, RunStore(tmp_path / "b")), 2
        )
    # … at one go: the study stopped and started again drew the same trials.
    assert _trials(twin) == four
