"""The campaign's plan, rows, table and figure (the runs themselves are ``hil run``)."""

from __future__ import annotations

import pytest

from contract.errors import ConfigError
from contract.fault_timeline import parse_timed_fault
from hil.campaign import (
    CampaignRun,
    campaign_figure,
    campaign_row,
    campaign_runs,
    campaign_table,
    parse_levels,
)


def test_each_law_gets_the_jitter_sweep_then_the_loss_sweep_with_one_clean_run():
    runs = campaign_runs(["nsc", "idc"], (0.0, 100.0), (0.0, 5.0))
    assert [(r.law, r.jitter_std_us, r.loss_percent) for r in runs] == [
        ("nsc", 0.0, 0.0),
        ("nsc", 100.0, 0.0),
        ("nsc", 0.0, 5.0),
        ("idc", 0.0, 0.0),
        ("idc", 100.0, 0.0),
        ("idc", 0.0, 5.0),
    ]
    # Without a zero jitter level, the clean run still comes first (for the loss sweep).
    assert campaign_runs(["nsc"], (50.0,), (0.0, 1.0))[0] == CampaignRun("nsc", 0.0, 0.0)


def test_a_run_becomes_drive_and_master_options():
    run = CampaignRun("nsc", 200.0, 0.0)
    assert run.jitter_model == "gaussian:std=200us" and run.faults == []
    assert run.name == "nsc_jitter200us_loss0pct"
    lossy = CampaignRun("idc", 0.0, 10.0)
    assert lossy.jitter_model == "none"
    faults = [parse_timed_fault(text) for text in lossy.faults]
    assert [f.target for f in faults] == [1, 2, 3, 4, 5, 6]
    assert all(f.at_s == 0.0 and f.request.probability == 0.1 for f in faults)


def test_levels_are_checked():
    assert parse_levels("0, 50,100", "--jitter-us", 5000) == (0.0, 50.0, 100.0)
    for text in ("", "a,b", "-1", "200"):
        with pytest.raises(ConfigError, match="--loss-percent"):
            parse_levels(text, "--loss-percent", 100)


def test_the_table_has_a_row_per_level_and_marks_stopped_runs(tmp_path):
    rows = [
        campaign_row(CampaignRun("nsc", 0.0, 0.0), {"mrmse_joint_deg": 0.02, "mrmse_cart_mm": 0.1}),
        campaign_row(
            CampaignRun("nsc", 100.0, 0.0), {"mrmse_joint_deg": 0.05, "mrmse_cart_mm": 0.2}
        ),
        campaign_row(
            CampaignRun("nsc", 0.0, 10.0),
            {
                "mrmse_joint_deg": 0.3,
                "mrmse_cart_mm": 1.0,
                "error": "10 cycles in a row",
                "cycles": 1234,
            },
        ),
        campaign_row(CampaignRun("idc", 0.0, 0.0), None),
    ]
    table = campaign_table(rows)
    assert "| 100 | 0.0500 | 0.200 | — | — |" in table
    assert "| 10 | 0.3000 | 1.000 (stopped after 1234 cycles) | — | — |" in table
    assert rows[3]["error"] == "no result written"
    campaign_figure(tmp_path / "campaign.png", rows)
    assert (tmp_path / "campaign.png").read_bytes()[:4] == b"\x89PNG"
