"""The queue between zenoh's callbacks and the writer: bounded, never blocking, drops counted."""

from __future__ import annotations

import threading

import pytest

from recorder.message_queue import MessageQueue, Received, TokenChange


def received(key: str, index: int = 0) -> Received:
    return Received(key, bytes([index % 256]), index)


def test_items_come_out_oldest_first_in_batches_of_at_most_the_limit():
    queue = MessageQueue(10)
    for index in range(5):
        assert queue.put(received("a", index))
    assert [item.receive_time_ns for item in queue.take(3)] == [0, 1, 2]
    assert [item.receive_time_ns for item in queue.take(10)] == [3, 4]
    assert queue.take(10) == []
    assert len(queue) == 0


def test_a_full_queue_drops_and_counts_by_key_instead_of_blocking():
    queue = MessageQueue(3)
    assert all(queue.put(received("a", i)) for i in range(3))
    assert not queue.put(received("a", 3))
    assert not queue.put(received("b", 4))
    dropped = queue.dropped()
    assert dropped.total == 2 and dropped.by_key == {"a": 1, "b": 1}
    assert len(queue) == 3
    queue.take(1)
    assert queue.put(received("a", 5))  # room again
    assert queue.dropped().total == 2


def test_token_changes_are_taken_even_when_full():
    queue = MessageQueue(1)
    queue.put(received("a"))
    queue.put_token_change(TokenChange("rig/master/alive", False, 9))
    items = queue.take(5)
    assert items[-1] == TokenChange("rig/master/alive", False, 9)
    assert queue.dropped().total == 0


def test_concurrent_producers_lose_nothing_that_was_accepted():
    queue = MessageQueue(1_000_000)
    per_thread = 20_000

    def produce(name: str) -> None:
        for index in range(per_thread):
            queue.put(received(name, index))

    threads = [threading.Thread(target=produce, args=(f"k{n}",)) for n in range(4)]
    taken: list = []
    for thread in threads:
        thread.start()
    while any(t.is_alive() for t in threads) or len(queue):
        taken += queue.take(1000)
    for thread in threads:
        thread.join(timeout=10)
    assert len(taken) == 4 * per_thread
    for name in ("k0", "k3"):
        assert [i.receive_time_ns for i in taken if i.key == name] == list(range(per_thread))


def test_capacity_must_be_positive():
    with pytest.raises(ValueError, match="at least 1"):
        MessageQueue(0)
