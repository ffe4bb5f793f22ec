"""Scores of a run against the plant's ground truth."""

import numpy as np
import pinocchio
import pytest

from controller.law import Reference
from controller.model import DynamicsModel
from controller.report import tracking_report, true_disturbance
from controller.run_trace import RunTrace

CYCLE_S = 1e-3


@pytest.fixture(scope="module")
def model():
    return DynamicsModel()


def _truth(model, steps, torque, external=None):
    """Rows of plant.history from the model itself, by semi-implicit Euler."""
    q = np.radians([0.0, 20.0, -10.0, 0.0, 60.0, 0.0])
    v = np.zeros(6)
    rows = [np.concatenate(([0], q, v, np.zeros(6)))]
    for c in range(steps):
        push = np.zeros(6) if external is None else external
        a = pinocchio.aba(model.model, model.data, q, v, torque + push)
        v = v + CYCLE_S * a
        q = q + CYCLE_S * v
        rows.append(np.concatenate(([c + 1], q, v, torque)))
    return np.array(rows)


def test_the_true_disturbance_is_zero_for_the_model_and_the_push_for_a_push(model):
    torque = np.array([1.0, 30.0, 10.0, 0.5, 0.5, 0.1])
    assert np.abs(true_disturbance(model, _truth(model, 50, torque), CYCLE_S, 6)).max() < 1e-9
    push = np.array([0.0, 0.0, 2.0, 0.0, 0.0, 0.0])
    truth = _truth(model, 50, torque, external=push)
    disturbance = true_disturbance(model, truth, CYCLE_S, 6)
    for c in range(len(disturbance)):
        expected = np.linalg.solve(model.mass_matrix(truth[c, 1:7]), push)
        assert np.allclose(disturbance[c], expected, atol=1e-9)


def _trace(truth, offset_rad=0.0, velocity_error=0.0):
    trace = RunTrace()
    for c in range(len(truth) - 1):
        q, v = truth[c, 1:7], truth[c, 7:13]
        reference = Reference(q + offset_rad, v, np.zeros(6))
        estimates = {"velocity_rad_s": v + velocity_error, "disturbance_rad_s2": np.zeros(6)}
        trace.append(int(truth[c, 0]), c * CYCLE_S, reference, q, np.zeros(6), estimates)
    return trace.arrays()


def test_perfect_tracking_and_estimates_score_zero(model):
    truth = _truth(model, 40, np.array([1.0, 30.0, 10.0, 0.5, 0.5, 0.1]))
    report = tracking_report(_trace(truth), model, CYCLE_S, truth=truth)
    assert report["mrmse_cart_mm"] == pytest.approx(0.0, abs=1e-12)
    assert report["mrmse_cart_true_mm"] == pytest.approx(0.0, abs=1e-12)
    assert max(report["velocity_estimate_rms_rad_s"]) == pytest.approx(0.0, abs=1e-12)
    assert max(report["disturbance_estimate_rms_rad_s2"]) < 1e-8


def test_errors_show_up_in_the_scores_with_their_size(model):
    truth = _truth(model, 40, np.array([1.0, 30.0, 10.0, 0.5, 0.5, 0.1]))
    report = tracking_report(
        _trace(truth, offset_rad=1e-3, velocity_error=0.02), model, CYCLE_S, truth=truth
    )
    # 1 mrad on every joint moves the flange by millimetres, not by nothing or metres.
    assert 0.05 < report["mrmse_cart_mm"] < 5.0
    assert report["mrmse_cart_true_mm"] == pytest.approx(report["mrmse_cart_mm"])
    assert report["mrmse_joint_true_deg"] == pytest.approx(np.degrees(1e-3))
    assert report["velocity_estimate_rms_rad_s"] == pytest.approx([0.02] * 6)


def test_without_truth_only_the_encoder_scores_are_given(model):
    truth = _truth(model, 10, np.zeros(6))
    report = tracking_report(_trace(truth), model, CYCLE_S)
    assert set(report) == {"mrmse_cart_mm", "rms_cart_mm"}
