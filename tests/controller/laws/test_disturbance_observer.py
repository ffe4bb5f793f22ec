"""The disturbance observer of RIDC and DSTC (method.md §4, §6a).

A known plant, q̈ = M⁻¹ τ + f + d, sampled exactly every T with the torque held over
each cycle and one cycle of transport delay, so that the only approximation left is
the observer's own explicit Euler step.
"""

from __future__ import annotations

import numpy as np
import pytest

from controller.laws.disturbance_observer import DisturbanceObserver

CYCLE_S = 1e-3
GAIN_PER_S = 35.0  # the paper's Ld
MASS = np.diag([4.0, 2.0, 1.0, 0.5, 0.2, 0.05])
DRIFT = np.array([0.3, -0.2, 0.1, 0.0, -0.5, 1.0])  # a known constant f [rad/s²]
DISTURBANCE = np.array([2.0, -1.0, 0.5, 3.0, -4.0, 10.0])  # the constant d [rad/s²]

EULER_RELATIVE_TOLERANCE = 0.06
"""(1 − Ld T)^(t/T) against exp(−Ld t) at t ≤ 3/Ld: the Euler step shortens the time
constant by a factor ln(1 − Ld T)/(−Ld T) = 1.018, 5.3 % at t = 3/Ld."""


def _run(cycles: int, feed_fresh_command: bool = False) -> np.ndarray:
    """d − d̂ per cycle for a sinusoidal torque (rows: cycles)."""
    observer = DisturbanceObserver(np.full(6, GAIN_PER_S))
    velocity = np.zeros(6)
    observer.reset(velocity)
    acting = np.zeros(6)  # the torque over the current cycle
    errors = []
    for k in range(cycles):
        command = 20.0 * np.sin(2 * np.pi * 2.0 * k * CYCLE_S) * np.ones(6)
        fed = command if feed_fresh_command else acting
        estimate = observer.update(velocity, fed, MASS, DRIFT, CYCLE_S)
        errors.append(DISTURBANCE - estimate)
        acceleration = np.linalg.solve(MASS, acting) + DRIFT + DISTURBANCE
        velocity = velocity + CYCLE_S * acceleration  # exact for a torque held over the cycle
        acting = command  # one cycle of transport delay
    return np.array(errors)


def test_error_decays_as_its_gain_implies() -> None:
    errors = _run(400)
    # The discrete decay is exactly geometric, whatever the torque: the input cancels.
    for k in (1, 10, 100, 399):
        np.testing.assert_allclose(errors[k], DISTURBANCE * (1 - GAIN_PER_S * CYCLE_S) ** k)
    # Against the continuous exp(−Ld t) at t = 1/Ld, 2/Ld, 3/Ld.
    for multiple in (1, 2, 3):
        k = round(multiple / GAIN_PER_S / CYCLE_S)
        expected = DISTURBANCE * np.exp(-GAIN_PER_S * k * CYCLE_S)
        np.testing.assert_allclose(errors[k], expected, rtol=EULER_RELATIVE_TOLERANCE)
    assert np.all(np.abs(errors[-1]) < 1e-5 * np.abs(DISTURBANCE))


def test_feeding_the_fresh_command_leaves_an_error() -> None:
    # method.md §6a: the torque acting over the step is the previous command; feeding
    # the new one leaves an error of M⁻¹ (τ_k − τ_{k−1}) ≈ T M⁻¹ τ̇, whatever Ld.
    right = _run(1000)[-200:]
    wrong = _run(1000, feed_fresh_command=True)[-200:]
    assert np.max(np.abs(right)) < 1e-9
    assert np.max(np.abs(wrong[:, 5])) > 4.0  # joint 6: T τ̇ / M = 0.25 N·m / 0.05 = 5


def test_reset_starts_at_zero_estimate() -> None:
    observer = DisturbanceObserver(np.full(6, GAIN_PER_S))
    with pytest.raises(RuntimeError, match="before reset"):
        observer.update(np.zeros(6), np.zeros(6), MASS, DRIFT, CYCLE_S)
    velocity = np.linspace(-1.0, 1.0, 6)
    observer.reset(velocity)
    np.testing.assert_array_equal(observer.estimate_rad_s2, np.zeros(6))
    np.testing.assert_array_equal(observer.internal_state_rad_s, velocity)
    np.testing.assert_array_equal(
        observer.update(velocity, np.zeros(6), MASS, DRIFT, CYCLE_S), np.zeros(6)
    )
