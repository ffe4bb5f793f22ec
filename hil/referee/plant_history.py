"""Asking a running plant for its true states of a window of cycles.

The plant keeps them in a ring buffer (:mod:`plant.history`) and answers ``history``
queries on its control queryable. Only the referee asks, after a run; nothing in the
control loop does.
"""

from __future__ import annotations

import json
import time

import numpy as np
import zenoh

from contract.arm import JOINT_COUNT
from contract.errors import RigTimeoutError
from contract.keys import Keys
from plant.history import HistoryUnavailableError, decode_window

HISTORY_CHUNK_CYCLES = 256
"""Cycles of plant history per query: 256 rows of 19 float64 are 39 KB, one batch."""

HISTORY_TIMEOUT_S = 10.0
"""How long the plant may take to answer one query after a run [s]."""

RETRY_PERIOD_S = 0.05
"""How soon a query that found no plant is asked again [s]."""


class PlantHistoryClient:
    """The plant's history over a zenoh session: ``window(first, last)`` like
    :meth:`plant.history.StateHistory.window`, raising HilError when it cannot."""

    def __init__(
        self, session: zenoh.Session, keys: Keys, timeout_s: float = HISTORY_TIMEOUT_S
    ) -> None:
        self.session = session
        self.keys = keys
        self.timeout_s = timeout_s

    def window(self, first: int, last: int) -> np.ndarray:
        """Rows ``[c, q…, q̇…, τ…]`` of cycles ``first``..``last``."""
        # zenoh's low-latency transport does not fragment: a reply must fit one batch
        # (64 KiB), so the window comes in chunks.
        chunks = []
        for start in range(first, last + 1, HISTORY_CHUNK_CYCLES):
            end = min(last, start + HISTORY_CHUNK_CYCLES - 1)
            chunks.append(self._chunk(start, end))
        return np.concatenate(chunks)

    def _chunk(self, first: int, last: int) -> np.ndarray:
        # A session opened moments before (a run of a second, or stopped at once) may
        # not know the plant's queryable yet: its query ends with no reply at all, and
        # is asked again until the time-out.
        deadline = time.monotonic() + self.timeout_s
        while True:
            replies = self.session.get(
                self.keys.plant_status,
                payload=json.dumps({"op": "history", "first": first, "last": last}),
                timeout=max(0.1, deadline - time.monotonic()),
            )
            for reply in replies:
                if reply.ok is None:
                    raise HistoryUnavailableError(
                        f"the plant refused the history: {reply.err.payload.to_string()}"
                    )
                return decode_window(reply.ok.payload.to_bytes(), JOINT_COUNT)
            if time.monotonic() >= deadline:
                break
            time.sleep(RETRY_PERIOD_S)
        raise RigTimeoutError(
            f"the plant did not send its history of cycles {first}..{last} within "
            f"{self.timeout_s} s"
        )
