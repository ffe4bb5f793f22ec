"""The offline identification pipeline on records whose truth is known exactly."""

import numpy as np
import pinocchio
import pytest

from contract.arm import URDF_PATH
from controller.identification.excitation_design import validation_excitation
from controller.identification.least_squares import (
    fit_base_parameters,
    identification_system,
    validate,
)
from controller.model.base_parameters import BaseParameters
from controller.model.regressor import stacked_regressor
from hil.referee.identification_truth import true_standard_parameters
from plant.truth import build_true_robot

CYCLE_S = 1e-3


@pytest.fixture(scope="module")
def setting():
    model = pinocchio.buildModelFromUrdf(str(URDF_PATH))
    base = BaseParameters.from_random_samples(model, seed=0)
    true = true_standard_parameters(build_true_robot(seed=2, payload_kg=0.0))
    return model, base, true


def _record(model, true, seed, periods=1):
    """Noise-free positions of an excitation and the torques the model law gives them."""
    excitation = validation_excitation(seed=seed)
    times = np.arange(0.0, excitation.duration_s, CYCLE_S)
    q, v, a = excitation.sample_arrays(times)
    torque = (stacked_regressor(model, q, v, a) @ true).reshape(-1, 6)
    return q, torque


def test_exact_records_give_the_true_base_parameters_and_predict_their_torques(setting):
    model, base, true = setting
    fit_system = identification_system(base, model, *_record(model, true, seed=3), CYCLE_S)
    fit = fit_base_parameters(fit_system)
    true_base = base.base_values(true)
    # The filter and the central differences leave a small error; the parameters that
    # carry the torque (the larger half) come back to 0.1 %, the torques to 1e-3.
    large = np.abs(true_base) > np.median(np.abs(true_base))
    relative = np.abs(fit.values - true_base)[large] / np.abs(true_base[large])
    assert relative.max() < 1e-3, relative.max()
    check = identification_system(base, model, *_record(model, true, seed=4), CYCLE_S)
    assert validate(fit.values, check).torque_rms_rel.max() < 1e-3


def test_slow_rows_and_filter_edges_are_left_out(setting):
    model, base, true = setting
    q, torque = _record(model, true, seed=3)
    system = identification_system(base, model, q, torque, CYCLE_S, edge_s=0.5, decimation=5)
    assert system.time_s[0] == pytest.approx(0.5) and system.time_s[-1] <= len(q) * CYCLE_S - 0.5
    assert np.allclose(np.diff(system.time_s), 5 * CYCLE_S)
    assert system.regressor.shape == (len(system.time_s), 6, base.count)
    assert 0.0 < (~system.used).mean() < 0.2  # a few rows near velocity reversals


def test_a_record_of_mismatched_or_too_few_samples_is_refused(setting):
    model, base, _ = setting
    with pytest.raises(ValueError, match="one shape"):
        identification_system(base, model, np.zeros((2000, 6)), np.zeros((2000, 5)), CYCLE_S)
    with pytest.raises(ValueError, match="too short"):
        identification_system(base, model, np.zeros((900, 6)), np.zeros((900, 6)), CYCLE_S)
