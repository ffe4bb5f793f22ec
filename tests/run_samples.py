"""A run's trace and the plant's truth of it, made from the controller's own model, for
the tests of the master's scores and of the referee's."""

from __future__ import annotations

import numpy as np
import pinocchio

from controller.laws.law import Reference
from controller.master.run_trace import RunTrace, TraceArrays
from controller.model.dynamics_model import DynamicsModel

CYCLE_S = 1e-3


def model_truth(model: DynamicsModel, steps: int, torque, external=None) -> np.ndarray:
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


def trace_of(truth: np.ndarray, offset_rad=0.0, velocity_error=0.0) -> TraceArrays:
    """A trace whose encoders read the truth exactly, whose reference is the truth moved
    by ``offset_rad`` and whose velocity estimate is off by ``velocity_error``."""
    trace = RunTrace()
    for c in range(len(truth) - 1):
        q, v = truth[c, 1:7], truth[c, 7:13]
        reference = Reference(q + offset_rad, v, np.zeros(6))
        estimates = {"velocity_rad_s": v + velocity_error, "disturbance_rad_s2": np.zeros(6)}
        trace.append(int(truth[c, 0]), c * CYCLE_S, reference, q, np.zeros(6), estimates)
    return trace.arrays()
