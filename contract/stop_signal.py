"""Stopping a process on SIGINT or SIGTERM: one flag that every blocking loop polls.

A process is asked to stop by its launcher's signal, by Ctrl-C, or by itself (the run
is over, a peer died). Whichever comes first wins, and a signal must never kill a
process instead of asking it to stop: not while it is still importing what it needs
(:func:`hold_stop_signals`, called first thing in each ``__main__``), and not after it
has done its work and only the interpreter's exit is left (:func:`ignore_stop_signals`).
A process that does not stop when asked is killed by its launcher, which first sends
:data:`STACKS_SIGNAL`: every thread's Python stack goes to the process's standard error
(its log), so that where it hung is known.
This module imports nothing heavy, so that it can be the first thing a process loads.
"""

from __future__ import annotations

import faulthandler
import signal
import threading
import time

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
"""The signals that ask a process to stop."""

STACKS_SIGNAL = signal.SIGUSR1
"""The signal on which a rig process writes every thread's Python stack to its stderr."""

_held: list[int] = []
"""Stop signals received before a :class:`StopSignal` was installed."""


def _hold(number, _frame) -> None:
    _held.append(number)


def hold_stop_signals() -> None:
    """Keep a stop signal that comes before the process's :class:`StopSignal` is installed.

    Called before a process's heavy imports (zenoh, pinocchio, PyBullet, viser: about a
    second): without it, a launcher that stops a rig still starting gets a
    KeyboardInterrupt traceback, a death by SIGTERM, or, where a library's bare
    ``except:`` swallowed the KeyboardInterrupt, a process that never stops (seen with
    the dashboard). :meth:`StopSignal.install` then sets itself at once.
    """
    for number in STOP_SIGNALS:
        signal.signal(number, _hold)
    faulthandler.register(STACKS_SIGNAL, all_threads=True)
    # A launcher starts its children with these blocked (hil.launcher): one sent before
    # this point is pending, and is delivered to the handler now.
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)


def ignore_stop_signals() -> None:
    """Ignore SIGINT and SIGTERM from now on (main thread only).

    For a process that has done its work: Python's exit puts the default handler back in
    place of a handler of its own, but leaves an ignored signal ignored, so a stop signal
    that crosses the process's own stop can no longer kill it on its way out.
    """
    for number in STOP_SIGNALS:
        signal.signal(number, signal.SIG_IGN)


class StopSignal:
    """Set by SIGINT or SIGTERM (or by code); every blocking loop polls it."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self.reason = ""
        self._wakers: list = []

    def add_waker(self, wake) -> None:
        """Call ``wake()`` when this is set: a loop blocked on a message (an
        :class:`~contract.inbox.Inbox`) must look at the stop at once. Called at once if
        already set."""
        self._wakers.append(wake)
        if self.is_set():
            wake()

    def install(self) -> None:
        """Route SIGINT and SIGTERM here (main thread only); a stop signal held since the
        process started (:func:`hold_stop_signals`) sets it at once."""
        for number in STOP_SIGNALS:
            signal.signal(number, self._on_signal)
        if _held:
            self.set(signal.Signals(_held[0]).name)

    def _on_signal(self, number, _frame) -> None:
        self.set(signal.Signals(number).name)

    def set(self, reason: str) -> None:
        """Ask the process to stop, saying why (the first reason wins)."""
        if not self.event.is_set():
            self.reason = reason
            self.event.set()
            # Every waker, even if one raises (an inbox ends its own wait that way when a
            # signal handler runs inside it); the first exception afterwards.
            raised: BaseException | None = None
            for wake in self._wakers:
                try:
                    wake()
                except BaseException as error:
                    raised = raised or error
            if raised is not None:
                raise raised

    def is_set(self) -> bool:
        return self.event.is_set()

    def wait(self, timeout: float | None = None) -> bool:
        return self.event.wait(timeout)


class LinkedStop(StopSignal):
    """A stop signal that is also set whenever ``parent`` is: one run of a process.

    Setting it stops the run only; the parent (SIGINT, SIGTERM) stops both.
    """

    POLL_S = 0.01
    """How often :meth:`wait` looks at the parent [s]."""

    def __init__(self, parent: StopSignal) -> None:
        super().__init__()
        self.parent = parent

    def is_set(self) -> bool:
        return self.event.is_set() or self.parent.is_set()

    def wait(self, timeout: float | None = None) -> bool:
        deadline = None if timeout is None else time.monotonic() + timeout
        while not self.is_set():
            left = (
                self.POLL_S if deadline is None else min(self.POLL_S, deadline - time.monotonic())
            )
            if left <= 0:
                break
            self.event.wait(left)
        return self.is_set()
