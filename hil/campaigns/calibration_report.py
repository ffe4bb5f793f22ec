"""What ``hil calibrate`` found: the calibrated profile file and a Markdown report, each
figure against its measurement with the file's own values and the calibrated ones, each
value against its bounds and their source."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

from contract.profile_file import ProfileFile, profile_file_text
from hil.campaigns.calibration import Targets, calibration_runs, log_ratios, trial_values
from hil.campaigns.calibrator import CalibrationResult
from hil.campaigns.run_store import RunStore


def write_calibrated_profile(
    path: Path, file: ProfileFile, targets: Targets, result: CalibrationResult, study: Path
) -> None:
    """The file with its uncertain values as the best trial found them."""
    assert result.best_values is not None
    comments = [
        f"Calibrated by hil calibrate from {file.path} against {targets.source}:",
        f"trial {result.best_number} of {result.finished}, score {result.best_value:.4g} "
        f"(the file's own values: {_number(result.first_value)}); study {study}.",
    ]
    path.parent.mkdir(parents=True, exist_ok=True)
    # A per-joint value's bounds are factors on the file's values: on the calibrated ones
    # they are the same physical range divided by the factor found.
    factors = _parameters(file, result.best_values)
    uncertain = {}
    for value in file.uncertain:
        bounds = dict((file.uncertain_table or {})[value.key])
        if value.per_joint:
            bounds["factor_low"] = value.low / factors[value.key]
            bounds["factor_high"] = value.high / factors[value.key]
        uncertain[value.key] = bounds
    calibrated = replace(file, uncertain_table=uncertain)
    path.write_text(profile_file_text(calibrated, _plain(result.best_values), comments))


def calibration_markdown(
    file: ProfileFile,
    targets: Targets,
    result: CalibrationResult,
    store: RunStore,
    first_parameters: dict,
) -> str:
    """The report: the fit per figure, then each value against its bounds."""
    first_results = _results(store, file, targets, trial_values(file, first_parameters))
    best_results = _results(store, file, targets, result.best_values or {})
    first_ratios = log_ratios(targets, first_results)
    best_ratios = log_ratios(targets, best_results)
    lines = [
        f"# hil calibrate: {file.profile.name}",
        "",
        f"{result.finished} trials against {targets.source} (model {targets.model}); the best, "
        f"trial {result.best_number}, scores {_number(result.best_value)} (mean squared "
        f"ln(simulated / measured)); the file's own values {_number(result.first_value)}.",
        "",
        "## The figures",
        "",
        "| law | case | figure | measured | the file's values | calibrated | ratio |",
        "|---|---|---|---|---|---|---|",
    ]
    for figure, first, best in zip(targets.figures, first_ratios, best_ratios, strict=True):
        lines.append(
            f"| {figure.law.upper()} | {figure.case} | {figure.metric} | {figure.value:.4g} | "
            f"{figure.value * math.exp(first):.4g} | {figure.value * math.exp(best):.4g} | "
            f"{math.exp(best):.2f} |"
        )
    lines += [
        "",
        "## The values",
        "",
        "| value | calibrated | bounds | where in them | source |",
        "|---|---|---|---|---|",
    ]
    best_parameters = _parameters(file, result.best_values or {})
    for value in file.uncertain:
        number = best_parameters[value.key]
        share = (number - value.low) / (value.high - value.low)
        kind = "× the file's" if value.per_joint else ""
        lines.append(
            f"| `{value.key}` | {number:.4g} {kind} | [{value.low:g}, {value.high:g}] | "
            f"{100 * share:.0f} % | {value.source} |"
        )
    return "\n".join(lines) + "\n"


def _results(store: RunStore, file: ProfileFile, targets: Targets, values: dict) -> list:
    return [store.result(run) for run in calibration_runs(file, targets, values)]


def _parameters(file: ProfileFile, values: dict) -> dict[str, float]:
    """The parameter (factor or value) each calibrated value stands for."""
    parameters = {}
    for value in file.uncertain:
        given = values[value.key]
        if value.per_joint:
            own = [float(v) for v in getattr(file.profile, value.key)]
            pairs = [(g, o) for g, o in zip(given, own, strict=True) if o != 0.0]
            parameters[value.key] = pairs[0][0] / pairs[0][1] if pairs else 1.0
        else:
            parameters[value.key] = float(given)
    return parameters


def _plain(values: dict) -> dict:
    return {key: list(v) if isinstance(v, tuple) else v for key, v in values.items()}


def _number(value: float | None) -> str:
    return "—" if value is None else f"{value:.4g}"
