"""Zero-phase filtering and differences: what passes, what is removed, how exact the
derivatives are, and what is refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controller.identification.excitation_design import random_excitation
from controller.identification.signal_processing import (
    central_difference,
    decimation_indices,
    minimum_filter_length,
    velocity_and_acceleration,
    zero_phase_lowpass,
)

CYCLE_S = 1e-3
ENCODER_QUANTUM_RAD = 5.9e-7
"""About one count of the joint encoders (17 bits per motor turn through the gears)."""


def _sine_fit(times: np.ndarray, signal: np.ndarray, frequency_hz: float) -> tuple[float, float]:
    """Amplitude and phase [rad] of the least-squares sine at ``frequency_hz``."""
    omega = 2 * math.pi * frequency_hz
    basis = np.column_stack([np.sin(omega * times), np.cos(omega * times)])
    (sine, cosine), *_ = np.linalg.lstsq(basis, signal, rcond=None)
    return math.hypot(sine, cosine), math.atan2(cosine, sine)


def test_a_sine_below_the_cutoff_passes_unchanged_and_without_lag() -> None:
    times = np.arange(0.0, 10.0, CYCLE_S)
    signal = 0.7 * np.sin(2 * math.pi * 1.0 * times + 0.3)
    filtered = zero_phase_lowpass(signal, CYCLE_S, cutoff_hz=10.0)
    inner = slice(500, -500)  # 5 / f_c from the ends
    amplitude, phase = _sine_fit(times[inner], filtered[inner], 1.0)
    assert abs(amplitude / 0.7 - 1.0) < 1e-3
    assert abs(phase - 0.3) < 1e-5
    assert np.max(np.abs(filtered - signal)[inner]) < 1e-3 * 0.7


def test_what_lies_above_the_cutoff_is_removed() -> None:
    times = np.arange(0.0, 10.0, CYCLE_S)
    tone = np.sin(2 * math.pi * 100.0 * times)
    # Gain (10 / 100)^8 = 1e-8 in steady state; the abrupt ends leak a little more.
    assert np.max(np.abs(zero_phase_lowpass(tone, CYCLE_S, 10.0))[1000:-1000]) < 1e-7
    noise = np.random.default_rng(0).standard_normal(len(times))
    filtered = zero_phase_lowpass(noise, CYCLE_S, 10.0)
    # White noise keeps the share of its power below f_c: √(10 / 500) ≈ 0.14 of its RMS.
    assert np.std(filtered) < 0.2 * np.std(noise)


def test_columns_are_filtered_independently_along_time() -> None:
    rng = np.random.default_rng(1)
    signals = rng.standard_normal((400, 3))
    together = zero_phase_lowpass(signals, CYCLE_S, 20.0)
    for column in range(3):
        np.testing.assert_allclose(
            together[:, column], zero_phase_lowpass(signals[:, column], CYCLE_S, 20.0)
        )


@pytest.mark.parametrize("cutoff_hz", [500.0, 600.0, 0.0, -1.0])
def test_a_cutoff_outside_zero_to_nyquist_is_refused(cutoff_hz: float) -> None:
    with pytest.raises(ValueError, match="Nyquist"):
        zero_phase_lowpass(np.zeros(1000), CYCLE_S, cutoff_hz)


def test_too_short_a_signal_is_refused() -> None:
    shortest = minimum_filter_length(4)
    zero_phase_lowpass(np.zeros(shortest), CYCLE_S, 10.0)
    with pytest.raises(ValueError, match="too short"):
        zero_phase_lowpass(np.zeros(shortest - 1), CYCLE_S, 10.0)
    with pytest.raises(ValueError, match="sample period"):
        zero_phase_lowpass(np.zeros(100), 0.0, 10.0)
    with pytest.raises(ValueError, match="order"):
        zero_phase_lowpass(np.zeros(100), CYCLE_S, 10.0, order=0)


def test_central_differences_of_a_quadratic_are_exact() -> None:
    times = np.arange(50) * CYCLE_S
    quadratic = 3.0 - 2.0 * times + 5.0 * times**2
    np.testing.assert_allclose(
        central_difference(quadratic, CYCLE_S), -2.0 + 10.0 * times, rtol=0, atol=1e-9
    )


def test_central_differences_are_second_order_inside() -> None:
    # For t³ the central difference is 3t² + h² exactly: the h² error of a second-order scheme.
    times = np.arange(50) * CYCLE_S
    derivative = central_difference(times**3, CYCLE_S)
    np.testing.assert_allclose(derivative[1:-1], 3 * times[1:-1] ** 2 + CYCLE_S**2, atol=1e-12)
    with pytest.raises(ValueError, match="3 samples"):
        central_difference(np.zeros(2), CYCLE_S)


def test_derivatives_of_a_quantised_sine() -> None:
    # 1 rad at 0.5 Hz (q̇ up to 3.1 rad/s, q̈ up to 9.9 rad/s²), encoder counts, 10 Hz cut-off.
    times = np.arange(0.0, 20.0, CYCLE_S)
    omega = 2 * math.pi * 0.5
    exact = np.sin(omega * times + 0.7)
    measured = np.round(exact / ENCODER_QUANTUM_RAD) * ENCODER_QUANTUM_RAD
    filtered, velocity, acceleration = velocity_and_acceleration(measured, CYCLE_S, 10.0)
    inner = slice(1000, -1000)  # the signal ends moving: leave 1 s (10 / f_c) at each end
    assert np.max(np.abs(filtered - exact)[inner]) < ENCODER_QUANTUM_RAD
    assert np.max(np.abs(velocity - omega * np.cos(omega * times + 0.7))[inner]) < 2e-5
    assert np.max(np.abs(acceleration + omega**2 * exact)[inner]) < 5e-4


def test_derivatives_of_a_quantised_excitation_right_to_its_ends() -> None:
    # An excitation starts and ends at rest: the whole record is usable.
    excitation = random_excitation(3)
    times = np.arange(-1.0, excitation.duration_s + 1.0, CYCLE_S)
    position, velocity, acceleration = excitation.sample_arrays(times)
    measured = np.round(position / ENCODER_QUANTUM_RAD) * ENCODER_QUANTUM_RAD
    _, estimated_velocity, estimated_acceleration = velocity_and_acceleration(
        measured, CYCLE_S, 10.0
    )
    assert np.max(np.abs(estimated_velocity - velocity)) < 5e-4
    # The jerk steps at the start and end of the motion: the filter rounds that corner.
    assert np.max(np.abs(estimated_acceleration - acceleration)) < 0.05
    moving = (times > 1.0) & (times < excitation.duration_s - 1.0)
    assert np.max(np.abs(estimated_velocity - velocity)[moving]) < 5e-5
    assert np.max(np.abs(estimated_acceleration - acceleration)[moving]) < 1e-3


def test_decimation_indices() -> None:
    np.testing.assert_array_equal(decimation_indices(10, 3), [0, 3, 6, 9])
    np.testing.assert_array_equal(decimation_indices(10, 3, edge_samples=2), [2, 5])
    assert len(decimation_indices(3, 1, edge_samples=2)) == 0
    with pytest.raises(ValueError, match="step"):
        decimation_indices(10, 0)
