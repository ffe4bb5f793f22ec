"""The master panel: what the master is doing and how the bus keeps up.

Cycle, phase, working counter, WKC errors, missed cycles, lateness and execution time
come with every telemetry message; law, case, model, mode and cycle time from the
master's status answer (once a second).
"""

from __future__ import annotations

import html

from contract.telemetry_window import TelemetryWindow
from contract.wire import MasterPhase, Telemetry
from dashboard.markup import (
    FAULT_COLOR,
    MUTED_COLOR,
    OK_COLOR,
    WARNING_COLOR,
    Field,
    fields_table,
    number,
)

TELEMETRY_STALE_S = 2.0
"""No telemetry for this long: the master is not running (or not reachable) [s]."""

PHASE_COLORS = {
    MasterPhase.BRINGING_UP: WARNING_COLOR,
    MasterPhase.RUNNING: OK_COLOR,
    MasterPhase.STOPPING: WARNING_COLOR,
    MasterPhase.SAFETY_STOP: FAULT_COLOR,
    MasterPhase.STOPPED: MUTED_COLOR,
    MasterPhase.IDLE: MUTED_COLOR,
}
"""How each phase is coloured."""


def _link(telemetry_age_s: float | None) -> Field:
    if telemetry_age_s is None:
        return Field("telemetry", "link", "waiting", MUTED_COLOR)
    if telemetry_age_s > TELEMETRY_STALE_S:
        return Field("telemetry", "link", f"none for {telemetry_age_s:.0f} s", FAULT_COLOR)
    return Field("telemetry", "link", "live", OK_COLOR)


def _telemetry_fields(
    telemetry: Telemetry | None, cycle_s: float | None, stale: bool
) -> list[Field]:
    if telemetry is None:
        return [Field("phase", "phase", "—")]
    complete = telemetry.working_counter == telemetry.expected_working_counter
    # A master that stopped publishing is not "RUNNING": say it is the last phase seen.
    phase = (
        Field("phase", "phase", f"{telemetry.phase.name} (last seen)", MUTED_COLOR)
        if stale
        else Field("phase", "phase", telemetry.phase.name, PHASE_COLORS[telemetry.phase])
    )
    return [
        phase,
        Field("cycle", "cycle", str(telemetry.cycle)),
        Field(
            "bus time",
            "bus-time-s",
            number(telemetry.cycle * cycle_s if cycle_s else None, 2, "s"),
        ),
        Field("run time", "run-time-s", number(telemetry.time_ns / 1e9, 2, "s")),
        Field(
            "WKC",
            "working-counter",
            f"{telemetry.working_counter}/{telemetry.expected_working_counter}",
            OK_COLOR if complete else FAULT_COLOR,
        ),
        Field(
            "WKC errors",
            "wkc-errors",
            str(telemetry.wkc_errors),
            FAULT_COLOR if telemetry.wkc_errors else None,
        ),
        Field(
            "missed cycles",
            "missed-cycles",
            str(telemetry.missed_cycles),
            FAULT_COLOR if telemetry.missed_cycles else None,
        ),
        Field("lateness", "lateness-us", number(telemetry.lateness_ns / 1e3, 1, "µs")),
        Field("execution", "execution-us", number(telemetry.execution_ns / 1e3, 1, "µs")),
    ]


def _recent_fields(recent: TelemetryWindow | None) -> list[Field]:
    """Realtime (the master is ever late): how the last second went."""
    late_us = recent.worst_lateness_us() if recent is not None else None
    if not late_us:
        return []
    share = recent.short_wkc_share()
    return [
        Field(
            "short WKC, last s",
            "recent-short-wkc",
            "—" if share is None else f"{100 * share:.1f} %",
            FAULT_COLOR if share else OK_COLOR,
        ),
        Field("lateness, last s (max)", "recent-lateness-us", number(late_us, 0, "µs")),
    ]


def master_panel_html(
    telemetry: Telemetry | None,
    status: dict | None,
    telemetry_age_s: float | None,
    decode_errors: int,
    recent: TelemetryWindow | None = None,
) -> str:
    """The panel's HTML from the latest telemetry and status (either may be None), and in
    realtime the last second (``recent``)."""
    status = status or {}
    cycle_s = status.get("cycle_s")
    stale = telemetry_age_s is not None and telemetry_age_s > TELEMETRY_STALE_S
    fields = [_link(telemetry_age_s), *_telemetry_fields(telemetry, cycle_s, stale)]
    fields += _recent_fields(recent)
    fields += [
        Field("law", "law", str(status.get("law") or "—")),
        Field("case", "case", str(status.get("case") or "—")),
        Field("model", "model", str(status.get("model") or "—")),
        Field("mode", "mode", _mode(status)),
        Field("cycle time", "cycle-time-ms", number(cycle_s * 1e3 if cycle_s else None, 3, "ms")),
        Field("trajectory", "trajectory", str(status.get("trajectory") or "—")),
        Field(
            "following error",
            "following-error-window",
            str(status.get("following_error_window") or "—"),
            FAULT_COLOR if status.get("following_error") else None,
        ),
        Field(
            "refused msgs",
            "decode-errors",
            str(decode_errors),
            FAULT_COLOR if decode_errors else None,
        ),
    ]
    panel = fields_table(fields)
    if status.get("error"):
        # Below the table, wrapped: an error names states and keys, too long for a cell.
        panel += (
            f'<div style="font-size:0.8em;color:{FAULT_COLOR};overflow-wrap:anywhere">'
            f'error: <span data-field="error">{html.escape(str(status["error"]))}</span></div>'
        )
    return panel


def _mode(status: dict) -> str:
    """The pacing as a user reads it: lockstep paced to the clock is not lockstep flat out."""
    mode = str(status.get("mode") or "—")
    return f"{mode}, paced to the clock" if status.get("paced") else mode
