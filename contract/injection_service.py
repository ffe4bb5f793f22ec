"""The applying side of fault injection, shared by the drives and the plant.

A process that applies faults serves one :class:`InjectionService` per target: it
answers requests on ``{prefix}/inject/slave/{n}`` or ``{prefix}/inject/plant`` (decode,
check, apply, reply, log one line), counts and refuses bad ones, and announces the
target's active faults on ``{prefix}/faults/slave/{n}`` or ``{prefix}/faults/plant``
whenever they change (a request taken, a duration over), so that a display or a
recorder knows what acts without asking. An announcement is JSON::

    {"target": "slave 3", "cycle": 1234, "active": ["frame_loss probability=0.2 …"]}

It is sent from the cycle loop, off the bus: at most once per change, never per cycle.
"""

from __future__ import annotations

import json
import sys
import threading
from collections.abc import Callable

import zenoh

from contract.errors import FaultRequestError, HilError
from contract.fault_request import (
    FaultRequest,
    Target,
    accepted_reply,
    announcement_key,
    check_target,
    describe_target,
    parse_fault_request,
    refused_reply,
    target_key,
)
from contract.keys import Keys
from contract.process import DropCounter


class InjectionService:
    """Serves one target's injections; :meth:`announce_if_changed` from its cycle loop.

    ``apply(request)`` applies a parsed request under the process's own lock and returns
    the cycle it takes effect in (None: the first) and the active faults then; it may
    raise HilError (FaultRequestError) to refuse. ``active()`` lists the active faults;
    :meth:`announce_if_changed` calls it, from the cycle loop, with that lock held.
    """

    def __init__(
        self,
        session: zenoh.Session,
        keys: Keys,
        target: Target,
        apply: Callable[[FaultRequest], tuple[int | None, list[str]]],
        active: Callable[[], list[str]],
        dropped: DropCounter,
    ) -> None:
        self.target = target
        self._label = describe_target(target)
        self._apply = apply
        self._active = active
        self._dropped = dropped
        self._key = target_key(keys, target)
        self._lock = threading.Lock()
        self._announced: list[str] = []
        self._publisher = session.declare_publisher(announcement_key(keys, target))
        self._queryable = session.declare_queryable(self._key, self._on_query)

    def _on_query(self, query: zenoh.Query) -> None:
        try:
            if query.payload is None:
                raise FaultRequestError("an injection request needs a JSON payload")
            try:
                content = json.loads(query.payload.to_bytes())
            except ValueError as error:  # UnicodeDecodeError is one too
                raise FaultRequestError(f"an injection request must be JSON: {error}") from None
            request = parse_fault_request(content)
            check_target(request, self.target)
            cycle, active = self._apply(request)
            reply = accepted_reply(request, cycle)
            when = "at the first cycle" if cycle is None else f"at cycle {cycle}"
            print(f"{self._label}: inject {request.describe()} {when}", file=sys.stderr, flush=True)
            self._announce(active, cycle)
        except (HilError, ValueError, TypeError) as error:
            self._dropped.drop("injection request", error)
            reply = refused_reply(f"{self._label}: {error}")
        query.reply(self._key, json.dumps(reply))
        query.drop()

    @property
    def announced(self) -> bool:
        """Whether the last announcement listed any fault (so an end is still to come)."""
        return bool(self._announced)

    def announce_if_changed(self, cycle: int | None) -> None:
        """Publish the active faults if they differ from the last ones announced."""
        self._announce(self._active(), cycle)

    def _announce(self, active: list[str], cycle: int | None) -> None:
        with self._lock:
            if active == self._announced:
                return
            self._announced = active
        message = {"target": self._label, "cycle": cycle, "active": active}
        self._publisher.put(json.dumps(message))

    def close(self) -> None:
        self._queryable.undeclare()
        self._publisher.undeclare()


def parse_announcement(message: object) -> tuple[str, list[str]]:
    """The target and active faults of a decoded announcement (ValueError if malformed)."""
    if not isinstance(message, dict):
        raise ValueError(f"an announcement is a JSON object, got {type(message).__name__}")
    target, active = message.get("target"), message.get("active")
    if not isinstance(target, str) or not isinstance(active, list):
        raise ValueError(f"an announcement needs a target and a list of faults, got {message}")
    if not all(isinstance(text, str) for text in active):
        raise ValueError(f"an announcement's faults are texts, got {active}")
    return target, active
