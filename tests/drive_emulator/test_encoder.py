"""Encoder quantisation (drive_emulator/encoder.py) against exact arithmetic.

The bounds are checked with :class:`fractions.Fraction`, so the only slack allowed is the
one rounding of the float product or quotient the function has to make (one ulp).
"""

from __future__ import annotations

import math
from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st

from contract.arm import ENCODER_COUNTS_PER_MOTOR_REV, JOINTS
from drive_emulator.encoder import (
    INT32_MAX,
    INT32_MIN,
    latch_position,
    position_counts,
    velocity_counts_per_s,
)

int32 = st.integers(-(1 << 31), (1 << 31) - 1)


@st.composite
def joint_positions(draw) -> tuple[float, float]:
    """(position within a joint's limits, that joint's counts per radian)."""
    joint = draw(st.sampled_from(JOINTS))
    position = draw(st.floats(joint.position_min_rad, joint.position_max_rad, allow_nan=False))
    return position, joint.counts_per_rad


def test_int32_bounds() -> None:
    assert INT32_MIN == -(2**31)
    assert INT32_MAX == 2**31 - 1


def test_counts_per_rad_is_the_17_bit_motor_encoder_behind_the_gear() -> None:
    assert ENCODER_COUNTS_PER_MOTOR_REV == 2**17
    for joint in JOINTS:
        per_joint_rev = joint.counts_per_rad * 2 * math.pi
        assert per_joint_rev == pytest.approx(2**17 * joint.gear_ratio, rel=1e-15)


@given(joint_positions())
def test_quantisation_error_is_at_most_half_a_count(sample) -> None:
    position, counts_per_rad = sample
    counts = position_counts(position, counts_per_rad)
    assert isinstance(counts, int)
    exact = Fraction(position) * Fraction(counts_per_rad)
    # round() acts on the float product, which is within half an ulp of the exact one.
    slack = Fraction(math.ulp(position * counts_per_rad))
    assert abs(exact - counts) <= Fraction(1, 2) + slack
    # And it is the nearest count: neither neighbour is closer.
    assert abs(exact - counts) <= abs(exact - (counts + 1)) + slack
    assert abs(exact - counts) <= abs(exact - (counts - 1)) + slack


@given(joint_positions())
def test_positions_within_the_limits_never_saturate(sample) -> None:
    position, counts_per_rad = sample
    counts = position_counts(position, counts_per_rad)
    assert INT32_MIN < counts < INT32_MAX
    # Far from either end: the whole travel of every joint is within 1 % of int32.
    assert abs(counts) < (1 << 31) // 100


def test_joint_limits_map_to_their_counts() -> None:
    for joint in JOINTS:
        for limit in (joint.position_min_rad, joint.position_max_rad):
            counts = position_counts(limit, joint.counts_per_rad)
            assert abs(counts / joint.counts_per_rad - limit) <= 0.5 / joint.counts_per_rad


@given(
    st.floats(1.0, 1e6, allow_nan=False),
    st.floats(1e-9, 1e200, allow_nan=False),
    st.sampled_from([1, -1]),
)
def test_positions_beyond_int32_saturate(counts_per_rad: float, scale: float, sign: int) -> None:
    position = sign * (2**31 / counts_per_rad) * (1.0 + scale)
    counts = position_counts(position, counts_per_rad)
    assert counts == (INT32_MAX if sign > 0 else INT32_MIN)


def test_saturation_edges() -> None:
    assert position_counts(INT32_MAX + 0.4, 1.0) == INT32_MAX
    assert position_counts(INT32_MAX + 0.6, 1.0) == INT32_MAX
    assert position_counts(INT32_MAX + 1e6, 1.0) == INT32_MAX
    assert position_counts(INT32_MIN - 0.4, 1.0) == INT32_MIN
    assert position_counts(INT32_MIN - 1e6, 1.0) == INT32_MIN
    assert position_counts(INT32_MAX - 0.6, 1.0) == INT32_MAX - 1


@given(int32, int32, st.floats(1e-4, 0.1, allow_nan=False))
def test_velocity_is_the_backward_difference(previous: int, counts: int, cycle_s: float) -> None:
    velocity = velocity_counts_per_s(previous, counts, cycle_s)
    assert isinstance(velocity, int)
    assert INT32_MIN <= velocity <= INT32_MAX
    exact = Fraction(counts - previous) / Fraction(cycle_s)
    clamped = min(max(exact, Fraction(INT32_MIN)), Fraction(INT32_MAX))
    slack = Fraction(math.ulp((counts - previous) / cycle_s))
    assert abs(velocity - clamped) <= Fraction(1, 2) + slack


def test_velocity_sign_and_one_count_resolution() -> None:
    """One count per 1 ms cycle is 1000 counts/s, the docstring's resolution."""
    assert velocity_counts_per_s(100, 101, 1e-3) == 1000
    assert velocity_counts_per_s(101, 100, 1e-3) == -1000
    assert velocity_counts_per_s(5, 5, 1e-3) == 0
    assert velocity_counts_per_s(0, 3, 0.5e-3) == 6000


def test_velocity_saturates() -> None:
    assert velocity_counts_per_s(INT32_MIN, INT32_MAX, 1e-3) == INT32_MAX
    assert velocity_counts_per_s(INT32_MAX, INT32_MIN, 1e-3) == INT32_MIN
    assert velocity_counts_per_s(0, 3_000_000, 1e-3) == INT32_MAX


@given(
    st.sampled_from(JOINTS),
    st.floats(-1.0, 1.0),
    st.floats(-2.0, 2.0),
)
def test_velocity_from_quantised_positions_is_within_one_count_per_cycle(
    joint, start_fraction: float, speed_fraction: float
) -> None:
    """A joint moving at constant speed: the estimate is off by at most the two
    half-count quantisations (one count per cycle) plus the final rounding (half a count/s)."""
    cycle_s = 1e-3
    cpr = joint.counts_per_rad
    middle = (joint.position_min_rad + joint.position_max_rad) / 2
    half_range = (joint.position_max_rad - joint.position_min_rad) / 2
    start = middle + 0.9 * start_fraction * half_range
    end = start + speed_fraction * joint.velocity_max_rad_s / 2 * cycle_s
    before = position_counts(start, cpr)
    after = position_counts(end, cpr)
    velocity = velocity_counts_per_s(before, after, cycle_s)
    true = (Fraction(end) - Fraction(start)) * Fraction(cpr) / Fraction(cycle_s)
    # The only float roundings: the two products inside position_counts and the quotient.
    slack = Fraction(math.ulp(start * cpr) + math.ulp(end * cpr)) / Fraction(cycle_s)
    slack += Fraction(math.ulp((after - before) / cycle_s))
    assert abs(velocity - true) <= 1 / Fraction(cycle_s) + Fraction(1, 2) + slack


@given(st.floats(-10, 10), st.floats(-20, 20), st.floats(-1e-3, 1e-3))
def test_latch_extrapolates_at_constant_velocity(
    position: float, velocity: float, offset: float
) -> None:
    latched = latch_position(position, velocity, offset)
    exact = Fraction(position) + Fraction(velocity) * Fraction(offset)
    # Two roundings: the product (|v·t| <= 0.02) and the sum.
    assert abs(Fraction(latched) - exact) <= Fraction(math.ulp(abs(position) + 0.04))


@given(st.floats(-10, 10), st.floats(-20, 20))
def test_latch_at_the_state_instant_is_the_state(position: float, velocity: float) -> None:
    assert latch_position(position, velocity, 0.0) == position


def test_latch_direction() -> None:
    assert latch_position(1.0, 2.0, 1e-4) > 1.0
    assert latch_position(1.0, 2.0, -1e-4) < 1.0
    assert latch_position(1.0, -2.0, 1e-4) < 1.0
    assert latch_position(1.0, 0.0, 1e-4) == 1.0


@given(
    st.sampled_from(JOINTS),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
    st.floats(-20e-6, 20e-6),
)
def test_latch_error_under_acceleration_is_below_a_count_for_small_jitter(
    joint, velocity_fraction: float, acceleration_fraction: float, offset: float
) -> None:
    """At the joint's limits of speed and acceleration, a 20 µs jitter (the rig's example)
    leaves the first-order latch within a twentieth of a count of the true position."""
    velocity = velocity_fraction * joint.velocity_max_rad_s
    acceleration = acceleration_fraction * joint.acceleration_max_rad_s2
    true = velocity * offset + 0.5 * acceleration * offset**2
    error_counts = abs(latch_position(0.0, velocity, offset) - true) * joint.counts_per_rad
    assert error_counts < 0.05
