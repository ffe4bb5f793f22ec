"""A one-line view of a running rig: from the master's telemetry, or, when a user's own
EtherCAT master drives the segment (``hil up --ethercat``), from the plant's state."""

from __future__ import annotations

import json
import math
import threading
import time
from collections import deque

import zenoh

from contract.errors import WireError
from contract.keys import Keys
from contract.telemetry_window import TelemetryWindow
from contract.wire import MasterPhase, PlantState, Telemetry

CLOCK_WINDOW_S = 3.0
"""How far back the status line's bus-to-wall-clock ratio looks [s]."""


class TelemetryMonitor:
    """Keeps the latest telemetry message; formats a status line."""

    def __init__(self, session: zenoh.Session, keys: Keys, cycle_s: float = 1e-3) -> None:
        self.latest: Telemetry | None = None
        self.dropped = 0
        self.window = TelemetryWindow(cycle_s)
        """The last second, for realtime runs."""
        self.cycle_s = cycle_s
        self._clock: deque[tuple[float, int]] = deque()
        """(wall time [s], cycle) of the telemetry of the last few seconds."""
        self.stop_reason: str | None = None
        """Why the latest run stopped in error (the master's error event), for the line;
        None while a run goes well."""
        self._lock = threading.Lock()
        self._subscriber = session.declare_subscriber(keys.telemetry, self._on_sample)
        self._events = session.declare_subscriber(keys.events, self._on_event)

    def _on_event(self, sample: zenoh.Sample) -> None:
        try:
            event = json.loads(sample.payload.to_bytes())
            kind, text = event["kind"], str(event["text"])
        except (ValueError, UnicodeDecodeError, TypeError, KeyError):
            self.dropped += 1
            return
        with self._lock:
            if kind == "error":
                self.stop_reason = text
            elif kind == "phase" and text == MasterPhase.BRINGING_UP.name:
                self.stop_reason = None

    def _on_sample(self, sample: zenoh.Sample) -> None:
        try:
            message = Telemetry.decode(sample.payload.to_bytes())
        except (WireError, ValueError):
            self.dropped += 1
            return
        now = time.monotonic()
        with self._lock:
            self.latest = message
            self.window.add(message)
            self._clock.append((now, message.cycle))
            while now - self._clock[0][0] > CLOCK_WINDOW_S:
                self._clock.popleft()

    def last_heard_s(self) -> float | None:
        """When the latest telemetry came (monotonic clock [s]); None before any: once
        the master's run is over, when it stopped cycling."""
        with self._lock:
            return self._clock[-1][0] if self._clock else None

    def clock_ratio(self) -> float | None:
        """Bus time over wall time in the last seconds (1: the arm moves at its true
        speed); None until there is a second of telemetry."""
        with self._lock:
            if len(self._clock) < 2:
                return None
            (first_s, first_cycle), (last_s, last_cycle) = self._clock[0], self._clock[-1]
        if last_s - first_s < 1.0 or last_cycle < first_cycle:
            return None
        return (last_cycle - first_cycle) * self.cycle_s / (last_s - first_s)

    def line(self) -> str:
        """``cycle … | t … s | PHASE | wkc errors … | missed … | max |e| …°``, and in
        realtime ``| last s: short wkc …% late ≤ … µs``."""
        with self._lock:
            message = self.latest
            share = self.window.short_wkc_share()
            late_us = self.window.worst_lateness_us()
            reason = self.stop_reason
        if message is None:
            return "waiting for the master's telemetry…"
        error = max(
            (abs(m - r) for m, r in zip(message.measured_rad, message.reference_rad, strict=True)),
            default=0.0,
        )
        line = (
            f"cycle {message.cycle:>8d} | t {message.time_ns / 1e9:7.2f} s | "
            f"{message.phase.name:<12s} | wkc errors {message.wkc_errors} | "
            f"missed {message.missed_cycles} | max |e| {math.degrees(error):6.3f}°"
        )
        if late_us:  # realtime: a lockstep master is never late
            recent = "—" if share is None else f"{100 * share:.1f} %"
            line += f" | last s: short wkc {recent}, late ≤ {late_us:.0f} µs"
        ratio = self.clock_ratio()
        if ratio is not None and message.phase is not MasterPhase.IDLE:
            line += f" | {ratio:.2f}× the clock"
        if reason is not None and message.phase is not MasterPhase.RUNNING:
            line += f" | stopped: {reason}"
        return line

    def close(self) -> None:
        self._subscriber.undeclare()
        self._events.undeclare()


class PlantMonitor:
    """Keeps the plant's latest state; formats a status line (no master of ours runs)."""

    def __init__(self, session: zenoh.Session, keys: Keys, cycle_s: float = 1e-3) -> None:
        self.latest: PlantState | None = None
        self.cycle_s = cycle_s
        self._lock = threading.Lock()
        self._subscriber = session.declare_subscriber(keys.plant_state, self._on_sample)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        try:
            state = PlantState.decode(sample.payload.to_bytes())
        except (WireError, ValueError):
            return
        with self._lock:
            self.latest = state

    def line(self) -> str:
        """``plant cycle … | t … s | q … °`` (the arm's true joint positions)."""
        with self._lock:
            state = self.latest
        if state is None:
            return "waiting for the plant's state…"
        positions = " ".join(f"{math.degrees(q):7.2f}" for q in state.positions_rad)
        return (
            f"plant cycle {state.cycle:>8d} | t {state.cycle * self.cycle_s:8.2f} s | "
            f"q [°] {positions}"
        )

    def close(self) -> None:
        self._subscriber.undeclare()
