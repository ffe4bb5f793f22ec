"""The statusword's shortcuts against the standard's state table."""

from __future__ import annotations

from contract.cia402 import (
    InvalidStatuswordError,
    PowerState,
    power_state_from_statusword,
    reports_operation_enabled,
)


def test_the_enabled_test_agrees_with_the_state_table_on_every_word() -> None:
    for word in range(1 << 16):
        try:
            enabled = power_state_from_statusword(word) is PowerState.OPERATION_ENABLED
        except InvalidStatuswordError:
            enabled = False
        assert reports_operation_enabled(word) is enabled, f"0x{word:04X}"
