"""The writing thread: everything queued reaches the file, drops become events, a stop
writes the footer, and a failing disk is reported instead of killing the thread silently."""

from __future__ import annotations

import io
import time

from hil.log import summarize
from recorder.log_writer import LogWriter
from recorder.message_queue import MessageQueue, Received, TokenChange
from recorder.writer_thread import WriterThread
from tests.recording_samples import CYCLE_S, PREFIX, key, new_writer, output_frame

STOP_TIMEOUT_S = 10.0


def test_what_is_queued_before_the_stop_is_written_and_the_file_finished(tmp_path):
    path = tmp_path / "run.mcap"
    writer, _ = new_writer(path)
    queue = MessageQueue(10_000)
    thread = WriterThread(queue, writer)
    thread.start()
    queue.put_token_change(TokenChange(key("master/alive"), True, 1))
    for cycle in range(3000):
        queue.put(Received(key("ecat/out"), output_frame(cycle), 10 + cycle))
    assert thread.stop("test over", STOP_TIMEOUT_S)
    assert thread.error is None
    assert thread.counts is not None and thread.counts.messages["ecat/out"] == 3000
    summary = summarize(path)
    assert summary.clean_end and summary.cycles == 3000 and summary.problems() == []
    assert summary.recording["stop_reason"] == "test over"


def test_a_file_being_written_is_readable_after_the_flush_period(tmp_path):
    path = tmp_path / "run.mcap"
    writer, _ = new_writer(path)
    queue = MessageQueue(10_000)
    thread = WriterThread(queue, writer)
    thread.start()
    try:
        for cycle in range(100):
            queue.put(Received(key("ecat/out"), output_frame(cycle), 10 + cycle))
        time.sleep(0.4)  # the flush period is 0.1 s
        summary = summarize(path)  # what a reader sees if the recorder is killed now
        assert not summary.clean_end and summary.last_cycle == 99
    finally:
        assert thread.stop("done", STOP_TIMEOUT_S)


def test_overflow_drops_are_recorded_as_an_event_before_the_footer(tmp_path):
    path = tmp_path / "run.mcap"
    writer, _ = new_writer(path)
    queue = MessageQueue(5)
    for cycle in range(8):  # three too many, before the thread even runs
        queue.put(Received(key("ecat/out"), output_frame(cycle), 10 + cycle))
    thread = WriterThread(queue, writer)
    thread.start()
    assert thread.stop("done", STOP_TIMEOUT_S)
    summary = summarize(path)
    assert summary.dropped == 3
    assert [e.kind for e in summary.events] == ["recorder_drop"]
    assert "3 message(s) dropped by the recorder" in summary.problems()


class FailingStream(io.BytesIO):
    def __init__(self) -> None:
        super().__init__()
        self.fail = False

    def write(self, data) -> int:
        if self.fail:
            raise OSError(28, "No space left on device")
        return super().write(data)


def test_a_write_error_is_kept_and_the_thread_ends():
    stream = FailingStream()
    writer = LogWriter(stream, PREFIX, CYCLE_S)
    queue = MessageQueue(100)
    thread = WriterThread(queue, writer)
    thread.start()
    stream.fail = True
    queue.put(Received(key("ecat/out"), output_frame(0), 1))
    deadline = time.monotonic() + STOP_TIMEOUT_S
    while thread.is_alive() and time.monotonic() < deadline:
        time.sleep(0.01)
    assert not thread.is_alive()
    assert isinstance(thread.error, OSError) and thread.counts is None
    assert thread.stop("done", STOP_TIMEOUT_S)
