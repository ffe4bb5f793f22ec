"""The baselines' velocity: backward difference of encoder positions (method.md §4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contract.errors import ConfigError
from controller.laws.velocity import BackwardDifference


def test_backward_difference() -> None:
    velocity = BackwardDifference()
    velocity.reset(np.zeros(6), 1e-3)
    np.testing.assert_array_equal(velocity.velocity_rad_s, np.zeros(6))
    np.testing.assert_array_equal(velocity.update(np.zeros(6)), np.zeros(6))
    q = np.arange(6) * 1e-3
    np.testing.assert_allclose(velocity.update(q), np.arange(6), rtol=1e-12)
    np.testing.assert_allclose(velocity.update(q), np.zeros(6))


def test_low_pass_filter_is_first_order_with_its_cutoff() -> None:
    cutoff_hz, cycle_s = 20.0, 1e-3
    velocity = BackwardDifference(cutoff_hz)
    velocity.reset(np.zeros(6), cycle_s)
    # A ramp of 1 rad/s: the filtered velocity approaches 1 with time constant
    # T_f = 1/(2π f_c); backward Euler gives 1 − (1 − α)^k, α = T / (T + T_f), which at
    # T_f / T = 8 lags the continuous 1 − exp(−t/T_f) by about 0.02.
    time_constant = 1.0 / (2 * math.pi * cutoff_hz)
    alpha = cycle_s / (cycle_s + time_constant)
    cycles = round(time_constant / cycle_s)
    for k in range(1, cycles + 1):
        value = velocity.update(np.full(6, k * cycle_s))
    assert value[0] == pytest.approx(1 - (1 - alpha) ** cycles, rel=1e-9)
    assert value[0] == pytest.approx(1 - math.exp(-cycles * cycle_s / time_constant), abs=0.03)


def test_reset_repeats() -> None:
    velocity = BackwardDifference(50.0)
    runs = []
    for _ in range(2):
        velocity.reset(np.ones(6), 1e-3)
        runs.append([velocity.update(np.ones(6) + 1e-4 * k**2) for k in range(20)])
    np.testing.assert_array_equal(runs[0], runs[1])


def test_bad_arguments() -> None:
    with pytest.raises(ConfigError, match=r"cutoff > 0 Hz or None, got -1"):
        BackwardDifference(-1.0)
    with pytest.raises(RuntimeError, match="before reset"):
        BackwardDifference().update(np.zeros(6))
    with pytest.raises(ConfigError, match="cycle > 0 s"):
        BackwardDifference().reset(np.zeros(6), 0.0)
