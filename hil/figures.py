"""PNG figures of runs: tracking errors over time, repeatability stops, comparisons.

matplotlib runs with its file-only backend, so figures need no display.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as pyplot

    return pyplot


def tracking_figure(
    path: Path,
    time_s: np.ndarray,
    joint_error_deg: np.ndarray,
    cartesian_error_mm: np.ndarray,
    title: str,
) -> None:
    """Joint errors q − q_r [deg] and flange errors x, y, z [mm] against time."""
    pyplot = _pyplot()
    figure, (joints, cartesian) = pyplot.subplots(2, 1, figsize=(10, 7), sharex=True)
    for j in range(joint_error_deg.shape[1]):
        joints.plot(time_s, joint_error_deg[:, j], linewidth=0.8, label=f"J{j + 1}")
    joints.set_ylabel("joint error [deg]")
    joints.legend(ncol=6, fontsize="small", loc="upper right")
    joints.grid(True, alpha=0.3)
    for axis, name in enumerate("xyz"):
        cartesian.plot(time_s, cartesian_error_mm[:, axis], linewidth=0.8, label=name)
    cartesian.plot(
        time_s, np.linalg.norm(cartesian_error_mm, axis=1), "k", linewidth=0.8, label="|e|"
    )
    cartesian.set_ylabel("flange error [mm]")
    cartesian.set_xlabel("time [s]")
    cartesian.legend(ncol=4, fontsize="small", loc="upper right")
    cartesian.grid(True, alpha=0.3)
    figure.suptitle(title)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    pyplot.close(figure)


def repeatability_figure(
    path: Path,
    target_mm: Sequence[float],
    stops_mm: np.ndarray,
    true_stops_mm: np.ndarray | None,
    circle_centre_mm: Sequence[float],
    circle_radius_mm: float,
    title: str,
) -> None:
    """The stops around the target in the x–y plane, with their enclosing circle."""
    pyplot = _pyplot()
    figure, axes = pyplot.subplots(figsize=(6, 6))
    # Micrometres: the stops of a good controller lie within a few of them.
    scale = 1e3
    origin = np.asarray(target_mm[:2], dtype=float)
    encoder = (np.asarray(stops_mm)[:, :2] - origin) * scale
    axes.plot(encoder[:, 0], encoder[:, 1], "o", label="stops (encoders)")
    if true_stops_mm is not None:
        truth = (np.asarray(true_stops_mm)[:, :2] - origin) * scale
        axes.plot(truth[:, 0], truth[:, 1], "x", label="stops (ground truth)")
    centre = (np.asarray(circle_centre_mm[:2], dtype=float) - origin) * scale
    angle = np.linspace(0, 2 * np.pi, 200)
    radius = circle_radius_mm * scale
    axes.plot(
        centre[0] + radius * np.cos(angle),
        centre[1] + radius * np.sin(angle),
        "--",
        label=f"enclosing circle, r = {circle_radius_mm * 1e3:.2f} µm",
    )
    axes.plot([0], [0], "k+", markersize=14, label="target")
    axes.set_xlabel("x − target [µm]")
    axes.set_ylabel("y − target [µm]")
    axes.set_aspect("equal", adjustable="datalim")
    axes.grid(True, alpha=0.3)
    axes.legend(fontsize="small")
    axes.set_title(title)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    pyplot.close(figure)


def comparison_figure(path: Path, table: dict[str, dict[str, float | None]], ylabel: str) -> None:
    """Grouped bars: ``table[case][law]`` → value."""
    pyplot = _pyplot()
    cases = list(table)
    laws = sorted({law for row in table.values() for law in row})
    figure, axes = pyplot.subplots(figsize=(8, 4.5))
    width = 0.8 / max(1, len(laws))
    for i, law in enumerate(laws):
        values = [table[case].get(law) or 0.0 for case in cases]
        axes.bar(np.arange(len(cases)) + i * width, values, width, label=law.upper())
    axes.set_xticks(np.arange(len(cases)) + width * (len(laws) - 1) / 2, cases)
    axes.set_ylabel(ylabel)
    axes.grid(True, axis="y", alpha=0.3)
    axes.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    pyplot.close(figure)


def comparison_traces_figure(
    path: Path,
    time_s: np.ndarray,
    error_a_deg: np.ndarray,
    error_b_deg: np.ndarray,
    names: tuple[str, str],
    parting_s: float | None,
) -> None:
    """Two runs' joint errors [deg] per joint, and their difference, against time; the
    instant they part marked (``hil compare``)."""
    pyplot = _pyplot()
    joints = error_a_deg.shape[1]
    figure, axes = pyplot.subplots(joints + 1, 1, figsize=(10, 2 + 1.6 * joints), sharex=True)
    for j in range(joints):
        axes[j].plot(time_s, error_a_deg[:, j], linewidth=0.8, label=f"A: {names[0]}")
        axes[j].plot(time_s, error_b_deg[:, j], linewidth=0.8, label=f"B: {names[1]}")
        axes[j].set_ylabel(f"J{j + 1} [deg]")
        axes[j].grid(True, alpha=0.3)
    axes[0].legend(fontsize="x-small", loc="upper right")
    difference = error_b_deg - error_a_deg
    for j in range(joints):
        axes[-1].plot(time_s, difference[:, j], linewidth=0.8, label=f"J{j + 1}")
    axes[-1].set_ylabel("B − A [deg]")
    axes[-1].legend(ncol=joints, fontsize="x-small", loc="upper right")
    axes[-1].grid(True, alpha=0.3)
    axes[-1].set_xlabel("tracked time [s]")
    if parting_s is not None:
        for axis in axes:
            axis.axvline(parting_s, color="k", linestyle="--", linewidth=0.8)
    figure.suptitle("Joint errors q − q_r, run B against run A")
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    pyplot.close(figure)
