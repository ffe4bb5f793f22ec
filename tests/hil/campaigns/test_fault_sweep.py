"""hil campaign jitter as the shipped jitter.toml: its plan, rows, table and figure."""

from __future__ import annotations

import pytest

from contract.errors import ConfigError
from contract.fault_timeline import parse_timed_fault
from hil.campaigns.campaign_file import shipped_campaign
from hil.campaigns.fault_sweep import (
    campaign_figure,
    campaign_row,
    campaign_table,
    parse_levels,
    run_levels,
    run_name,
)


def _sweep(laws, jitters, losses):
    return shipped_campaign(
        "jitter", {}, {"law": laws, "jitter_std_us": jitters, "loss_percent": losses}
    )


def test_each_law_gets_the_jitter_sweep_and_the_loss_sweep_with_one_clean_run():
    campaign = _sweep(["nsc", "idc"], [0, 100], [0, 5])
    plan = sorted((run.law, *run_levels(run)) for run in campaign.runs)
    assert plan == [
        ("idc", 0.0, 0.0),
        ("idc", 0.0, 5.0),
        ("idc", 100.0, 0.0),
        ("nsc", 0.0, 0.0),
        ("nsc", 0.0, 5.0),
        ("nsc", 100.0, 0.0),
    ]
    # The file's base: case I, 6 s, the nominal model, the runs' own files kept.
    assert {(run.case, run.duration_s, run.model) for run in campaign.runs} == {
        ("1", 6.0, "nominal")
    }
    assert campaign.run_files
    # Without a zero jitter level, the clean run comes from the loss sweep's zero.
    runs = _sweep(["nsc"], [50], [0, 1]).runs
    assert sorted(run_levels(run) for run in runs) == [(0.0, 0.0), (0.0, 1.0), (50.0, 0.0)]


def test_the_shipped_sweep_is_32_runs_as_before():
    assert len(shipped_campaign("jitter", {}, {}).runs) == 4 * (5 + 3)


def test_a_run_becomes_drive_and_master_options():
    runs = {run_name(run): run for run in _sweep(["nsc", "idc"], [0, 200], [0, 10]).runs}
    jittery = runs["nsc_jitter200us_loss0pct"]
    assert jittery.jitter == "gaussian:std=200us" and jittery.faults == ()
    lossy = runs["idc_jitter0us_loss10pct"]
    assert lossy.jitter == "none"
    faults = [parse_timed_fault(text) for text in lossy.faults]
    assert [f.target for f in faults] == [1, 2, 3, 4, 5, 6]
    assert all(f.at_s == 0.0 and f.request.probability == 0.1 for f in faults)


def test_levels_are_checked():
    assert parse_levels("0, 50,100", "--jitter-us", 5000) == (0.0, 50.0, 100.0)
    for text in ("", "a,b", "-1", "200"):
        with pytest.raises(ConfigError, match="--loss-percent"):
            parse_levels(text, "--loss-percent", 100)


def test_the_table_has_a_row_per_level_and_marks_stopped_runs(tmp_path):
    runs = {run_name(run): run for run in _sweep(["nsc", "idc"], [0, 100], [0, 10]).runs}
    rows = [
        campaign_row(
            runs["nsc_jitter0us_loss0pct"], {"mrmse_joint_deg": 0.02, "mrmse_cart_mm": 0.1}
        ),
        campaign_row(
            runs["nsc_jitter100us_loss0pct"], {"mrmse_joint_deg": 0.05, "mrmse_cart_mm": 0.2}
        ),
        campaign_row(
            runs["nsc_jitter0us_loss10pct"],
            {
                "mrmse_joint_deg": 0.3,
                "mrmse_cart_mm": 1.0,
                "error": "10 cycles in a row",
                "cycles": 1234,
            },
        ),
        campaign_row(runs["idc_jitter0us_loss0pct"], None),
    ]
    table = campaign_table(rows)
    assert "| 100 | 0.0500 | 0.200 | — | — |" in table
    assert "| 10 | 0.3000 | 1.000 (stopped after 1234 cycles) | — | — |" in table
    assert rows[3]["error"] == "no result written"
    campaign_figure(tmp_path / "campaign.png", rows)
    assert (tmp_path / "campaign.png").read_bytes()[:4] == b"\x89PNG"
