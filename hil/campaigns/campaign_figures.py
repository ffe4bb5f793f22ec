"""A campaign's figures: each metric against each swept fault size (and the payload), a
line per law with the spread over seeds as a band (mean ± one standard deviation), or,
for values drawn at random (more than :data:`MOST_LEVELS` of them), every run as a
point; one PNG per metric."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

FAULT_SIZES = {
    "jitter_std_us": "Sync0 jitter σ [µs]",
    "loss_percent": "frame loss [%]",
    "burst_cycles": "burst of lost frames [cycles]",
}
"""Fault sizes a figure's x axis can be (0: no such fault), and their labels."""

SWEEPS = {**FAULT_SIZES, "payload_kg": "payload [kg]"}
"""Everything a figure's x axis can be."""

MOST_LEVELS = 12
"""More distinct values than this: drawn, not swept; plotted run by run."""


def campaign_figures(frame: pd.DataFrame, metrics, directory: Path, name: str) -> list[Path]:
    """Write ``DIR/figure_<metric>.png`` for each numeric metric with a sweep to plot
    against (none: no figure); return the paths."""
    sweeps = [key for key in SWEEPS if key in frame and frame[key].nunique(dropna=True) > 1]
    if not sweeps:
        return []
    frame = frame[frame["ok"]]
    paths = []
    for metric in metrics:
        if metric not in frame or not pd.api.types.is_numeric_dtype(frame[metric]):
            continue
        figure, axes = plt.subplots(1, len(sweeps), figsize=(5.5 * len(sweeps), 4), squeeze=False)
        for axis, sweep in zip(axes[0], sweeps, strict=True):
            drawn = frame[sweep].nunique(dropna=True) > MOST_LEVELS
            others = [key for key in sweeps if key != sweep and key in FAULT_SIZES]
            # A sweep's own runs: the other faults at their zero (drawn: every run).
            rows = frame if drawn or not others else frame[(frame[others] == 0).all(axis=1)]
            for law, runs in rows.groupby("law", sort=False):
                if drawn:
                    axis.plot(runs[sweep], runs[metric], ".", alpha=0.6, label=law.upper())
                    continue
                stats = runs.groupby(sweep)[metric].agg(["mean", "std", "count"]).sort_index()
                axis.plot(stats.index, stats["mean"], marker="o", label=law.upper())
                spread = stats["std"].fillna(0.0)
                axis.fill_between(
                    stats.index, stats["mean"] - spread, stats["mean"] + spread, alpha=0.2
                )
            axis.set_xlabel(SWEEPS[sweep])
            axis.set_ylabel(metric)
            values = rows[metric].dropna()
            if len(values) and values.min() > 0 and values.max() > 20 * values.min():
                axis.set_yscale("log")  # laws an order of magnitude apart all stay visible
            axis.grid(True, alpha=0.3)
            axis.legend()
        figure.suptitle(
            f"{name}: {metric} (mean ± std over seeds and whatever else varies; "
            "drawn values: each run)"
        )
        figure.tight_layout()
        path = Path(directory) / f"figure_{metric}.png"
        figure.savefig(path, dpi=110)
        plt.close(figure)
        paths.append(path)
    return paths
