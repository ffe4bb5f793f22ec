"""hil.campaigns.campaign_table: the runs the following-error window stopped."""

from __future__ import annotations

from hil.campaigns.campaign_file import campaign_from_table
from hil.campaigns.campaign_table import FOLLOWING_ERROR_COLUMN, campaign_frame, summary_markdown
from hil.campaigns.run_store import RunStore


def test_a_stopped_run_is_marked_and_left_out_of_the_means_and_counted(tmp_path) -> None:
    campaign = campaign_from_table(
        {
            "metrics": ["mrmse_joint_deg", "error"],
            "grid": [{"law": "idc", "rig": "inprocess", "seed": {"first": 0, "count": 3}}],
        },
        str(tmp_path / "c.toml"),
    )
    store = RunStore(tmp_path / "out")
    trip = {"joint": 3, "error_deg": -10.42, "cycle": 5120}
    results = [
        {"mrmse_joint_deg": 1.0, "error": None},
        {"mrmse_joint_deg": 3.0, "error": None},
        {"mrmse_joint_deg": 0.01, "error": "following error on J3: …", "following_error": trip},
    ]
    for run, result in zip(campaign.runs, results, strict=True):
        store.record(run, {"ok": True, "result": result, "wall_s": 1.0})
    frame = campaign_frame(campaign, store)
    assert list(frame[FOLLOWING_ERROR_COLUMN]) == ["", "", "J3 -10.4° at cycle 5120"]
    summary = summary_markdown(campaign, frame)
    assert "| mrmse_joint_deg | stopped by the following error | n |" in summary
    assert "| 2 ± 1.4 | 1 | 3 |" in summary  # the mean of the two that ran to the end


def test_a_campaign_without_a_stop_has_no_such_column(tmp_path) -> None:
    campaign = campaign_from_table(
        {"metrics": ["mrmse_joint_deg"], "grid": [{"law": "idc", "rig": "inprocess"}]},
        str(tmp_path / "c.toml"),
    )
    store = RunStore(tmp_path / "out")
    store.record(campaign.runs[0], {"ok": True, "result": {"mrmse_joint_deg": 1.0}})
    assert "stopped by" not in summary_markdown(campaign, campaign_frame(campaign, store))
