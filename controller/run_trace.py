"""What happened in each tracked cycle of a run, kept for metrics and figures.

The master appends one row per cycle of the tracked part of a run (after any approach
move). Nothing in the control loop reads it back; reports and figures do, after the
run, together with the plant's ground truth of the same cycles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controller.law import Reference


@dataclass(frozen=True)
class TraceArrays:
    """A finished trace as arrays, one row per tracked cycle."""

    plant_cycles: np.ndarray
    """Plant cycle whose state the encoders latched for this row (int, shape (N,))."""
    time_s: np.ndarray
    """Time along the tracked trajectory [s], shape (N,)."""
    reference_rad: np.ndarray
    """q_r [rad], shape (N, n)."""
    reference_velocity_rad_s: np.ndarray
    """q̇_r [rad/s], shape (N, n)."""
    measured_rad: np.ndarray
    """Encoder positions [rad], shape (N, n)."""
    torque_nm: np.ndarray
    """Torques the law commanded in this cycle [N·m], shape (N, n)."""
    torque_actual_nm: np.ndarray
    """The drives' torque actual values (0x6077) in the same replies as the encoder
    positions: the torque acting from that Sync0 on, after clamping and the 1 ‰
    quantisation [N·m], shape (N, n)."""
    velocity_estimate_rad_s: np.ndarray | None
    """The law's velocity estimate [rad/s], shape (N, n), if it reports one."""
    disturbance_estimate_rad_s2: np.ndarray | None
    """The law's lumped-disturbance estimate d̂ [rad/s²], shape (N, n), if it has one."""

    def __len__(self) -> int:
        return len(self.time_s)


class RunTrace:
    """Grows by one row per tracked cycle."""

    def __init__(self) -> None:
        self._plant_cycles: list[int] = []
        self._time_s: list[float] = []
        self._reference: list[np.ndarray] = []
        self._reference_velocity: list[np.ndarray] = []
        self._measured: list[np.ndarray] = []
        self._torque: list[np.ndarray] = []
        self._torque_actual: list[np.ndarray] = []
        self._velocity_estimate: list[np.ndarray] = []
        self._disturbance_estimate: list[np.ndarray] = []

    def __len__(self) -> int:
        return len(self._time_s)

    def append(
        self,
        plant_cycle: int,
        time_s: float,
        reference: Reference,
        measured_rad: np.ndarray,
        torque_nm: np.ndarray,
        estimates: dict[str, np.ndarray] | None,
        torque_actual_nm: np.ndarray | None = None,
    ) -> None:
        """Record one cycle; ``estimates`` is what the law's ``estimates()`` returned."""
        self._plant_cycles.append(plant_cycle)
        self._time_s.append(time_s)
        self._reference.append(np.array(reference.position_rad, dtype=float))
        self._reference_velocity.append(np.array(reference.velocity_rad_s, dtype=float))
        self._measured.append(np.array(measured_rad, dtype=float))
        self._torque.append(np.array(torque_nm, dtype=float))
        self._torque_actual.append(
            np.full(len(self._torque[-1]), np.nan)
            if torque_actual_nm is None
            else np.array(torque_actual_nm, dtype=float)
        )
        estimates = estimates or {}
        for name, rows in (
            ("velocity_rad_s", self._velocity_estimate),
            ("disturbance_rad_s2", self._disturbance_estimate),
        ):
            if name in estimates:
                rows.append(np.array(estimates[name], dtype=float))

    def arrays(self) -> TraceArrays:
        """The trace so far as arrays (estimates only if every row has them)."""

        def stacked(rows: list[np.ndarray]) -> np.ndarray:
            # A run that never tracked (a failed bring-up) has no rows and no width.
            return np.array(rows, dtype=float).reshape(len(self), -1) if rows else np.zeros((0, 0))

        def optional(rows: list[np.ndarray]) -> np.ndarray | None:
            return stacked(rows) if rows and len(rows) == len(self) else None

        return TraceArrays(
            plant_cycles=np.array(self._plant_cycles, dtype=np.int64),
            time_s=np.array(self._time_s, dtype=float),
            reference_rad=stacked(self._reference),
            reference_velocity_rad_s=stacked(self._reference_velocity),
            measured_rad=stacked(self._measured),
            torque_nm=stacked(self._torque),
            torque_actual_nm=stacked(self._torque_actual),
            velocity_estimate_rad_s=optional(self._velocity_estimate),
            disturbance_estimate_rad_s2=optional(self._disturbance_estimate),
        )
