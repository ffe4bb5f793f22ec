"""``hil campaign jitter``: tracking error against the size of a timing fault, per law.

The sweep is the shipped campaign file ``jitter.toml``: for each law, one run per Sync0
jitter level (Gaussian, standard deviation in µs, on every drive, no frame loss) and one
per frame-loss level (every slave loses each frame with that probability from t = 0, no
jitter); the zero of both sweeps is one clean run (the same identity). Here is what the
command adds to the campaign's own tables: the levels it is given, and the outputs it
has always written (``campaign.json``, ``table.md``, ``campaign.png``, a directory per
run). A run the master safety-stops (frame loss trips the consecutive-failure limit at
high rates) is kept in the table with its error and its cycles.
"""

from __future__ import annotations

from pathlib import Path

from contract.errors import ConfigError
from hil.campaigns.run_config import RunConfig


def parse_levels(text: str, what: str, maximum: float) -> tuple[float, ...]:
    """Comma-separated levels, each in [0, maximum] (ConfigError with the reason)."""
    try:
        levels = tuple(float(part) for part in text.split(",") if part.strip())
    except ValueError:
        raise ConfigError(f"{what}: expected comma-separated numbers, got {text!r}") from None
    if not levels or not all(0.0 <= level <= maximum for level in levels):
        raise ConfigError(f"{what}: expected numbers in [0, {maximum:g}], got {text!r}")
    return levels


def run_levels(run: RunConfig) -> tuple[float, float]:
    """The run's jitter σ [µs] and frame loss [%] (0 for the sweep it is not in)."""
    labels = dict(run.extra)
    return float(labels.get("jitter_std_us", 0.0)), float(labels.get("loss_percent", 0.0))


def run_name(run: RunConfig) -> str:
    """The run's directory name in the command's output."""
    jitter, loss = run_levels(run)
    return f"{run.law}_jitter{jitter:g}us_loss{loss:g}pct"


ROW_KEYS = (
    "mrmse_joint_deg",
    "mrmse_cart_mm",
    "cycles",
    "wkc_errors",
    "missed_cycles",
    "error",
)
"""What a campaign row takes from its run's result."""


def campaign_row(run: RunConfig, result: dict | None) -> dict:
    """The table's row of one run (``result`` None: the run wrote none)."""
    jitter, loss = run_levels(run)
    row: dict = {"law": run.law, "jitter_std_us": jitter, "loss_percent": loss}
    if result is None:
        return {**row, **dict.fromkeys(ROW_KEYS), "error": "no result written"}
    return {**row, **{key: result.get(key) for key in ROW_KEYS}}


def campaign_table(rows: list[dict]) -> str:
    """Markdown: one table per sweep, one row per level, one column pair per law."""
    laws = list(dict.fromkeys(row["law"] for row in rows))

    def cell(row: dict | None) -> str:
        if row is None:
            return "— | —"
        joint, cart = row.get("mrmse_joint_deg"), row.get("mrmse_cart_mm")
        text = "—" if joint is None else f"{joint:.4f}"
        text += " | " + ("—" if cart is None else f"{cart:.3f}")
        if row.get("error"):
            text += f" (stopped after {row.get('cycles') or 0} cycles)"
        return text

    def sweep(title: str, key: str, unit: str, other: str) -> list[str]:
        levels = sorted({row[key] for row in rows if row[other] == 0})
        header = f"| {title} [{unit}] | " + " | ".join(
            f"{law.upper()} MRMSE_J [deg] | {law.upper()} MRMSE_C [mm]" for law in laws
        )
        lines = [header + " |", "|---" * (1 + 2 * len(laws)) + "|"]
        for level in levels:
            cells = []
            for law in laws:
                match = [r for r in rows if r["law"] == law and r[key] == level and r[other] == 0]
                cells.append(cell(match[0] if match else None))
            lines.append(f"| {level:g} | " + " | ".join(cells) + " |")
        return lines

    lines = ["# Fault campaign: tracking error against the fault's size", ""]
    lines += ["## Sync0 jitter (Gaussian, every drive), no frame loss", ""]
    lines += sweep("jitter σ", "jitter_std_us", "µs", "loss_percent")
    lines += ["", "## Frame loss (every slave, each cycle), no jitter", ""]
    lines += sweep("frame loss", "loss_percent", "%", "jitter_std_us")
    return "\n".join(lines) + "\n"


def campaign_figure(path: Path, rows: list[dict]) -> None:
    """MRMSE_J against jitter σ and against frame loss, one line per law (log scale)."""
    from hil.figures import _pyplot

    pyplot = _pyplot()
    figure, (jitter_axes, loss_axes) = pyplot.subplots(1, 2, figsize=(10, 4.2))
    laws = list(dict.fromkeys(row["law"] for row in rows))
    for law in laws:
        for axes, key, other in (
            (jitter_axes, "jitter_std_us", "loss_percent"),
            (loss_axes, "loss_percent", "jitter_std_us"),
        ):
            sweep = sorted(
                (row[key], row["mrmse_joint_deg"], bool(row.get("error")))
                for row in rows
                if row["law"] == law and row[other] == 0 and row["mrmse_joint_deg"] is not None
            )
            # A run the master stopped scored a few cycles only: a cross, off the line.
            full = [(level, value) for level, value, stopped in sweep if not stopped]
            stopped = [(level, value) for level, value, stopped in sweep if stopped]
            if full:
                (line,) = axes.plot(*zip(*full, strict=True), marker="o", label=law.upper())
                color = line.get_color()
            else:
                color = None
            if stopped:
                axes.plot(*zip(*stopped, strict=True), "x", color=color, markersize=9)
    for axes, label in (
        (jitter_axes, "Sync0 jitter σ [µs]"),
        (loss_axes, "frame loss per slave [%]"),
    ):
        axes.set_xlabel(label)
        axes.set_ylabel("MRMSE_J [deg]")
        axes.set_yscale("log")
        axes.grid(True, which="both", alpha=0.3)
        axes.legend()
    figure.suptitle(
        "Tracking error against the fault's size (×: the master safety-stopped the run)"
    )
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    pyplot.close(figure)
