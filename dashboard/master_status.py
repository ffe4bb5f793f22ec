"""The master's status (law, case, model, mode, cycle time), as the master publishes it.

What does not change within a run is not in the telemetry; the master publishes it
once a second on :attr:`~contract.keys.Keys.master_status`
(``controller/master/status_publisher.py``). Subscribing, not asking, is what a
read-only dashboard may do on a secure rig; the callback only stores the latest.
"""

from __future__ import annotations

import json
import threading
import time

import zenoh

from contract.keys import Keys


class MasterStatusFeed:
    """Keeps the master's latest published status (a dict)."""

    def __init__(self, session: zenoh.Session, keys: Keys) -> None:
        self._lock = threading.Lock()
        self._latest: dict | None = None
        self._received_at: float | None = None
        self.dropped = 0
        """Status messages that were not a JSON object with ``ok``."""
        self._subscriber = session.declare_subscriber(keys.master_status, self._on_sample)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        try:
            status = json.loads(sample.payload.to_bytes())
        except (ValueError, UnicodeDecodeError):
            status = None
        if not (isinstance(status, dict) and status.get("ok")):
            self.dropped += 1
            return
        with self._lock:
            self._latest = status
            self._received_at = time.monotonic()

    def latest(self) -> tuple[dict | None, float | None]:
        """The latest status and its age [s] (None, None: the master never published)."""
        with self._lock:
            if self._received_at is None:
                return None, None
            return self._latest, time.monotonic() - self._received_at

    def close(self) -> None:
        self._subscriber.undeclare()
