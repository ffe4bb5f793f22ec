"""The master's own Cartesian scores, from its encoders against the desired path."""

import numpy as np
import pytest

from controller.experiments.tracking_scores import (
    cartesian_scores,
    desired_flange_positions,
    error_series,
)
from controller.master.run_trace import RunTrace
from controller.model.dynamics_model import DynamicsModel
from tests.run_samples import model_truth, trace_of


@pytest.fixture(scope="module")
def model():
    return DynamicsModel()


def test_perfect_tracking_scores_zero(model):
    trace = trace_of(model_truth(model, 40, np.array([1.0, 30.0, 10.0, 0.5, 0.5, 0.1])))
    scores = cartesian_scores(trace, model, desired_flange_positions(trace, model, None))
    assert scores["mrmse_cart_mm"] == pytest.approx(0.0, abs=1e-12)


def test_an_error_shows_up_with_its_size(model):
    truth = model_truth(model, 40, np.array([1.0, 30.0, 10.0, 0.5, 0.5, 0.1]))
    trace = trace_of(truth, offset_rad=1e-3)
    desired = desired_flange_positions(trace, model, None)
    scores = cartesian_scores(trace, model, desired)
    # 1 mrad on every joint moves the flange by millimetres, not by nothing or metres.
    assert 0.05 < scores["mrmse_cart_mm"] < 5.0
    assert scores["mrmse_cart_mm"] == pytest.approx(max(scores["rms_cart_mm"]))
    joint, flange = error_series(trace, model, desired)
    assert joint == pytest.approx(np.full_like(joint, -np.degrees(1e-3)))
    assert np.sqrt(np.mean(flange**2, axis=0)) == pytest.approx(scores["rms_cart_mm"])


def test_a_cartesian_reference_is_its_own_desired_path(model):
    trace = trace_of(model_truth(model, 10, np.zeros(6)))
    desired = desired_flange_positions(trace, model, lambda t: np.array([t, 0.0, 1.0]))
    assert desired[:, 0] == pytest.approx(trace.time_s) and desired.shape == (len(trace), 3)


def test_a_run_that_never_tracked_has_no_scores(model):
    trace = RunTrace().arrays()
    scores = cartesian_scores(trace, model, desired_flange_positions(trace, model, None))
    assert scores == {"mrmse_cart_mm": None, "rms_cart_mm": None}
