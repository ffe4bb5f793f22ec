"""``hil reproduce``: the paper's comparison, every law on every case.

The runs are the shipped campaign file ``reproduce.toml`` (the cases and laws the command
is given in place of the file's); here is what the command has always written from their
results: ``results.json`` (the list of results, case by case, law by law), ``table.md``
(MRMSE_J and MRMSE_C per law, one table per case), ``mrmse_joint.png``,
``mrmse_cart.png`` and a directory per run, ``case_{case}_{law}``.
"""

from __future__ import annotations

import json
from pathlib import Path

from hil.campaigns.run_config import RunConfig


def comparison_table(results: list[dict], cases: list[str], laws: list[str]) -> str:
    """Markdown: one table per case (by name), one row per law."""

    def cell(value, digits: int) -> str:
        return "—" if value is None else f"{value:.{digits}f}"

    lines = ["# Tracking comparison", ""]
    for case in cases:
        rows = [r for r in results if r.get("case") == case]
        lines += [
            f"## Case {case}",
            "",
            "| law | MRMSE_J [deg] | MRMSE_C [mm] | MRMSE_C, ground truth [mm] | error |",
            "|---|---|---|---|---|",
        ]
        for law in laws:
            found = [r for r in rows if r["law"] == law]
            if not found:
                lines.append(f"| {law.upper()} | — | — | — | not run |")
                continue
            r = found[0]
            lines.append(
                f"| {law.upper()} | {cell(r['mrmse_joint_deg'], 4)} | "
                f"{cell(r.get('mrmse_cart_mm'), 3)} | {cell(r.get('mrmse_cart_true_mm'), 3)} | "
                f"{r['error'] or ''} |"
            )
        lines.append("")
    return "\n".join(lines)


def run_name(run: RunConfig, case_names: dict[str, str]) -> str:
    """The run's directory name in the command's output (``case_names``: the case as
    given → its name)."""
    return f"case_{case_names[run.case]}_{run.law}"


def write_comparison(
    out: Path, results: list[dict], cases: list[str], laws: list[str], notes=()
) -> str:
    """``results.json``, ``table.md`` (``notes`` under it, e.g. the bit check's line) and
    the two figures in ``out``; returns the table."""
    from hil.figures import comparison_figure

    (out / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    table = comparison_table(results, cases, laws) + "".join(f"{note}\n" for note in notes)
    (out / "table.md").write_text(table)
    for key, label, name in (
        ("mrmse_joint_deg", "MRMSE_J [deg]", "mrmse_joint.png"),
        ("mrmse_cart_mm", "MRMSE_C [mm]", "mrmse_cart.png"),
    ):
        figure = {
            f"case {case}": {r["law"]: r.get(key) for r in results if r.get("case") == case}
            for case in cases
        }
        comparison_figure(out / name, figure, label)
    return table
