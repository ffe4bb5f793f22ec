"""Turns what has arrived into what the page shows, once per refresh.

The refresh runs on the dashboard's main loop, never in a zenoh callback: it takes the
telemetry that arrived since the last refresh (:class:`~dashboard.telemetry_feed.TelemetryFeed`),
adds it to the tracking history (forward kinematics of reference and measured
positions), and updates the view: the panels and the arm every refresh, the trails and
the plots every ``tracking_every``-th (they are the largest messages to the browser).
With no browser connected, only the history is kept up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from contract.telemetry_window import TelemetryWindow
from contract.wire import Telemetry
from dashboard.drive_panel import drive_panel_html
from dashboard.joint_panel import joint_panel_html
from dashboard.master_panel import TELEMETRY_STALE_S, master_panel_html
from dashboard.master_status import MasterStatusFeed
from dashboard.results_panel import results_panel_html
from dashboard.telemetry_feed import FeedUpdate, TelemetryFeed
from dashboard.tracking_history import TrackingHistory
from dashboard.view import DashboardView

ARM_STILL_RAD = 1e-5
"""A joint that moved less than this since the arm was last posed has not moved [rad]."""


@dataclass(frozen=True)
class RefreshCounts:
    """What one refresh did, for tests and logs."""

    telemetry: int
    """Telemetry messages taken in."""
    arm_moved: bool
    """Whether the arm was posed anew."""
    tracking_shown: bool
    """Whether the trails and plots were redrawn."""


class Presenter:
    """Feeds the view from the telemetry feed and the master's status."""

    def __init__(
        self,
        feed: TelemetryFeed,
        status: MasterStatusFeed,
        history: TrackingHistory,
        view: DashboardView,
        joint_count: int,
        default_cycle_s: float,
        tracking_every: int,
    ) -> None:
        self._feed = feed
        self._status = status
        self._history = history
        self._view = view
        self._joint_count = joint_count
        self._default_cycle_s = default_cycle_s
        self._tracking_every = tracking_every
        self._latest: Telemetry | None = None
        self._refreshes = 0
        self._tracking_pending = False
        self._arm_pending = False
        self._shown_pose: np.ndarray | None = None
        self._recent = TelemetryWindow(default_cycle_s)

    @staticmethod
    def _stale_for(update: FeedUpdate) -> float | None:
        """How long the master has been silent, if longer than a stale link (else None)."""
        age = update.telemetry_age_s
        return age if age is not None and age > TELEMETRY_STALE_S else None

    def refresh(self) -> RefreshCounts:
        """Take what arrived and update the page."""
        update = self._feed.take()
        status, _ = self._status.latest()
        for message in update.telemetry:
            self._history.add(message)
            self._recent.add(message)
        if update.telemetry:
            self._latest = update.telemetry[-1]
            self._tracking_pending = True
        self._refreshes += 1
        if not self._view.has_viewers():
            # Nobody looks: keep the history, skip the page (a browser that connects
            # gets the next refresh, a twentieth of a second later).
            self._arm_pending = self._arm_pending or bool(update.telemetry)
            return RefreshCounts(len(update.telemetry), False, False)
        self._view.show_panels(
            master_panel_html(
                self._latest,
                status,
                update.telemetry_age_s,
                update.decode_errors,
                self._recent,
            ),
            joint_panel_html(self._latest, self._joint_count),
            drive_panel_html(
                update.slaves,
                self._joint_count,
                self._stale_for(update),
                (status or {}).get("slave_wkc_errors"),
                update.faults,
            ),
        )
        self._view.show_results(results_panel_html((status or {}).get("results")))
        latest_sample = self._history.latest
        arm_moved = latest_sample is not None and (bool(update.telemetry) or self._arm_pending)
        if arm_moved:
            pose = np.asarray(self._latest.measured_rad[: self._joint_count])
            # An arm at rest (idle, holding) is not posed again: posing is the dearest
            # part of a refresh.
            arm_moved = (
                self._arm_pending
                or self._shown_pose is None
                or bool(np.max(np.abs(pose - self._shown_pose)) > ARM_STILL_RAD)
            )
        if arm_moved:
            self._view.show_arm(pose, np.asarray(latest_sample.desired_flange_m))
            self._shown_pose = pose
            self._arm_pending = False
        elif self._latest is None and update.plant_positions_rad is not None:
            # No master of ours (a user's drives the segment): the arm as the plant has it.
            pose = np.asarray(update.plant_positions_rad[: self._joint_count])
            if self._shown_pose is None or np.max(np.abs(pose - self._shown_pose)) > ARM_STILL_RAD:
                self._view.show_arm(pose, None)
                self._shown_pose = pose
                arm_moved = True
        tracking_shown = False
        if self._tracking_pending and self._refreshes % self._tracking_every == 0:
            cycle_s = (status or {}).get("cycle_s") or self._default_cycle_s
            self._view.show_tracking(self._history.window(cycle_s))
            self._tracking_pending = False
            tracking_shown = True
        return RefreshCounts(len(update.telemetry), arm_moved, tracking_shown)
