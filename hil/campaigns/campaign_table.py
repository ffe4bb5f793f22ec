"""A campaign's results as tables: every run's configuration and metrics in one table
(Parquet and CSV, through pandas and pyarrow), a summary per law and fault size with the
spread over seeds (Markdown), and the figures (:mod:`hil.campaigns.campaign_figures`)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pandas as pd

from hil.campaigns.campaign_figures import MOST_LEVELS, campaign_figures
from hil.campaigns.campaign_file import DERIVED_KEYS, CampaignFile
from hil.campaigns.run_store import RunStore

CONFIG_COLUMNS = (
    "law",
    "gains",
    "case",
    "trajectory",
    "duration_s",
    "model",
    "seed",
    "profile",
    "payload_kg",
    "jitter",
    "rig",
)
"""The configuration's columns, first in the table."""

FOLLOWING_ERROR_COLUMN = "stopped_by_following_error"
"""Which joint's following-error window stopped the run, how far out, when (empty: it
did not). Such a run's metrics cover its short stretch only: the summary leaves them
out of its means and counts the stopped runs instead."""


def campaign_frame(campaign: CampaignFile, store: RunStore) -> pd.DataFrame:
    """One row per run: its identity, configuration, labels, metrics and outcome."""
    rows = []
    for run in campaign.runs:
        values = run.as_json()
        row = {"run_id": run.run_id(), **{key: values[key] for key in CONFIG_COLUMNS}}
        row.update(values["extra"])
        row["layers"] = json.dumps(values["layers"], sort_keys=True) if values["layers"] else ""
        if isinstance(values["gains"], dict):
            # A run's own gains: named by their file (or a digest), whole in their own cell.
            whole = json.dumps(values["gains"], sort_keys=True)
            digest = hashlib.sha256(whole.encode()).hexdigest()[:8]
            row["gains"] = values["extra"].get("gain_file") or f"own {digest}"
            row["gain_values"] = whole
        row["faults"] = "; ".join(values["faults"])
        outcome = store.outcome(run)
        result = (outcome or {}).get("result") or {}
        for metric in campaign.metrics:
            row[metric] = result.get(metric)
        trip = result.get("following_error")
        row[FOLLOWING_ERROR_COLUMN] = (
            f"J{trip['joint']} {trip['error_deg']:+.1f}° at cycle {trip['cycle']}" if trip else ""
        )
        row["ok"] = bool(outcome and outcome.get("ok"))
        row["failure"] = None if outcome is None or outcome.get("ok") else outcome.get("error")
        row["wall_s"] = (outcome or {}).get("wall_s")
        rows.append(row)
    # A run of another grid has no label of a sweep it is not in: it is at that sweep's
    # zero when its settings say so (no jitter, no frame loss).
    implied = {
        "jitter_std_us": lambda row: 0.0 if row["jitter"] == "none" else None,
        "loss_percent": lambda row: None if "frame_loss" in row["faults"] else 0.0,
    }
    for key, zero in implied.items():
        if any(key in row for row in rows):
            for row in rows:
                row.setdefault(key, zero(row))
    return pd.DataFrame(rows)


def group_keys(frame: pd.DataFrame) -> list[str]:
    """What a summary groups by: the columns that vary across the campaign, but the seed
    and values drawn at random (more than MOST_LEVELS of them: a group per run would
    summarise nothing; the figures show them run by run)."""
    candidates = [
        c
        for c in frame.columns
        if c not in ("run_id", "seed", "ok", "failure", "wall_s", FOLLOWING_ERROR_COLUMN)
    ]
    return [
        column
        for column in candidates
        if column in CONFIG_COLUMNS or column in (*DERIVED_KEYS, "layers")
        if 1 < frame[column].astype(str).nunique(dropna=False) <= MOST_LEVELS
    ]


def summary_markdown(campaign: CampaignFile, frame: pd.DataFrame, notes=()) -> str:
    """Mean ± standard deviation over seeds of each numeric metric, per group, without
    the runs the following-error window stopped (counted in a column of their own when
    there are any); ``notes`` (e.g. the bit check's line) under the table."""
    keys = group_keys(frame) or ["law"]
    drawn = [
        column
        for column in frame.columns
        if column in (*CONFIG_COLUMNS, *DERIVED_KEYS)
        and column != "seed"
        and frame[column].astype(str).nunique(dropna=False) > MOST_LEVELS
    ]
    numeric = [
        m for m in campaign.metrics if m in frame and pd.api.types.is_numeric_dtype(frame[m])
    ]
    lines = [f"# Campaign {campaign.name}: summary", ""]
    lines.append(
        f"{len(frame)} runs, {int(frame['ok'].sum())} with a result; grouped by "
        f"{', '.join(keys)}; mean ± standard deviation over the seeds (n runs)"
        + (f" and the values drawn ({', '.join(drawn)})" if drawn else "")
        + "."
    )
    stops = FOLLOWING_ERROR_COLUMN in frame and bool((frame[FOLLOWING_ERROR_COLUMN] != "").any())
    stopped_column = ["stopped by the following error"] if stops else []
    lines += ["", "| " + " | ".join([*keys, *numeric, *stopped_column, "n"]) + " |"]
    lines.append("|" + "---|" * (len(keys) + len(numeric) + len(stopped_column) + 1))
    for group, rows in frame.groupby(keys, sort=False, dropna=False):
        group = group if isinstance(group, tuple) else (group,)
        cells = [str(value) for value in group]
        stopped = rows[FOLLOWING_ERROR_COLUMN] != "" if stops else None
        for metric in numeric:
            values = (rows[metric] if stopped is None else rows[metric][~stopped]).dropna()
            if values.empty:
                cells.append("—")
            elif len(values) == 1:
                cells.append(f"{values.iloc[0]:.4g}")
            else:
                cells.append(f"{values.mean():.4g} ± {values.std():.2g}")
        if stopped is not None:
            cells.append(str(int(stopped.sum())))
        cells.append(str(len(rows)))
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", *notes] if notes else []
    return "\n".join(lines) + "\n"


def write_tables(campaign: CampaignFile, store: RunStore, notes=()) -> dict[str, Path]:
    """``runs.parquet``, ``runs.csv`` and ``summary.md`` in the store's directory."""
    frame = campaign_frame(campaign, store)
    paths = {
        "parquet": store.root / "runs.parquet",
        "csv": store.root / "runs.csv",
        "summary": store.root / "summary.md",
    }
    frame.to_parquet(paths["parquet"], index=False)
    frame.to_csv(paths["csv"], index=False)
    paths["summary"].write_text(summary_markdown(campaign, frame, notes))
    for figure in campaign_figures(frame, campaign.metrics, store.root, campaign.name):
        paths[figure.stem] = figure
    return paths
