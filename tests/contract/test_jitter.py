"""Sync0 jitter models and their parser (contract/jitter.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import stats

from contract.errors import ConfigError
from contract.jitter import (
    GaussianJitter,
    HeavyTailedJitter,
    NoJitter,
    PeriodicSpikeJitter,
    UniformJitter,
    parse_duration,
    parse_jitter,
)

DRAWS = 20_000


def _draws(model, seed: int = 1, count: int = DRAWS, start: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.array([model.draw(rng, cycle) for cycle in range(start, start + count)])


# ------------------------------------------------------------------ durations


@pytest.mark.parametrize(
    ("text", "seconds"),
    [
        ("1s", 1.0),
        ("0.25s", 0.25),
        ("3ms", 3e-3),
        ("20us", 20e-6),
        ("20\u00b5s", 20e-6),  # MICRO SIGN, what "µ" on a keyboard types
        ("750ns", 750e-9),
        ("0.5", 0.5),
        ("2e-5", 2e-5),
        ("1.5e3us", 1.5e-3),
        ("  7 ms ", 7e-3),
        ("+4us", 4e-6),
    ],
)
def test_parse_duration_units(text: str, seconds: float) -> None:
    assert parse_duration(text) == pytest.approx(seconds, rel=1e-15)


@pytest.mark.parametrize("text", ["", "ms", "abc", "1e", "1..2ms", "5 min", "5 Ms", "nan", "inf"])
def test_parse_duration_refuses_non_durations(text: str) -> None:
    with pytest.raises(ConfigError) as error:
        parse_duration(text)
    assert "expected a duration" in str(error.value)
    assert repr(text) in str(error.value)


@given(st.floats(0, 1000), st.sampled_from([("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)]))
def test_parse_duration_scales_any_number(value: float, unit) -> None:
    suffix, scale = unit
    assert parse_duration(f"{value!r}{suffix}") == pytest.approx(value * scale, rel=1e-15)


# ----------------------------------------------------------------- the parser


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("none", NoJitter()),
        ("uniform:half_width=50us", UniformJitter(50e-6)),
        ("uniform:half_width=0.05ms", UniformJitter(0.05e-3)),
        ("gaussian:std=20us", GaussianJitter(20e-6)),
        ("gaussian:std=20000ns", GaussianJitter(20000e-9)),
        ("gaussian:std=2e-5", GaussianJitter(2e-5)),
        ("gaussian:std=1s", GaussianJitter(1.0)),
        ("heavy:scale=10us", HeavyTailedJitter(10e-6)),
        ("heavy:scale=10us,dof=2.5", HeavyTailedJitter(10e-6, 2.5)),
        ("spike:period=100,spike=300us", PeriodicSpikeJitter(100, 300e-6)),
        ("spike:period=7,spike=1ms,std=5us", PeriodicSpikeJitter(7, 1e-3, 5e-6)),
        (" gaussian: std=20us, ", GaussianJitter(20e-6)),  # blanks around items, empty item
    ],
)
def test_parse_each_kind(text: str, expected) -> None:
    model = parse_jitter(text)
    assert type(model) is type(expected)
    for name in expected.__dataclass_fields__:
        assert getattr(model, name) == pytest.approx(getattr(expected, name), rel=1e-15)


def test_parse_default_dof_and_std() -> None:
    assert parse_jitter("heavy:scale=1us").dof == 3.0
    assert parse_jitter("spike:period=3,spike=1us").std_s == 0.0


@pytest.mark.parametrize(
    ("text", "mentions"),
    [
        ("laplace:scale=1us", ["kind", "'laplace'", "gaussian"]),
        ("Gaussian:std=1us", ["kind", "'Gaussian'"]),
        ("", ["kind", "''"]),
        ("gaussian:sd=1us", ["'sd=1us'", "std"]),
        ("gaussian:std", ["'std'"]),
        ("uniform:std=1us", ["half_width", "'std=1us'"]),
        ("none:std=1us", ["none", "'std=1us'"]),
        ("heavy:scale=1us,df=3", ["dof", "'df=3'"]),
    ],
)
def test_parse_refuses_unknown_kinds_and_keys(text: str, mentions: list[str]) -> None:
    with pytest.raises(ConfigError) as error:
        parse_jitter(text)
    for word in mentions:
        assert word in str(error.value)


@pytest.mark.parametrize(
    ("text", "mentions"),
    [
        ("gaussian:std=-0.5s", ["std", "[0, 1] s", "got -0.5"]),
        ("gaussian:std=-5us", ["std", "[0, 1] s", "got -"]),
        ("uniform:half_width=-1ms", ["half_width", "[0, 1] s", "-0.001"]),
        ("gaussian:std=abc", ["duration", "'abc'"]),
        ("gaussian:std=", ["duration", "''"]),
        ("gaussian:std=1e400", ["std", "inf"]),
        ("gaussian:std=1.5s", ["std", "[0, 1] s", "1.5"]),
        ("uniform:half_width=1001ms", ["half_width", "[0, 1] s", "1.001"]),
        ("heavy:scale=2s", ["scale", "[0, 1] s", "2"]),
        ("heavy:scale=1us,dof=0", ["dof", "> 0", "0"]),
        ("heavy:scale=1us,dof=-2", ["dof", "> 0", "-2"]),
        ("heavy:scale=1us,dof=nan", ["dof", "nan"]),
        ("heavy:scale=1us,dof=three", ["dof", "number", "'three'"]),
        ("spike:period=0,spike=1us", ["period", "≥ 1 cycle", "got 0"]),
        ("spike:period=-3,spike=1us", ["period", "≥ 1 cycle", "got -3"]),
        ("spike:period=2.5,spike=1us", ["period", "whole number", "'2.5'"]),
        ("spike:period=10,spike=2s", ["spike", "[0, 1] s", "2"]),
        ("spike:period=10,spike=1us,std=-1us", ["std", "[0, 1] s"]),
    ],
)
def test_parse_refuses_bad_values(text: str, mentions: list[str]) -> None:
    with pytest.raises(ConfigError) as error:
        parse_jitter(text)
    for word in mentions:
        assert word in str(error.value), str(error.value)


@pytest.mark.parametrize("text", ["uniform", "gaussian", "heavy:dof=3", "spike:period=10"])
def test_parse_refuses_missing_required_keys(text: str) -> None:
    with pytest.raises(ConfigError) as error:
        parse_jitter(text)
    assert repr(text.partition(":")[0]) in str(error.value)


@given(st.floats(1.0, 1e6, exclude_min=True, allow_nan=False))
def test_durations_over_a_second_are_refused(seconds: float) -> None:
    with pytest.raises(ConfigError):
        parse_jitter(f"gaussian:std={seconds!r}s")
    with pytest.raises(ConfigError):
        GaussianJitter(seconds)


@pytest.mark.parametrize(
    "build",
    [
        lambda: UniformJitter(-1e-6),
        lambda: UniformJitter(math.nan),
        lambda: GaussianJitter(math.inf),
        lambda: HeavyTailedJitter(1e-6, 0.0),
        lambda: PeriodicSpikeJitter(0, 1e-6),
        lambda: PeriodicSpikeJitter(1.5, 1e-6),
        lambda: PeriodicSpikeJitter(10, 1e-6, -1e-6),
    ],
)
def test_models_refuse_bad_parameters_directly(build) -> None:
    with pytest.raises(ConfigError):
        build()


def test_bounds_are_inclusive() -> None:
    assert parse_jitter("gaussian:std=0").std_s == 0.0
    assert parse_jitter("gaussian:std=1s").std_s == 1.0
    assert parse_jitter("spike:period=1,spike=0s").period_cycles == 1


# --------------------------------------------------------------- determinism

MODELS = [
    UniformJitter(50e-6),
    GaussianJitter(20e-6),
    HeavyTailedJitter(10e-6, 3.0),
    PeriodicSpikeJitter(10, 300e-6, 5e-6),
]


@pytest.mark.parametrize("model", MODELS, ids=lambda m: type(m).__name__)
@given(seed=st.integers(0, 2**32 - 1))
def test_same_seed_same_sequence(model, seed: int) -> None:
    np.testing.assert_array_equal(_draws(model, seed, count=50), _draws(model, seed, count=50))


@pytest.mark.parametrize("model", MODELS, ids=lambda m: type(m).__name__)
def test_different_seeds_differ(model) -> None:
    first, second = _draws(model, 1, count=50), _draws(model, 2, count=50)
    assert np.mean(first != second) > 0.9


def test_no_jitter_is_zero_and_consumes_nothing() -> None:
    rng = np.random.default_rng(5)
    assert all(NoJitter().draw(rng, k) == 0.0 for k in range(100))
    assert rng.bit_generator.state == np.random.default_rng(5).bit_generator.state


def test_draws_are_floats() -> None:
    rng = np.random.default_rng(0)
    for model in [NoJitter(), *MODELS]:
        assert type(model.draw(rng, 0)) is float


# ----------------------------------------------------------------- statistics


def test_gaussian_sample_statistics() -> None:
    """20000 draws: the sample std is within 5 standard errors (σ/√(2(n−1)), 2.5 %) of σ,
    the mean within 5 σ/√n of 0, and the distribution passes a KS test against N(0, σ)."""
    std = 20e-6
    draws = _draws(GaussianJitter(std), seed=11)
    standard_error = std / math.sqrt(2 * (DRAWS - 1))
    assert abs(draws.std(ddof=1) - std) < 5 * standard_error
    assert abs(draws.mean()) < 5 * std / math.sqrt(DRAWS)
    assert stats.kstest(draws, stats.norm(scale=std).cdf).pvalue > 1e-3


def test_uniform_sample_bounds_and_spread() -> None:
    half_width = 50e-6
    draws = _draws(UniformJitter(half_width), seed=12)
    assert draws.min() >= -half_width
    assert draws.max() <= half_width
    # The ends are reached: P(no draw in the outer 0.1 %) = 0.999^20000 ≈ 2e-9.
    assert draws.min() < -0.998 * half_width
    assert draws.max() > 0.998 * half_width
    # Variance of U(−h, h) is h²/3; its sample estimate has relative std ≈ √(0.8/n).
    assert draws.var() == pytest.approx(half_width**2 / 3, rel=5 * math.sqrt(0.8 / DRAWS))
    assert stats.kstest(draws, stats.uniform(-half_width, 2 * half_width).cdf).pvalue > 1e-3


def test_heavy_tailed_is_a_scaled_student_t() -> None:
    scale, dof = 10e-6, 3.0
    draws = _draws(HeavyTailedJitter(scale, dof), seed=13)
    assert stats.kstest(draws, stats.t(dof, scale=scale).cdf).pvalue > 1e-3
    # The tail itself: the share beyond 4 scales is the t's (2.8 %, binomial 5σ), some 400
    # times a Gaussian's.
    expected = 2 * stats.t.sf(4, dof)
    beyond = np.mean(np.abs(draws) > 4 * scale)
    assert beyond == pytest.approx(expected, abs=5 * math.sqrt(expected * (1 - expected) / DRAWS))
    assert beyond > 100 * 2 * stats.norm.sf(4)


@pytest.mark.parametrize("period", [1, 3, 100])
def test_spike_period_without_background(period: int) -> None:
    spike = 300e-6
    start = 5
    draws = _draws(PeriodicSpikeJitter(period, spike), seed=14, count=1000, start=start)
    cycles = np.arange(start, start + 1000)
    is_spike = cycles % period == 0
    assert np.all(draws[is_spike] == spike)
    assert np.all(draws[~is_spike] == 0.0)


def test_spike_period_with_background() -> None:
    period, spike, std = 50, 300e-6, 5e-6
    draws = _draws(PeriodicSpikeJitter(period, spike, std), seed=15)
    cycles = np.arange(DRAWS)
    spikes = draws[cycles % period == 0]
    others = draws[cycles % period != 0]
    assert len(spikes) == DRAWS // period
    # Background N(0, std) on both: every spike cycle is far above every other one.
    assert spikes.min() > spike - 6 * std
    assert np.abs(others).max() < 6 * std
    assert spikes.mean() == pytest.approx(spike, abs=5 * std / math.sqrt(len(spikes)))
    assert others.std(ddof=1) == pytest.approx(std, abs=5 * std / math.sqrt(2 * (len(others) - 1)))
