"""The drive panels: each slave's EtherCAT and CiA 402 state as the master last saw it.

From :class:`~contract.wire.SlaveTelemetry` (the master's copy of each slave's latest
TxPDO), never from the drives' mailboxes: the dashboard adds no traffic to the bus.
"""

from __future__ import annotations

import html

from contract.cia402 import InvalidStatuswordError, PowerState, power_state_from_statusword
from contract.ethercat import AL_STATE_MASK, AL_STATUS_ERROR_FLAG, AlState
from contract.wire import SlaveStatus, SlaveTelemetry
from dashboard.markup import (
    FAULT_COLOR,
    MUTED_COLOR,
    OK_COLOR,
    WARNING_COLOR,
    Field,
    fields_table,
)

CARD_STYLE = "border:1px solid #dee2e6;border-radius:4px;padding:3px 5px"
"""Inline style of one drive's card."""

GRID_STYLE = "display:grid;grid-template-columns:1fr;gap:5px"
"""One card per row (a side panel is narrow)."""


def al_state_text(al_state: int) -> tuple[str, str]:
    """The AL status register as shown (``OP``, ``SAFE_OP (error)``…) and its colour."""
    state = al_state & AL_STATE_MASK
    name = AlState(state).name if state in AlState._value2member_map_ else f"0x{state:X}"
    if al_state & AL_STATUS_ERROR_FLAG:
        return f"{name} (error)", FAULT_COLOR
    return name, OK_COLOR if state == AlState.OP else WARNING_COLOR


def power_state_text(statusword: int) -> tuple[str, str]:
    """The CiA 402 state a statusword codes (names as ``hil status`` prints them)."""
    try:
        state = power_state_from_statusword(statusword)
    except InvalidStatuswordError:
        return "invalid statusword", FAULT_COLOR
    if state is PowerState.OPERATION_ENABLED:
        return state.name, OK_COLOR
    if state in (PowerState.FAULT, PowerState.FAULT_REACTION_ACTIVE):
        return state.name, FAULT_COLOR
    return state.name, WARNING_COLOR


def injected_html(name: str, faults: list[str] | None) -> str:
    """The injected faults that act on a target now, one per line (none: "none")."""
    if not faults:
        return (
            f'<div style="font-size:0.8em;color:{MUTED_COLOR}">injected: '
            f'<span data-field="{html.escape(name)}">none</span></div>'
        )
    text = "; ".join(faults)
    return (
        f'<div style="font-size:0.8em;color:{WARNING_COLOR};overflow-wrap:anywhere">injected: '
        f'<span data-field="{html.escape(name)}">{html.escape(text)}</span></div>'
    )


def _card(
    slave: int,
    status: SlaveStatus | None,
    stale: bool,
    wkc_errors: int | None,
    faults: list[str] | None,
) -> str:
    title = (
        f'<div style="font-weight:600;font-size:0.85em">Drive {slave} '
        f'<span style="color:{MUTED_COLOR};font-weight:400">· slave {slave}, J{slave}</span></div>'
    )
    prefix = f"drive-{slave}"
    if status is None:
        body = fields_table([Field("AL", f"{prefix}-al-state", "no reply yet", MUTED_COLOR)])
        body += injected_html(f"{prefix}-injected", faults)
        return f'<div style="{CARD_STYLE}">{title}{body}</div>'
    al_text, al_color = al_state_text(status.al_state)
    power_text, power_color = power_state_text(status.statusword)
    if stale:
        al_color = power_color = MUTED_COLOR
    body = fields_table(
        [
            Field("AL", f"{prefix}-al-state", al_text, al_color),
            Field("CiA 402", f"{prefix}-cia402-state", power_text, power_color),
            Field("statusword", f"{prefix}-statusword", f"0x{status.statusword:04X}"),
            Field("torque", f"{prefix}-torque-per-mille", f"{status.torque_per_mille} ‰"),
            Field(
                "missed Sync0",
                f"{prefix}-missed-sync0",
                str(status.missed_sync_events),
                WARNING_COLOR if status.missed_sync_events else None,
            ),
            Field(
                "Sync0 offset",
                f"{prefix}-sync0-offset-us",
                f"{status.sync0_offset_ns / 1e3:.1f} µs",
            ),
            Field(
                "error code",
                f"{prefix}-error-code",
                f"0x{status.error_code:04X}",
                FAULT_COLOR if status.error_code else None,
            ),
            Field(
                "AL code",
                f"{prefix}-al-status-code",
                f"0x{status.al_status_code:04X}",
                FAULT_COLOR if status.al_status_code else None,
            ),
            Field(
                "WKC errors",
                f"{prefix}-wkc-errors",
                "—" if wkc_errors is None else str(wkc_errors),
                FAULT_COLOR if wkc_errors else None,
            ),
        ]
    )
    body += injected_html(f"{prefix}-injected", faults)
    return f'<div style="{CARD_STYLE}">{title}{body}</div>'


def drive_panel_html(
    slaves: SlaveTelemetry | None,
    slave_count: int,
    stale_for_s: float | None = None,
    wkc_errors: list[int] | None = None,
    faults: dict[str, list[str]] | None = None,
) -> str:
    """One card per slave, 1 to ``slave_count``, and one for the plant's injected faults.

    ``stale_for_s``: how long the master has not reported (None: it reports now); the
    states are then shown greyed, under a line saying how old they are. ``wkc_errors``:
    each slave's cycles with a short working counter in the current run (the master's
    status). ``faults``: the active injected faults by target (``"slave 3"``, ``"plant"``).
    """
    by_slave = {status.slave: status for status in slaves.slaves} if slaves else {}
    stale = stale_for_s is not None and slaves is not None
    faults = faults or {}
    cards = "".join(
        _card(
            slave,
            by_slave.get(slave),
            stale,
            wkc_errors[slave - 1] if wkc_errors and len(wkc_errors) >= slave else None,
            faults.get(f"slave {slave}"),
        )
        for slave in range(1, slave_count + 1)
    )
    plant_title = '<div style="font-weight:600;font-size:0.85em">Plant</div>'
    cards += (
        f'<div style="{CARD_STYLE}">{plant_title}'
        f"{injected_html('plant-injected', faults.get('plant'))}</div>"
    )
    note = (
        f'<div data-field="drives-age" style="color:{MUTED_COLOR};font-size:0.8em">'
        f"as the master last reported them, {stale_for_s:.0f} s ago</div>"
        if stale
        else ""
    )
    return f'{note}<div style="{GRID_STYLE}" data-field="{html.escape("drives")}">{cards}</div>'
