"""hil.referee.plant_history over real zenoh sessions: a plant that is not known yet."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from contract.errors import RigTimeoutError
from contract.keys import Keys
from contract.session import SessionConfig, loopback_endpoint, open_session
from hil.launcher import free_base_port
from hil.referee.plant_history import PlantHistoryClient
from plant.history import encode_window

KEYS = Keys("history_test")


@pytest.fixture
def two_sessions():
    endpoint = loopback_endpoint(free_base_port(count=1))
    plant = open_session(SessionConfig(listen=(endpoint,)))
    referee = open_session(SessionConfig(connect=(endpoint,)))
    yield plant, referee
    referee.close()
    plant.close()


def rows(first: int, last: int) -> np.ndarray:
    cycles = np.arange(first, last + 1, dtype=float)[:, None]
    return np.hstack([cycles, np.zeros((len(cycles), 18))])


def test_a_plant_whose_queryable_comes_late_is_asked_again(two_sessions) -> None:
    plant, referee = two_sessions
    declared = []

    def answer(query) -> None:
        query.reply(query.key_expr, encode_window(rows(3, 9)))
        query.drop()

    # As after a run of a fraction of a second: the referee asks before it knows the
    # plant's queryable.
    timer = threading.Timer(
        0.5, lambda: declared.append(plant.declare_queryable(KEYS.plant_status, answer))
    )
    timer.start()
    try:
        window = PlantHistoryClient(referee, KEYS, timeout_s=10.0).window(3, 9)
    finally:
        timer.join()
    assert window[:, 0].tolist() == list(range(3, 10))
    assert declared


def test_no_plant_at_all_is_a_timeout_naming_the_cycles(two_sessions) -> None:
    _, referee = two_sessions
    with pytest.raises(RigTimeoutError, match=r"history of cycles 3\.\.9 within 0\.3 s"):
        PlantHistoryClient(referee, KEYS, timeout_s=0.3).window(3, 9)
