"""The panels' HTML: what each field shows, in which colour, and that it is escaped."""

from __future__ import annotations

import re

from contract.cia402 import PowerState, statusword_for
from contract.ethercat import AL_STATUS_ERROR_FLAG, AlState
from contract.wire import MasterPhase, SlaveStatus, SlaveTelemetry, Telemetry
from dashboard.drive_panel import al_state_text, drive_panel_html, power_state_text
from dashboard.joint_panel import joint_panel_html
from dashboard.markup import FAULT_COLOR, OK_COLOR, WARNING_COLOR
from dashboard.master_panel import master_panel_html

STATUS = {
    "ok": True,
    "phase": "RUNNING",
    "law": "nsc",
    "case": "I",
    "model": "identified",
    "mode": "lockstep",
    "cycle_s": 0.001,
    "trajectory": "case I",
    "error": None,
}


def fields(html: str) -> dict[str, str]:
    """data-field name → the text shown."""
    return dict(re.findall(r'data-field="([^"]+)"[^>]*>([^<]*)<', html))


def telemetry(**changes) -> Telemetry:
    values = dict(
        cycle=12340,
        time_ns=5_500_000_000,
        phase=MasterPhase.RUNNING,
        working_counter=18,
        expected_working_counter=18,
        wkc_errors=0,
        missed_cycles=0,
        lateness_ns=12_300,
        execution_ns=450_000,
        reference_rad=(0.1,) * 6,
        measured_rad=(0.1,) * 6,
        torque_nm=(1.5,) * 6,
    )
    values.update(changes)
    return Telemetry(**values)


def test_master_panel_shows_telemetry_and_status_in_their_units() -> None:
    shown = fields(master_panel_html(telemetry(), STATUS, 0.05, 0))
    assert shown["link"] == "live"
    assert shown["phase"] == "RUNNING"
    assert shown["cycle"] == "12340"
    assert shown["bus-time-s"] == "12.34 s"
    assert shown["run-time-s"] == "5.50 s"
    assert shown["working-counter"] == "18/18"
    assert shown["lateness-us"] == "12.3 µs"
    assert shown["execution-us"] == "450.0 µs"
    assert shown["law"] == "nsc" and shown["case"] == "I" and shown["model"] == "identified"
    assert shown["mode"] == "lockstep" and shown["cycle-time-ms"] == "1.000 ms"
    assert shown["decode-errors"] == "0"


def test_master_panel_before_anything_arrived() -> None:
    shown = fields(master_panel_html(None, None, None, 0))
    assert shown["link"] == "waiting"
    assert shown["phase"] == "—" and shown["law"] == "—" and shown["cycle-time-ms"] == "—"


def test_master_panel_marks_stale_telemetry_faults_and_refused_messages() -> None:
    html = master_panel_html(
        telemetry(phase=MasterPhase.SAFETY_STOP, working_counter=15, wkc_errors=3),
        {**STATUS, "error": "lost hil/ecat/alive/3"},
        7.2,
        4,
    )
    shown = fields(html)
    assert shown["link"] == "none for 7 s"
    assert shown["phase"] == "SAFETY_STOP (last seen)"
    assert shown["working-counter"] == "15/18" and shown["wkc-errors"] == "3"
    assert shown["error"] == "lost hil/ecat/alive/3"
    assert shown["decode-errors"] == "4"
    assert html.count(FAULT_COLOR) >= 5  # link, WKC, WKC errors, error, refused
    fresh = fields(master_panel_html(telemetry(phase=MasterPhase.SAFETY_STOP), STATUS, 0.1, 0))
    assert fresh["phase"] == "SAFETY_STOP"


def test_master_panel_escapes_what_came_from_files() -> None:
    html = master_panel_html(telemetry(), {**STATUS, "case": "<script>x</script>"}, 0.1, 0)
    assert "<script>" not in html
    assert "&lt;script&gt;" in html


def test_joint_panel_shows_degrees_and_the_error() -> None:
    reference = (0.0, 0.5, 0.0, 0.0, 0.0, 0.0)
    measured = (0.0, 0.5 + 0.001, 0.0, 0.0, 0.0, 0.0)
    shown = fields(joint_panel_html(telemetry(reference_rad=reference, measured_rad=measured), 6))
    assert shown["reference-deg-2"] == "28.648"
    assert shown["measured-deg-2"] == "28.705"
    assert shown["error-deg-2"] == "+0.0573"
    assert shown["torque-nm-6"] == "1.50"
    assert fields(joint_panel_html(None, 6))["measured-deg-1"] == "—"


def test_al_state_names_and_the_error_flag() -> None:
    assert al_state_text(AlState.OP) == ("OP", OK_COLOR)
    assert al_state_text(AlState.SAFE_OP) == ("SAFE_OP", WARNING_COLOR)
    assert al_state_text(AlState.SAFE_OP | AL_STATUS_ERROR_FLAG) == ("SAFE_OP (error)", FAULT_COLOR)
    assert al_state_text(0x07)[0] == "0x7"


def test_power_state_from_the_statusword() -> None:
    enabled = statusword_for(PowerState.OPERATION_ENABLED)
    assert power_state_text(enabled) == ("OPERATION_ENABLED", OK_COLOR)
    assert power_state_text(statusword_for(PowerState.FAULT))[1] == FAULT_COLOR
    assert power_state_text(statusword_for(PowerState.SWITCHED_ON))[1] == WARNING_COLOR


def test_drive_panel_has_a_card_per_slave_with_its_fields() -> None:
    enabled = statusword_for(PowerState.OPERATION_ENABLED)
    slaves = SlaveTelemetry(
        10,
        (
            SlaveStatus(1, AlState.OP, 0, enabled, 0, -123, 2, -15_500),
            SlaveStatus(3, AlState.SAFE_OP | AL_STATUS_ERROR_FLAG, 0x001B, 0x0218, 0x7300, 0, 0, 0),
        ),
    )
    html = drive_panel_html(slaves, 6)
    shown = fields(html)
    assert html.count("Drive ") == 6
    assert shown["drive-1-al-state"] == "OP"
    assert shown["drive-1-cia402-state"] == "OPERATION_ENABLED"
    assert shown["drive-1-statusword"] == f"0x{enabled:04X}"
    assert shown["drive-1-torque-per-mille"] == "-123 ‰"
    assert shown["drive-1-missed-sync0"] == "2"
    assert shown["drive-1-sync0-offset-us"] == "-15.5 µs"
    assert shown["drive-3-al-state"] == "SAFE_OP (error)"
    assert shown["drive-3-error-code"] == "0x7300"
    assert shown["drive-3-al-status-code"] == "0x001B"
    assert shown["drive-2-al-state"] == "no reply yet"  # not in the message
    assert "drives-age" not in shown
    assert fields(drive_panel_html(None, 6))["drive-6-al-state"] == "no reply yet"


def test_drive_states_the_master_no_longer_reports_are_greyed_with_their_age() -> None:
    enabled = statusword_for(PowerState.OPERATION_ENABLED)
    slaves = SlaveTelemetry(10, (SlaveStatus(1, AlState.OP, 0, enabled, 0, 0, 0, 0),))
    html = drive_panel_html(slaves, 6, stale_for_s=12.4)
    assert fields(html)["drives-age"] == "as the master last reported them, 12 s ago"
    assert OK_COLOR not in html


def test_the_results_panel_lists_the_newest_run_first_and_marks_errors():
    from dashboard.results_panel import results_panel_html

    assert 'data-field="results-none"' in results_panel_html([])
    rows = [
        {"run": 1, "law": "idc", "case": "I", "mrmse_joint_deg": 0.72, "mrmse_cart_mm": 1.5},
        {"run": 2, "law": "nsc", "trajectory": "joint_test", "error": "lost slave 3"},
    ]
    text = results_panel_html(rows)
    assert text.index("result-run-2") < text.index("result-run-1")
    assert "case I" in text and "0.7200" in text and "1.500" in text
    assert "joint_test (error)" in text and "—" in text


def test_a_drive_card_shows_its_wkc_errors_and_injected_faults_and_the_plant_has_a_card():
    slaves = SlaveTelemetry(5, tuple(SlaveStatus(s, 8, 0, 0x1237, 0, 0, 0, 0) for s in range(1, 7)))
    faults = {"slave 2": ["jitter model=gaussian:std=100us until cleared"], "plant": []}
    text = drive_panel_html(slaves, 6, None, [0, 4, 0, 0, 0, 0], faults)
    shown = dict(re.findall(r'data-field="([^"]+)"[^>]*>([^<]*)<', text))
    assert shown["drive-2-wkc-errors"] == "4" and shown["drive-1-wkc-errors"] == "0"
    assert shown["drive-2-injected"] == "jitter model=gaussian:std=100us until cleared"
    assert shown["drive-1-injected"] == "none" and shown["plant-injected"] == "none"
    # Before the master's status has answered, the counts are unknown, not zero.
    before = dict(re.findall(r'data-field="([^"]+)"[^>]*>([^<]*)<', drive_panel_html(slaves, 6)))
    assert before["drive-1-wkc-errors"] == "—"


def test_a_realtime_master_panel_shows_the_last_second():
    from contract.telemetry_window import TelemetryWindow

    recent = TelemetryWindow(cycle_s=1e-3)
    recent.add(telemetry(cycle=1000, wkc_errors=2, lateness_ns=40_000))
    recent.add(telemetry(cycle=1500, wkc_errors=7, lateness_ns=12_000))
    shown = fields(master_panel_html(telemetry(), {"cycle_s": 1e-3}, 0.1, 0, recent))
    assert shown["recent-short-wkc"] == "1.0 %"
    assert shown["recent-lateness-us"] == "40 µs"
    # Lockstep: never late, nothing to show.
    lockstep = TelemetryWindow(cycle_s=1e-3)
    lockstep.add(telemetry(cycle=1000, lateness_ns=0))
    assert "recent-short-wkc" not in fields(master_panel_html(telemetry(), {}, 0.1, 0, lockstep))


def test_master_panel_shows_the_following_error_window_and_a_trip_in_red() -> None:
    shown = fields(
        master_panel_html(
            telemetry(),
            {**STATUS, "following_error_window": "±10° on every joint for 20 ms"},
            0.1,
            0,
        )
    )
    assert shown["following-error-window"] == "±10° on every joint for 20 ms"
    message = "following error on J2: +12.40° outside its ±10° window for 21 ms"
    tripped = {
        **STATUS,
        "following_error_window": "±10° on every joint for 20 ms",
        "following_error": {"joint": 2, "error_deg": 12.4, "cycle": 900},
        "error": message,
    }
    html = master_panel_html(telemetry(phase=MasterPhase.SAFETY_STOP), tripped, 0.1, 0)
    assert fields(html)["error"] == message
    row = re.search(r'<td[^>]*data-field="following-error-window"[^>]*>', html)
    assert row is not None and FAULT_COLOR in row.group(0)
