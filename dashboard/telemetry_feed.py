"""The master's decimated telemetry as it arrives, held for the dashboard's refresh loop.

The zenoh callbacks only decode and store under a lock: they never wait for the GUI,
a browser or anything else, so the dashboard cannot slow the master's publisher down.
The refresh loop takes what has arrived at its own pace (:meth:`TelemetryFeed.take`).
"""

from __future__ import annotations

import json
import threading
import time
from collections import deque
from dataclasses import dataclass

import zenoh

from contract.errors import WireError
from contract.injection_service import parse_announcement
from contract.keys import Keys
from contract.process import DropCounter
from contract.wire import PlantState, SlaveTelemetry, Telemetry

PENDING_CAPACITY = 4000
"""Telemetry messages kept between two refreshes at most (40 s of a lockstep rig, 4 s at
1 kHz with every 10th cycle); if the refresh loop stalls, the oldest go first."""


@dataclass(frozen=True)
class FeedUpdate:
    """What arrived since the previous :meth:`TelemetryFeed.take`."""

    telemetry: tuple[Telemetry, ...]
    """New master telemetry messages, oldest first."""
    slaves: SlaveTelemetry | None
    """The latest slaves' states (None: none received yet)."""
    telemetry_age_s: float | None
    """Seconds since the latest master telemetry arrived (None: none yet)."""
    decode_errors: int
    """Messages refused so far because they did not decode."""
    faults: dict[str, list[str]]
    """The latest announced active injected faults, by target (``"slave 3"``, ``"plant"``)."""
    plant_positions_rad: tuple[float, ...] | None = None
    """The plant's latest true joint positions [rad], when the feed follows the plant
    (a user's own master drives the bus; None otherwise or before the first state)."""


class TelemetryFeed:
    """Subscribes to ``{prefix}/telemetry/master``, ``{prefix}/telemetry/slaves`` and
    the targets' announcements of their active faults, ``{prefix}/faults/**``."""

    def __init__(
        self,
        session: zenoh.Session,
        keys: Keys,
        capacity: int = PENDING_CAPACITY,
        plant: bool = False,
    ) -> None:
        """With ``plant``, also follow the plant's state (every cycle: only where no master
        of ours publishes telemetry, ``hil up --ethercat``)."""
        self.dropped = DropCounter("dashboard")
        """Refused messages by kind (logged at the 1st, 10th, 100th…)."""
        self._lock = threading.Lock()
        self._pending: deque[Telemetry] = deque(maxlen=capacity)
        self._slaves: SlaveTelemetry | None = None
        self._last_arrival: float | None = None
        self._faults: dict[str, list[str]] = {}
        self._plant_positions: tuple[float, ...] | None = None
        self._subscribers = [
            session.declare_subscriber(keys.telemetry, self._on_telemetry),
            session.declare_subscriber(keys.slave_telemetry, self._on_slaves),
            session.declare_subscriber(keys.active_faults, self._on_faults),
        ]
        if plant:
            self._subscribers.append(session.declare_subscriber(keys.plant_state, self._on_plant))

    def _on_telemetry(self, sample: zenoh.Sample) -> None:
        try:
            message = Telemetry.decode(sample.payload.to_bytes())
        except (WireError, ValueError) as error:
            with self._lock:
                self.dropped.drop("telemetry", error)
            return
        with self._lock:
            self._pending.append(message)
            self._last_arrival = time.monotonic()

    def _on_slaves(self, sample: zenoh.Sample) -> None:
        try:
            message = SlaveTelemetry.decode(sample.payload.to_bytes())
        except (WireError, ValueError) as error:
            with self._lock:
                self.dropped.drop("slave telemetry", error)
            return
        with self._lock:
            self._slaves = message

    def _on_faults(self, sample: zenoh.Sample) -> None:
        try:
            target, active = parse_announcement(json.loads(sample.payload.to_bytes()))
        except (ValueError, UnicodeDecodeError) as error:
            with self._lock:
                self.dropped.drop("fault announcement", error)
            return
        with self._lock:
            self._faults[target] = active

    def _on_plant(self, sample: zenoh.Sample) -> None:
        try:
            state = PlantState.decode(sample.payload.to_bytes())
        except (WireError, ValueError) as error:
            with self._lock:
                self.dropped.drop("plant state", error)
            return
        with self._lock:
            self._plant_positions = state.positions_rad

    def take(self) -> FeedUpdate:
        """The telemetry that arrived since the last call, and the latest slaves' states."""
        with self._lock:
            telemetry = tuple(self._pending)
            self._pending.clear()
            age = None if self._last_arrival is None else time.monotonic() - self._last_arrival
            return FeedUpdate(
                telemetry,
                self._slaves,
                age,
                sum(self.dropped.values()),
                dict(self._faults),
                self._plant_positions,
            )

    def close(self) -> None:
        for subscriber in self._subscribers:
            subscriber.undeclare()
