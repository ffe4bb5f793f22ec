"""What happened in each tracked cycle of a run, kept for metrics and figures.

The master appends one row per cycle of the tracked part of a run (after any approach
move). Nothing in the control loop reads it back; reports and figures do, after the
run, together with the plant's ground truth of the same cycles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controller.laws.law import Reference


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
    reply_missing: np.ndarray | None = None
    """Per slave, whether its reply to the cycle this row measured was missing or short
    (its position is then its previous reply's), bool, shape (N, n); what a realtime
    run's wall clock did to the master (None: not recorded)."""
    sync0_offset_ns: np.ndarray | None = None
    """Per slave, its Sync0's offset from k·T as its latest reply says [ns], shape (N, n)."""
    missed_set_points: np.ndarray | None = None
    """Per slave, its count of set-points that came too late for their Sync0, as its
    latest reply says (wrapping at 65,536), shape (N, n)."""

    def __len__(self) -> int:
        return len(self.time_s)


DEFAULT_CAPACITY_CYCLES = 250_000
"""Cycles a trace keeps: the most recent 250 s at 1 kHz, inside the plant's history
(:data:`plant.history.DEFAULT_CAPACITY_CYCLES`) so that the truth of every kept row can
still be fetched. A run that goes on longer (``hil up`` runs until Ctrl-C) keeps its
last cycles and a bounded memory; its joint-space metrics still cover every cycle."""

_VECTOR_FIELDS = (
    "reference_rad",
    "reference_velocity_rad_s",
    "measured_rad",
    "torque_nm",
    "torque_actual_nm",
    "velocity_estimate_rad_s",
    "disturbance_estimate_rad_s2",
)


BUS_FIELDS = ("reply_missing", "sync0_offset_ns", "missed_set_points")
"""The fields of :class:`TraceArrays` that record the bus rather than the arm."""
_BUS_TYPES = (bool, np.int32, np.int32)


class RunTrace:
    """One row per tracked cycle, in arrays allocated once; the oldest rows give way."""

    def __init__(self, capacity: int = DEFAULT_CAPACITY_CYCLES) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be ≥ 1 cycle, got {capacity}")
        self.capacity = capacity
        self._count = 0
        """Rows appended so far (kept or not)."""
        self._plant_cycles = np.zeros(capacity, dtype=np.int64)
        self._time_s = np.zeros(capacity)
        self._vectors: dict[str, np.ndarray] = {}
        """Per field of :data:`_VECTOR_FIELDS`, a (capacity, n) array, made on first use."""
        self._estimate_rows = {"velocity_estimate_rad_s": 0, "disturbance_estimate_rad_s2": 0}
        self._bus: dict[str, np.ndarray] = {}
        """The bus's record per row (:class:`TraceArrays`' last three), made on first use."""
        self._bus_rows = 0

    def __len__(self) -> int:
        return min(self._count, self.capacity)

    def _store(self, name: str, row: int, values: np.ndarray) -> None:
        array = self._vectors.get(name)
        if array is None:
            # np.empty: pages are only touched by the rows a run actually writes.
            array = self._vectors[name] = np.empty((self.capacity, len(values)))
        array[row] = values

    def append(
        self,
        plant_cycle: int,
        time_s: float,
        reference: Reference,
        measured_rad: np.ndarray,
        torque_nm: np.ndarray,
        estimates: dict[str, np.ndarray] | None,
        torque_actual_nm: np.ndarray | None = None,
        bus: tuple[list, list, list] | None = None,
    ) -> None:
        """Record one cycle; ``estimates`` is what the law's ``estimates()`` returned,
        ``bus`` the slaves' reply-missing flags, Sync0 offsets [ns] and missed set-point
        counts (:class:`TraceArrays`)."""
        row = self._count % self.capacity
        self._count += 1
        self._plant_cycles[row] = plant_cycle
        self._time_s[row] = time_s
        self._store("reference_rad", row, reference.position_rad)
        self._store("reference_velocity_rad_s", row, reference.velocity_rad_s)
        self._store("measured_rad", row, measured_rad)
        self._store("torque_nm", row, torque_nm)
        self._store(
            "torque_actual_nm",
            row,
            np.full(len(torque_nm), np.nan) if torque_actual_nm is None else torque_actual_nm,
        )
        if bus is not None:
            for name, dtype, values in zip(BUS_FIELDS, _BUS_TYPES, bus, strict=True):
                array = self._bus.get(name)
                if array is None:
                    array = self._bus[name] = np.zeros((self.capacity, len(values)), dtype)
                array[row] = values
            self._bus_rows += 1
        estimates = estimates or {}
        for field_name, key in (
            ("velocity_estimate_rad_s", "velocity_rad_s"),
            ("disturbance_estimate_rad_s2", "disturbance_rad_s2"),
        ):
            if key in estimates:
                self._store(field_name, row, estimates[key])
                self._estimate_rows[field_name] += 1

    def arrays(self) -> TraceArrays:
        """The kept rows, oldest first, as arrays (estimates only if every row has them)."""
        kept = len(self)
        order = np.arange(self._count - kept, self._count) % self.capacity

        def rows(name: str) -> np.ndarray:
            # A run that never tracked (a failed bring-up) has no rows and no width.
            array = self._vectors.get(name)
            return array[order] if array is not None else np.zeros((0, 0))

        def optional(name: str) -> np.ndarray | None:
            complete = kept > 0 and self._estimate_rows[name] == self._count
            return rows(name) if complete else None

        complete_bus = kept > 0 and self._bus_rows == self._count
        return TraceArrays(
            plant_cycles=self._plant_cycles[order],
            time_s=self._time_s[order],
            **{name: rows(name) for name in _VECTOR_FIELDS[:5]},
            **{name: optional(name) for name in _VECTOR_FIELDS[5:]},
            **{name: self._bus[name][order] if complete_bus else None for name in BUS_FIELDS},
        )
