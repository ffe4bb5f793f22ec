"""The master's status, published once a second for whoever watches the rig.

A display that only watches (a read-only dashboard, which a secure rig lets subscribe
and nothing else) cannot ask the master's command queryable; so the master puts the
answer to ``{"op": "status"}`` on :attr:`~contract.keys.Keys.master_status` from a
thread of its own, off the bus cycle.
"""

from __future__ import annotations

import json
import threading
from collections.abc import Callable

import zenoh

PERIOD_S = 1.0
"""How often the status is published [s]."""

STOP_TIMEOUT_S = 2.0
"""How long :meth:`StatusPublisher.close` waits for the thread to end [s]."""


class StatusPublisher:
    """Puts ``status()`` (a JSON-serialisable dict) on ``key`` every ``period_s``."""

    def __init__(
        self,
        session: zenoh.Session,
        key: str,
        status: Callable[[], dict],
        period_s: float = PERIOD_S,
    ) -> None:
        if not period_s > 0:
            raise ValueError(f"period must be positive, got {period_s} s")
        self._publisher = session.declare_publisher(key)
        self._status = status
        self._period_s = period_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="master-status", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            try:
                self._publisher.put(json.dumps(self._status()))
            except zenoh.ZError:
                return  # the session is closing
            if self._stop.wait(self._period_s):
                return

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=STOP_TIMEOUT_S)
        self._publisher.undeclare()
