"""The drive's current loop (drive_emulator/current_loop.py): each term alone, measured."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contract.errors import ConfigError
from drive_emulator.current_loop import CurrentLoop, CurrentLoopConfig, lagged_cycle, ripple

CYCLE_S = 1e-3


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"bandwidth_hz": 5.0}, "bandwidth"),
        ({"torque_constant_error": 0.7}, "torque-constant"),
        ({"ripple_fraction": -0.1}, "ripple"),
        ({"ripple_periods_per_motor_revolution": 0}, "periods"),
    ],
)
def test_bad_values_are_refused(arguments, message) -> None:
    with pytest.raises(ConfigError, match=message):
        CurrentLoopConfig(**arguments)


@pytest.mark.parametrize("asked", [0.0, 1.25, -37.5, 1e-9])
def test_the_ideal_loop_passes_the_torque_through_bit_for_bit(asked) -> None:
    loop = CurrentLoop(CurrentLoopConfig(), CYCLE_S, 50.0)
    assert loop.config.ideal
    assert loop.torque(asked, 1.234, True) == asked
    assert loop.torque(asked, 1.234, False) == asked


def test_the_lag_over_a_cycle_is_the_mean_of_the_exponential() -> None:
    tau = 0.3e-3
    mean, end = lagged_cycle(2.0, 0.5, CYCLE_S, tau)
    t = np.linspace(0.0, CYCLE_S, 200_001)
    curve = 2.0 + (0.5 - 2.0) * np.exp(-t / tau)
    assert end == pytest.approx(curve[-1], rel=1e-12)
    assert mean == pytest.approx(np.trapezoid(curve, t) / CYCLE_S, rel=1e-6)


def test_the_bandwidth_measured_back_from_a_step() -> None:
    bandwidth = 20.0  # slow enough to see its time constant at a 1 ms cycle
    loop = CurrentLoop(CurrentLoopConfig(bandwidth_hz=bandwidth), CYCLE_S, 50.0)
    means = [loop.torque(1.0, 0.0, True) for _ in range(100)]
    # The cycle mean crosses 1 − 1/e half a cycle after the end torque does.
    crossing = next(n for n, value in enumerate(means) if value >= 1 - math.exp(-1))
    tau = 1.0 / (2 * math.pi * bandwidth)
    assert crossing * CYCLE_S == pytest.approx(tau, abs=CYCLE_S)
    assert means[-1] == pytest.approx(1.0, abs=1e-3)


def test_the_gain_error_scales_the_torque() -> None:
    loop = CurrentLoop(CurrentLoopConfig(torque_constant_error=-0.04), CYCLE_S, 50.0)
    assert loop.torque(10.0, 0.0, True) == pytest.approx(9.6)


def test_ripple_has_its_amplitude_and_period() -> None:
    angles = np.linspace(0.0, 2 * math.pi, 24_001)
    values = np.array([ripple(a, 1.5, 24) for a in angles])
    assert values.max() == pytest.approx(1.5, rel=1e-6)
    crossings = np.count_nonzero(np.diff(np.signbit(values)))
    assert crossings == pytest.approx(48, abs=1)  # two per period, 24 periods
    loop = CurrentLoop(CurrentLoopConfig(ripple_fraction=0.02), CYCLE_S, 50.0)
    quarter_period = 2 * math.pi / 24 / 4
    assert loop.torque(0.0, quarter_period, True) == pytest.approx(0.02 * 50.0)


def test_with_the_power_stage_off_there_is_no_torque_and_the_loop_starts_again() -> None:
    loop = CurrentLoop(CurrentLoopConfig(bandwidth_hz=50.0), CYCLE_S, 50.0)
    for _ in range(50):
        loop.torque(5.0, 0.0, True)
    assert loop.torque(5.0, 0.0, False) == 0.0
    first = loop.torque(5.0, 0.0, True)
    assert first == pytest.approx(lagged_cycle(5.0, 0.0, CYCLE_S, 1 / (2 * math.pi * 50.0))[0])
