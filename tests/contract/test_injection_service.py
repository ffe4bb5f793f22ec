"""The applying side of injection over a real zenoh session (one process): replies,
refusals counted, and announcements of the active faults only when they change."""

from __future__ import annotations

import json
import threading
import time
import uuid

import pytest

from contract.fault_request import PLANT
from contract.injection_service import InjectionService, parse_announcement
from contract.json_request import json_request
from contract.keys import Keys
from contract.process import DropCounter
from contract.session import SessionConfig, open_session

TIMEOUT_S = 5.0


@pytest.fixture
def session_and_keys():
    session = open_session(SessionConfig())
    yield session, Keys(f"t{uuid.uuid4().hex[:10]}")
    session.close()


class Target:
    """A stand-in for a drive's injected faults: a list the requests change."""

    def __init__(self) -> None:
        self.active: list[str] = []
        self.cycle = 41

    def apply(self, request):
        self.active = [] if request.fault == "clear" else [*self.active, request.describe()]
        return self.cycle, list(self.active)

    def describe(self) -> list[str]:
        return list(self.active)


def test_requests_are_answered_and_every_change_announced_once(session_and_keys):
    session, keys = session_and_keys
    target = Target()
    dropped = DropCounter("test")
    service = InjectionService(session, keys, 3, target.apply, target.describe, dropped)
    announcements: list[tuple[str, list[str]]] = []
    arrived = threading.Condition()

    def on_announcement(sample) -> None:
        with arrived:
            announcements.append(parse_announcement(json.loads(sample.payload.to_bytes())))
            arrived.notify_all()

    subscriber = session.declare_subscriber(keys.active_faults, on_announcement)

    def wait_for(count: int) -> None:
        with arrived:
            assert arrived.wait_for(lambda: len(announcements) >= count, TIMEOUT_S), announcements

    try:
        request = {"fault": "frame_loss", "probability": 0.2, "duration_s": 0.5}
        reply = json_request(session, keys.inject_slave(3), request, TIMEOUT_S)
        assert reply == {"ok": True, "fault": "frame_loss", "cycle": 41}
        wait_for(1)
        assert announcements[0] == ("slave 3", ["frame_loss probability=0.2 for 0.5 s"])

        # Nothing changed: nothing announced, however often the cycle loop asks.
        for _ in range(5):
            service.announce_if_changed(42)
        target.active = []  # the duration is over
        service.announce_if_changed(43)
        wait_for(2)
        time.sleep(0.2)
        assert announcements[1] == ("slave 3", []) and len(announcements) == 2
        assert not service.announced

        refused = json_request(session, keys.inject_slave(3), {"fault": "push"}, TIMEOUT_S)
        assert refused["ok"] is False and refused["error"].startswith("slave 3: ")
        wrong = json_request(
            session,
            keys.inject_slave(3),
            {"fault": "push", "torques_nm": [1, 0, 0, 0, 0, 0], "duration_s": 0.1},
            TIMEOUT_S,
        )
        assert wrong["ok"] is False and "send it to the plant" in wrong["error"]
        assert dropped["injection request"] == 2
        assert len(announcements) == 2  # a refusal changes nothing
    finally:
        subscriber.undeclare()
        service.close()


def test_the_plant_answers_on_its_own_key(session_and_keys):
    session, keys = session_and_keys
    target = Target()
    service = InjectionService(
        session, keys, PLANT, target.apply, target.describe, DropCounter("test")
    )
    try:
        reply = json_request(session, keys.inject_plant, {"fault": "clear"}, TIMEOUT_S)
        assert reply["ok"] and reply["fault"] == "clear"
    finally:
        service.close()


@pytest.mark.parametrize(
    "message",
    [[], {"target": 3, "active": []}, {"target": "plant"}, {"target": "plant", "active": [1]}],
)
def test_a_malformed_announcement_is_refused(message):
    with pytest.raises(ValueError, match="announcement"):
        parse_announcement(message)
