"""The presenter: what reaches the page on each refresh, with and without a browser."""

from __future__ import annotations

import numpy as np

from contract.wire import MasterPhase, Telemetry
from dashboard.presenter import Presenter
from dashboard.telemetry_feed import FeedUpdate
from dashboard.tracking_history import TrackingHistory


def telemetry(cycle: int, joint1_rad: float) -> Telemetry:
    measured = (joint1_rad,) + (0.0,) * 5
    zeros = (0.0,) * 6
    return Telemetry(cycle, 0, MasterPhase.RUNNING, 18, 18, 0, 0, 0, 0, zeros, measured, zeros)


class ScriptedFeed:
    """Hands out the given batches of telemetry, one per take()."""

    def __init__(self, batches) -> None:
        self.batches = list(batches)

    def take(self) -> FeedUpdate:
        batch = tuple(self.batches.pop(0)) if self.batches else ()
        return FeedUpdate(batch, None, 0.01 if batch else None, 0, {})


class AnsweredStatus:
    def latest(self):
        return {
            "ok": True,
            "law": "idc",
            "cycle_s": 0.002,
            "results": [{"run": 1, "law": "nsc", "case": "I", "mrmse_joint_deg": 0.0213}],
        }, 0.1


class RecordingView:
    def __init__(self, viewers: bool) -> None:
        self.viewers = viewers
        self.panels: list[tuple[str, str, str]] = []
        self.arm: list[np.ndarray] = []
        self.targets: list[np.ndarray] = []
        self.tracking = []
        self.results: list[str] = []

    def has_viewers(self) -> bool:
        return self.viewers

    def show_panels(self, master: str, joints: str, drives: str) -> None:
        self.panels.append((master, joints, drives))

    def show_arm(self, position_rad, target_m) -> None:
        self.arm.append(np.asarray(position_rad))
        self.targets.append(np.asarray(target_m))

    def show_tracking(self, window) -> None:
        self.tracking.append(window)

    def show_results(self, results_html: str) -> None:
        self.results.append(results_html)


def presenter(feed, view) -> Presenter:
    history = TrackingHistory(lambda q: np.array([q[0], 0.0, 0.0]))
    return Presenter(feed, AnsweredStatus(), history, view, 6, 1e-3, tracking_every=2)


def test_the_arm_follows_the_latest_measurement_and_plots_come_every_nth_refresh() -> None:
    feed = ScriptedFeed([[telemetry(10, 0.1), telemetry(20, 0.2)], [telemetry(30, 0.3)], []])
    view = RecordingView(viewers=True)
    shown = presenter(feed, view)
    first, second, third = shown.refresh(), shown.refresh(), shown.refresh()
    assert (first.telemetry, second.telemetry, third.telemetry) == (2, 1, 0)
    assert [a[0] for a in view.arm] == [0.2, 0.3]  # the newest of each batch; none when idle
    assert [t.tolist() for t in view.targets] == [[0.0, 0.0, 0.0]] * 2  # reference at 0
    assert third.arm_moved is False
    assert len(view.panels) == 3  # the panels every refresh (age and status change)
    # The finished runs from the master's status, as a table.
    assert 'data-field="result-law-1"' in view.results[-1] and "0.0213" in view.results[-1]
    assert [r.tracking_shown for r in (first, second, third)] == [False, True, False]
    window = view.tracking[0]
    assert window.size == 3
    # The bus time uses the master's cycle time from its status (2 ms), not the default.
    assert window.time_s.tolist() == [0.02, 0.04, 0.06]


def test_without_a_browser_nothing_is_sent_but_the_history_is_kept() -> None:
    feed = ScriptedFeed([[telemetry(10, 0.1)], [telemetry(20, 0.2)], []])
    view = RecordingView(viewers=False)
    shown = presenter(feed, view)
    shown.refresh()
    shown.refresh()
    assert view.panels == [] and view.arm == [] and view.tracking == []
    view.viewers = True  # a browser connects
    counts = shown.refresh()
    assert counts.arm_moved and view.arm[-1][0] == 0.2  # posed at once, without new data
    shown.refresh()
    assert view.tracking and view.tracking[-1].size == 2


def test_an_arm_at_rest_is_not_posed_again() -> None:
    feed = ScriptedFeed([[telemetry(10, 0.1)], [telemetry(20, 0.1)], [telemetry(30, 0.2)]])
    view = RecordingView(viewers=True)
    shown = presenter(feed, view)
    moved = [shown.refresh().arm_moved for _ in range(3)]
    assert moved == [True, False, True]
    assert [a[0] for a in view.arm] == [0.1, 0.2]
