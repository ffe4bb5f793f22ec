"""The messages of a key expression, read by the process's own loop thread.

The cheapest way for a Python process to receive a zenoh message (``hil bench
--messaging``, docs/benchmark.md): a :class:`zenoh.handlers.FifoChannel` that the loop
thread reads itself, blocking in Rust with the GIL released. A callback subscriber costs
a Python thread of zenoh-python's and a hand-over to the loop on every message: measured
about 1.35× the round trips and 0.65× the CPU per message here.

``recv()`` has no timeout, and a loop must stop on Ctrl-C, notice a dead peer, and
resend a lockstep frame after a while. So an :class:`Inbox` can be woken: :meth:`wake`,
from any thread (a stop, a liveliness change), puts an empty message on the inbox's own
key that only this session sees (``Locality.SESSION_LOCAL``), and :meth:`wait` returns
None for it; a deadline is kept by the process's one :class:`Alarm` thread, which wakes
an inbox whose deadline has passed. Empty messages are never a message of the rig (every
message has a header), so a wake-up cannot be mistaken for one.
"""

from __future__ import annotations

import contextlib
import threading
import time

import zenoh

CAPACITY = 1024
"""Messages an inbox holds before zenoh's receiving thread waits for the loop (about a
second of cyclic traffic at 1 kHz; a loop that lags that far is stalled anyway)."""

ALARM_PERIOD_S = 0.01
"""How often the alarm thread looks at the inboxes' deadlines [s]: the resolution of a
timeout (:meth:`Inbox.wait`)."""


class Alarm:
    """One thread that wakes every inbox whose deadline has passed.

    Setting a deadline is two attribute writes, not a notification, so that a loop that
    waits once a cycle pays nothing for it; the thread looks every :data:`ALARM_PERIOD_S`.
    """

    def __init__(self) -> None:
        self._inboxes: list[Inbox] = []
        self._lock = threading.Lock()
        self._closed = threading.Event()
        self._thread: threading.Thread | None = None

    def watch(self, inbox: Inbox) -> None:
        with self._lock:
            self._inboxes.append(inbox)
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name="inbox-alarm", daemon=True)
                self._thread.start()

    def forget(self, inbox: Inbox) -> None:
        with self._lock:
            if inbox in self._inboxes:
                self._inboxes.remove(inbox)

    def _run(self) -> None:
        while not self._closed.wait(ALARM_PERIOD_S):
            now = time.monotonic()
            with self._lock:
                due = [i for i in self._inboxes if i.deadline is not None and now >= i.deadline]
            for inbox in due:
                inbox.wake()

    def close(self) -> None:
        self._closed.set()


ALARM = Alarm()
"""The process's alarm thread (started with the first inbox that is given a deadline)."""


class _WokenInside(BaseException):
    """A wake-up on the reader's own thread, raised inside its ``recv()`` to end it."""


class Inbox:
    """A FIFO of the samples on ``key_expr``, for one reader thread.

    ``wake_key`` must match ``key_expr`` (it is where the wake-ups go); it defaults to
    ``key_expr`` itself, which must then be a plain key. Like a condition variable's,
    a wake-up says only that something may have changed: a reader looks at what it
    waits for after every None, and waits again if need be.
    """

    def __init__(
        self,
        session: zenoh.Session,
        key_expr: str,
        wake_key: str | None = None,
        capacity: int = CAPACITY,
    ) -> None:
        self._subscriber = session.declare_subscriber(
            key_expr, zenoh.handlers.FifoChannel(capacity)
        )
        self._handler = self._subscriber.handler
        self._session = session
        self._wake_key = wake_key or key_expr
        self.deadline: float | None = None
        """When the wait in progress gives up (monotonic clock [s]), for the alarm."""
        self._closed = False
        self._lock = threading.RLock()
        """Guards the hand-over between the reader and a waker; re-entrant, because a
        signal handler may run on the reader's thread while it holds it."""
        self._receiving = False
        """The reader is about to block, or blocks, in ``recv()``."""
        self._in_recv = False
        """The reader's thread is inside the ``recv()`` call itself."""
        self._reader = 0
        """The reader's thread."""
        self._woken = False
        """A wake-up came while the reader was not waiting."""
        ALARM.watch(self)

    def take(self) -> zenoh.Sample | None:
        """The next message if one is here (never blocks); wake-ups are skipped."""
        while True:
            sample = self._handler.try_recv()
            if sample is None or len(sample.payload) > 0:
                return sample

    def wait(self, timeout_s: float | None = None) -> zenoh.Sample | None:
        """The next message, or None when woken (:meth:`wake`) or after ``timeout_s`` [s]
        (to the alarm's resolution, :data:`ALARM_PERIOD_S`)."""
        sample = self._handler.try_recv()
        if sample is not None:
            return sample if len(sample.payload) > 0 else None
        self.deadline = None if timeout_s is None else time.monotonic() + timeout_s
        try:
            with self._lock:
                if self._woken:
                    self._woken = False
                    return None
                self._receiving = True
                self._reader = threading.get_ident()
            self._in_recv = True
            try:
                sample = self._handler.recv()
            finally:
                self._in_recv = False
        except _WokenInside:
            return None
        finally:
            with self._lock:
                self._receiving = False
            self.deadline = None
        return sample if len(sample.payload) > 0 else None

    def wake(self) -> None:
        """End the wait in progress, or the next one (any thread).

        A reader blocked in ``recv()`` is sent an empty message; one that is not waiting
        finds a flag before it waits (a put to a full channel would block, and the caller
        may be the reader itself with a full channel that only it empties). Called by a
        signal handler inside the reader's own ``recv()`` (zenoh-python runs them there
        every 100 ms), it ends the wait by raising there.
        """
        with self._lock:
            if self._closed:
                return
            if not self._receiving:
                self._woken = True
                return
            if self._in_recv and threading.get_ident() == self._reader:
                raise _WokenInside
        # Outside the lock: the reader takes it on its way out of recv(). A wake-up that
        # comes after it left stays in the channel and ends its next wait early, which a
        # reader takes as it takes any wake-up. Put by the session, not by a publisher of
        # the inbox's: wake-ups come from any thread, and a publisher undeclared by one
        # while another puts on it raises. A closing session refuses the put.
        with contextlib.suppress(zenoh.ZError):
            self._session.put(self._wake_key, b"", allowed_destination=zenoh.Locality.SESSION_LOCAL)

    def close(self) -> None:
        """Stop receiving (the loop must not wait any more)."""
        self._closed = True
        ALARM.forget(self)
        self._subscriber.undeclare()
