"""What hil calibrate fits (hil/campaigns/calibration.py) and the profile files it reads
and writes (contract/profile_file.py's [uncertain])."""

from __future__ import annotations

import math

import pytest

from contract.errors import ConfigError
from contract.profile import REALISTIC
from contract.profile_file import (
    profile_file_text,
    read_profile_file_with_uncertain,
)
from hil.campaigns.calibration import (
    UNFINISHED_LOG_RATIO,
    calibration_runs,
    first_parameters,
    fit_score,
    log_ratios,
    read_targets,
    trial_values,
)

PROFILE = """
base = "realistic"
[values]
torque_ripple_fraction = 0.03
[uncertain]
torque_ripple_fraction = { low = 0.0, high = 0.02, source = "a few %" }
joint_damping_nm_s_rad = { factor_low = 0.5, factor_high = 2.0, source = "2–4 %" }
"""

TARGETS = """
model = "nominal"
[[figure]]
law = "nsc"
case = "1"
mrmse_joint_deg = 0.01
mrmse_cart_mm = 0.05
[[figure]]
law = "idc"
case = "I"
mrmse_joint_deg = 0.1
"""


def write(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_uncertain_values_are_factors_on_per_joint_values_and_values_on_the_rest(tmp_path):
    file = read_profile_file_with_uncertain(write(tmp_path, "arm.toml", PROFILE))
    ripple, damping = file.uncertain
    assert (ripple.key, ripple.per_joint, ripple.low, ripple.high) == (
        "torque_ripple_fraction",
        False,
        0.0,
        0.02,
    )
    assert damping.per_joint and damping.source == "2–4 %"
    # The first trial is the file's own values, within the bounds (0.03 is above 0.02).
    assert first_parameters(file) == {"torque_ripple_fraction": 0.02, "joint_damping_nm_s_rad": 1.0}
    values = trial_values(file, {"torque_ripple_fraction": 0.01, "joint_damping_nm_s_rad": 2.0})
    assert values["torque_ripple_fraction"] == 0.01
    assert values["joint_damping_nm_s_rad"] == [2 * v for v in REALISTIC.joint_damping_nm_s_rad]


@pytest.mark.parametrize(
    ("uncertain", "message"),
    [
        ('stiffness = { low = 0, high = 1, source = "x" }', "not a profile value"),
        ('stribeck_ratio = { factor_low = 0, factor_high = 1, source = "x" }', "unknown key"),
        ('stribeck_ratio = { low = 2, high = 1, source = "x" }', "expected numbers low < high"),
        ("stribeck_ratio = { low = 1, high = 2 }", "say where the bounds come from"),
        ('stribeck_ratio = { low = 1, high = 2, source = "x", step = 1 }', "unknown key 'step'"),
        ('joint_damping_nm_s_rad = { factor_low = -1, factor_high = 2, source = "x" }', "≥ 0"),
        ('stribeck_ratio = { low = 1, high = 2, source = "x", log = 1 }', "log: expected"),
    ],
)
def test_a_bad_uncertain_value_is_refused_naming_it(tmp_path, uncertain, message) -> None:
    path = write(tmp_path, "arm.toml", f'base = "realistic"\n[uncertain]\n{uncertain}\n')
    with pytest.raises(ConfigError, match=message) as error:
        read_profile_file_with_uncertain(path)
    assert "arm.toml: uncertain." in str(error.value)


def test_a_written_profile_file_reads_back_with_its_values_and_bounds(tmp_path) -> None:
    file = read_profile_file_with_uncertain(write(tmp_path, "arm.toml", PROFILE))
    text = profile_file_text(file, {"stribeck_ratio": 1.2}, ["calibrated"])
    again = read_profile_file_with_uncertain(write(tmp_path, "again.toml", text))
    assert again.profile.stribeck_ratio == 1.2
    assert again.profile.torque_ripple_fraction == 0.03
    assert again.uncertain == file.uncertain
    assert text.startswith("# calibrated\n")


def test_targets_give_each_run_once_and_the_score_is_the_mean_squared_log_ratio(tmp_path):
    targets = read_targets(write(tmp_path, "targets.toml", TARGETS))
    assert targets.runs == (("nsc", "1"), ("idc", "I"))
    assert [figure.metric for figure in targets.figures] == [
        "mrmse_joint_deg",
        "mrmse_cart_mm",
        "mrmse_joint_deg",
    ]
    nsc = {"mrmse_joint_deg": 0.02, "mrmse_cart_mm": 0.025, "error": None}
    idc = {"mrmse_joint_deg": 0.1, "error": None}
    ratios = log_ratios(targets, [nsc, idc])
    assert ratios == pytest.approx([math.log(2), math.log(0.5), 0.0])
    assert fit_score(targets, [nsc, idc]) == pytest.approx(2 * math.log(2) ** 2 / 3)
    failed = {"error": "safety stop", "mrmse_joint_deg": 0.0001}
    assert log_ratios(targets, [nsc, failed])[2] == UNFINISHED_LOG_RATIO
    assert log_ratios(targets, [None, idc])[:2] == [UNFINISHED_LOG_RATIO] * 2


def test_each_trial_runs_the_profile_file_with_its_values_as_layers(tmp_path) -> None:
    file = read_profile_file_with_uncertain(write(tmp_path, "arm.toml", PROFILE))
    targets = read_targets(write(tmp_path, "targets.toml", TARGETS))
    runs = calibration_runs(file, targets, {"stribeck_ratio": 1.2})
    assert [(run.law, run.case) for run in runs] == [("nsc", "1"), ("idc", "I")]
    assert all(run.profile == str((tmp_path / "arm.toml").resolve()) for run in runs)
    assert runs[0].layers == (("stribeck_ratio", 1.2),)
    # The profile file's content is part of a run's identity, not only its name.
    before = runs[0].run_id()
    (tmp_path / "arm.toml").write_text(PROFILE.replace("0.03", "0.01"))
    from hil.campaigns.run_config import _file_digest

    _file_digest.cache_clear()
    assert calibration_runs(file, targets, {"stribeck_ratio": 1.2})[0].run_id() != before


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "expected at least one"),
        ('[[figure]]\nlaw = "xyz"\ncase = "1"\nmrmse_joint_deg = 1\n', "law: expected one of"),
        ('[[figure]]\nlaw = "nsc"\ncase = "9"\nmrmse_joint_deg = 1\n', "case:"),
        ('[[figure]]\nlaw = "nsc"\ncase = "1"\n', "expected at least one of"),
        ('[[figure]]\nlaw = "nsc"\ncase = "1"\nmrmse_joint_deg = 0\n', "a number > 0"),
        ('[[figure]]\nlaw = "nsc"\ncase = "1"\nrms = 1\n', "unknown key 'rms'"),
        ('units = "deg"\n', "unknown key 'units'"),
    ],
)
def test_a_bad_target_table_is_refused_naming_the_figure(tmp_path, text, message) -> None:
    path = write(tmp_path, "targets.toml", text)
    with pytest.raises(ConfigError, match=message) as error:
        read_targets(path)
    assert "targets.toml" in str(error.value)
