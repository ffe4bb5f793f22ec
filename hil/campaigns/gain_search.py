"""What ``hil tune`` searches: a law's gains as a few numbers, and a trial's score.

A law's gains are six values per field (:mod:`controller.laws.gains`); searching 12–42
numbers with a few dozen runs would learn little. The search moves each per-joint field
by one factor on the law's default gains (the joints keep their ratios, which the paper
chose per joint), and the NSC's scalars ℓ and σ as themselves:

=======  ==============================================================================
law      searched (factor ranges on the default gains; ℓ and σ as values)
=======  ==============================================================================
idc      kp, kd ×[0.1, 10]
ridc     kp, kd, ld ×[0.1, 10]
dstc     ld, k1, k2, k3 ×[0.1, 10]
nsc      l1, l2, l3 ×[0.5, 4]; k1, k2 ×[0.1, 10]; ℓ in [3, 30] 1/s; σ in [−0.2, −0.02]
=======  ==============================================================================

NSC gains that fail the observer check at the bus cycle (a linear part that is not
Hurwitz, or a discrete limit cycle above one encoder count: the project's rule for
gains fit for 1 ms, :func:`~controller.laws.gains.observer_check`) are not run: the trial
is pruned with the check's verdict. (σ stops at −0.2: at −0.3 the limit cycle stays
below a count only with a headroom of 74, which next to no gains have.)

A trial's score is the mean of ``metric`` over its runs; a run that did not finish (the
master stopped it, or it failed) scores :data:`UNFINISHED_SCORE`, worse than any run
that did, so that the search learns to stay away from gains that lose the arm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from contract.errors import ConfigError
from controller.laws.gains import NOMINAL_CYCLE_S, Gains, NscGains, observer_check, resolve_preset


@dataclass(frozen=True)
class SearchedValue:
    """One number of the search."""

    field: str
    """The gains' field it sets."""
    low: float
    """Smallest value tried."""
    high: float
    """Largest value tried."""
    factor: bool = True
    """True: a factor on the default gains' per-joint values; False: the value itself."""
    log: bool = True
    """Searched on a log scale (factors, rates) or a linear one (σ)."""

    @property
    def name(self) -> str:
        """The parameter's name in the study (``kp_factor``, ``ell``)."""
        return f"{self.field}_factor" if self.factor else self.field


_WIDE = (0.1, 10.0)
SEARCH_SPACES: dict[str, tuple[SearchedValue, ...]] = {
    "idc": (SearchedValue("kp", *_WIDE), SearchedValue("kd", *_WIDE)),
    "ridc": tuple(SearchedValue(name, *_WIDE) for name in ("kp", "kd", "ld")),
    "dstc": tuple(SearchedValue(name, *_WIDE) for name in ("ld", "k1", "k2", "k3")),
    "nsc": (
        SearchedValue("l1", 0.5, 4.0),
        SearchedValue("l2", 0.5, 4.0),
        SearchedValue("l3", 0.5, 4.0),
        SearchedValue("k1", *_WIDE),
        SearchedValue("k2", *_WIDE),
        SearchedValue("ell", 3.0, 30.0, factor=False),
        SearchedValue("sigma", -0.2, -0.02, factor=False, log=False),
    ),
}
"""What is searched, per built-in law."""

UNFINISHED_SCORE = 90.0
"""A run that did not finish scores this (in the metric's unit: 90° for MRMSE_J)."""


def search_space(law: str) -> tuple[SearchedValue, ...]:
    """The law's searched values (ConfigError for a law without one)."""
    if law not in SEARCH_SPACES:
        raise ConfigError(f"--law: expected one of {sorted(SEARCH_SPACES)}, got {law!r}")
    return SEARCH_SPACES[law]


def trial_gains(law: str, parameters: dict[str, float]) -> Gains:
    """The gains a trial's parameters stand for (on the law's default gains)."""
    gains = resolve_preset(law, "default")
    changes = {}
    for value in search_space(law):
        number = float(parameters[value.name])
        if value.factor:
            changes[value.field] = tuple(v * number for v in getattr(gains, value.field))
        else:
            changes[value.field] = number
    return replace(gains, **changes)


def default_parameters(law: str) -> dict[str, float]:
    """The parameters of the default gains (every factor 1): a study's first trial, so
    that the search starts from where the project does."""
    gains = resolve_preset(law, "default")
    return {
        value.name: 1.0 if value.factor else float(getattr(gains, value.field))
        for value in search_space(law)
    }


def refusal(gains: Gains, cycle_s: float = NOMINAL_CYCLE_S) -> str | None:
    """Why gains are not run (None: they are): NSC's observer check at ``cycle_s``."""
    if not isinstance(gains, NscGains):
        return None
    check = observer_check(gains, cycle_s)
    return None if check.ok else check.summary()


def trial_score(results: list[dict | None], metric: str) -> float:
    """The mean of ``metric`` over a trial's runs (None: no result), an unfinished run
    counting :data:`UNFINISHED_SCORE`."""
    if not results:
        raise ConfigError("a trial needs at least one run")
    scores = []
    for result in results:
        value = None if result is None or result.get("error") else result.get(metric)
        finite = isinstance(value, (int, float)) and math.isfinite(value)
        scores.append(float(value) if finite else UNFINISHED_SCORE)
    return sum(scores) / len(scores)
