"""What ``hil calibrate`` fits: a profile file's uncertain values
(:class:`~contract.profile_file.UncertainValue`) against a table of measured figures.

The targets are a TOML file:

.. code-block:: toml

    # Han et al., Table II, the real XB4 (cases I and II)
    model = "nominal"                # the controller's model in every run (default nominal)

    [[figure]]
    law = "nsc"
    case = "1"
    mrmse_joint_deg = 0.008          # any of the figures, each > 0
    mrmse_cart_mm = 0.04

A trial runs each (law, case) of the table once, in-process, with the trial's values as
the profile's ``layers``; its score is the mean over the figures of ln(simulated /
measured)²: a factor of two either way costs the same, whatever the figure's size. A
run that did not finish scores :data:`UNFINISHED_LOG_RATIO` on each of its figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from contract.errors import ConfigError
from contract.profile_file import ProfileFile
from contract.scenario import load_case
from contract.toml_file import read_toml
from controller.laws.registry import builtin_laws
from hil.campaigns.run_config import RunConfig, frozen_pairs

METRICS = ("mrmse_joint_deg", "mrmse_cart_mm")
"""The figures a target table may give."""

UNFINISHED_LOG_RATIO = math.log(1000.0)
"""|ln(simulated / measured)| a figure of an unfinished run counts as."""


@dataclass(frozen=True)
class Figure:
    """One measured figure."""

    law: str
    """The law it was measured with."""
    case: str
    """The tracking case, as :func:`~contract.scenario.load_case` takes it."""
    metric: str
    """One of :data:`METRICS`."""
    value: float
    """What was measured (> 0), in the metric's unit."""


@dataclass(frozen=True)
class Targets:
    """A table of figures to calibrate to."""

    figures: tuple[Figure, ...]
    """Each figure."""
    model: str
    """The controller's model of every run."""
    source: str
    """Where the table was read from."""

    @property
    def runs(self) -> tuple[tuple[str, str], ...]:
        """The (law, case) pairs to run, each once, in the table's order."""
        return tuple(dict.fromkeys((figure.law, figure.case) for figure in self.figures))


def read_targets(path: Path | str) -> Targets:
    """The table in ``path`` (ConfigError naming the file, the figure and why)."""
    table = read_toml(path, "no such file (expected a table of measured figures)")
    unknown = sorted(set(table) - {"model", "figure"})
    if unknown:
        raise ConfigError(f"{path}: unknown key {unknown[0]!r} (expected model and [[figure]])")
    model = table.get("model", "nominal")
    if not isinstance(model, str):
        raise ConfigError(f"{path}: model: expected a model's name or file, got {model!r}")
    rows = table.get("figure")
    if not isinstance(rows, list) or not rows:
        raise ConfigError(f"{path}: expected at least one [[figure]]")
    laws = builtin_laws()
    figures = []
    for number, row in enumerate(rows, start=1):
        where = f"{path}: figure {number}"
        if not isinstance(row, dict):
            raise ConfigError(f"{where}: expected a table")
        extra = sorted(set(row) - {"law", "case", *METRICS})
        if extra:
            raise ConfigError(
                f"{where}: unknown key {extra[0]!r} (expected law, case, {', '.join(METRICS)})"
            )
        law, case = row.get("law"), row.get("case")
        if law not in laws:
            raise ConfigError(f"{where}: law: expected one of {sorted(laws)}, got {law!r}")
        if not isinstance(case, (str, int)) or isinstance(case, bool):
            raise ConfigError(f"{where}: case: expected a case (1–4, I–IV or a file), got {case!r}")
        try:
            load_case(str(case))
        except ConfigError as error:
            raise ConfigError(f"{where}: case: {error}") from None
        given = [metric for metric in METRICS if metric in row]
        if not given:
            raise ConfigError(f"{where}: expected at least one of {list(METRICS)}")
        for metric in given:
            value = row[metric]
            number_ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            if not (number_ok and math.isfinite(value) and value > 0):
                raise ConfigError(f"{where}: {metric}: expected a number > 0, got {value!r}")
            figures.append(Figure(law, str(case), metric, float(value)))
    return Targets(tuple(figures), model, str(path))


def trial_values(file: ProfileFile, parameters: dict[str, float]) -> dict:
    """The profile values a trial's parameters stand for (the uncertain ones only)."""
    return {
        value.key: value.value(file.profile, float(parameters[value.key]))
        for value in file.uncertain
    }


def first_parameters(file: ProfileFile) -> dict[str, float]:
    """The parameters of the file's own values (every factor 1, every value as written,
    within its bounds): a study's first trial."""
    first = {}
    for value in file.uncertain:
        own = 1.0 if value.per_joint else float(getattr(file.profile, value.key))
        first[value.key] = min(max(own, value.low), value.high)
    return first


def calibration_runs(file: ProfileFile, targets: Targets, values: dict) -> tuple[RunConfig, ...]:
    """One in-process run per (law, case) of ``targets``, on the file's profile with
    ``values`` replacing some of its own."""
    return tuple(
        RunConfig(
            law=law,
            case=case,
            model=targets.model,
            profile=str(file.path.resolve()),
            layers=frozen_pairs(values),
            rig="inprocess",
        )
        for law, case in targets.runs
    )


def log_ratios(targets: Targets, results: list[dict | None]) -> list[float]:
    """ln(simulated / measured) of each figure, the results in :attr:`Targets.runs`'s order
    (an unfinished run: :data:`UNFINISHED_LOG_RATIO`)."""
    by_run = dict(zip(targets.runs, results, strict=True))
    ratios = []
    for figure in targets.figures:
        result = by_run[(figure.law, figure.case)]
        value = None if result is None or result.get("error") else result.get(figure.metric)
        if isinstance(value, (int, float)) and math.isfinite(value) and value > 0:
            ratios.append(math.log(value / figure.value))
        else:
            ratios.append(UNFINISHED_LOG_RATIO)
    return ratios


def fit_score(targets: Targets, results: list[dict | None]) -> float:
    """The mean squared log ratio of the figures (module docstring)."""
    ratios = log_ratios(targets, results)
    return sum(ratio * ratio for ratio in ratios) / len(ratios)
