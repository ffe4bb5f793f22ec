"""The page the browser shows, built with viser: the one module that knows viser's API.

Centre: the arm in 3-D from its URDF, posed at the measured joint positions, with the
desired flange path (forward kinematics of the reference) and the actual one (of the
encoders) as trails. Left: a card per drive. Right (the main panel): the master panel,
the joint table, and the plots of the joint tracking errors [deg] and the Cartesian
error [mm].

viser sends each change to every connected browser from its own event loop; setting a
value here only queues a message, so a slow or absent browser never blocks the caller.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

import numpy as np
import viser
from viser.extras import ViserUrdf

from dashboard.arm_pose import joint_frames_from_urdf
from dashboard.tracking_history import TrackingWindow

DESIRED_PATH_COLOR = (34, 139, 230)
"""Trail of the desired flange path (blue)."""

ACTUAL_PATH_COLOR = (253, 126, 20)
"""Trail of the actual flange path (orange)."""

JOINT_COLORS = ("#1c7ed6", "#e8590c", "#2f9e44", "#ae3ec9", "#f08c00", "#0c8599")
"""One plot colour per joint, J1 first."""

TARGET_RADIUS_M = 0.012
"""Radius of the sphere marking the desired flange position now [m]."""

TRAIL_WIDTH_PX = 3.0
"""Trail thickness on screen [px]."""

CAMERA_POSITION_M = (1.0, -0.9, 0.7)
"""Where the view starts: in front of the arm, to its right, above the shoulder [m]."""

CAMERA_TARGET_M = (0.25, 0.0, 0.3)
"""Point the view starts looking at: between the base and the work space [m]."""

SIDE_PANEL_WIDTH_PX = 360
"""Width of the docked panels [px]."""

JOINT_PLOT_HEIGHT_PX = 200
"""Height of the joint error plot, legend included [px]."""

CARTESIAN_PLOT_HEIGHT_PX = 150
"""Height of the Cartesian error plot [px]."""

PLOT_POINTS = 500
"""Samples sent per plot series at most (every n-th kept): enough for a 360 px plot."""


def _direct_joint_frames(arm: ViserUrdf):
    """The arm's joint frames and their scene handles, to pose it without yourdfpy's
    scene graph (:mod:`dashboard.arm_pose`); None where viser's helper must do it.

    Reads attributes of viser's URDF helper that are not its public API: a viser that
    changed them falls back to ``update_cfg``, slower but the same pose.
    """
    try:
        urdf = arm._urdf
        joints = list(arm._joint_map_values)
        handles = list(arm._joint_frames)
        if len(joints) != len(handles) or getattr(arm, "_scale", 1.0) != 1.0:
            return None
        return joint_frames_from_urdf(joints, list(urdf.actuated_joint_names)), handles
    except (AttributeError, ValueError):
        return None


def _segments(path_m: np.ndarray) -> np.ndarray:
    """A polyline of n points as n − 1 line segments, shape (max(n − 1, 1), 2, 3)."""
    if len(path_m) < 2:
        point = path_m[0] if len(path_m) else np.zeros(3)
        return np.array([[point, point]], dtype=np.float32)
    return np.stack([path_m[:-1], path_m[1:]], axis=1).astype(np.float32)


def _thinned(window: TrackingWindow) -> slice:
    """Every n-th sample so that a plot gets at most :data:`PLOT_POINTS` of them."""
    step = max(1, -(-window.size // PLOT_POINTS))
    return slice(None, None, step)


class Controls(Protocol):
    """What the page offers a user to do (see :class:`dashboard.commands.RigCommands`)."""

    laws: tuple[str, ...]
    """Laws to choose from."""
    cases: tuple[str, ...]
    """References to choose from, as labelled on the page."""
    targets: tuple[str, ...]
    """Where a fault can be injected, as labelled on the page."""
    faults: dict[str, str]
    """Faults to choose from, each with its parameters' default text."""
    identity: str
    """Whom the rig takes the commands from, as shown on the page."""

    def start(self, law: str, case: str): ...
    def stop(self): ...
    def enable(self): ...
    def inject(self, target: str, fault: str, parameters: str): ...


class DashboardView:
    """Builds the page on ``server`` once; ``show_*`` change what it shows."""

    def __init__(
        self,
        server: viser.ViserServer,
        urdf_path: Path,
        joint_count: int,
        controls: Controls | None = None,
    ) -> None:
        """``controls``: what the page's buttons do (None: a view without controls)."""
        self._server = server
        self._joint_count = joint_count
        server.gui.configure_theme(
            control_width="large", show_share_button=False, brand_color=(34, 139, 230)
        )
        server.initial_camera.position = CAMERA_POSITION_M
        server.initial_camera.look_at = CAMERA_TARGET_M
        server.scene.add_grid("/floor", width=1.6, height=1.6, cell_size=0.1)
        self._arm = ViserUrdf(server, urdf_path, root_node_name="/arm")
        self._joint_frames = _direct_joint_frames(self._arm)
        self._desired_trail = server.scene.add_line_segments(
            "/trails/desired",
            _segments(np.zeros((0, 3))),
            DESIRED_PATH_COLOR,
            thickness=TRAIL_WIDTH_PX,
            thickness_units="screen",
        )
        # Where the flange should be now: moved with the arm, at the page's full rate.
        self._target = server.scene.add_icosphere(
            "/target", radius=TARGET_RADIUS_M, color=DESIRED_PATH_COLOR, visible=False
        )
        self._actual_trail = server.scene.add_line_segments(
            "/trails/actual",
            _segments(np.zeros((0, 3))),
            ACTUAL_PATH_COLOR,
            thickness=TRAIL_WIDTH_PX,
            thickness_units="screen",
        )

        gui = server.gui
        self._shown: dict[str, str] = {}
        if controls is not None:
            self._add_controls(controls)
        with gui.add_folder("Master"):
            self._master = gui.add_html("")
        with gui.add_folder("Joints"):
            self._joints = gui.add_html("")
        with gui.add_folder("Results"):
            self._results = gui.add_html("")
        empty = np.zeros(1)
        # In the main panel, below the joints: a docked split would get half the
        # column's height whatever its content.
        with gui.add_folder("Tracking"):
            gui.add_html(
                '<div style="font-size:0.8em">3-D: '
                f'<span style="color:rgb{DESIRED_PATH_COLOR}">━</span> desired flange path '
                f'(<span style="color:rgb{DESIRED_PATH_COLOR}">●</span> now), '
                f'<span style="color:rgb{ACTUAL_PATH_COLOR}">━</span> actual (encoders)'
                "</div>"
            )
            self._joint_plot = gui.add_uplot(
                data=(empty, *([empty] * joint_count)),
                series=(
                    {"label": "t [s]"},
                    *(
                        {"label": f"J{j + 1}", "stroke": JOINT_COLORS[j % len(JOINT_COLORS)]}
                        for j in range(joint_count)
                    ),
                ),
                title="Joint tracking error [deg]",
                scales={"x": {"time": False}},
                height=JOINT_PLOT_HEIGHT_PX,
            )
            self._cartesian_plot = gui.add_uplot(
                data=(empty, empty),
                series=({"label": "t [s]"}, {"label": "|e| [mm]", "stroke": "#c92a2a"}),
                title="Cartesian error [mm]",
                scales={"x": {"time": False}},
                height=CARTESIAN_PLOT_HEIGHT_PX,
            )
        gui.main_panel.dock_right()
        gui.main_panel.set_width(SIDE_PANEL_WIDTH_PX)

        self._drive_panel = gui.add_panel()
        with self._drive_panel.add_tab("Drives", viser.Icon.CPU):
            self._drives = gui.add_html("")
        self._drive_panel.dock_left()
        self._drive_panel.set_width(SIDE_PANEL_WIDTH_PX)

    def _add_controls(self, controls: Controls) -> None:
        """The run and fault-injection controls, calling ``controls``' functions on click.

        A click's function runs on viser's thread pool and may wait for the rig's answer;
        its outcome (done, or refused and why) shows under the controls.
        """
        gui = self._server.gui

        def shown(outcome) -> None:
            self._set_html(self._outcome, "outcome", outcome.html())

        with gui.add_folder("Run"):
            gui.add_html(f'<p style="font-size: 0.85em">Commands sent as: {controls.identity}</p>')
            law = gui.add_dropdown("law", controls.laws, initial_value=controls.laws[0])
            case = gui.add_dropdown("reference", controls.cases, initial_value=controls.cases[0])
            profile = gui.add_dropdown(
                "profile", controls.profiles, initial_value=controls.profiles[0]
            )
            start = gui.add_button("Start", color="green", icon=viser.Icon.PLAYER_PLAY)
            stop = gui.add_button("Stop", color="red", icon=viser.Icon.PLAYER_STOP)
            enable = gui.add_button("Fault reset & enable", icon=viser.Icon.REFRESH)
        with gui.add_folder("Inject a fault", expand_by_default=False):
            target = gui.add_dropdown("target", controls.targets, initial_value=controls.targets[0])
            fault = gui.add_dropdown(
                "fault", tuple(controls.faults), initial_value=next(iter(controls.faults))
            )
            parameters = gui.add_text("parameters", controls.faults[fault.value])
            inject = gui.add_button("Inject", color="orange", icon=viser.Icon.BOLT)
        self._outcome = gui.add_html("")

        start.on_click(lambda _: shown(controls.start(law.value, case.value, profile.value)))
        stop.on_click(lambda _: shown(controls.stop()))
        enable.on_click(lambda _: shown(controls.enable()))

        @fault.on_update
        def _(_event) -> None:
            parameters.value = controls.faults[fault.value]

        inject.on_click(
            lambda _: shown(controls.inject(target.value, fault.value, parameters.value))
        )

    def show_results(self, results_html: str) -> None:
        """Replace the table of finished runs."""
        self._set_html(self._results, "results", results_html)

    def has_viewers(self) -> bool:
        """Whether a browser is connected (with none, there is nothing to update)."""
        return bool(self._server.get_clients())

    def _set_html(self, handle, name: str, content: str) -> None:
        # Resend a panel only when it changed: every change goes to every browser.
        if self._shown.get(name) != content:
            handle.content = content
            self._shown[name] = content

    def show_panels(self, master_html: str, joints_html: str, drives_html: str) -> None:
        """Replace the master panel, the joint table and the drive cards."""
        self._set_html(self._master, "master", master_html)
        self._set_html(self._joints, "joints", joints_html)
        self._set_html(self._drives, "drives", drives_html)

    def show_arm(self, position_rad: np.ndarray, target_m: np.ndarray | None) -> None:
        """Pose the arm at these joint positions [rad]; mark the desired flange position [m]
        (None: there is none, hide the mark)."""
        with self._server.atomic():
            if self._joint_frames is None:
                self._arm.update_cfg(np.asarray(position_rad, dtype=float))
            else:
                frames, handles = self._joint_frames
                for (wxyz, position), handle in zip(
                    frames.frames(position_rad), handles, strict=True
                ):
                    handle.wxyz = wxyz
                    handle.position = position
            if target_m is None:
                self._target.visible = False
                return
            self._target.position = tuple(float(v) for v in target_m)
            self._target.visible = True

    def show_tracking(self, window: TrackingWindow) -> None:
        """Redraw the trails and the plots from the recent tracking."""
        if window.size == 0:
            return
        # Several updates in one message: the browser redraws once.
        with self._server.atomic():
            self._desired_trail.points = _segments(window.desired_flange_m)
            self._actual_trail.points = _segments(window.actual_flange_m)
            every = _thinned(window)
            time_s = window.time_s[every]
            self._joint_plot.data = (
                time_s,
                *(window.joint_error_deg[every, j] for j in range(window.joint_error_deg.shape[1])),
            )
            self._cartesian_plot.data = (time_s, window.cartesian_error_mm[every])
