"""The master's status (law, case, model, mode, cycle time), asked for once a second.

What does not change within a run is not in the telemetry; the master answers it on
its command queryable (``{"op": "status"}``, see ``controller/master/process.py``). The query
runs on a thread of its own, with a timeout, so a master that is slow to answer or
absent never holds up the dashboard's refresh loop.
"""

from __future__ import annotations

import json
import threading
import time

import zenoh

from contract.keys import Keys

STATUS_PERIOD_S = 1.0
"""How often the master is asked [s]."""

STATUS_TIMEOUT_S = 0.5
"""How long one query waits for the master's answer [s]."""

STOP_TIMEOUT_S = 2.0
"""How long :meth:`MasterStatusPoller.stop` waits for the thread to end [s]."""


class MasterStatusPoller:
    """Keeps the master's latest status answer (a dict), refreshed every ``period_s``."""

    def __init__(
        self,
        session: zenoh.Session,
        keys: Keys,
        period_s: float = STATUS_PERIOD_S,
        timeout_s: float = STATUS_TIMEOUT_S,
    ) -> None:
        self._session = session
        self._key = keys.master_command
        self._period_s = period_s
        self._timeout_s = timeout_s
        self._lock = threading.Lock()
        self._latest: dict | None = None
        self._answered_at: float | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="master-status", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def _ask(self) -> dict | None:
        request = json.dumps({"op": "status"}).encode()
        for reply in self._session.get(self._key, payload=request, timeout=self._timeout_s):
            if reply.ok is None:
                continue
            try:
                answer = json.loads(reply.ok.payload.to_bytes())
            except (ValueError, UnicodeDecodeError):
                continue
            if isinstance(answer, dict) and answer.get("ok"):
                return answer
        return None

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                answer = self._ask()
            except zenoh.ZError:
                answer = None  # the session is closing
            if answer is not None:
                with self._lock:
                    self._latest = answer
                    self._answered_at = time.monotonic()
            self._stop.wait(self._period_s)

    def latest(self) -> tuple[dict | None, float | None]:
        """The latest answer and its age [s] (None, None: the master never answered)."""
        with self._lock:
            if self._answered_at is None:
                return None, None
            return self._latest, time.monotonic() - self._answered_at

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=STOP_TIMEOUT_S)
