"""The latest values of a per-cycle figure, in bounded memory."""

import numpy as np
import pytest

from controller.master.recent_values import RecentValues


def test_it_keeps_the_latest_values_and_counts_them_all():
    values = RecentValues(capacity=4)
    assert len(values) == 0 and values.values().size == 0
    for value in range(10):
        values.append(value)
    assert len(values) == 4 and values.total == 10
    assert sorted(values.values().tolist()) == [6, 7, 8, 9]


def test_a_capacity_is_at_least_one():
    with pytest.raises(ValueError, match="capacity"):
        RecentValues(0)
    assert np.array_equal(RecentValues(1).values(), np.zeros(0, dtype=np.int64))
