"""The paper's experiments through the real rig: laws, cases, your own law, repeatability.

Runs use the batching drive host (the same bits as six drive processes, a test in
test_rig.py checks that) to keep the suite short.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.integration.conftest import assert_nothing_left

pytestmark = pytest.mark.integration

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

# Bounds for tests/fixtures/short_case.toml (a 4 s figure-eight loop, 0.25 kg, seed 3) on
# the nominal model. Measured when written (MRMSE_J deg / MRMSE_C mm): IDC 0.97 / 4.8,
# RIDC 0.12 / 0.46, DSTC 0.11 / 0.27, NSC 0.070 / 0.16. Most of IDC's error is the
# friction the nominal model lacks, which the observers estimate. Bounds leave about
# 50 % margin; the ranking is asserted separately.
JOINT_BOUND_DEG = {"idc": 1.5, "ridc": 0.18, "dstc": 0.16, "nsc": 0.11}
CARTESIAN_BOUND_MM = {"idc": 7.0, "ridc": 0.7, "dstc": 0.45, "nsc": 0.25}


def test_reproduce_runs_every_law_on_a_case_and_scores_it_against_the_truth(rig):
    # The shipped campaign reproduce.toml with this case in place of the four.
    out = rig.out / "reproduce"
    rig.start("reproduce", "--cases", str(FIXTURES / "short_case.toml"), "--out", str(out))
    assert rig.wait() == 0, rig.output()
    results = json.loads((out / "results.json").read_text())
    assert [r["law"] for r in results] == ["idc", "ridc", "dstc", "nsc"]
    for result in results:
        law = result["law"]
        assert result["error"] is None and result["truth_error"] is None, result
        assert result["case"] == "short" and result["payload_kg"] == 0.25
        assert result["cycles"] == 5000 and result["mode"] == "lockstep"
        assert result["mrmse_joint_deg"] < JOINT_BOUND_DEG[law], result
        assert result["mrmse_cart_mm"] < CARTESIAN_BOUND_MM[law], result
        # The encoders are exact to a count: the true flange error is the same to a µm.
        assert abs(result["mrmse_cart_true_mm"] - result["mrmse_cart_mm"]) < 1e-3
        assert max(result["velocity_estimate_rms_rad_s"]) < 0.06
        assert (out / f"case_short_{law}" / "tracking.png").stat().st_size > 10_000
    by_law = {r["law"]: r for r in results}
    for law in ("ridc", "dstc", "nsc"):
        assert by_law[law]["mrmse_joint_deg"] < 0.3 * by_law["idc"]["mrmse_joint_deg"]
        # The observers' disturbance estimates are far closer to the truth than zero is.
        estimate = by_law[law]["disturbance_estimate_rms_rad_s2"]
        truth = by_law[law]["true_disturbance_rms_rad_s2"]
        assert all(e < 0.3 * t for e, t in zip(estimate, truth, strict=True)), (estimate, truth)
    assert by_law["idc"]["disturbance_estimate_rms_rad_s2"] is None
    table = (out / "table.md").read_text()
    assert "## Case short" in table
    for law in ("IDC", "RIDC", "DSTC", "NSC"):
        assert f"| {law} | {by_law[law.lower()]['mrmse_joint_deg']:.4f} |" in table
    assert (out / "mrmse_joint.png").exists() and (out / "mrmse_cart.png").exists()
    # The runs were in-process on a Dask LocalCluster; one also ran through the drive
    # host's processes, and gave the same bits.
    assert "bit check: 1 in-process run(s) also run on the drive-host rig: 1 identical" in table
    assert_nothing_left(rig)


def test_a_law_from_outside_the_project_runs_through_the_rig(rig):
    code = rig.run(
        "--law",
        "my_law:GravityPd",
        "--duration",
        "2",
        "--drive-host",
        env={"PYTHONPATH": str(EXAMPLES)},
    )
    assert code == 0, rig.output()
    result = rig.result()
    assert result["law"] == "gravity_pd" and result["error"] is None
    assert result["cycles"] == 2001
    # A PD with gravity compensation tracks, if loosely (measured 1.3° over 3 s in-process).
    assert result["mrmse_joint_deg"] < 3.0
    assert_nothing_left(rig)


def test_a_bad_law_is_refused_before_anything_starts(rig):
    code = rig.run("--law", "no_such_module:Law", "--duration", "1")
    assert code == 2
    assert "cannot import 'no_such_module'" in rig.output()
    assert_nothing_left(rig)


def test_repeatability_writes_the_stops_and_their_spread(rig):
    rig.start("repeatability", "--law", "nsc", "--n", "2", "--drive-host", "--out", str(rig.out))
    assert rig.wait() == 0, rig.output()
    result = rig.result()
    assert result["error"] is None
    assert len(result["stops_mm"]) == 2 and len(result["stops_true_mm"]) == 2
    for stop in result["stops_true_mm"]:
        # At rest on the target (449.95, −0.03) mm, within a few µm.
        assert abs(stop[0] - 449.95) < 0.01 and abs(stop[1] + 0.03) < 0.01
    assert 0 <= result["enclosing_circle_radius_mm"] < 0.01
    # Two stops lie at the same distance from their mean (S_l = 0), so ISO 9283's RP is
    # half their distance in space; the paper's circle is drawn in the x–y plane only.
    first, second = (np.asarray(stop) for stop in result["stops_mm"])
    assert result["iso_rp_mm"] == pytest.approx(np.linalg.norm(first - second) / 2, rel=1e-9)
    assert result["enclosing_circle_radius_mm"] == pytest.approx(
        np.linalg.norm((first - second)[:2]) / 2, rel=1e-9
    )
    assert (rig.out / "repeatability.png").stat().st_size > 10_000
    assert_nothing_left(rig)
