"""How old the plant's state is when a drive latches it at Sync0.

In lockstep a drive latches the state at k·T in cycle k (age 0). In realtime it latches
the latest state it has: the plant publishes the state at k·T once it has integrated
cycle k − 1, so a plant that keeps pace with the bus gives age 0 or 1, and one that
falls behind gives its lag in cycles. A controller then sees an arm that many cycles in
the past; the count tells whether a realtime run means anything.
"""

from __future__ import annotations

from collections import Counter


class StateAges:
    """The plant state's age at each Sync0 of a drive host, counted [cycles]."""

    def __init__(self) -> None:
        self.counts: Counter[int] = Counter()
        """Sync0s per age [cycles]."""

    def record(self, age_cycles: int) -> None:
        """One Sync0 that latched a state ``age_cycles`` old (a negative age, a state
        from the future of a frame that came late, counts as 0)."""
        self.counts[max(0, age_cycles)] += 1

    def summary(self) -> dict:
        """``sync0s``, the shares of ages 0 (``fresh_share``) and at most 1
        (``within_one_cycle_share``), and ``oldest_cycles`` (None before any Sync0)."""
        total = sum(self.counts.values())
        if not total:
            return {
                "sync0s": 0,
                "fresh_share": None,
                "within_one_cycle_share": None,
                "oldest_cycles": None,
            }
        return {
            "sync0s": total,
            "fresh_share": round(self.counts[0] / total, 6),
            "within_one_cycle_share": round((self.counts[0] + self.counts[1]) / total, 6),
            "oldest_cycles": max(self.counts),
        }

    def describe(self) -> str:
        """One line for a log."""
        summary = self.summary()
        if not summary["sync0s"]:
            return "no Sync0 ran"
        return (
            f"plant state at Sync0 over {summary['sync0s']} cycles: "
            f"{100 * summary['fresh_share']:.2f} % of this cycle, "
            f"{100 * summary['within_one_cycle_share']:.2f} % at most one cycle old, "
            f"oldest {summary['oldest_cycles']} cycles"
        )
