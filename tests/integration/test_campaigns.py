"""The shipped campaigns through the command: hil campaign jitter on a LocalCluster, its
outputs as they always were, one run checked bit for bit on the drive host's processes."""

from __future__ import annotations

import json

import pytest

from tests.integration.conftest import assert_nothing_left

pytestmark = pytest.mark.integration


def test_campaign_jitter_writes_its_table_figure_and_runs(rig):
    out = rig.out / "jitter"
    rig.start(
        "campaign", "jitter",
        "--laws", "idc,nsc",
        "--jitter-us", "0,200",
        "--loss-percent", "0,20",
        "--duration", "1",
        "--out", str(out),
    )  # fmt: skip
    assert rig.wait() == 0, rig.output()
    rows = json.loads((out / "campaign.json").read_text())
    levels = sorted((r["law"], r["jitter_std_us"], r["loss_percent"]) for r in rows)
    assert levels == [
        ("idc", 0.0, 0.0),
        ("idc", 0.0, 20.0),
        ("idc", 200.0, 0.0),
        ("nsc", 0.0, 0.0),
        ("nsc", 0.0, 20.0),
        ("nsc", 200.0, 0.0),
    ]
    clean = {r["law"]: r for r in rows if r["jitter_std_us"] == r["loss_percent"] == 0}
    assert all(r["error"] is None and r["wkc_errors"] == 0 for r in clean.values())
    # 20 % loss on every slave trips the master's consecutive-failure limit: a finding,
    # kept in the table, not a failure of the command.
    lossy = [r for r in rows if r["loss_percent"] == 20.0]
    assert all(r["error"] and r["wkc_errors"] > 0 for r in lossy), lossy
    table = (out / "table.md").read_text()
    assert "## Sync0 jitter" in table and "(stopped after" in table
    assert "1 identical beyond timing, 0 different" in table
    assert (out / "campaign.png").stat().st_size > 10_000
    assert (out / "nsc_jitter200us_loss0pct" / "tracking.png").stat().st_size > 10_000
    assert (out / "runs.parquet").exists() and (out / "summary.md").exists()
    assert_nothing_left(rig)
