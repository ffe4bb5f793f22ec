"""What zenoh's callbacks hand to the writing thread: a bounded queue that counts drops.

A callback runs on zenoh's receive thread, the one that also serves every other key of
the session; if it waited on a disk write the publishers' links would back up. So a
callback only appends and returns; when the writer falls so far behind that the queue is
full, new messages are dropped and counted (the writer then records how many), never
silently lost and never blocking.
"""

from __future__ import annotations

import threading
from collections import Counter, deque
from dataclasses import dataclass
from typing import NamedTuple

DEFAULT_CAPACITY = 100_000
"""Messages held at most: about 7 s of the lockstep rig's traffic, some 15 MB."""


class Received(NamedTuple):
    """One message as a callback saw it (a named tuple: made on the receive thread, for
    every message, at a third of a frozen dataclass's cost)."""

    key: str
    """Its key expression."""
    payload: bytes
    """Its bytes."""
    receive_time_ns: int
    """When the callback ran [ns since the Unix epoch]."""


class TokenChange(NamedTuple):
    """A liveliness token appeared or disappeared."""

    key: str
    """The token's key expression."""
    alive: bool
    """True: it appeared; False: it disappeared (its process closed or died)."""
    receive_time_ns: int
    """When the callback ran [ns since the Unix epoch]."""


@dataclass(frozen=True)
class DropCount:
    """Messages the queue refused so far."""

    total: int
    by_key: dict[str, int]


class MessageQueue:
    """Bounded, many producers (callbacks), one consumer (the writer); never blocks.

    ``deque.append`` and ``popleft`` are atomic under the GIL, so the fast path takes
    no lock; only counting a drop does.
    """

    def __init__(self, capacity: int = DEFAULT_CAPACITY) -> None:
        if capacity < 1:
            raise ValueError(f"queue capacity must be at least 1, got {capacity}")
        self.capacity = capacity
        """Messages held at most (token changes are always taken)."""
        self._items: deque[Received | TokenChange] = deque()
        self._lock = threading.Lock()
        self._dropped = 0
        self._dropped_by_key: Counter[str] = Counter()

    def put(self, item: Received) -> bool:
        """Queue ``item``, or count it dropped if the queue is full; True if queued."""
        if len(self._items) >= self.capacity:
            with self._lock:
                self._dropped += 1
                self._dropped_by_key[item.key] += 1
            return False
        self._items.append(item)
        return True

    def put_token_change(self, change: TokenChange) -> None:
        """Queue a token change even when full: they are few, and one ends the recording."""
        self._items.append(change)

    def take(self, limit: int) -> list[Received | TokenChange]:
        """Up to ``limit`` items, oldest first; empty if there are none."""
        items: list[Received | TokenChange] = []
        pop = self._items.popleft
        try:
            for _ in range(limit):
                items.append(pop())
        except IndexError:
            pass
        return items

    def __len__(self) -> int:
        return len(self._items)

    def dropped(self) -> DropCount:
        """What was dropped so far."""
        with self._lock:
            return DropCount(self._dropped, dict(self._dropped_by_key))
