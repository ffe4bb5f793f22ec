"""The plant's ring buffer of true states, and its wire form."""

import numpy as np
import pytest

from plant.history import HistoryUnavailableError, StateHistory, decode_window, encode_window


def _fill(history: StateHistory, first: int, last: int) -> None:
    for cycle in range(first, last + 1):
        value = np.full(history.joint_count, float(cycle))
        history.record(cycle, value, -value, 2 * value)


def test_a_window_holds_the_recorded_rows_in_cycle_order():
    history = StateHistory(joint_count=2, capacity=8)
    _fill(history, 0, 5)
    rows = history.window(2, 4)
    assert rows[:, 0].tolist() == [2, 3, 4]
    assert rows[1].tolist() == [3, 3, 3, -3, -3, 6, 6]


def test_evicted_future_and_reversed_cycles_are_refused_with_the_reason():
    history = StateHistory(joint_count=1, capacity=4)
    _fill(history, 0, 9)
    with pytest.raises(HistoryUnavailableError, match="no longer"):
        history.window(4, 7)
    with pytest.raises(HistoryUnavailableError, match="has reached 9"):
        history.window(8, 10)
    with pytest.raises(HistoryUnavailableError, match="first ≤ last"):
        history.window(7, 6)
    with pytest.raises(HistoryUnavailableError, match="keeps 4"):
        history.window(0, 9)
    assert history.window(6, 9)[:, 0].tolist() == [6, 7, 8, 9]


def test_a_resync_back_in_time_overwrites_the_later_rows():
    history = StateHistory(joint_count=1, capacity=16)
    _fill(history, 0, 10)
    history.record(0, np.array([42.0]), np.zeros(1), np.zeros(1))
    with pytest.raises(HistoryUnavailableError, match="has reached 0"):
        history.window(0, 1)
    assert history.window(0, 0)[0, 1] == 42.0


def test_the_wire_form_round_trips_exactly_and_checks_its_shape():
    history = StateHistory(joint_count=6, capacity=32)
    rng = np.random.default_rng(0)
    for cycle in range(20):
        history.record(cycle, rng.normal(size=6), rng.normal(size=6), rng.normal(size=6))
    rows = history.window(3, 19)
    assert np.array_equal(decode_window(encode_window(rows), 6), rows)
    with pytest.raises(HistoryUnavailableError, match="shape"):
        decode_window(encode_window(rows), 5)
    with pytest.raises(HistoryUnavailableError, match=r"\.npy"):
        decode_window(b"not an array", 6)
