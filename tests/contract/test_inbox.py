"""The inbox: a process's loop reads its messages itself, and can be woken or time out;
a wake-up stays in the session that made it."""

from __future__ import annotations

import os
import signal
import threading
import time

import pytest
import zenoh

from contract.inbox import ALARM_PERIOD_S, Inbox
from contract.session import SessionConfig, loopback_endpoint, open_session
from contract.stop_signal import StopSignal
from hil.launcher import free_base_port

KEY = "inbox_test/ecat/in$*/*"
WAKE = "inbox_test/ecat/in/wake"


@pytest.fixture
def two_sessions():
    endpoint = loopback_endpoint(free_base_port(count=1))
    near = open_session(SessionConfig(listen=(endpoint,)))
    far = open_session(SessionConfig(connect=(endpoint,)))
    yield near, far
    far.close()
    near.close()


@pytest.fixture
def inbox(two_sessions):
    """An inbox of the near session, closed after the test."""
    near, _ = two_sessions
    inbox = Inbox(near, KEY, wake_key=WAKE)
    yield inbox
    inbox.close()


def linked(far, inbox: Inbox) -> None:
    """Until a message of ``far``'s reaches ``inbox`` (the link is up), and that one read."""

    def probe() -> bool:
        far.put("inbox_test/ecat/in/1", b"probe")
        time.sleep(0.05)
        return inbox.take() is not None

    until(probe)


def until(predicate, timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


def test_messages_come_in_order_and_take_never_blocks(two_sessions):
    near, far = two_sessions
    inbox = Inbox(near, KEY, wake_key=WAKE)
    try:
        assert inbox.take() is None
        arrived = []
        deadline = time.monotonic() + 10
        while len(arrived) < 3 and time.monotonic() < deadline:
            if not arrived:  # until the link is up, nothing arrives: send again
                far.put("inbox_test/ecat/in/1", b"first")
                time.sleep(0.05)
            sample = inbox.take()
            if sample is not None:
                arrived.append(sample.payload.to_bytes())
                if len(arrived) == 1:
                    far.put("inbox_test/ecat/inputs/2", b"second")
                    far.put("inbox_test/ecat/in/3", b"third")
        assert arrived[-2:] == [b"second", b"third"]
    finally:
        inbox.close()


def test_a_wait_ends_when_woken_from_another_thread(inbox):
    threading.Timer(0.2, inbox.wake).start()
    started = time.monotonic()
    assert inbox.wait() is None
    assert 0.15 < time.monotonic() - started < 5.0


def test_a_wait_ends_at_its_timeout(inbox):
    started = time.monotonic()
    assert inbox.wait(0.1) is None
    took = time.monotonic() - started
    assert 0.1 <= took < 0.1 + 10 * ALARM_PERIOD_S + 1.0


def test_a_stop_wakes_the_loop(inbox):
    stop = StopSignal()
    stop.add_waker(inbox.wake)
    threading.Timer(0.2, stop.set, args=("test",)).start()
    assert inbox.wait() is None and stop.is_set()


def test_a_wake_up_stays_in_its_session(two_sessions):
    near, far = two_sessions
    inbox = Inbox(near, KEY, wake_key=WAKE)
    seen = far.declare_subscriber(KEY, zenoh.handlers.FifoChannel(16))
    try:
        linked(far, inbox)
        time.sleep(0.3)
        while inbox.take() is not None:
            pass
        while seen.handler.try_recv() is not None:
            pass
        inbox.wake()
        time.sleep(0.3)
        payloads = []
        while (sample := seen.handler.try_recv()) is not None:
            payloads.append(sample.payload.to_bytes())
        assert payloads == []
        # Taking skips the wake-up; waiting would have returned None for it.
        assert inbox.take() is None
    finally:
        seen.undeclare()
        inbox.close()


def test_waking_a_closed_inbox_is_harmless(two_sessions):
    near, _ = two_sessions
    inbox = Inbox(near, KEY, wake_key=WAKE)
    inbox.close()
    inbox.wake()


def test_a_stop_signal_ends_a_wait_of_the_main_thread(two_sessions):
    """The handler runs inside recv() (zenoh-python checks for signals every 100 ms)."""
    near, _ = two_sessions
    inbox = Inbox(near, KEY, wake_key=WAKE)
    stop = StopSignal()
    previous = signal.getsignal(signal.SIGINT)
    stop.install()
    stop.add_waker(inbox.wake)
    try:
        threading.Timer(0.3, os.kill, args=(os.getpid(), signal.SIGINT)).start()
        started = time.monotonic()
        assert inbox.wait() is None
        assert stop.reason == "SIGINT" and time.monotonic() - started < 5.0
    finally:
        signal.signal(signal.SIGINT, previous)
        inbox.close()


def test_waking_a_reader_that_is_busy_never_blocks_on_a_full_channel(two_sessions):
    near, far = two_sessions
    inbox = Inbox(near, KEY, wake_key=WAKE, capacity=4)
    try:
        linked(far, inbox)
        for _ in range(8):  # more than the channel holds: it is full
            far.put("inbox_test/ecat/in/1", b"x")
        time.sleep(0.3)
        done = threading.Event()
        threading.Thread(target=lambda: (inbox.wake(), done.set()), daemon=True).start()
        assert done.wait(2.0), "wake() blocked"
        inbox.wake()  # on the reader's own thread, too
        assert inbox.take() is not None  # the messages are still there
    finally:
        inbox.close()
