"""hil calibrate through the real thing: a table computed from a known profile, two of its
values the table's figures tell apart (shown first), recovered by a study on a
LocalCluster within a tenth of their bounds; the same command again goes on from the
study without a trial or a run more."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from contract.profile import REALISTIC
from contract.profile_file import read_profile_file_with_uncertain
from controller.experiments.spec import ExperimentSpec
from controller.master.bus_cycle import MasterConfig
from hil.local_rig import local_experiment
from tests.integration.conftest import assert_nothing_left

pytestmark = pytest.mark.integration

CASE = """name = "short"
curve = "figure_eight"
payload_kg = 0.25
speed = 1.0
loops = 1
loop_s = 2.0
ramp_s = 0.5
seed = 0
"""
# The search starts away from the truth (the realistic profile's own values): a ripple
# of 0.035 for 0.02, torque-constant errors 1.7 times the realistic ones.
START = """name = "start"
base = "realistic"
[values]
torque_ripple_fraction = 0.035
torque_constant_error = [0.051, -0.034, 0.0255, -0.0425, 0.034, -0.017]
[uncertain]
torque_ripple_fraction = { low = 0.0, high = 0.1, source = "wide, for the test" }
torque_constant_error = { factor_low = 0.0, factor_high = 1.2, source = "the ±5 % tolerance" }
"""
TRUTH = {"torque_ripple_fraction": 0.02, "torque_constant_error": 1 / 1.7}
LAWS = ("idc", "nsc")
METRICS = ("mrmse_joint_deg", "mrmse_cart_mm")


def figures(case: Path, layers: dict | None = None) -> list[float]:
    """MRMSE_J and MRMSE_C of IDC and NSC on ``case``, the realistic arm with ``layers``."""
    values = []
    for law in LAWS:
        result = local_experiment(
            MasterConfig(duration_s=None, seed=0),
            ExperimentSpec(law=law, case=str(case), model="nominal"),
            profile="realistic",
            payload_kg=0.25,
            layers=layers,
        )
        values += [result[metric] for metric in METRICS]
    return values


def test_calibrate_recovers_the_values_of_a_known_profile(rig, tmp_path):
    case = tmp_path / "short.toml"
    case.write_text(CASE)
    start = tmp_path / "start.toml"
    start.write_text(START)
    truth = figures(case)
    # The figures tell the two values apart: each moved alone across its bounds (in the
    # start file's terms) moves them, and in different directions.
    tolerances = [v * 1.7 for v in REALISTIC.torque_constant_error]
    ends = (
        ({"torque_ripple_fraction": 0.0}, {"torque_ripple_fraction": 0.1}),
        (
            {"torque_constant_error": [0.0] * 6},
            {"torque_constant_error": [v * 1.2 for v in tolerances]},
        ),
    )
    moves = []
    for low, high in ends:
        below, above = figures(case, low), figures(case, high)
        moves.append([math.log(a / b) for a, b in zip(above, below, strict=True)])
    sizes = [math.sqrt(sum(x * x for x in move)) for move in moves]
    assert min(sizes) > 0.01, sizes
    cosine = sum(a * b for a, b in zip(*moves, strict=True)) / (sizes[0] * sizes[1])
    assert abs(cosine) < 0.9, cosine
    targets = tmp_path / "targets.toml"
    rows = ['model = "nominal"']
    for number, law in enumerate(LAWS):
        rows += ["[[figure]]", f'law = "{law}"', f'case = "{case}"']
        rows += [f"{metric} = {truth[2 * number + k]!r}" for k, metric in enumerate(METRICS)]
    targets.write_text("\n".join(rows) + "\n")

    out = tmp_path / "calibration"
    words = ["calibrate", str(start), "--targets", str(targets), "--trials", "30"]
    rig.start(*words, "--out", str(out))
    assert rig.wait(timeout=900) == 0, rig.output()
    calibrated = read_profile_file_with_uncertain(out / "calibrated.toml")
    found = {
        "torque_ripple_fraction": calibrated.profile.torque_ripple_fraction,
        "torque_constant_error": calibrated.profile.torque_constant_error[0] / 0.051,
    }
    for value in read_profile_file_with_uncertain(start).uncertain:
        tolerance = 0.1 * (value.high - value.low)
        assert abs(found[value.key] - TRUTH[value.key]) < tolerance, (value.key, found)
    report = (out / "report.md").read_text()
    assert "30 trials against" in report and "| `torque_ripple_fraction` |" in report
    assert len((out / "trials.csv").read_text().splitlines()) == 1 + 30
    runs = sorted(path.name for path in out.glob("runs/*"))
    assert_nothing_left(rig)

    # Again: the study has its 30 trials, so nothing runs; the result is the same.
    rig.start(*words, "--out", str(out))
    assert rig.wait(timeout=300) == 0, rig.output()
    assert sorted(path.name for path in out.glob("runs/*")) == runs
    assert read_profile_file_with_uncertain(out / "calibrated.toml").profile == calibrated.profile
    assert_nothing_left(rig)
