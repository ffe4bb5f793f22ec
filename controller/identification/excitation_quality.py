"""How good an excitation is for identification: the condition number of its stacked base
regressor, and the share of time it spends near zero velocity (where the plant's smoothed
Coulomb friction differs from sign q̇)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import scipy.linalg

from contract.arm import JOINT_COUNT
from controller.references.fourier_excitation import FourierExcitation

BaseRegressor = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
"""``base_regressor(q, q̇, q̈) -> W_b``: q [rad], q̇ [rad/s], q̈ [rad/s²] of shape (N, 6); W_b
of shape (6N, r), rows 6n … 6n + 5 the six joint torques of sample n (checked)."""


DEFAULT_SAMPLES = 300
"""Instants per period at which the regressor is stacked for the condition number."""


DEFAULT_SLOW_VELOCITY_RAD_S = 0.1
"""v_s of the slowness penalty [rad/s]: the width of the velocity band it discourages."""


SLOW_SAMPLES = 1000
"""Instants per period at which the time spent near zero velocity is measured."""


def check_regressor_layout(base_regressor: BaseRegressor, position, velocity, acceleration) -> None:
    """Raise unless ``base_regressor`` gives 6 rows per sample, sample-major (the gradient
    of the condition number relies on it)."""
    stacked = np.asarray(base_regressor(position, velocity, acceleration))
    count = len(position)
    if stacked.ndim != 2 or stacked.shape[0] != JOINT_COUNT * count:
        raise ValueError(
            f"base regressor: expected shape ({JOINT_COUNT * count}, r) for {count} samples, "
            f"got {stacked.shape}"
        )
    head = np.asarray(base_regressor(position[:2], velocity[:2], acceleration[:2]))
    if not np.allclose(head, stacked[: 2 * JOINT_COUNT], rtol=1e-9, atol=1e-12):
        raise ValueError(
            "base regressor: rows 6n … 6n + 5 must be the torques of sample n (sample-major)"
        )


def gram_log_condition(gram: np.ndarray) -> tuple[float, float, float]:
    """log cond(W), λ_min and λ_max of WᵀW, from the Gram matrix ``gram`` = WᵀW.

    [choice] The Gram matrix (r × r) rather than an SVD of the tall W: ~50× faster here,
    and its eigenvalues are accurate to eps·cond² relative, 1e-8 at cond 1e4.
    """
    values = scipy.linalg.eigh(gram, eigvals_only=True, driver="evr")
    smallest, largest = max(float(values[0]), 1e-300), float(values[-1])
    return 0.5 * (math.log(largest) - math.log(smallest)), smallest, largest


def extreme_eigenvectors(gram: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit eigenvectors of the smallest and the largest eigenvalue of ``gram``."""
    # Only two vectors: computing all of them costs more and, on this machine, calls a
    # LAPACK path that is slow when the cores are busy.
    last = len(gram) - 1
    smallest = scipy.linalg.eigh(gram, subset_by_index=[0, 0], driver="evr")[1][:, 0]
    largest = scipy.linalg.eigh(gram, subset_by_index=[last, last], driver="evr")[1][:, 0]
    return smallest, largest


def condition_number(
    excitation: FourierExcitation,
    base_regressor: BaseRegressor,
    samples: int = DEFAULT_SAMPLES,
) -> float:
    """cond(W_b) of the base regressor stacked at ``samples`` instants of one period
    (mid-points of equal intervals, so never at the rest instants where sign(q̇) = 0)."""
    times = (np.arange(samples) + 0.5) * excitation.period_s / samples
    stacked = np.asarray(base_regressor(*excitation.sample_arrays(times)))
    singular = np.linalg.svd(stacked, compute_uv=False)
    return float(singular[0] / singular[-1])


def slow_velocity_fraction(
    excitation: FourierExcitation, threshold_rad_s: float = 0.05, step_s: float = 1e-3
) -> np.ndarray:
    """Per joint, the fraction of instants (every ``step_s`` over the whole run) with
    |q̇_j| < ``threshold_rad_s``: where the plant's smoothed Coulomb friction
    (tanh(q̇ / 0.02 rad/s)) differs from the model's sign(q̇)."""
    times = np.arange(0.0, excitation.duration_s + 0.5 * step_s, step_s)
    _, velocity, _ = excitation.sample_arrays(times)
    return np.mean(np.abs(velocity) < threshold_rad_s, axis=0)
