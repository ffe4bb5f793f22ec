"""Identification through the real rig, and control on the identified model."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from controller.model.identified_model import IdentifiedModel
from tests.integration.conftest import assert_nothing_left

pytestmark = pytest.mark.integration

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"

VALIDATION_BOUND = 0.05
"""The issue's target: validation torque error under 5 % per joint (measured 0.5–2 %)."""


def test_identify_through_the_rig_then_track_better_on_the_identified_model(rig):
    model_file = rig.out / "model.json"
    rig.start("identify", "--out", str(model_file), "--seed", "3")
    assert rig.wait() == 0, rig.output()
    report = json.loads((rig.out / "model.report.json").read_text())
    assert report["base_parameter_count"] == 58
    assert max(report["validation_torque_rms_rel"]) < VALIDATION_BOUND, report
    assert report["condition_number"] < 200
    assert (rig.out / "model_torques.png").stat().st_size > 20_000
    assert IdentifiedModel.from_file(model_file).name == "identified"
    assert_nothing_left(rig)

    # The short test case's seed is the robot identified above.
    results = {}
    for model in ("nominal", str(model_file)):
        out = rig.out / Path(model).stem
        rig.start(
            "run",
            "--case",
            str(FIXTURES / "short_case.toml"),
            "--law",
            "idc",
            "--drive-host",
            "--model",
            model,
            "--out",
            str(out),
        )
        assert rig.wait() == 0, rig.output()
        results[model] = json.loads((out / "result.json").read_text())
    nominal, identified = results["nominal"], results[str(model_file)]
    assert nominal["model"] == "nominal" and identified["model"] == "identified"
    assert identified["model_file"] == str(model_file)
    # Measured: 0.97° on the nominal model; the identified model knows the friction.
    assert identified["mrmse_joint_deg"] < 0.5 * nominal["mrmse_joint_deg"], (
        identified["mrmse_joint_deg"],
        nominal["mrmse_joint_deg"],
    )
    assert_nothing_left(rig)
