"""Random draws of a campaign file (hil/campaigns/random_draws.py), and what they set."""

from __future__ import annotations

import pytest

from contract.errors import ConfigError
from contract.fault_timeline import parse_timed_fault
from hil.campaigns.campaign_file import campaign_from_table
from hil.campaigns.random_draws import draw_settings


def _draws(**draw) -> dict:
    return {"name": "drawn", "base": {"case": "1", "duration_s": 2.0}, "draw": [draw]}


def test_each_distribution_stays_in_its_range_and_the_seed_decides_the_draws() -> None:
    table = {
        "count": 400,
        "draw_seed": 5,
        "payload_kg": {"uniform": [0.0, 3.0]},
        "jitter_std_us": {"log_uniform": [10, 500]},
        "burst_cycles": {"integers": [1, 4]},
        "law": ["idc", "nsc"],
        "case": "1",
    }
    drawn = draw_settings(table, "here")
    assert len(drawn) == 400
    assert all(0.0 <= d["payload_kg"] <= 3.0 for d in drawn)
    assert all(10 <= d["jitter_std_us"] <= 500 for d in drawn)
    assert {d["burst_cycles"] for d in drawn} == {1, 2, 3, 4}  # both ends included
    assert {d["law"] for d in drawn} == {"idc", "nsc"} and {d["case"] for d in drawn} == {"1"}
    # Log-uniform: as many below the geometric middle (~70.7 µs) as above.
    below = sum(d["jitter_std_us"] < (10 * 500) ** 0.5 for d in drawn)
    assert 150 < below < 250
    assert draw_settings(table, "here") == drawn
    assert draw_settings({**table, "draw_seed": 6}, "here") != drawn
    # Six significant digits: the table shows what the run used.
    assert all(d["payload_kg"] == float(f"{d['payload_kg']:.6g}") for d in drawn)


def test_drawn_runs_are_campaign_runs_with_their_labels() -> None:
    campaign = campaign_from_table(
        _draws(count=6, payload_kg={"uniform": [0, 3]}, burst_cycles={"integers": [1, 50]}),
        "drawn.toml",
    )
    assert len(campaign.runs) == 6
    for run in campaign.runs:
        labels = dict(run.extra)
        assert 0 <= run.payload_kg <= 3 and labels["burst_at_s"] == 1.0
        faults = [parse_timed_fault(text) for text in run.faults]
        assert [f.target for f in faults] == [1, 2, 3, 4, 5, 6]
        assert all(f.at_s == 1.0 for f in faults)
        assert {f.request.burst_cycles for f in faults} == {labels["burst_cycles"]}
    # A grid and draws together: their union, each run once.
    both = campaign_from_table(
        {**_draws(count=3, seed={"integers": [0, 2]}), "grid": [{"seed": [0, 1, 2]}]}, "x.toml"
    )
    assert len(both.runs) == 3


def test_a_fault_timeline_may_be_drawn() -> None:
    timelines = [
        [],
        ["2.0 slave 3 drive_fault"],
        ["1.0 plant push torques_nm=0,5,0,0,0,0 duration_s=0.2"],
    ]
    campaign = campaign_from_table(_draws(count=30, faults={"choice": timelines}), "x.toml")
    assert {run.faults for run in campaign.runs} == {tuple(t) for t in timelines}


@pytest.mark.parametrize(
    ("draw", "message"),
    [
        ({"count": 0}, "count: expected a whole number of runs"),
        ({"count": 2, "draw_seed": -1}, "draw_seed: expected an integer"),
        ({"count": 2, "payload_kg": {"uniform": [3, 0]}}, "low ≤ high"),
        ({"count": 2, "jitter_std_us": {"log_uniform": [0, 10]}}, "bounds > 0"),
        ({"count": 2, "seed": {"integers": [0.5, 3]}}, "whole bounds"),
        ({"count": 2, "law": {"choice": []}}, "non-empty list"),
        ({"count": 2, "payload_kg": {"uniform": [0, 1], "choice": [1]}}, "one distribution"),
        ({"count": 2, "payload_kg": {"uniform": [0, 30]}}, "payload_kg: expected"),
        ({"count": 2, "colour": ["red"]}, "unknown key 'colour'"),
        ({"count": 2, "burst_cycles": 3, "burst_at_s": -2.0}, "burst_at_s: expected"),
        ({"count": 2, "law": ["idc", "pid"]}, "law must be one of"),
    ],
)
def test_a_bad_draw_is_refused_naming_it(draw: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message) as refused:
        campaign_from_table(_draws(**draw), "drawn.toml")
    assert "drawn.toml" in str(refused.value)
