"""Least-squares identification of the base parameters from a recorded run.

method.md §3, offline, the way a real rig does it: the encoder positions are filtered
forward and backward (no phase lag) and differentiated by central differences for
q̇ and q̈, the base regressor W_b(q, q̇, q̈) is evaluated at every sample, and then
**[choice]** the regressor's columns and the drives' torque values go through the same
zero-phase low-pass ("parallel filtering"): since τ = W_b π_b with constant π_b and
the filter F is linear, F[τ] = F[W_b] π_b holds exactly whatever the nonlinearity of
W_b. Filtering τ alone, as the simplest reading of method.md goes, smears each Coulomb
step of the measured torque over the filter's width while sign(q̇) of the model stays
sharp; that cost J6 (small torques, Coulomb-dominated) 5.4 % of validation error.
Then π_b = argmin ‖F[W_b] π_b − F[τ]‖².

**[choice]** Two kinds of samples are left out of the fit:

* the first and last :data:`EDGE_S` of a record, where the forward-backward filter
  has its start-up transients;
* per joint, the rows where |q̇_j| < :data:`SLOW_RAD_S`: the model's Coulomb term is
  fc·sign(q̇), the plant's a smoothed fc·tanh(q̇ / 0.02 rad/s), and near rest the two
  disagree (and a real joint's stiction is worse). One row of W is one joint's
  equation, so dropping it loses nothing else.

The rows are decimated by :data:`DECIMATION` (the filtered signals have no content
near the 1 kHz sampling rate, so neighbouring samples carry the same information).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio

from controller.identification.signal_processing import (
    velocity_and_acceleration,
    zero_phase_lowpass,
)
from controller.model.base_parameters import BaseParameters
from controller.model.identified_model import COULOMB_SMOOTHING_RAD_S

CUTOFF_HZ = 10.0
"""Zero-phase low-pass cut-off for positions, regressor and torques [Hz] (the
excitation's highest harmonic is 0.5 Hz; 10 Hz keeps its shape and removes the
quantisation noise of the differentiated encoder counts)."""

EDGE_S = 0.5
"""Left out at each end of a record [s]: the filter's transients."""

SLOW_RAD_S = COULOMB_SMOOTHING_RAD_S
"""A joint's rows with |q̇| below this are left out [rad/s] (see the module docstring);
the identified model's Coulomb term is smoothed over the same band."""

DECIMATION = 5
"""Use every this-many-th sample."""


@dataclass(frozen=True)
class IdentificationSystem:
    """The filtered linear system of one record, at the kept sample instants."""

    regressor: np.ndarray
    """F[W_b] at the kept samples, shape (N, n, r): sample, joint, base parameter."""
    torque_nm: np.ndarray
    """F[τ] measured, shape (N, n) [N·m]."""
    used: np.ndarray
    """Which joint rows enter the fit and the scores, bool, shape (N, n)."""
    time_s: np.ndarray
    """Time of each kept sample from the record's start [s], shape (N,)."""


@dataclass(frozen=True)
class Fit:
    """The least-squares solution and how well posed it was."""

    values: np.ndarray
    """π_b [units of each base parameter's leading standard parameter]."""
    condition_number: float
    """Of the stacked (filtered) base regressor of the rows used."""
    rows: int
    """Rows of W_b used."""


@dataclass(frozen=True)
class Validation:
    """Predicted against measured torques on a record not used for the fit."""

    torque_rms_rel: np.ndarray
    """Per joint: RMS(predicted − measured) / RMS(measured), over the used rows."""
    predicted_nm: np.ndarray
    """F[W_b] π_b per sample, shape (N, n) [N·m]."""
    measured_nm: np.ndarray
    """F[τ] per sample, shape (N, n) [N·m]."""
    time_s: np.ndarray
    """Time of each sample [s]."""


def identification_system(
    base: BaseParameters,
    model: pinocchio.Model,
    position_rad: np.ndarray,
    torque_nm: np.ndarray,
    cycle_s: float,
    cutoff_hz: float = CUTOFF_HZ,
    edge_s: float = EDGE_S,
    decimation: int = DECIMATION,
    slow_rad_s: float = SLOW_RAD_S,
) -> IdentificationSystem:
    """Filter, differentiate, build and filter W_b, trim and decimate one record.

    ``position_rad`` and ``torque_nm`` are (N, n) arrays sampled every ``cycle_s``.
    """
    position_rad = np.asarray(position_rad, dtype=float)
    torque_nm = np.asarray(torque_nm, dtype=float)
    if position_rad.shape != torque_nm.shape or position_rad.ndim != 2:
        raise ValueError(
            f"positions and torques must be (N, n) of one shape, got "
            f"{position_rad.shape} and {torque_nm.shape}"
        )
    samples, joints = position_rad.shape
    edge = round(edge_s / cycle_s)
    if samples <= 2 * edge + decimation:
        raise ValueError(f"a record of {samples} samples is too short for {edge_s} s edges")
    position, velocity, acceleration = velocity_and_acceleration(position_rad, cycle_s, cutoff_hz)
    stacked = base.stacked_base_regressor(model, position, velocity, acceleration)
    regressor = zero_phase_lowpass(stacked.reshape(samples, -1), cycle_s, cutoff_hz)
    keep = np.arange(edge, samples - edge, decimation)
    return IdentificationSystem(
        regressor=regressor[keep].reshape(len(keep), joints, -1),
        torque_nm=zero_phase_lowpass(torque_nm, cycle_s, cutoff_hz)[keep],
        used=np.abs(velocity[keep]) >= slow_rad_s,
        time_s=keep * cycle_s,
    )


def fit_base_parameters(system: IdentificationSystem) -> Fit:
    """π_b by least squares on the used rows."""
    matrix = system.regressor[system.used]
    values, *_ = np.linalg.lstsq(matrix, system.torque_nm[system.used], rcond=None)
    return Fit(values=values, condition_number=float(np.linalg.cond(matrix)), rows=len(matrix))


def validate(values: np.ndarray, system: IdentificationSystem) -> Validation:
    """Relative RMS torque error per joint of ``values`` on ``system``'s used rows."""
    predicted = system.regressor @ values
    error = np.where(system.used, predicted - system.torque_nm, 0.0)
    measured = np.where(system.used, system.torque_nm, 0.0)
    counts = np.maximum(system.used.sum(axis=0), 1)
    rms_error = np.sqrt((error**2).sum(axis=0) / counts)
    rms_measured = np.sqrt((measured**2).sum(axis=0) / counts)
    return Validation(
        torque_rms_rel=rms_error / np.maximum(rms_measured, 1e-12),
        predicted_nm=predicted,
        measured_nm=system.torque_nm,
        time_s=system.time_s,
    )


def relative_errors(estimated: np.ndarray, true: np.ndarray, floor: float = 1e-6) -> np.ndarray:
    """|estimated − true| / max(|true|, floor) per parameter (tests and reports only)."""
    true = np.asarray(true, dtype=float)
    return np.abs(np.asarray(estimated) - true) / np.maximum(np.abs(true), floor)
