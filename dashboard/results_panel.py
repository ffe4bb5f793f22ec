"""The results panel: one row per finished run, newest first (MRMSE_J, MRMSE_C).

The rows come from the master's status answer (``results``, see
:mod:`controller.master.run_control`); the figures are the run's own, as in its result.json.
"""

from __future__ import annotations

from dashboard.markup import FAULT_COLOR, MUTED_COLOR, header_cell, table, value_cell

ROWS_SHOWN = 12
"""Runs listed at most (the newest)."""


def _reference(row: dict) -> str:
    case = row.get("case")
    return f"case {case}" if case else str(row.get("trajectory") or "—")


def _figure(value: object, digits: int) -> str:
    return f"{value:.{digits}f}" if isinstance(value, (int, float)) else "—"


def results_panel_html(results: list[dict] | None) -> str:
    """A table of the finished runs, or a line saying there are none yet."""
    if not results:
        return (
            f'<div data-field="results-none" style="font-size:0.8em;color:{MUTED_COLOR}">'
            "No finished run yet.</div>"
        )
    rows = [
        header_cell("#")
        + header_cell("law", "left")
        + header_cell("reference", "left")
        + header_cell("MRMSE_J [°]")
        + header_cell("MRMSE_C [mm]")
    ]
    for row in reversed(results[-ROWS_SHOWN:]):
        run = row.get("run")
        error = row.get("error")
        rows.append(
            value_cell(f"result-run-{run}", str(run))
            + value_cell(f"result-law-{run}", str(row.get("law") or "—"), align="left")
            + value_cell(
                f"result-reference-{run}",
                _reference(row) + (" (error)" if error else ""),
                FAULT_COLOR if error else None,
                align="left",
            )
            + value_cell(f"result-mrmse-joint-deg-{run}", _figure(row.get("mrmse_joint_deg"), 4))
            + value_cell(f"result-mrmse-cart-mm-{run}", _figure(row.get("mrmse_cart_mm"), 3))
        )
    return table(rows)
