"""Cycle-jitter models: when a drive's Sync0 fires relative to k·T.

Each model is a small frozen dataclass with ``draw(rng, cycle) -> seconds``; all
randomness comes from the generator passed in, so one seed gives one sequence.
:func:`parse_jitter` reads the command-line and scenario form
``kind[:key=value,...]``, with durations in s, ms, us or ns (``gaussian:std=20us``).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from contract.errors import ConfigError


class JitterModel(Protocol):
    """A distribution of Sync0 offsets."""

    def draw(self, rng: np.random.Generator, cycle: int) -> float:
        """Offset of cycle ``cycle``'s Sync0 from k·T [s]."""
        ...


@dataclass(frozen=True)
class NoJitter:
    """Sync0 exactly at k·T."""

    def draw(self, rng: np.random.Generator, cycle: int) -> float:
        return 0.0


@dataclass(frozen=True)
class UniformJitter:
    """Offsets uniform in [−half_width_s, +half_width_s]."""

    half_width_s: float
    """Half width of the interval [s]."""

    def __post_init__(self) -> None:
        _check_duration("half_width", self.half_width_s)

    def draw(self, rng: np.random.Generator, cycle: int) -> float:
        return float(rng.uniform(-self.half_width_s, self.half_width_s))


@dataclass(frozen=True)
class GaussianJitter:
    """Offsets normal with zero mean."""

    std_s: float
    """Standard deviation [s]."""

    def __post_init__(self) -> None:
        _check_duration("std", self.std_s)

    def draw(self, rng: np.random.Generator, cycle: int) -> float:
        return float(rng.normal(0.0, self.std_s))


@dataclass(frozen=True)
class HeavyTailedJitter:
    """Student-t offsets: mostly small, with rare large excursions, like an OS."""

    scale_s: float
    """Scale of the distribution [s] (its standard deviation for large dof)."""
    dof: float = 3.0
    """Degrees of freedom; smaller is heavier-tailed (> 0)."""

    def __post_init__(self) -> None:
        _check_duration("scale", self.scale_s)
        if not self.dof > 0:
            raise ConfigError(f"heavy-tailed jitter: dof must be > 0, got {self.dof}")

    def draw(self, rng: np.random.Generator, cycle: int) -> float:
        return float(self.scale_s * rng.standard_t(self.dof))


@dataclass(frozen=True)
class PeriodicSpikeJitter:
    """A late Sync0 every ``period_cycles`` cycles, on top of Gaussian jitter."""

    period_cycles: int
    """Cycles between spikes (≥ 1)."""
    spike_s: float
    """Extra delay of a spike cycle [s]."""
    std_s: float = 0.0
    """Standard deviation of the background jitter [s]."""

    def __post_init__(self) -> None:
        if not isinstance(self.period_cycles, int) or self.period_cycles < 1:
            raise ConfigError(f"spike jitter: period must be ≥ 1 cycle, got {self.period_cycles}")
        _check_duration("spike", self.spike_s)
        _check_duration("std", self.std_s)

    def draw(self, rng: np.random.Generator, cycle: int) -> float:
        background = float(rng.normal(0.0, self.std_s)) if self.std_s > 0 else 0.0
        spike = self.spike_s if cycle % self.period_cycles == 0 else 0.0
        return background + spike


def _check_duration(name: str, value: float) -> None:
    if not (math.isfinite(value) and 0.0 <= value <= 1.0):
        raise ConfigError(f"jitter {name} must be a duration in [0, 1] s, got {value!r}")


_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "ns": 1e-9, "": 1.0}
_QUANTITY = re.compile(r"^\s*([-+0-9.eE]+)\s*(s|ms|us|µs|ns)?\s*$")


def parse_duration(text: str) -> float:
    """``"20us"`` → 2e-05 [s]; a bare number is in seconds."""
    match = _QUANTITY.match(text)
    if not match:
        raise ConfigError(f"expected a duration like '20us' or '0.5ms', got {text!r}")
    try:
        value = float(match.group(1))
    except ValueError:
        raise ConfigError(f"expected a duration like '20us' or '0.5ms', got {text!r}") from None
    return value * _UNITS[match.group(2) or ""]


_KINDS = {
    "none": (NoJitter, {}),
    "uniform": (UniformJitter, {"half_width": "half_width_s"}),
    "gaussian": (GaussianJitter, {"std": "std_s"}),
    "heavy": (HeavyTailedJitter, {"scale": "scale_s", "dof": "dof"}),
    "spike": (
        PeriodicSpikeJitter,
        {"period": "period_cycles", "spike": "spike_s", "std": "std_s"},
    ),
}


def parse_jitter(text: str) -> JitterModel:
    """Read ``kind[:key=value,...]``: ``gaussian:std=20us``, ``spike:period=100,spike=300us``.

    Kinds and keys: none; uniform (half_width); gaussian (std); heavy (scale, dof);
    spike (period [cycles], spike, std).
    """
    kind, _, rest = text.strip().partition(":")
    if kind not in _KINDS:
        raise ConfigError(f"jitter kind must be one of {sorted(_KINDS)}, got {kind!r}")
    cls, keys = _KINDS[kind]
    arguments: dict[str, float | int] = {}
    for item in filter(None, (part.strip() for part in rest.split(","))):
        key, sep, value = item.partition("=")
        if not sep or key not in keys:
            raise ConfigError(f"jitter {kind!r} takes keys {sorted(keys) or 'none'}, got {item!r}")
        if key == "period":
            try:
                arguments[keys[key]] = int(value)
            except ValueError:
                raise ConfigError(f"jitter period must be a whole number, got {value!r}") from None
        elif key == "dof":
            try:
                arguments[keys[key]] = float(value)
            except ValueError:
                raise ConfigError(f"jitter dof must be a number, got {value!r}") from None
        else:
            arguments[keys[key]] = parse_duration(value)
    try:
        return cls(**arguments)
    except TypeError as error:
        raise ConfigError(f"jitter {kind!r}: {error}") from None
