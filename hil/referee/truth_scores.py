"""A run's scores against the plant's ground truth: what no real master can know.

Inputs are the master's trace (:mod:`controller.master.run_trace`), the desired flange
path it scored itself against, and the plant's true states of the same cycles
(:mod:`plant.history`). The truth is used here only, after the run, never by a control
law nor by the master.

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

import numpy as np

from controller.experiments.tracking_scores import flange_positions, rms
from controller.master.run_trace import TraceArrays
from controller.model.dynamics_model import DynamicsModel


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


def truth_scores(
    trace: TraceArrays,
    model: DynamicsModel,
    desired_flange_m: np.ndarray,
    truth: np.ndarray,
    cycle_s: float,
) -> dict:
    """The true errors, and the errors of the law's estimates, JSON-ready.

    ``truth`` holds the plant's rows of the trace's plant cycles and one more
    (:func:`truth_window`). Keys: ``mrmse_cart_true_mm``, ``rms_cart_true_mm``,
    ``mrmse_joint_true_deg``, ``true_disturbance_rms_rad_s2``, and per joint
    ``velocity_estimate_rms_rad_s`` and ``disturbance_estimate_rms_rad_s2`` (None when
    the law reports no such estimate).
    """
    n = trace.measured_rad.shape[1]
    first = int(trace.plant_cycles[0])
    rows = trace.plant_cycles - first
    true_positions = truth[rows, 1 : 1 + n]
    true_velocities = truth[rows, 1 + n : 1 + 2 * n]
    rms_true = rms(flange_positions(model, true_positions) - desired_flange_m) * 1e3
    rms_joint_true = np.degrees(rms(true_positions - trace.reference_rad))
    disturbance = true_disturbance(model, truth, cycle_s, n)[rows]
    scores: dict = {
        "mrmse_cart_true_mm": float(rms_true.max()),
        "rms_cart_true_mm": rms_true.tolist(),
        "mrmse_joint_true_deg": float(rms_joint_true.max()),
        "true_disturbance_rms_rad_s2": rms(disturbance).tolist(),
        "velocity_estimate_rms_rad_s": None,
        "disturbance_estimate_rms_rad_s2": None,
    }
    if trace.velocity_estimate_rad_s is not None:
        scores["velocity_estimate_rms_rad_s"] = rms(
            trace.velocity_estimate_rad_s - true_velocities
        ).tolist()
    if trace.disturbance_estimate_rad_s2 is not None:
        scores["disturbance_estimate_rms_rad_s2"] = rms(
            trace.disturbance_estimate_rad_s2 - disturbance
        ).tolist()
    return scores


def truth_window(trace: TraceArrays) -> tuple[int, int] | None:
    """The plant cycles :func:`truth_scores` needs: the trace's, and one more."""
    if len(trace) == 0:
        return None
    return int(trace.plant_cycles[0]), int(trace.plant_cycles[-1]) + 1
