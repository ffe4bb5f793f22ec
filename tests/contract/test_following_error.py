"""contract.following_error: the window, its options and its scenario keys."""

import pytest

from contract.errors import ConfigError
from contract.following_error import (
    DEFAULT_TIME_MS,
    DEFAULT_WINDOW,
    FollowingErrorWindow,
    parse_window,
    resolve_window,
)
from contract.scenario import case_from_table

CASE = {"curve": "figure_eight", "payload_kg": 0.0, "speed": 1.0, "loops": 1, "seed": 0}


@pytest.mark.parametrize(
    "widths", [(0.0,) * 6, (-1.0,) * 6, (10.0,) * 5, (float("nan"),) * 6, (float("inf"),) * 6]
)
def test_a_window_of_no_size_or_the_wrong_shape_is_refused(widths) -> None:
    with pytest.raises(ConfigError, match="expected 6 finite widths > 0"):
        FollowingErrorWindow(widths)


@pytest.mark.parametrize("time_ms", [-1.0, 1e6, float("nan")])
def test_a_time_out_out_of_range_is_refused(time_ms) -> None:
    with pytest.raises(ConfigError, match="following-error time"):
        FollowingErrorWindow(time_ms=time_ms)


def test_the_option_takes_one_width_six_or_off() -> None:
    assert parse_window("5").window_deg == (5.0,) * 6
    assert parse_window("10,10,8,8,5,5", 50).window_deg == (10.0, 10.0, 8.0, 8.0, 5.0, 5.0)
    assert parse_window("10,10,8,8,5,5", 50).time_ms == 50.0
    assert parse_window("off") is None and parse_window(" OFF ") is None
    with pytest.raises(ConfigError, match="expected a width"):
        parse_window("wide")
    with pytest.raises(ConfigError, match="expected 6 finite widths"):
        parse_window("10,10")
    with pytest.raises(ConfigError, match="expected 6 finite widths"):
        parse_window("0")


def test_the_command_line_wins_over_the_case_which_wins_over_the_default() -> None:
    assert resolve_window(None, None) == DEFAULT_WINDOW
    assert resolve_window(None, None, 4.0, 20.0) == FollowingErrorWindow((4.0,) * 6, 20.0)
    assert resolve_window("6", None, 4.0, 20.0) == FollowingErrorWindow((6.0,) * 6, 20.0)
    assert resolve_window("6", 30.0, 4.0, 20.0) == FollowingErrorWindow((6.0,) * 6, 30.0)
    assert resolve_window(None, None, "off") is None
    assert resolve_window(None, None, None, 20.0).window_deg == DEFAULT_WINDOW.window_deg


def test_a_scenario_file_sets_the_window_and_a_bad_one_is_refused_naming_the_key() -> None:
    case = case_from_table(
        {**CASE, "following_error_window_deg": [10, 10, 8, 8, 5, 5]}, "case.toml", "x"
    )
    assert case.following_error_window_deg == (10, 10, 8, 8, 5, 5)
    assert case_from_table({**CASE, "following_error_window_deg": "off"}, "c", "x")
    with pytest.raises(ConfigError, match=r"case\.toml: following_error_window_deg"):
        case_from_table({**CASE, "following_error_window_deg": -2}, "case.toml", "x")
    with pytest.raises(ConfigError, match="following-error time"):
        case_from_table({**CASE, "following_error_time_ms": "long"}, "case.toml", "x")


def test_the_default_is_documented_and_described() -> None:
    assert DEFAULT_WINDOW.time_ms == DEFAULT_TIME_MS
    assert DEFAULT_WINDOW.describe() == "±10° on every joint for 20 ms"
    assert parse_window("1,2,3,4,5,6").describe() == "±1/2/3/4/5/6° (J1…J6) for 20 ms"
