"""hil compare on real in-process runs: identical runs never part, others part where
they first differ, and what is not a run is refused."""

from __future__ import annotations

import json

import pytest

from contract.errors import ConfigError
from controller.experiments.spec import ExperimentSpec
from controller.master.bus_cycle import MasterConfig
from hil.compare import compare_runs, comparison_lines, load_run, write_comparison
from hil.local_rig import local_experiment


def run(directory, law: str = "idc", faults=()) -> None:
    spec = ExperimentSpec(law=law, duration_s=1.0, model="nominal", faults=faults)
    local_experiment(MasterConfig(duration_s=1.0), spec, out=directory)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    from contract.fault_timeline import parse_timed_fault

    root = tmp_path_factory.mktemp("runs")
    run(root / "a")
    run(root / "again")
    push = parse_timed_fault("0.4 plant push torques_nm=0,0,15,0,0,0 duration_s=0.05")
    run(root / "pushed", faults=(push,))
    loss = parse_timed_fault("0.5 slave 2 frame_loss probability=0.5 duration_s=0.3")
    run(root / "lossy", faults=(loss,))
    return root


def test_a_run_against_itself_never_parts(runs, tmp_path) -> None:
    comparison = compare_runs(load_run(runs / "a"), load_run(runs / "again"))
    figures = comparison.figures
    assert figures["parting"] is None and figures["rms_difference_share"] == 0.0
    assert figures["mrmse_ratio"] == 1.0 and figures["common_rows"] == 1001
    assert "the errors never part by more than 0.01°" in comparison_lines(figures)
    paths = write_comparison(comparison, tmp_path / "out")
    assert json.loads(paths["json"].read_text())["parting"] is None
    assert paths["figure"].stat().st_size > 10_000


def test_a_push_parts_the_runs_where_it_came_and_names_it(runs) -> None:
    figures = compare_runs(load_run(runs / "a"), load_run(runs / "pushed")).figures
    parting = figures["parting"]
    assert 0.4 <= parting["time_s"] <= 0.45 and parting["cycle_a"] == parting["cycle_b"]
    assert any("push" in event for event in parting["events_before"]["b"])
    assert figures["rms_difference_share"] > 0 and figures["joints"][2]["parts_at_s"] >= 0.4
    lines = comparison_lines(figures)
    assert any(line.startswith("the errors part at t = 0.4") for line in lines)
    assert any(line.startswith("B's events before it:") and "push" in line for line in lines)


def test_the_bus_before_the_parting_names_the_slave_whose_replies_were_missing(runs) -> None:
    figures = compare_runs(load_run(runs / "a"), load_run(runs / "lossy")).figures
    parting = figures["parting"]
    assert parting["time_s"] >= 0.5
    lossy, clean = parting["bus_before"]["b"], parting["bus_before"]["a"]
    assert (
        lossy["replies_missing"][1] > 0
        and sum(lossy["replies_missing"]) == (lossy["replies_missing"][1])
    )
    assert sum(clean["replies_missing"]) == 0
    assert any(
        line.startswith("B's bus in the 0.5 s before it: replies missing") and "on slave 2" in line
        for line in comparison_lines(figures)
    )


def test_what_is_not_a_run_is_refused(runs, tmp_path) -> None:
    with pytest.raises(ConfigError, match="not a run directory of hil run"):
        load_run(tmp_path)
    with pytest.raises(ConfigError, match="threshold: expected an angle > 0"):
        compare_runs(load_run(runs / "a"), load_run(runs / "again"), threshold_deg=0.0)


def test_the_command_prints_its_lines_and_writes_its_files(runs, tmp_path) -> None:
    import subprocess
    import sys

    command = [sys.executable, "-m", "hil.cli", "compare", str(runs / "a"), str(runs / "pushed")]
    done = subprocess.run(
        [*command, "--out", str(tmp_path / "c")], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert "the errors part at t = 0.4" in done.stdout
    assert (tmp_path / "c" / "compare.png").is_file()
    refused = subprocess.run(
        [*command[:4], str(tmp_path), str(runs / "a")], capture_output=True, text=True, timeout=120
    )
    assert refused.returncode == 2 and "not a run directory of hil run" in refused.stderr
