"""Experiment 2's scores: where the flange stopped, N times, around its target.

From the positions of the trace rows nearest to each stop time, the flange positions by
forward kinematics of the controller's model, then the paper's measure (the smallest
circle around the stops in the x–y plane) and ISO 9283's pose repeatability
(:mod:`controller.experiments.metrics`). The master scores its encoders' stops; the
referee the plant's true ones (suffix ``_true``), with the same function.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from controller.experiments.metrics import iso_pose_repeatability, smallest_enclosing_circle
from controller.experiments.tracking_scores import flange_positions
from controller.model.dynamics_model import DynamicsModel

STOP_TIME_TOLERANCE_S = 1e-9
"""A trace that ends this close before the last stop time still holds it [s]."""


def holds_every_stop(time_s: np.ndarray, stop_times_s: Sequence[float]) -> bool:
    """Whether a trace with these row times [s] reaches the last stop."""
    return len(time_s) > 0 and time_s[-1] >= max(stop_times_s) - STOP_TIME_TOLERANCE_S


def stop_scores(
    time_s: np.ndarray,
    positions_rad: np.ndarray,
    stop_times_s: Sequence[float],
    target_mm: np.ndarray,
    model: DynamicsModel,
    suffix: str = "",
) -> dict:
    """The stops [mm] and their spread, JSON-ready, with ``suffix`` in every key.

    ``positions_rad`` has one row per ``time_s`` [s]; each stop is the row nearest to its
    stop time; ``target_mm`` is where they should be [mm]. Keys: ``stops{suffix}_mm``,
    ``enclosing_circle_centre{suffix}_mm``, ``enclosing_circle_radius{suffix}_mm``,
    ``iso_rp{suffix}_mm``, ``mean_offset_from_target{suffix}_mm``.
    """
    indices = [int(np.argmin(np.abs(time_s - t))) for t in stop_times_s]
    stops = flange_positions(model, positions_rad[indices]) * 1e3
    centre, radius = smallest_enclosing_circle(stops[:, :2])
    return {
        f"stops{suffix}_mm": stops.tolist(),
        f"enclosing_circle_centre{suffix}_mm": [float(v) for v in centre],
        f"enclosing_circle_radius{suffix}_mm": float(radius),
        f"iso_rp{suffix}_mm": float(iso_pose_repeatability(stops)),
        f"mean_offset_from_target{suffix}_mm": float(
            np.linalg.norm(stops.mean(axis=0) - target_mm)
        ),
    }
