"""A campaign's figures (hil/campaigns/campaign_figures.py), from a table made by hand."""

from __future__ import annotations

import pandas as pd

from hil.campaigns.campaign_figures import campaign_figures


def test_a_figure_per_metric_against_each_sweep_and_none_without_a_sweep(tmp_path) -> None:
    rows = [
        {
            "law": law,
            "seed": seed,
            "jitter_std_us": std,
            "loss_percent": 0.0,
            "ok": True,
            "mrmse_joint_deg": 0.1 + std / 1000 + seed / 100,
            "error": None,
        }
        for law in ("idc", "nsc")
        for std in (0.0, 50.0, 100.0)
        for seed in (0, 1)
    ]
    rows += [
        {
            "law": "nsc",
            "seed": 0,
            "jitter_std_us": 0.0,
            "loss_percent": 5.0,
            "ok": True,
            "mrmse_joint_deg": 0.3,
            "error": None,
        }
    ]
    frame = pd.DataFrame(rows)
    paths = campaign_figures(frame, ["mrmse_joint_deg", "error"], tmp_path, "test")
    assert [p.name for p in paths] == ["figure_mrmse_joint_deg.png"]
    assert paths[0].stat().st_size > 10_000
    flat = frame.drop(columns=["jitter_std_us", "loss_percent"])
    assert campaign_figures(flat, ["mrmse_joint_deg"], tmp_path, "test") == []


def test_drawn_values_are_plotted_run_by_run(tmp_path) -> None:
    import numpy as np

    generator = np.random.default_rng(0)
    frame = pd.DataFrame(
        {
            "law": ["idc", "nsc"] * 20,
            "payload_kg": generator.uniform(0, 3, 40),
            "burst_cycles": generator.integers(1, 50, 40),
            "ok": True,
            "mrmse_joint_deg": generator.uniform(0.01, 0.1, 40),
        }
    )
    (path,) = campaign_figures(frame, ["mrmse_joint_deg"], tmp_path, "drawn")
    assert path.stat().st_size > 10_000
