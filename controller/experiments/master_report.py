"""What the master reports of a run by itself, from what a real master knows.

The master's result (:meth:`controller.master.bus_cycle.Master.result`: phases,
counters, the joint-space tracking error summed in the cycle) gains the experiment's
facts (case, payload, faults), the Cartesian scores from the encoders
(:mod:`controller.experiments.tracking_scores`) and, for the repeatability test, the
encoders' stops (:mod:`controller.experiments.repeatability`). Scoring against the plant's
truth is the referee's (:mod:`hil.referee`).
"""

from __future__ import annotations

import numpy as np

from controller.experiments.repeatability import holds_every_stop, stop_scores
from controller.experiments.run_record import RunRecord
from controller.experiments.spec import Prepared
from controller.experiments.tracking_scores import cartesian_scores, desired_flange_positions
from controller.master.run_trace import TraceArrays
from controller.model.dynamics_model import DynamicsModel


def master_report(
    result: dict, trace: TraceArrays, prepared: Prepared, model: DynamicsModel
) -> RunRecord:
    """The run's record: the master's result with the scores above, and its trace."""
    result = {**result, **prepared.extras}
    # The Cartesian scores cover the trace, which keeps the latest cycles only.
    result["trace_cycles"] = len(trace)
    cartesian = getattr(prepared.trajectory, "cartesian_position", None)
    desired = desired_flange_positions(trace, model, cartesian)
    result.update(cartesian_scores(trace, model, desired))
    stop_times = None
    if prepared.extras.get("repeatability_stops"):
        trajectory = prepared.trajectory
        stop_times = tuple(float(t) for t in trajectory.stop_times_s)
        if holds_every_stop(trace.time_s, stop_times):
            target_mm = np.asarray(trajectory.target_position_m, dtype=float) * 1e3
            result["target_mm"] = target_mm.tolist()
            result.update(
                stop_scores(trace.time_s, trace.measured_rad, stop_times, target_mm, model)
            )
        else:
            result["repeatability_error"] = "the run ended before its last stop"
    return RunRecord(result, trace, desired, stop_times)
