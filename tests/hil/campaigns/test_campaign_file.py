"""Campaign files (hil/campaigns/campaign_file.py) and run identities (run_config.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

from contract.errors import ConfigError
from hil.campaigns.campaign_file import campaign_from_table, load_campaign
from hil.campaigns.run_config import RunConfig


def test_grids_expand_to_their_products_and_their_union_once() -> None:
    campaign = campaign_from_table(
        {
            "name": "sweep",
            "base": {"case": 1, "duration_s": 6},
            "grid": [
                {"law": ["idc", "nsc"], "jitter_std_us": [0, 50], "seed": {"first": 3, "count": 2}},
                {"law": ["idc", "nsc"], "loss_percent": [0, 5], "seed": 3},
            ],
        },
        "sweep.toml",
    )
    # 2 × 2 × 2 and 2 × 2, less the second grid's loss-0 runs: the first's jitter-0 runs
    # of seed 3, the same settings under another label.
    assert len(campaign.runs) == 8 + 2
    first = campaign.runs[0]
    assert (first.law, first.case, first.duration_s, first.seed) == ("idc", "1", 6.0, 3)
    lossy = [run for run in campaign.runs if dict(run.extra).get("loss_percent") == 5.0]
    assert len(lossy) == 2 and all(len(run.faults) == 6 for run in lossy)
    assert "probability=0.05" in lossy[0].faults[0]
    jittery = [run for run in campaign.runs if dict(run.extra).get("jitter_std_us") == 50.0]
    assert {run.jitter for run in jittery} == {"gaussian:std=50us"}


def test_the_same_run_twice_in_a_file_is_kept_once() -> None:
    campaign = campaign_from_table(
        {"grid": [{"law": ["idc"], "seed": [1, 1]}, {"law": "idc", "seed": 1}]}, "x.toml"
    )
    assert len(campaign.runs) == 1


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"runs": 3}, "unknown key 'runs'"),
        ({"rig": "cloud"}, "rig: expected one of"),
        ({"metrics": []}, "metrics: expected a list"),
        ({"base": {"speed": 2}}, "base: unknown key 'speed'"),
        ({"grid": [{"lawz": ["idc"]}]}, "grid 1: unknown key 'lawz'"),
        ({"grid": [{"seed": {"first": 0}}]}, r"grid 1: seed: expected \{first = N, count = M\}"),
        ({"grid": [{"seed": [-1]}]}, "grid 1: seed: expected an integer ≥ 0"),
        ({"grid": [{"jitter_std_us": [9000]}]}, "grid 1: jitter_std_us: expected"),
        ({"grid": [{"profile": ["rough"]}]}, "grid 1: profile: expected one of"),
        ({"grid": [{"law": []}]}, "grid 1: law: expected at least one value"),
    ],
)
def test_a_bad_file_is_refused_with_where_and_why(table, message) -> None:
    with pytest.raises(ConfigError, match=message):
        campaign_from_table(table, "bad.toml")


def test_a_file_that_is_not_there_or_not_toml_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such campaign file"):
        load_campaign(tmp_path / "none.toml")
    broken = tmp_path / "broken.toml"
    broken.write_text("grid = [")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_campaign(broken)


def test_a_runs_identity_is_its_whole_configuration_and_the_version(monkeypatch) -> None:
    run = RunConfig(law="nsc", case="1", seed=2)
    assert run.run_id() == RunConfig(law="nsc", case="1", seed=2).run_id()
    assert run.run_id() != RunConfig(law="nsc", case="1", seed=3).run_id()
    assert run.run_id() != RunConfig(law="nsc", case="1", seed=2, rig="processes").run_id()
    assert run.run_id() != RunConfig(law="nsc", case="1", seed=2, layers=(("a", 1),)).run_id()
    labelled = RunConfig(law="nsc", case="1", seed=2, extra=(("loss_percent", 0.0),))
    assert labelled.run_id() == run.run_id()  # a label is not a setting
    before = run.run_id()
    monkeypatch.setattr("hil.campaigns.run_config.__version__", "99.0")
    assert run.run_id() != before


@pytest.mark.parametrize(
    ("name", "runs"),
    [("jitter", 32), ("reproduce", 16), ("seeds", 1200), ("tune_mix", 3), ("payload_bursts", 200)],
)
def test_the_shipped_campaign_files_expand_as_they_say(name, runs) -> None:
    from hil.campaigns.campaign_file import SHIPPED_DIRECTORY

    campaign = load_campaign(SHIPPED_DIRECTORY / f"{name}.toml")
    assert campaign.name == name and len(campaign.runs) == runs


@pytest.mark.parametrize(
    ("grid", "message"),
    [
        ({"law": ["xyz"]}, "law must be one of"),
        ({"case": ["9"]}, "case: expected 1–4"),
        ({"jitter": ["wobbly"]}, "jitter"),
        ({"faults": [["1.0 slave 9 drive_fault"]]}, "slave"),
        ({"trajectory": ["loop"]}, "trajectory must be one of"),
        ({"profile": "realistic", "layers": {"brakes": 1}}, "layers: unknown key 'brakes'"),
        ({"gains": "missing.toml"}, "no such file"),
        ({"model": "missing.json"}, "no model file"),
        ({"case": "1", "payload_kg": 12.0}, r"payload_kg: expected \[0, 10\]"),
        ({"burst_cycles": [-1]}, "burst_cycles: expected a whole number"),
    ],
)
def test_what_a_run_is_built_from_is_checked_when_the_file_is_read(grid, message) -> None:
    with pytest.raises(ConfigError, match=f"bad.toml: .*{message}"):
        campaign_from_table({"grid": [grid]}, "bad.toml")


def test_a_gain_file_and_a_model_file_are_their_content_in_the_identity(tmp_path: Path) -> None:
    from controller.laws.gain_file import write_gain_file
    from controller.laws.gains import IDC_PAPER

    write_gain_file(tmp_path / "gains.toml", "idc", IDC_PAPER)
    (tmp_path / "model.json").write_text("{}")
    table = {"grid": [{"law": "idc", "gains": "gains.toml", "model": "model.json"}]}
    (run,) = campaign_from_table(table, str(tmp_path / "c.toml")).runs
    # The gains themselves (relative to the campaign file), the model's absolute path.
    assert dict(run.gains) == {"kp": IDC_PAPER.kp, "kd": IDC_PAPER.kd}
    assert run.model == str((tmp_path / "model.json").resolve())
    assert dict(run.extra) == {"gain_file": "gains.toml"}
    first = run.run_id()
    (tmp_path / "model.json").write_text('{"changed": true}')
    from hil.campaigns.run_config import _file_digest

    _file_digest.cache_clear()
    assert run.run_id() != first  # another model file's content: another run
    # The table holds the gains themselves, and writes as Parquet.
    from hil.campaigns.campaign_table import campaign_frame
    from hil.campaigns.run_store import RunStore

    campaign = campaign_from_table(table, str(tmp_path / "c.toml"))
    frame = campaign_frame(campaign, RunStore(tmp_path / "out"))
    assert frame["gains"][0] == "gains.toml" and '"kp": [1000.0' in frame["gain_values"][0]
    frame.to_parquet(tmp_path / "runs.parquet")
    with pytest.raises(ConfigError, match="holds idc's gains, not nsc's"):
        campaign_from_table(
            {"grid": [{"law": "nsc", "gains": "gains.toml"}]}, str(tmp_path / "c.toml")
        )


def test_a_run_left_to_its_case_takes_the_cases_seed_and_profile() -> None:
    (run,) = campaign_from_table({"base": {"case": "1"}}, "c.toml").runs
    assert (run.seed, run.profile, run.payload_kg) == (None, None, None)
    assert "seed" not in run.describe()
    sweep = campaign_from_table({"base": {"case": "1"}, "grid": {"payload_kg": [0, 3]}}, "c")
    assert [run.payload_kg for run in sweep.runs] == [0.0, 3.0]


def test_a_run_may_choose_its_rig_and_the_command_line_chooses_for_all() -> None:
    table = {
        "out": "results/loss",
        "grid": [{"law": "idc"}, {"law": "nsc", "rig": "inprocess"}],
    }
    campaign = campaign_from_table(table, "c.toml")
    # The processes by default (they test the transport too); a run's own choice.
    assert [run.rig for run in campaign.runs] == ["processes", "inprocess"]
    assert campaign.out == "results/loss"
    forced = campaign_from_table(table, "c.toml", "drive-host")
    assert {run.rig for run in forced.runs} == {"drive-host"}
    with pytest.raises(ConfigError, match="rig: expected one of"):
        campaign_from_table({"grid": [{"rig": "cloud"}]}, "c.toml")
    with pytest.raises(ConfigError, match="out: expected a directory"):
        campaign_from_table({"out": 3}, "c.toml")
