"""The plant state's age at Sync0, as a drive host counts it."""

from __future__ import annotations

from drive_emulator.state_age import StateAges


def test_ages_are_counted_and_summarised_as_shares_and_the_oldest() -> None:
    ages = StateAges()
    for age in [0] * 6 + [1] * 3 + [4, -2]:
        ages.record(age)
    summary = ages.summary()
    assert summary["sync0s"] == 11
    assert summary["fresh_share"] == round(7 / 11, 6)  # the state from the future counts as 0
    assert summary["within_one_cycle_share"] == round(10 / 11, 6)
    assert summary["oldest_cycles"] == 4
    assert "oldest 4 cycles" in ages.describe()


def test_no_sync0_has_no_shares() -> None:
    summary = StateAges().summary()
    assert summary["sync0s"] == 0 and summary["within_one_cycle_share"] is None
    assert StateAges().describe() == "no Sync0 ran"
