"""The thread that empties the queue into the file, so that callbacks never wait on a disk.

It polls instead of being woken per message: a wake-up per message would cost every
callback a lock and a notify, and a recording need not be written within milliseconds.
It flushes at least every :data:`~recorder.log_writer.FLUSH_PERIOD_S`, records queue
drops (at most once a second while they go on), and on :meth:`WriterThread.stop`
writes what is left, the summary and the footer.
"""

from __future__ import annotations

import sys
import threading
import time

from recorder.log_writer import LogWriter, RecordingCounts
from recorder.message_queue import MessageQueue

BATCH = 1000
"""Items taken from the queue at a time."""

IDLE_WAIT_S = 0.01
"""How long the thread sleeps when the queue is empty [s]."""

DROP_REPORT_PERIOD_S = 1.0
"""While the queue overflows, one event per this period says how many were dropped [s]."""


class WriterThread:
    """Writes ``queue`` into ``writer`` until stopped; the only user of ``writer``."""

    def __init__(self, queue: MessageQueue, writer: LogWriter) -> None:
        self.queue = queue
        self.writer = writer
        self.counts: RecordingCounts | None = None
        """What was recorded, once the file is finished."""
        self.error: BaseException | None = None
        """Why writing failed (disk full, …), if it did; the file is then left as it is."""
        self._stop = threading.Event()
        self._stop_reason = ""
        self._thread = threading.Thread(target=self._run, name="recorder-writer", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def is_alive(self) -> bool:
        return self._thread.is_alive()

    def stop(self, reason: str, timeout_s: float) -> bool:
        """Write what is queued, then the summary and footer; True if done within ``timeout_s``."""
        self._stop_reason = reason
        self._stop.set()
        self._thread.join(timeout_s)
        return not self._thread.is_alive()

    def _run(self) -> None:
        try:
            self._write_until_stopped()
            self._report_drops()
            self.counts = self.writer.finish(self._stop_reason)
        except Exception as error:  # a thread dies silently otherwise: kept, and exit 1
            self.error = error
            print(f"recorder: writing failed: {error!r}", file=sys.stderr, flush=True)

    def _write_until_stopped(self) -> None:
        writer = self.writer
        last_drop_report = 0.0
        while True:
            items = self.queue.take(BATCH)
            for item in items:
                writer.write(item)
            now = time.monotonic()
            if now - last_drop_report >= DROP_REPORT_PERIOD_S:
                self._report_drops()
                last_drop_report = now
            writer.flush_if_due()
            if not items:
                if self._stop.is_set() and not len(self.queue):
                    return
                self._stop.wait(IDLE_WAIT_S)

    def _report_drops(self) -> None:
        self.writer.note_drops(self.queue.dropped(), time.time_ns())
