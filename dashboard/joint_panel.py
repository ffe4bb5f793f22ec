"""The joint panel: reference, measured position, error and torque of each joint."""

from __future__ import annotations

import math

from contract.wire import Telemetry
from dashboard.markup import header_cell, label_cell, table, value_cell


def joint_panel_html(telemetry: Telemetry | None, joint_count: int) -> str:
    """One row per joint: reference and measured [deg], error [deg], commanded torque [N·m]."""
    rows = [
        header_cell("", "left")
        + header_cell("ref [°]")
        + header_cell("meas [°]")
        + header_cell("err [°]")
        + header_cell("τ [N·m]")
    ]
    for index in range(joint_count):
        joint = index + 1
        if telemetry is None or index >= len(telemetry.measured_rad):
            values = ["—"] * 4
        else:
            reference = math.degrees(telemetry.reference_rad[index])
            measured = math.degrees(telemetry.measured_rad[index])
            values = [
                f"{reference:.3f}",
                f"{measured:.3f}",
                f"{measured - reference:+.4f}",
                f"{telemetry.torque_nm[index]:.2f}",
            ]
        fields = ("reference-deg", "measured-deg", "error-deg", "torque-nm")
        rows.append(
            label_cell(f"J{joint}")
            + "".join(
                value_cell(f"{field}-{joint}", value)
                for field, value in zip(fields, values, strict=True)
            )
        )
    return table(rows)
