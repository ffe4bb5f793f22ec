"""How the arm came to rest after a stop, from the plant's true states.

Scored by the referee after the run, like the tracking
(:mod:`hil.referee.truth_scores`): from the cycle whose frame first commanded the stop
(shutdown at the end of a run, quick stop on a fault), how long until every joint's true
speed stayed below :data:`STANDSTILL_RAD_S`, how far each joint travelled meanwhile, and
the fastest any joint moved after the command.
"""

from __future__ import annotations

import numpy as np

STANDSTILL_RAD_S = 1e-3
"""A joint slower than this stands still [rad/s]."""


def stop_report(truth: np.ndarray, stop_cycle: int, cycle_s: float) -> dict:
    """The stop's figures from plant rows ``[c, q…, q̇…, τ…]`` (:mod:`plant.history`).

    Keys (JSON-ready): ``time_to_standstill_s`` (None if the rows end before the arm
    stands still), ``travel_deg`` (per joint, from the stop command to standstill or
    the last row), ``max_travel_deg``, ``peak_speed_after_stop_rad_s``.
    """
    joints = (truth.shape[1] - 1) // 3
    rows = truth[truth[:, 0] >= stop_cycle]
    if len(rows) == 0:
        return {
            "time_to_standstill_s": None,
            "travel_deg": None,
            "max_travel_deg": None,
            "peak_speed_after_stop_rad_s": None,
        }
    speeds = np.max(np.abs(rows[:, 1 + joints : 1 + 2 * joints]), axis=1)
    moving = np.flatnonzero(speeds >= STANDSTILL_RAD_S)
    still = 0 if len(moving) == 0 else int(moving[-1]) + 1
    at_rest = still < len(rows)
    end = still if at_rest else len(rows) - 1
    travel = np.degrees(np.abs(rows[end, 1 : 1 + joints] - rows[0, 1 : 1 + joints]))
    return {
        "time_to_standstill_s": (
            round(float(rows[still, 0] - stop_cycle) * cycle_s, 9) if at_rest else None
        ),
        "travel_deg": [float(v) for v in travel],
        "max_travel_deg": float(np.max(travel)),
        "peak_speed_after_stop_rad_s": float(np.max(speeds)),
    }
