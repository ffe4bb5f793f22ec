"""The master's bus over zenoh (controller/master/zenoh_bus.py): the first frame of a
slot stands; a repeat is a drive answering a resent frame, another frame is counted."""

from __future__ import annotations

import time

import pytest

from contract.keys import Keys
from contract.session import SessionConfig, loopback_endpoint, open_session
from contract.wire import InputFrame
from controller.master.zenoh_bus import ZenohBus
from hil.launcher import free_base_port

KEYS = Keys("bus_test")


@pytest.fixture
def bus_and_drive():
    endpoint = loopback_endpoint(free_base_port(count=1))
    master = open_session(SessionConfig(listen=(endpoint,)))
    drive = open_session(SessionConfig(connect=(endpoint,)))
    bus = ZenohBus(master, KEYS, slave_count=2)
    time.sleep(0.5)  # the drive's session has seen the bus's subscription
    yield bus, drive
    drive.close()
    master.close()


def frame(slave: int, position_counts: int, cycle: int = 5) -> InputFrame:
    return InputFrame(cycle, slave, 8, 0, 0x27, 10, position_counts, 0, 0, 0, 3, 0, 0)


def receive(bus: ZenohBus, cycle: int, expected: int) -> dict[int, InputFrame]:
    """The replies of ``cycle`` once ``expected`` messages were taken (realtime read)."""
    deadline = time.monotonic() + 5.0
    while bus.reply_statistics().taken < expected:
        assert time.monotonic() < deadline, "the messages did not come"
        bus._take_arrived()
        time.sleep(0.01)
    return bus.receive(cycle, deadline=0.0)


def test_a_repeated_frame_is_no_fault_and_another_one_is_counted(bus_and_drive) -> None:
    bus, drive = bus_and_drive
    first, forged = frame(1, 1000), frame(1, -5000)
    for message in (first, first, forged, frame(2, 7)):
        drive.put(KEYS.input_frame(message.slave), message.encode())
    replies = receive(bus, 5, expected=4)
    assert replies == {1: first, 2: frame(2, 7)}
    assert bus.dropped == {"second input frame": 1}
