"""The referee's scores of a run against the plant's ground truth."""

import numpy as np
import pytest

from controller.experiments.tracking_scores import desired_flange_positions
from controller.model.dynamics_model import DynamicsModel
from hil.referee.truth_scores import true_disturbance, truth_scores, truth_window
from tests.run_samples import CYCLE_S, model_truth, trace_of


@pytest.fixture(scope="module")
def model():
    return DynamicsModel()


def test_the_true_disturbance_is_zero_for_the_model_and_the_push_for_a_push(model):
    torque = np.array([1.0, 30.0, 10.0, 0.5, 0.5, 0.1])
    assert np.abs(true_disturbance(model, model_truth(model, 50, torque), CYCLE_S, 6)).max() < 1e-9
    push = np.array([0.0, 0.0, 2.0, 0.0, 0.0, 0.0])
    truth = model_truth(model, 50, torque, external=push)
    disturbance = true_disturbance(model, truth, CYCLE_S, 6)
    for c in range(len(disturbance)):
        expected = np.linalg.solve(model.mass_matrix(truth[c, 1:7]), push)
        assert np.allclose(disturbance[c], expected, atol=1e-9)


def scores_of(model, truth, trace):
    desired = desired_flange_positions(trace, model, None)
    return truth_scores(trace, model, desired, truth, CYCLE_S)


def test_perfect_tracking_and_estimates_score_zero(model):
    truth = model_truth(model, 40, np.array([1.0, 30.0, 10.0, 0.5, 0.5, 0.1]))
    scores = scores_of(model, truth, trace_of(truth))
    assert scores["mrmse_cart_true_mm"] == pytest.approx(0.0, abs=1e-12)
    assert max(scores["velocity_estimate_rms_rad_s"]) == pytest.approx(0.0, abs=1e-12)
    assert max(scores["disturbance_estimate_rms_rad_s2"]) < 1e-8


def test_errors_show_up_in_the_scores_with_their_size(model):
    truth = model_truth(model, 40, np.array([1.0, 30.0, 10.0, 0.5, 0.5, 0.1]))
    scores = scores_of(model, truth, trace_of(truth, offset_rad=1e-3, velocity_error=0.02))
    assert 0.05 < scores["mrmse_cart_true_mm"] < 5.0
    assert scores["mrmse_joint_true_deg"] == pytest.approx(np.degrees(1e-3))
    assert scores["velocity_estimate_rms_rad_s"] == pytest.approx([0.02] * 6)


def test_the_window_is_the_trace_s_plant_cycles_and_one_more(model):
    truth = model_truth(model, 10, np.zeros(6))
    assert truth_window(trace_of(truth)) == (0, 10)
