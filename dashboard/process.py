"""The web dashboard: watch and drive a running rig from the browser.

Joins the rig's zenoh session as a client (it dials every process, like ``hil status``;
nobody dials it, it declares no liveliness token), subscribes to the master's decimated
telemetry, the slaves' states beside it and the status the master publishes once a
second, and serves the page with viser. It never reads a drive's mailbox (acyclic
traffic on the bus): what the page shows of the drives comes from the master. The
page's controls (none with ``--read-only``) send the CLI's requests (``hil start``,
``hil stop``, ``hil enable``, ``hil inject``) to the queryables of the processes that
serve them (:mod:`dashboard.commands`).

So that it cannot disturb the rig: the zenoh callbacks only store messages; the page is
refreshed from the main loop at most ``--refresh-hz`` times a second; the process runs
at a lower CPU priority (nice), and with a realtime rig it keeps off the master's CPU.
It stops on SIGINT or SIGTERM (``hil up`` sends SIGINT when the rig stops), closing its
HTTP port and its zenoh session.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from contract.access_control import OBSERVER_IDENTITY, OPERATOR_IDENTITY
from contract.arm import FLANGE_FRAME, JOINT_COUNT, JOINT_NAMES, URDF_PATH
from contract.errors import ConfigError
from contract.keys import Keys
from contract.process import add_common_arguments, session_config
from contract.rig_layout import (
    add_base_port_argument,
    add_router_argument,
    client_endpoints,
    client_mode,
)
from contract.session import close_session, open_session
from contract.stop_signal import StopSignal
from dashboard.commands import RigCommands
from dashboard.master_status import MasterStatusFeed
from dashboard.telemetry_feed import TelemetryFeed
from dashboard.tracking_history import TrackingHistory
from dashboard.web_server import DEFAULT_HOST, DEFAULT_HTTP_PORT, dashboard_url, start_web_server

REFRESH_HZ = 10.0
"""Page refreshes per second (panels and arm) by default: enough to read the panels and
follow the arm, at half the CPU of 20 Hz (``hil bench`` measures what the dashboard costs
the rig: posing the arm is the dearest part of a refresh)."""

MAX_REFRESH_HZ = 50.0
"""Refreshes per second allowed at most."""

TRACKING_EVERY = 3
"""Trails and plots are redrawn every this many refreshes (3.3 Hz at 10 Hz): they are
the largest messages to the browser."""

NICENESS = 10
"""CPU priority given up (``nice``): the rig's processes come first on a busy machine."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_common_arguments(parser)
    group = parser.add_argument_group("dashboard")
    add_base_port_argument(group)
    add_router_argument(group)
    group.add_argument(
        "--port",
        type=int,
        default=DEFAULT_HTTP_PORT,
        help=f"HTTP port of the page (default {DEFAULT_HTTP_PORT})",
    )
    group.add_argument(
        "--host",
        default=DEFAULT_HOST,
        help=f"address to serve the page on (default {DEFAULT_HOST}; 0.0.0.0 for every interface)",
    )
    group.add_argument(
        "--read-only",
        action="store_true",
        help="a page without controls; with --tls it authenticates as the observer, "
        "which the rig lets subscribe and nothing else (default: controls, as the operator)",
    )
    group.add_argument(
        "--plant-view",
        action="store_true",
        help="pose the arm from the plant's state when no master of ours publishes telemetry "
        "(hil up --ethercat: a user's master drives the drives)",
    )
    group.add_argument(
        "--refresh-hz",
        type=float,
        default=REFRESH_HZ,
        help=f"page refreshes per second (default {REFRESH_HZ:g}, at most {MAX_REFRESH_HZ:g})",
    )


def _lower_priority() -> str:
    """Give the rig the CPU first; return what was done, for the log."""
    done = []
    try:
        # SCHED_IDLE: the page gets a CPU only when no process of the rig wants one. A
        # nice level alone still lets it keep a CPU for a time slice when a rig process
        # wakes, and lockstep's chain of wake-ups pays for every such delay.
        os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
        done.append("SCHED_IDLE")
    except (OSError, AttributeError) as error:
        done.append(f"SCHED_IDLE refused ({error})")
        try:
            os.nice(NICENESS)
            done.append(f"nice +{NICENESS}")
        except OSError as error:
            done.append(f"nice refused ({error})")
    return ", ".join(done)


def main(args: argparse.Namespace) -> int:
    stop = StopSignal()
    stop.install()
    if not 0 < args.refresh_hz <= MAX_REFRESH_HZ:
        print(
            f"dashboard: refresh rate must be in (0, {MAX_REFRESH_HZ:g}] Hz, got {args.refresh_hz}",
            file=sys.stderr,
        )
        return 2
    # The page's modules (viser, its URDF loader, trimesh) only where the page is made:
    # every hil command builds its parser from add_arguments above.
    from dashboard.arm_pose import FlangeKinematics
    from dashboard.presenter import Presenter
    from dashboard.view import DashboardView

    try:
        keys = Keys(args.prefix)
        connect = client_endpoints(args)
        identity = OBSERVER_IDENTITY if args.read_only else OPERATOR_IDENTITY
        config = session_config(args, identity, client_mode(args), connect)
        priority = _lower_priority()
        kinematics = FlangeKinematics(URDF_PATH, FLANGE_FRAME, JOINT_NAMES)
        server = start_web_server(args.host, args.port)
    except ConfigError as error:
        print(f"dashboard: {error}", file=sys.stderr)
        return 2
    session = None
    feed = None
    status = None
    try:
        session = open_session(config)
        view = DashboardView(
            server,
            URDF_PATH,
            JOINT_COUNT,
            None if args.read_only else RigCommands(session, keys, identity if args.tls else None),
        )
        feed = TelemetryFeed(session, keys, plant=args.plant_view)
        status = MasterStatusFeed(session, keys)
        presenter = Presenter(
            feed,
            status,
            TrackingHistory(kinematics.flange_position),
            view,
            JOINT_COUNT,
            default_cycle_s=args.cycle_ms * 1e-3,
            tracking_every=TRACKING_EVERY,
        )
        print(
            f"dashboard: {dashboard_url(args.host, server.get_port())} for the rig under "
            f"'{keys.prefix}' (connecting to {len(connect)} endpoint(s); {priority})",
            file=sys.stderr,
            flush=True,
        )
        period_s = 1.0 / args.refresh_hz
        next_refresh = time.monotonic()
        while not stop.is_set():
            presenter.refresh()
            next_refresh += period_s
            # After a stall, start afresh rather than refresh in a burst to catch up.
            next_refresh = max(next_refresh, time.monotonic())
            stop.wait(max(0.0, next_refresh - time.monotonic()))
    except ConfigError as error:
        print(f"dashboard: {error}", file=sys.stderr)
        return 2
    finally:
        if status is not None:
            status.close()
        if feed is not None:
            feed.close()
        if session is not None:
            close_session(session, "dashboard")
        server.stop()
    print(f"dashboard: stopped ({stop.reason or 'done'})", file=sys.stderr)
    return 0
