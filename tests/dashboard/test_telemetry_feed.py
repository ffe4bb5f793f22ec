"""The telemetry feed over a real zenoh session (one process, no network): messages are
kept until taken, bad ones are counted and dropped, and the queue is bounded."""

from __future__ import annotations

import json
import time
import uuid

import pytest

from contract.keys import Keys
from contract.session import SessionConfig, open_session
from contract.wire import MasterPhase, SlaveStatus, SlaveTelemetry, Telemetry
from dashboard.telemetry_feed import TelemetryFeed

DELIVERY_TIMEOUT_S = 5.0
"""How long a local publication may take to reach the subscriber [s]."""


def telemetry(cycle: int) -> Telemetry:
    vector = (0.25,) * 6
    return Telemetry(cycle, 0, MasterPhase.RUNNING, 18, 18, 0, 0, 0, 0, vector, vector, vector)


@pytest.fixture
def rig_keys_and_session():
    session = open_session(SessionConfig())
    keys = Keys(f"t{uuid.uuid4().hex[:10]}")
    yield keys, session
    session.close()


def wait_until(predicate, what: str):
    deadline = time.monotonic() + DELIVERY_TIMEOUT_S
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.01)
    raise AssertionError(f"timed out waiting for {what}")


def test_messages_are_kept_in_order_until_taken(rig_keys_and_session) -> None:
    keys, session = rig_keys_and_session
    feed = TelemetryFeed(session, keys)
    try:
        for cycle in (10, 20, 30):
            session.put(keys.telemetry, telemetry(cycle).encode())
        slaves = SlaveTelemetry(30, (SlaveStatus(1, 8, 0, 0x1237, 0, 5, 0, 0),))
        session.put(keys.slave_telemetry, slaves.encode())
        taken: list[Telemetry] = []

        def all_arrived():
            update = feed.take()
            taken.extend(update.telemetry)
            return update if len(taken) == 3 and update.slaves is not None else None

        update = wait_until(all_arrived, "three telemetry messages and the slaves")
        assert [m.cycle for m in taken] == [10, 20, 30]
        assert update.slaves == slaves
        assert update.telemetry_age_s is not None and update.telemetry_age_s < 5
        assert feed.take().telemetry == ()  # taken once
    finally:
        feed.close()


def test_messages_that_do_not_decode_are_counted_and_dropped(rig_keys_and_session) -> None:
    keys, session = rig_keys_and_session
    feed = TelemetryFeed(session, keys)
    try:
        session.put(keys.telemetry, b"HX\x01\x07 not telemetry")
        session.put(keys.slave_telemetry, telemetry(5).encode())  # the wrong type
        session.put(keys.telemetry, telemetry(40).encode())
        update = wait_until(
            lambda: (u := feed.take()).decode_errors == 2 and u, "two refused messages"
        )
        assert feed.dropped == {"telemetry": 1, "slave telemetry": 1}
        assert update.slaves is None
    finally:
        feed.close()


def test_a_refresh_loop_that_stalls_keeps_only_the_newest(rig_keys_and_session) -> None:
    keys, session = rig_keys_and_session
    feed = TelemetryFeed(session, keys, capacity=5)
    try:
        for cycle in range(0, 200, 10):
            session.put(keys.telemetry, telemetry(cycle).encode())
        wait_until(lambda: feed._pending and feed._pending[-1].cycle == 190, "the last message")
        assert [m.cycle for m in feed.take().telemetry] == [150, 160, 170, 180, 190]
    finally:
        feed.close()


def test_fault_announcements_are_kept_by_target_and_bad_ones_dropped(rig_keys_and_session):
    keys, session = rig_keys_and_session
    feed = TelemetryFeed(session, keys)
    try:
        active = ["frame_loss probability=0.2 for 0.5 s"]
        session.put(
            keys.active_faults_slave(3),
            json.dumps({"target": "slave 3", "cycle": 7, "active": active}),
        )
        session.put(keys.active_faults_plant, b"not json")
        session.put(keys.active_faults_plant, json.dumps({"target": "plant", "active": "push"}))

        def announced():
            update = feed.take()
            return update if update.faults and update.decode_errors == 2 else None

        update = wait_until(announced, "the announcement and two refusals")
        assert update.faults == {"slave 3": active}
        session.put(keys.active_faults_slave(3), json.dumps({"target": "slave 3", "active": []}))
        wait_until(lambda: feed.take().faults == {"slave 3": []}, "the fault's end")
    finally:
        feed.close()
