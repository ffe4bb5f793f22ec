"""The compiled Sync0's guard against a stale cache (drive_emulator/sync0.py).

numba freezes the rows' layout and the state values into the compiled code, and its
cache notices edits to sync0.py only: the digest of those constants is what tells a
stale cache from a good one, so it must change with any of them."""

from __future__ import annotations

import pytest

from drive_emulator import drive_state, sync0


def test_the_code_in_use_was_compiled_with_the_constants_of_today() -> None:
    sync0.load()
    assert sync0._constants_compiled_with() == sync0.CONSTANTS == sync0._constants()


@pytest.mark.parametrize("name", ["CONTROLWORD", "LOOP_END_NM", "INTEGER_COUNT", "AL_STATE"])
def test_the_digest_changes_with_the_rows_layout(monkeypatch, name: str) -> None:
    monkeypatch.setattr(drive_state, name, getattr(drive_state, name) + 1)
    assert sync0._constants() != sync0.CONSTANTS


def test_the_digest_changes_with_a_state_value(monkeypatch) -> None:
    monkeypatch.setattr(sync0, "AL_OP", sync0.AL_OP + 1)
    assert sync0._constants() != sync0.CONSTANTS
