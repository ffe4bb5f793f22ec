"""Scores of a finished run: Cartesian tracking, and truth against the observers.

Inputs are the master's trace (:mod:`controller.run_trace`) and, when the plant can
provide it, the plant's ground truth of the same cycles (:mod:`plant.history`). The
truth is used here only, after the run, never by a control law.

The *true lumped disturbance* is what the observers of method.md estimate, at the
acceleration level and against the controller's own model: with the plant's true
q_c, q̇_c at the start of cycle c and τ̄_c the motor torque it applied over cycle c,

    d_c = (q̇_{c+1} − q̇_c) / T − f̂(q_c, q̇_c) − M̂(q_c)⁻¹ τ̄_c

where f̂ and M̂ come from the controller's model. It contains everything the model
lacks: friction it does not know, inertial errors, the payload, external pushes. The
finite difference over one cycle makes it the cycle's mean, as a discrete observer
sees it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from controller.model import DynamicsModel
from controller.run_trace import TraceArrays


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


def _rms(values: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(np.square(values), axis=0))


def true_disturbance(
    model: DynamicsModel, truth: np.ndarray, cycle_s: float, joint_count: int
) -> np.ndarray:
    """d_c of the module docstring for every truth row but the last [rad/s²]."""
    n = joint_count
    positions = truth[:, 1 : 1 + n]
    velocities = truth[:, 1 + n : 1 + 2 * n]
    applied = truth[1:, 1 + 2 * n :]  # row c+1 holds the torque applied over cycle c
    rows = []
    for c in range(len(truth) - 1):
        q, v = positions[c], velocities[c]
        mass = model.mass_matrix(q)
        acceleration = (velocities[c + 1] - v) / cycle_s
        rows.append(acceleration - model.drift(q, v) - np.linalg.solve(mass, applied[c]))
    return np.array(rows).reshape(-1, n)


def tracking_report(
    trace: TraceArrays,
    model: DynamicsModel,
    cycle_s: float,
    cartesian_position: Callable[[float], np.ndarray] | None = None,
    truth: np.ndarray | None = None,
) -> dict:
    """Cartesian errors, and the true errors and estimate errors when truth is given.

    ``truth`` holds the plant's rows (:mod:`plant.history`) of the trace's plant cycles
    and one more. Keys, all JSON-ready: ``mrmse_cart_mm`` (max over x, y, z of the RMS
    flange error from the encoders), ``rms_cart_mm``, and with truth
    ``mrmse_cart_true_mm``, ``rms_cart_true_mm``, ``mrmse_joint_true_deg``,
    ``velocity_estimate_rms_rad_s`` and ``disturbance_estimate_rms_rad_s2`` (per joint,
    None when the law reports no such estimate), ``true_disturbance_rms_rad_s2``.
    """
    if len(trace) == 0:
        return {"mrmse_cart_mm": None, "rms_cart_mm": None}
    desired = desired_flange_positions(trace, model, cartesian_position)
    measured = flange_positions(model, trace.measured_rad)
    rms_cart = _rms(measured - desired) * 1e3
    report: dict = {
        "mrmse_cart_mm": float(rms_cart.max()),
        "rms_cart_mm": rms_cart.tolist(),
    }
    if truth is None:
        return report
    n = trace.measured_rad.shape[1]
    first = int(trace.plant_cycles[0])
    rows = trace.plant_cycles - first
    true_positions = truth[rows, 1 : 1 + n]
    true_velocities = truth[rows, 1 + n : 1 + 2 * n]
    rms_true = _rms(flange_positions(model, true_positions) - desired) * 1e3
    rms_joint_true = np.degrees(_rms(true_positions - trace.reference_rad))
    disturbance = true_disturbance(model, truth, cycle_s, n)[rows]
    report.update(
        {
            "mrmse_cart_true_mm": float(rms_true.max()),
            "rms_cart_true_mm": rms_true.tolist(),
            "mrmse_joint_true_deg": float(rms_joint_true.max()),
            "true_disturbance_rms_rad_s2": _rms(disturbance).tolist(),
            "velocity_estimate_rms_rad_s": None,
            "disturbance_estimate_rms_rad_s2": None,
        }
    )
    if trace.velocity_estimate_rad_s is not None:
        report["velocity_estimate_rms_rad_s"] = _rms(
            trace.velocity_estimate_rad_s - true_velocities
        ).tolist()
    if trace.disturbance_estimate_rad_s2 is not None:
        report["disturbance_estimate_rms_rad_s2"] = _rms(
            trace.disturbance_estimate_rad_s2 - disturbance
        ).tolist()
    return report


def truth_window(trace: TraceArrays) -> tuple[int, int] | None:
    """The plant cycles :func:`tracking_report` needs: the trace's, and one more."""
    if len(trace) == 0:
        return None
    return int(trace.plant_cycles[0]), int(trace.plant_cycles[-1]) + 1
