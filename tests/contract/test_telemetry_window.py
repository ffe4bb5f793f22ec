"""The last second of telemetry: the recent share of short working counters and the
latest wake-up, over a sliding window that a new run restarts."""

from __future__ import annotations

import pytest

from contract.telemetry_window import TelemetryWindow
from contract.wire import MasterPhase, Telemetry

VECTOR = (0.0,) * 6


def message(cycle: int, wkc_errors: int, lateness_ns: int = 0) -> Telemetry:
    return Telemetry(
        cycle,
        cycle * 10**6,
        MasterPhase.RUNNING,
        6,
        6,
        wkc_errors,
        0,
        lateness_ns,
        100,
        VECTOR,
        VECTOR,
        VECTOR,
    )


def test_too_little_says_nothing():
    window = TelemetryWindow(cycle_s=1e-3)
    assert window.short_wkc_share() is None and window.worst_lateness_us() is None
    window.add(message(10, 0))
    assert window.short_wkc_share() is None and window.worst_lateness_us() == 0.0


def test_the_share_and_the_lateness_cover_the_last_second_only():
    window = TelemetryWindow(cycle_s=1e-3)
    # 2 s of messages every 10 cycles: 30 short cycles in the first second, 5 in the second.
    for cycle in range(0, 2001, 10):
        errors = min(cycle, 1000) * 30 // 1000 + max(0, cycle - 1000) * 5 // 1000
        window.add(message(cycle, errors, 900_000 if cycle == 500 else 20_000))
    assert window.short_wkc_share() == pytest.approx(5 / 1000)
    assert window.worst_lateness_us() == pytest.approx(20.0)  # the 900 µs one is older


def test_a_new_run_restarts_the_window():
    window = TelemetryWindow(cycle_s=1e-3)
    for cycle in range(0, 500, 10):
        window.add(message(cycle, cycle))
    window.add(message(20, 0))
    window.add(message(30, 1))
    assert window.short_wkc_share() == pytest.approx(0.1)
