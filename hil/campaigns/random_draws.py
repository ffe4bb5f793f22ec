"""Random draws of a campaign file: ``[[draw]]`` tables, beside or instead of grids.

.. code-block:: toml

    [[draw]]
    count = 200                            # runs drawn
    draw_seed = 1                          # the draw's own seed: the same file, the same runs
    law = ["idc", "nsc"]                   # a list: one of its values, each equally likely
    payload_kg = {uniform = [0.0, 3.0]}    # uniform in [low, high]
    jitter_std_us = {log_uniform = [10, 500]}
    burst_cycles = {integers = [1, 50]}    # a whole number in [low, high], both included
    seed = {integers = [0, 999999]}
    faults = {choice = [[], ["2.0 slave 3 drive_fault"]]}   # one of these timelines
    case = "1"                             # anything else: that value in every run

Each drawn value is a setting of the run as a grid's would be (the keys of
:class:`~hil.campaigns.run_config.RunConfig`, ``jitter_std_us``, ``loss_percent``,
``burst_cycles``, ``burst_at_s``). The draws come from their own generator (numpy's
PCG64 seeded with ``draw_seed``), in the table's key order, so that a campaign file
always expands to the same runs, and a run drawn twice is kept once. Drawn real numbers
are rounded to 6 significant digits: the table then shows the value the run used.
"""

from __future__ import annotations

import math

import numpy as np

from contract.errors import ConfigError

DISTRIBUTIONS = ("uniform", "log_uniform", "integers", "choice")
"""How a key's value may be drawn (a table with one of these keys)."""

DRAW_KEYS = ("count", "draw_seed")
"""The keys of a ``[[draw]]`` table that are not settings."""


def is_distribution(value: object) -> bool:
    """Whether a draw's value is drawn (a one-key table naming a distribution)."""
    return isinstance(value, dict) and len(value) == 1 and next(iter(value)) in DISTRIBUTIONS


def draw_settings(table: dict, where: str) -> list[dict]:
    """The settings of each run ``table`` (one ``[[draw]]``) draws (ConfigError naming
    ``where``)."""
    count = table.get("count")
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ConfigError(f"{where}: count: expected a whole number of runs ≥ 1, got {count!r}")
    seed = table.get("draw_seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"{where}: draw_seed: expected an integer ≥ 0, got {seed!r}")
    keys = {key: value for key, value in table.items() if key not in DRAW_KEYS}
    samplers = {key: _sampler(value, f"{where}: {key}") for key, value in keys.items()}
    generator = np.random.Generator(np.random.PCG64(seed))
    return [{key: draw(generator) for key, draw in samplers.items()} for _ in range(count)]


def _sampler(value: object, where: str):
    """A function of the generator giving one value of this key."""
    if isinstance(value, list):
        return _sampler({"choice": value}, where)
    if isinstance(value, dict) and not is_distribution(value):
        if any(key in DISTRIBUTIONS for key in value):
            raise ConfigError(
                f"{where}: expected one distribution of {list(DISTRIBUTIONS)}, got {value!r}"
            )
        return lambda generator: value  # a table (e.g. layers) is one value
    if not isinstance(value, dict):
        return lambda generator: value
    ((kind, parameters),) = value.items()
    if kind == "choice":
        if not isinstance(parameters, list) or not parameters:
            raise ConfigError(f"{where}: choice: expected a non-empty list, got {parameters!r}")
        return lambda generator: parameters[int(generator.integers(len(parameters)))]
    low, high = _bounds(kind, parameters, where)
    if kind == "integers":
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in (low, high)):
            raise ConfigError(f"{where}: integers: expected whole bounds, got {parameters!r}")
        return lambda generator: int(generator.integers(low, high, endpoint=True))
    if kind == "uniform":
        return lambda generator: _rounded(generator.uniform(low, high))
    if low <= 0:
        raise ConfigError(f"{where}: log_uniform: expected bounds > 0, got {parameters!r}")
    return lambda generator: _rounded(math.exp(generator.uniform(math.log(low), math.log(high))))


def _bounds(kind: str, parameters: object, where: str) -> tuple[float, float]:
    if (
        not isinstance(parameters, list)
        or len(parameters) != 2
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in parameters)
        or not all(math.isfinite(v) for v in parameters)
        or parameters[0] > parameters[1]
    ):
        raise ConfigError(
            f"{where}: {kind}: expected [low, high] with low ≤ high, got {parameters!r}"
        )
    return parameters[0], parameters[1]


def _rounded(value: float) -> float:
    """``value`` to 6 significant digits."""
    return float(f"{value:.6g}")
