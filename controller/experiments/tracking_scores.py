"""How well a run tracked, as the master sees it: from its encoders and its own reference.

The joint-space scores (MRMSE_J) are summed in the bus cycle itself
(:mod:`controller.master.bus_cycle`); these are the Cartesian ones, after the run, from the
trace (:mod:`controller.master.run_trace`): the flange position by forward kinematics of the
controller's model at the encoder positions, against the desired path. What the plant's
ground truth adds is the referee's (:mod:`hil.referee.truth_scores`), never the master's.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from controller.master.run_trace import TraceArrays
from controller.model.dynamics_model import DynamicsModel


def flange_positions(model: DynamicsModel, positions_rad: np.ndarray) -> np.ndarray:
    """Forward kinematics of every row [m], shape (N, 3)."""
    return np.array([model.flange_position(q) for q in positions_rad]).reshape(-1, 3)


def desired_flange_positions(
    trace: TraceArrays,
    model: DynamicsModel,
    cartesian_position: Callable[[float], np.ndarray] | None,
) -> np.ndarray:
    """The desired path [m]: the trajectory's own, or the forward kinematics of q_r."""
    if cartesian_position is not None:
        return np.array([cartesian_position(t) for t in trace.time_s]).reshape(-1, 3)
    return flange_positions(model, trace.reference_rad)


def rms(values: np.ndarray) -> np.ndarray:
    """Root mean square of each column (over axis 0)."""
    return np.sqrt(np.mean(np.square(values), axis=0))


def cartesian_scores(
    trace: TraceArrays, model: DynamicsModel, desired_flange_m: np.ndarray
) -> dict:
    """``mrmse_cart_mm`` (max over x, y, z of the RMS flange error from the encoders) and
    ``rms_cart_mm``, JSON-ready; both None for a run that never tracked."""
    if len(trace) == 0:
        return {"mrmse_cart_mm": None, "rms_cart_mm": None}
    measured = flange_positions(model, trace.measured_rad)
    rms_cart = rms(measured - desired_flange_m) * 1e3
    return {"mrmse_cart_mm": float(rms_cart.max()), "rms_cart_mm": rms_cart.tolist()}


def error_series(
    trace: TraceArrays, model: DynamicsModel, desired_flange_m: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Joint errors [deg] and flange errors [mm] per row, for figures."""
    joint = np.degrees(trace.measured_rad - trace.reference_rad)
    flange = (flange_positions(model, trace.measured_rad) - desired_flange_m) * 1e3
    return joint, flange
