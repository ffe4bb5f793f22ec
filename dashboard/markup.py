"""Small HTML building blocks shared by the dashboard's panels.

Every value is escaped: a case name comes from a file a user wrote. Each displayed value
carries a ``data-field`` attribute naming it, so a test (or a user's script) can read
what the page shows from the DOM.
"""

from __future__ import annotations

import html
from dataclasses import dataclass

OK_COLOR = "#2b8a3e"
"""Text colour of a healthy state (OP, Operation enabled, running)."""

WARNING_COLOR = "#e67700"
"""Text colour of a transitional state (bring-up, SAFE-OP, switched on)."""

FAULT_COLOR = "#c92a2a"
"""Text colour of a fault (AL error flag, CiA 402 fault, safety stop)."""

MUTED_COLOR = "#868e96"
"""Text colour of labels and of values not known yet."""

TABLE_STYLE = (
    "width:100%;border-collapse:collapse;font-size:0.8em;"
    "font-variant-numeric:tabular-nums;line-height:1.35"
)
"""Inline style of every panel table (the page has no style sheet of ours)."""


def value_cell(field: str, text: str, color: str | None = None, align: str = "right") -> str:
    """A ``<td>`` showing ``text``, named ``field`` for readers of the DOM."""
    style = f"text-align:{align};padding:0 6px 0 2px;white-space:nowrap"
    if color:
        style += f";color:{color};font-weight:600"
    return f'<td data-field="{html.escape(field)}" style="{style}">{html.escape(text)}</td>'


def label_cell(text: str) -> str:
    """A ``<td>`` with a muted label."""
    return f'<td style="color:{MUTED_COLOR};padding:0 2px">{html.escape(text)}</td>'


def header_cell(text: str, align: str = "right") -> str:
    """A ``<th>`` column title."""
    return (
        f'<th style="text-align:{align};font-weight:600;padding:0 2px;'
        f'border-bottom:1px solid #dee2e6">{html.escape(text)}</th>'
    )


def table(rows: list[str]) -> str:
    """A table of ``rows`` (each a sequence of cells without the ``<tr>``)."""
    body = "".join(f"<tr>{row}</tr>" for row in rows)
    return f'<table style="{TABLE_STYLE}">{body}</table>'


@dataclass(frozen=True)
class Field:
    """One labelled value of a panel."""

    label: str
    """What the value is, as shown."""
    name: str
    """Its ``data-field`` name."""
    text: str
    """The value as shown."""
    color: str | None = None
    """Text colour (None: the page's)."""


def fields_table(fields: list[Field], per_row: int = 2) -> str:
    """``per_row`` label–value pairs to a row: compact enough for a side panel."""
    rows = []
    for start in range(0, len(fields), per_row):
        chunk = fields[start : start + per_row]
        rows.append(
            "".join(label_cell(f.label) + value_cell(f.name, f.text, f.color) for f in chunk)
        )
    return table(rows)


def number(value: float | None, digits: int, unit: str = "") -> str:
    """``value`` with ``digits`` decimals and a unit, or an em dash if unknown."""
    if value is None:
        return "—"
    return f"{value:.{digits}f}{' ' + unit if unit else ''}"
