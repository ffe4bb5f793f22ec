"""What ``hil tune`` found, against the paper's gains: the tuned, the paper's and the
default gains on the tracking cases, each a run of its own (no fault, the mix's model and
profile), in one campaign; a Markdown report and the gain file."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from contract.scenario import load_case
from controller.laws.gain_file import write_gain_file
from controller.laws.gains import Gains, resolve_preset
from hil.campaigns.campaign_file import CampaignFile
from hil.campaigns.gain_search import search_space
from hil.campaigns.run_config import RunConfig, frozen_pairs
from hil.campaigns.run_store import RunStore
from hil.campaigns.tuner import TuneResult

GAIN_SETS = ("paper", "default", "tuned")
"""The report's columns."""


def report_campaign(
    template: RunConfig, law: str, tuned: Gains, cases: list[str]
) -> tuple[CampaignFile, dict[tuple[str, str], RunConfig]]:
    """Each case with each gain set (the template's model, profile and rig, no fault, the
    case's full length), and which run is which (case, gain set)."""
    gains = {"paper": resolve_preset(law, "paper"), "default": resolve_preset(law, "default")}
    gains["tuned"] = tuned
    clean = replace(
        template,
        law=law,
        duration_s=None,
        jitter="none",
        faults=(),
        seed=None,
        payload_kg=None,
        extra=(),
    )
    runs = {
        (case, name): replace(clean, case=case, gains=frozen_pairs(gains[name].as_dict()))
        for case in cases
        for name in GAIN_SETS
    }
    unique = tuple(dict.fromkeys(runs.values()))  # paper = default for the baselines
    return CampaignFile(f"tune-{law}-report", unique, ("mrmse_joint_deg",), "hil tune"), runs


def report_markdown(
    law: str,
    result: TuneResult,
    mix: CampaignFile,
    metric: str,
    runs: dict[tuple[str, str], RunConfig],
    cases: list[str],
    store: RunStore,
    notes=(),
) -> str:
    """The search's outcome and the table of the cases."""
    lines = [f"# hil tune: {law.upper()}", ""]
    lines.append(
        f"Searched {', '.join(value.name for value in search_space(law))} over "
        f"{result.finished} trials ({result.refused} more refused by the observer check "
        f"without a run); each trial {len(mix.runs)} run(s) of {mix.name} "
        f"({mix.source}); the score is the mean {metric} (a run that did not finish "
        "counts 90)."
    )
    if result.best_value is not None:
        lines.append("")
        lines.append(
            f"Best: trial {result.best_number}, score {result.best_value:.4g}"
            + (
                f"; the default gains scored {result.default_value:.4g}"
                if result.default_value is not None
                else ""
            )
            + "."
        )
    if cases:
        lines += ["", "## On the cases (no fault, full length)", ""]
        header = " | ".join(f"{name} MRMSE_J [deg] | {name} MRMSE_C [mm]" for name in GAIN_SETS)
        lines += [f"| case | {header} |", "|---" * (1 + 2 * len(GAIN_SETS)) + "|"]
        for case in cases:
            cells = []
            for name in GAIN_SETS:
                result_ = store.result(runs[(case, name)]) or {}
                joint, cart = result_.get("mrmse_joint_deg"), result_.get("mrmse_cart_mm")
                text = "—" if joint is None else f"{joint:.4f}"
                text += " | " + ("—" if cart is None else f"{cart:.3f}")
                if result_.get("error"):
                    text += f" (stopped: {result_['error']})"
                cells.append(text)
            lines.append(f"| {load_case(case).name} | " + " | ".join(cells) + " |")
    lines += ["", *notes] if notes else []
    return "\n".join(lines) + "\n"


def write_best_gains(path: Path, law: str, result: TuneResult, study_path: Path) -> None:
    """The best trial's gains as a gain preset file (``hil run --gains FILE``)."""
    assert result.best_gains is not None
    write_gain_file(
        path,
        law,
        result.best_gains,
        [
            f"{law.upper()} gains found by hil tune: trial {result.best_number} of the "
            f"study in {study_path.name}, score {result.best_value:.6g}",
            f"hil run --law {law} --gains {path.name} …",
        ],
    )
