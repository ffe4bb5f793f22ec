"""The ``hil`` command: start the rig, run experiments, inspect, benchmark.

hil up                      start the whole rig and its web dashboard; Ctrl-C stops it
hil dashboard               the web dashboard alone, for a rig already running
hil run --out DIR           start the rig, run one experiment, write DIR/result.json, stop
hil reproduce --out DIR     the paper's comparison: 4 laws × 4 cases, a table and figures
hil campaign run FILE       many runs from a campaign file, on Dask; resumable, cached
hil campaign jitter         tracking error against Sync0 jitter and frame loss, per law
hil tune --law L            search a law's gains (Optuna); write the best as a gain file
hil repeatability --out DIR experiment 2: stops at one target, their spread
hil soak --out DIR          a long realtime run with jitter and the recorder; checks it
hil identify [--out FILE]   identify the dynamics through the rig; write the model file
hil status                  list the live processes and their states
hil log FILE                summary of a recording (--record), --csv DIR exports it
hil compare A B             two runs' joint errors cycle by cycle: where they part, and why
hil replay RUN --out DIR    a realtime run in lockstep with its recorded disturbances
hil bench [--json FILE]     throughput and timing figures
hil master|drive|plant ...  start one process on its own (the rig can span hosts)
hil record --out FILE       record a running rig to an MCAP file
"""

from __future__ import annotations

import argparse
import contextlib
import json
import shlex
import shutil
import sys
import tempfile
import time
from pathlib import Path

from contract import cycle_record
from contract.errors import ConfigError, HilError
from contract.keys import Keys
from contract.pacing import Pacing
from contract.profile import DEFAULT_PROFILE, PROFILE_NAMES
from contract.rig_layout import (
    DASHBOARD_ROLE,
    DEFAULT_BASE_PORT,
    RECORDER_ROLE,
    ROUTER_ROLE,
    RigLayout,
)
from contract.scenario import DEFAULT_PAYLOAD_OFFSET_M
from contract.stop_signal import StopSignal
from hil.campaigns.run_config import RIGS
from hil.deployment import RIG_OPTIONS, add_client_options, add_tls_option, client_layout
from hil.launcher import Launcher, free_base_port
from hil.one_shot import CLIENT_MARGIN_S, OneShot, client_watchdog, one_shot

STATUS_PERIOD_S = 0.5
"""How often ``hil up`` and ``hil run`` refresh their status line on a terminal."""

MASTER_REACTION_S = 30.0
"""How long the master may take to stop the drives and report after a peer died."""

DEFAULT_RUN_S = 10.0
"""``hil run`` without a case: how long to follow the joint-space trajectory [s]."""

LOG_PERIOD_S = 5.0
"""How often ``hil run`` writes a status line when its output is not a terminal."""


def _add_rig_options(parser: argparse.ArgumentParser, default_base_port: int | None) -> None:
    from controller.master.process import add_experiment_arguments

    add_experiment_arguments(parser)
    parser.add_argument(
        "--base-port",
        type=int,
        default=default_base_port,
        help="first of the rig's loopback ports"
        + (f" (default: {default_base_port})" if default_base_port else " (default: any free)"),
    )
    parser.add_argument("--prefix", default="hil", help="key-expression prefix (default: hil)")
    parser.add_argument(
        "--mode",
        choices=[p.value for p in Pacing],
        default=RIG_OPTIONS["mode"],
        help="pacing (default: lockstep)",
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=RIG_OPTIONS["seed"],
        help="seed of every random draw (default: the case's, or 0)",
    )
    parser.add_argument(
        "--cycle-ms", type=float, default=RIG_OPTIONS["cycle_ms"], help="bus cycle [ms] (default 1)"
    )
    parser.add_argument(
        "--jitter",
        default=RIG_OPTIONS["jitter"],
        help="drives' Sync0 jitter, e.g. gaussian:std=20us",
    )
    parser.add_argument(
        "--payload-kg",
        type=float,
        default=RIG_OPTIONS["payload_kg"],
        help="payload on the flange [kg], in place of a case's (default: the case's, or none)",
    )
    parser.add_argument(
        "--profile",
        default=None,
        metavar="NAME|FILE",
        help="the arm's and drives' non-idealities: ideal (none, the bit-exact default), "
        "realistic (strain-wave gears, Stribeck and warming friction, brake delays, hard "
        "stops, current loop, ripple, encoder noise and latency), "
        + ", ".join(PROFILE_NAMES[2:])
        + (" " if PROFILE_NAMES[2:] else "")
        + "or a profile file (TOML, docs/profiles.md); default: the case's, or ideal",
    )
    parser.add_argument(
        "--layers",
        default=None,
        metavar="JSON",
        help="some of the profile's values replaced, e.g. '{\"brake_engage_s\": 0.02}' (on "
        "top of a case's [layers] table; the keys of contract/profile.py)",
    )
    parser.add_argument(
        "--warm-k",
        type=float,
        default=None,
        help="the joints start this far above ambient [K], with the friction of a warm arm "
        "(the realistic profile's thermal drift; default 0, a cold arm)",
    )
    parser.add_argument(
        "--max-consecutive-failures",
        type=int,
        default=10,
        help="short working counters in a row before a safety stop (0: never; default 10)",
    )
    parser.add_argument(
        "--drive-host",
        action="store_true",
        help="host the six drives in one process that batches its messages (faster; the "
        "default is one process per drive, as on the real bus)",
    )
    parser.add_argument(
        "--deployment",
        type=Path,
        default=None,
        help="a deployment file (TOML): the host, address and launch command of each "
        "process (default: every process on this machine's loopback)",
    )
    add_tls_option(parser)


def _resolve(args: argparse.Namespace, build: bool = True) -> None:
    """Check every option the processes will get, so a bad one fails here, clearly.

    Fills in what a case decides (seed, payload) and builds the experiment once, which
    also rejects a reference that would leave the arm's limits.
    """
    from contract.jitter import parse_jitter
    from controller.experiments.spec import prepare
    from controller.laws.registry import load_law
    from controller.master.bus_cycle import MasterConfig
    from controller.master.process import experiment_spec
    from drive_emulator.drive import DriveConfig

    _deployment(args)  # its [rig] table's values become the options (or one is refused)
    cycle_s = args.cycle_ms * 1e-3
    DriveConfig(slave=1, cycle_s=cycle_s, jitter=parse_jitter(args.jitter))
    MasterConfig(cycle_s=cycle_s, duration_s=args.duration)
    if args.max_consecutive_failures < 0:
        raise ConfigError(
            f"max consecutive failures must be ≥ 0, got {args.max_consecutive_failures}"
        )
    from contract.profile_file import is_profile_file
    from contract.scenario import load_case, run_settings
    from controller.laws.gain_file import is_gain_file

    if getattr(args, "gains", None) and is_gain_file(args.gains):
        # The master reads it, from wherever it runs; a path from here, then.
        args.gains = str(Path(args.gains).resolve())
    if getattr(args, "profile", None) and is_profile_file(args.profile):
        args.profile = str(Path(args.profile).resolve())  # the plant and drives read it
    case = load_case(args.case) if args.case is not None else None
    settings = run_settings(case, args.seed, args.payload_kg, args.profile)
    args.seed, args.payload_kg = settings.seed, settings.payload_kg
    args.payload_offset_m, args.profile = settings.payload_offset_m, settings.profile
    _resolve_layers(args, settings.layers)
    spec = experiment_spec(args)
    if build:
        prepare(spec, cycle_s)
    else:
        load_law(spec.law, spec.gains, spec.observer_integration)


def _resolve_layers(args: argparse.Namespace, case_layers: dict) -> None:
    """The profile's values a case's ``[layers]`` and ``--layers`` replace (the latter
    last), as ``args.layer_values``; built once here, so that a bad value fails now."""
    from contract.process import profile_from_arguments
    from hil.profile_check import check_profile

    given = getattr(args, "layers", None)
    if isinstance(given, str):
        profile_from_arguments(args)  # a clear error for bad JSON or an unknown key
        given = json.loads(given)
    values = {**case_layers, **(given or {})}
    args.layers = json.dumps(values) if values else None
    check_profile(
        profile_from_arguments(args),
        f"profile {args.profile}",
        seed=args.seed or 0,
        payload_kg=getattr(args, "payload_kg", None) or 0.0,
        cycle_s=getattr(args, "cycle_ms", 1.0) * 1e-3,
        warm_k=getattr(args, "warm_k", None),
    )
    args.layer_values = values


def _layout(args: argparse.Namespace) -> RigLayout:
    deployment = _deployment(args)
    transport = "tls" if args.tls else "tcp"
    router = bool(getattr(args, "router", False))
    if deployment is not None:
        return deployment.layout(args.prefix, transport, router)
    base = args.base_port if args.base_port is not None else free_base_port()
    return RigLayout(base_port=base, prefix=args.prefix, transport=transport, router=router)


def _deployment(args: argparse.Namespace):
    from hil.deployment import from_arguments

    return from_arguments(args)


def _client_session(layout: RigLayout, endpoint: str | None = None, tls: str | None = None):
    from contract.session import open_session
    from hil.deployment import client_session_config

    return open_session(client_session_config(layout, tls, endpoint))


def _recording_config(args: argparse.Namespace, serve: bool) -> str:
    """What ``--record`` puts in the file's ``rig`` metadata: the run's configuration."""
    case = getattr(args, "case", None)
    return json.dumps(
        {
            "command": "hil up" if serve else "hil run",
            "command_line": shlex.join(sys.argv),
            "mode": args.mode,
            "seed": args.seed,
            "cycle_ms": args.cycle_ms,
            "law": args.law,
            "gains": args.gains,
            "case": None if case is None else str(case),
            "trajectory": args.trajectory,
            "duration_s": getattr(args, "duration", None),
            "model": args.model,
            "jitter": args.jitter,
            "payload_kg": args.payload_kg,
            "profile": args.profile,
            "layers": getattr(args, "layer_values", None) or None,
            "warm_k": getattr(args, "warm_k", None),
            "drive_host": args.drive_host,
            "faults": list(getattr(args, "faults", []) or []),
        }
    )


def _start_recorder(launcher: Launcher, args: argparse.Namespace, serve: bool) -> None:
    """``--record FILE``: the recorder, subscribed before the master starts (or none at all)."""
    try:
        launcher.start_recorder(
            args.record, args.mode, args.seed, args.cycle_ms, _recording_config(args, serve)
        )
    except HilError:
        launcher.stop()
        raise


def _launch(
    args: argparse.Namespace,
    layout: RigLayout,
    log_dir: Path,
    duration: float | None,
    serve: bool = False,
):
    deployment = _deployment(args)
    host = getattr(args, "host", None)
    if host is not None and deployment is None:
        raise ConfigError("--host names a host of a deployment file: give --deployment too")
    if host is not None:
        # This launcher runs on that host: it starts its processes itself.
        here = deployment.roles_on(host)
        if not serve and "master" not in here:
            raise ConfigError(
                f"--host {host}: the master runs on {deployment.placement['master']!r}, and "
                "a run is started where its master is; start the processes of the other "
                f"hosts there with hil up --deployment {deployment.source} --host NAME"
            )
        launcher = Launcher(layout, log_dir, here=here, tls=args.tls)
    else:
        launch = deployment.launch_commands() if deployment else {}
        launcher = Launcher(layout, log_dir, launch=launch, tls=args.tls)
    if layout.router:
        # First: every process of the rig dials it.
        launcher.start(ROUTER_ROLE, "hil.router", [])
    if getattr(args, "ethercat", None):
        # The user's master drives the segment: no master, no zenoh drives here.
        launcher.start_segment(
            args.ethercat,
            args.seed,
            args.cycle_ms,
            _plant_args(args),
            segment_args=_profile_args(args),
        )
        return launcher, None
    launcher.start_peers(
        args.mode,
        args.seed,
        args.cycle_ms,
        plant_args=_plant_args(args) + _disturbance_args(args, serve),
        drive_args=[
            "--jitter",
            args.jitter,
            *_profile_args(args),
            *_statistics_args(args),
            *_disturbance_args(args, serve),
        ],
        drive_host=args.drive_host,
    )
    if getattr(args, "record", None) is not None and launcher.starts(RECORDER_ROLE):
        _start_recorder(launcher, args, serve)
    master_args = [
        "--mode",
        args.mode,
        "--seed",
        str(args.seed),
        "--cycle-ms",
        repr(args.cycle_ms),
        "--trajectory",
        args.trajectory,
        "--max-consecutive-failures",
        str(args.max_consecutive_failures),
    ]
    master_args += ["--model", args.model]
    if args.law is not None:
        master_args += ["--law", args.law]
    if args.gains is not None:
        master_args += ["--gains", args.gains]
    if getattr(args, "observer_integration", None) is not None:
        master_args += ["--observer-integration", args.observer_integration]
    if args.case is not None:
        master_args += ["--case", str(args.case)]
    if args.repeatability is not None:
        master_args += ["--repeatability", str(args.repeatability)]
    if args.excitation is not None:
        master_args += ["--excitation", str(args.excitation)]
    for fault in getattr(args, "faults", []):
        master_args += ["--fault", fault]
    if getattr(args, "following_error", None) is not None:
        master_args += ["--following-error", args.following_error]
    if getattr(args, "following_error_time_ms", None) is not None:
        master_args += ["--following-error-time-ms", repr(args.following_error_time_ms)]
    if duration is not None:
        master_args += ["--duration", repr(duration)]
    if getattr(args, "out", None) is not None:
        master_args += ["--out", str(args.out)]
    if serve:
        master_args.append("--serve")
    if getattr(args, "paced", False) and args.mode == Pacing.LOCKSTEP.value:
        master_args.append("--paced")
    master = launcher.start("master", "controller", master_args)
    return launcher, master


def _statistics_args(args: argparse.Namespace) -> list[str]:
    """Where the drives write what they measured at exit, if asked (``hil soak``)."""
    directory = getattr(args, "statistics_dir", None)
    return [] if directory is None else ["--statistics-dir", str(directory)]


def _disturbance_args(args: argparse.Namespace, serve: bool) -> list[str]:
    """Realtime, one run into a directory: where the drives and the plant write their
    record of each cycle at exit (:mod:`contract.cycle_record`, for ``hil replay``)."""
    out = getattr(args, "out", None)
    if serve or out is None or args.mode != Pacing.REALTIME.value:
        return []
    return ["--disturbance-dir", str(out / cycle_record.DIRECTORY)]


def _profile_args(args: argparse.Namespace) -> list[str]:
    """``--profile`` and ``--layers`` for the plant and the drives."""
    layers = getattr(args, "layers", None)
    return ["--profile", args.profile, *(["--layers", layers] if layers else [])]


def _plant_args(args: argparse.Namespace) -> list[str]:
    """The plant's own options: its profile, warmth and payload."""
    warm = [] if getattr(args, "warm_k", None) is None else ["--warm-k", repr(args.warm_k)]
    return [
        *warm,
        *_profile_args(args),
        "--payload-kg",
        repr(args.payload_kg),
        "--payload-offset-m",
        *(repr(v) for v in getattr(args, "payload_offset_m", DEFAULT_PAYLOAD_OFFSET_M)),
    ]


def _check_ethercat(args: argparse.Namespace) -> None:
    """``hil up --ethercat``: the interface must open here, and the rest must fit."""
    from drive_emulator.ethercat.link import EthernetLink

    if args.deployment or args.drive_host:
        raise ConfigError(
            "--ethercat starts the plant, the segment and the dashboard on this machine, on "
            "loopback (over TLS with --tls): it takes neither --deployment nor --drive-host"
        )
    EthernetLink(args.ethercat).close()  # raises ConfigError with the reason
    args.mode = Pacing.REALTIME.value


def _report_recorder_exit(exits: list[tuple[str, int]], reported: bool) -> bool:
    """A recorder that died (not one that ended with the master): say so, once; the run goes
    on (the recording stops there, readable)."""
    codes = [code for role, code in exits if role == RECORDER_ROLE and code != 0]
    if codes and not reported:
        print(
            f"\nhil: the recorder exited with {codes[0]}; the run goes on without it "
            "(its file ends there; see recorder.log)",
            file=sys.stderr,
        )
        return True
    return reported


def _recording_status(launcher: Launcher) -> int:
    """1 if a recorder was launched and its file is not complete (killed, or it failed)."""
    problems = launcher.recording_problems()
    for problem in problems:
        print(f"hil: the recording is incomplete: {problem}", file=sys.stderr)
    return 1 if problems else 0


def _referee_runs(session, layout: RigLayout, out: Path) -> None:
    """Referee every run in ``out`` whose master's record awaits it (:mod:`hil.referee`)."""
    from hil.referee.plant_history import PlantHistoryClient
    from hil.referee.referee import awaiting_referee, referee_directory

    history = PlantHistoryClient(session, Keys(layout.prefix))
    for directory in awaiting_referee(out):
        try:
            referee_directory(directory, history.window)
        except (OSError, ValueError, KeyError) as error:
            print(f"\nhil: could not referee the run in {directory}: {error!r}", file=sys.stderr)


def _supervise(
    launcher: Launcher,
    master,
    layout: RigLayout,
    stop: StopSignal,
    live: bool,
    out: Path | None = None,
    cycle_s: float = 1e-3,
    observe=None,
    plant_only: bool = False,
) -> int:
    """Show the status line until the master exits, a child dies, or Ctrl-C; then stop all.

    With ``out``, each run the master writes there (``out`` itself, or one directory per
    run when serving) is refereed against the plant's truth as soon as the master's record
    of it appears, and the last one after the master has stopped, before the plant does.
    ``observe(launcher, monitor)`` is called every status period (``hil soak`` samples
    memory while the master's telemetry says the run goes on).
    With ``plant_only`` (a user's master drives the segment), the line shows the plant.
    """
    from hil.monitor import PlantMonitor, TelemetryMonitor

    session = _client_session(layout, layout.dashboard_endpoint, launcher.tls)
    kind = PlantMonitor if plant_only else TelemetryMonitor
    monitor = kind(session, Keys(layout.prefix), cycle_s)
    status = 0
    last_line = time.monotonic()
    dashboard_reported = False
    recorder_reported = False
    try:
        # A host without the master (hil up --host) serves until Ctrl-C or a death.
        while master is None or master.process.poll() is None:
            exits = launcher.unexpected_exits()
            recorder_reported = _report_recorder_exit(exits, recorder_reported)
            # Views and their router: the rig goes on without them.
            dead = [
                (r, c) for r, c in exits if r not in (DASHBOARD_ROLE, RECORDER_ROLE, ROUTER_ROLE)
            ]
            if not dashboard_reported and any(r == DASHBOARD_ROLE for r, _ in exits):
                # Only a view: the rig goes on without it.
                print(
                    "\nhil: the dashboard exited; the rig goes on without it "
                    "(see its log, dashboard.log)",
                    file=sys.stderr,
                )
                dashboard_reported = True
            if dead:
                print(
                    f"\nhil: {', '.join(f'{r} exited with {c}' for r, c in dead)}", file=sys.stderr
                )
                status = 1
                break
            if stop.wait(STATUS_PERIOD_S):
                break
            if observe is not None:
                observe(launcher, monitor)
            if out is not None:
                _referee_runs(session, layout, out)
            # A terminal gets a live line; a log gets one line every few seconds.
            if sys.stderr.isatty():
                print(monitor.line(), end="\r", file=sys.stderr, flush=True)
            elif time.monotonic() - last_line > (STATUS_PERIOD_S if live else LOG_PERIOD_S):
                print(monitor.line(), file=sys.stderr, flush=True)
                last_line = time.monotonic()
        print(file=sys.stderr)
    finally:
        # The master first: it disables the drives (brakes on) and writes its record of
        # the run; the plant must still be there to give the referee its truth.
        launcher.stop("master")
        if out is not None:
            _referee_runs(session, layout, out)
        monitor.close()
        session.close()
        launcher.stop()
    if master is not None and master.process.returncode not in (0, None) and not stop.is_set():
        status = status or master.process.returncode
    for role, code in launcher.unexpected_exits():
        if role != "master" and code != 0:
            status = status or 1
    recording = _recording_status(launcher)
    return status or recording


def cmd_up(args: argparse.Namespace) -> int:
    stop = StopSignal()
    stop.install()
    args.duration = None
    if args.ethercat:
        _check_ethercat(args)
    _resolve(args)
    from dashboard.web_server import DEFAULT_HOST

    layout = _layout(args)
    deployment = _deployment(args)
    if args.dashboard and deployment and args.host is not None:
        args.dashboard = DASHBOARD_ROLE in deployment.roles_on(args.host)
    dashboard_host = deployment.host_of(DASHBOARD_ROLE) if deployment else None
    if dashboard_host is not None and args.dashboard_host == DEFAULT_HOST:
        args.dashboard_host = dashboard_host.address  # where its host's browsers reach it
    dashboard = ""
    if args.dashboard:
        from dashboard.web_server import check_port_free, dashboard_url

        if dashboard_host is None or not dashboard_host.launch:
            # Before anything starts: the URL printed below must be the page's.
            check_port_free(args.dashboard_host, args.dashboard_port)
        dashboard = f", dashboard {dashboard_url(args.dashboard_host, args.dashboard_port)}"
    log_dir = Path(args.log_dir) if args.log_dir else Path(tempfile.mkdtemp(prefix="hil-up-"))
    if deployment is None:
        where = f"on {layout.transport}/127.0.0.1:{layout.base_port}..{layout.base_port + 7}"
    elif args.host is None:
        where = f"on {len(deployment.hosts)} hosts ({deployment.source})"
    else:
        roles = sorted(deployment.roles_on(args.host))
        where = f"host {args.host!r} of {deployment.source} ({', '.join(roles)})"
    router = f", router for clients at {layout.router_endpoint}" if layout.router else ""
    if not args.ethercat:
        paced = args.paced and args.mode == Pacing.LOCKSTEP.value
        where += f", {args.mode}{' paced to the clock' if paced else ''}"
    if args.ethercat:
        where += (
            f", six EtherCAT drives on {args.ethercat} for your master (realtime, "
            f"{args.cycle_ms:g} ms SYNC0 cycle)"
        )
    print(
        f"hil: rig {where}, prefix {layout.prefix!r}{dashboard}{router}, logs in {log_dir}; "
        "Ctrl-C stops it",
        file=sys.stderr,
    )
    launcher, master = _launch(args, layout, log_dir, duration=None, serve=True)
    if args.dashboard:
        # Last, so that a dashboard never delays the rig's start-up; it joins as a
        # client whenever it is ready.
        launcher.start(
            DASHBOARD_ROLE,
            "dashboard",
            [
                "--mode",
                args.mode,
                "--cycle-ms",
                repr(args.cycle_ms),
                "--host",
                args.dashboard_host,
                "--port",
                str(args.dashboard_port),
                *(("--plant-view",) if args.ethercat else ()),
            ],
        )
    out = getattr(args, "out", None)
    return _supervise(
        launcher,
        master,
        layout,
        stop,
        live=True,
        out=out,
        cycle_s=args.cycle_ms * 1e-3,
        plant_only=bool(args.ethercat),
    )


def _run_once(args: argparse.Namespace, stop: StopSignal, observe=None) -> tuple[int, dict | None]:
    """Start a rig for one experiment into ``args.out``; return the status and result."""
    args.out.mkdir(parents=True, exist_ok=True)
    from controller.experiments.run_record import MASTER_RESULT_FILE, RESULT_FILE, write_json
    from hil.replay import write_experiment

    result_path = args.out / RESULT_FILE
    result_path.unlink(missing_ok=True)
    (args.out / MASTER_RESULT_FILE).unlink(missing_ok=True)
    # An earlier run's records must not pass for this one's.
    shutil.rmtree(args.out / cycle_record.DIRECTORY, ignore_errors=True)
    write_experiment(args.out, args)
    layout = _layout(args)
    launcher, master = _launch(args, layout, args.out / "logs", duration=args.duration)
    status = _supervise(
        launcher,
        master,
        layout,
        stop,
        live=False,
        out=args.out,
        cycle_s=args.cycle_ms * 1e-3,
        observe=observe,
    )
    if not result_path.exists():
        print(f"hil: no result written; see the logs in {args.out / 'logs'}", file=sys.stderr)
        return status or 1, None
    result = json.loads(result_path.read_text())
    # What the plant and drives were is the launcher's to say: the master cannot tell.
    result["profile"] = args.profile
    if result.get("case") is not None:
        result["payload_kg"] = args.payload_kg  # the plant's, which may replace the case's
    if getattr(args, "layer_values", None):
        result["layers"] = args.layer_values
    write_json(result_path, result)
    return status, result


def _figure(value) -> str:
    """A metric as the summaries print it (n/a: none)."""
    return "n/a" if value is None else f"{value:.4g}"


def _summary(result: dict) -> str:
    return (
        f"{result['cycles']} cycles, MRMSE_J {_figure(result['mrmse_joint_deg'])} deg, "
        f"MRMSE_C {_figure(result.get('mrmse_cart_mm'))} mm "
        f"(true {_figure(result.get('mrmse_cart_true_mm'))} mm), "
        f"wkc errors {result['wkc_errors']}, missed {result['missed_cycles']}"
        + (f", error: {result['error']}" if result["error"] else "")
    )


def cmd_run(args: argparse.Namespace) -> int:
    stop = StopSignal()
    stop.install()
    if args.duration is None and args.case is None and args.repeatability is None:
        args.duration = DEFAULT_RUN_S
    _resolve(args)
    status, result = _run_once(args, stop)
    if result is not None:
        print(f"hil run: {_summary(result)}", file=sys.stderr)
    return status


def _experiment_args(args: argparse.Namespace, out: Path, **changes) -> argparse.Namespace:
    """A copy of ``args`` for one experiment of a series."""
    values = {
        **vars(args),
        "out": out,
        "duration": None,
        "case": None,
        "repeatability": None,
        "excitation": None,
        "trajectory": "joint_test",
        **changes,
    }
    return argparse.Namespace(**values)


def _say(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def _execute_campaign(campaign, out: Path, args: argparse.Namespace, notes: list[str] = ()):
    """Run ``campaign`` into ``out`` on Dask with its bit check; write its tables. Returns
    the store, the progress, the check and the notes for a report (the check's line)."""
    from hil.campaigns.campaign_runner import dask_client, run_checked
    from hil.campaigns.campaign_table import write_tables
    from hil.campaigns.run_store import RunStore

    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be ≥ 1, got {args.workers}")
    if args.check_sample < 0:
        raise ConfigError(f"--check-sample must be ≥ 0, got {args.check_sample}")
    store = RunStore(out)
    stop = StopSignal()
    stop.install()
    with dask_client(args.scheduler, args.workers) as client:
        progress, check = run_checked(campaign, store, client, args.check_sample, _say, stop)
    notes = [*notes, check.line()] if args.check_sample else list(notes)
    if args.check_sample:
        _say(f"hil campaign: {check.line()}")
    paths = write_tables(campaign, store, notes=notes)
    _say(
        f"hil campaign: {progress.line(campaign.name)} in {progress.elapsed_s:.0f} s; "
        f"{paths['parquet']}, {paths['csv']}, {paths['summary']}"
    )
    return store, progress, check, notes


def _campaign_status(progress, check) -> int:
    """1 when a run failed, the bit check found a difference, or the campaign was
    stopped; else 0."""
    return 1 if progress.failed or progress.stopped or check.differing else 0


def _case_argument(case: str) -> str:
    """A case as a campaign's runs name it: 1–4 or I–IV as given, a scenario file by its
    absolute path (the same from every worker on this machine)."""
    return str(Path(case).resolve()) if Path(case).suffix else case


def _shipped_base(args: argparse.Namespace) -> dict:
    """What the shipped campaigns' wrappers put in the file's base (None: the file's)."""
    from controller.laws.gain_file import is_gain_file

    model = args.model
    if model not in (None, "auto", "nominal", "identified"):
        model = str(Path(model).resolve())
    gains = args.gains
    if gains is not None and is_gain_file(gains):
        gains = str(Path(gains).resolve())
    layers = json.loads(args.layers) if args.layers else None
    if layers is not None and not isinstance(layers, dict):
        raise ConfigError(f"--layers: expected a JSON object, got {args.layers!r}")
    return {
        "seed": args.seed,
        "profile": args.profile,
        "layers": layers,
        "model": model,
        "gains": gains,
    }


def cmd_reproduce(args: argparse.Namespace) -> int:
    """``hil reproduce``: the shipped ``reproduce.toml`` with the cases and laws given."""
    from contract.scenario import load_case
    from hil.campaigns.campaign_file import shipped_campaign
    from hil.campaigns.comparison import run_name, write_comparison

    given = [case.strip() for case in args.cases.split(",") if case.strip()]
    laws = [law.strip() for law in args.laws.split(",") if law.strip()]
    if not given or not laws:
        raise ConfigError(f"need at least one case and one law, got {args.cases!r}, {args.laws!r}")
    given = [_case_argument(case) for case in given]
    names = {case: load_case(case).name for case in given}
    campaign = shipped_campaign(
        "reproduce", _shipped_base(args), {"case": given, "law": laws}, args.rig
    )
    store, progress, check, notes = _execute_campaign(campaign, args.out, args)
    results = []
    for run in campaign.runs:
        result = store.result(run)
        if result is not None:
            results.append(result)
            store.link(run, run_name(run, names))
    cases = list(dict.fromkeys(names.values()))
    table = write_comparison(args.out, results, cases, laws, notes)
    print(table)
    _say(f"hil: {len(results)}/{len(campaign.runs)} runs; {args.out / 'table.md'}")
    return _campaign_status(progress, check)


def cmd_campaign(args: argparse.Namespace) -> int:
    """``hil campaign jitter``: the shipped ``jitter.toml`` with the levels given."""
    from hil.campaigns.campaign_file import shipped_campaign
    from hil.campaigns.fault_sweep import (
        campaign_figure,
        campaign_row,
        campaign_table,
        parse_levels,
        run_name,
    )

    laws = [law.strip() for law in args.laws.split(",") if law.strip()]
    if not laws:
        raise ConfigError(f"need at least one law, got {args.laws!r}")
    grid = {
        "law": laws,
        "jitter_std_us": args.jitter_us and list(parse_levels(args.jitter_us, "--jitter-us", 5000)),
        "loss_percent": args.loss_percent
        and list(parse_levels(args.loss_percent, "--loss-percent", 100)),
    }
    case = None if args.case is None else _case_argument(args.case)
    base = {**_shipped_base(args), "case": case, "duration_s": args.duration}
    campaign = shipped_campaign("jitter", base, {k: v for k, v in grid.items() if v}, args.rig)
    store, progress, check, notes = _execute_campaign(campaign, args.out, args)
    rows = []
    for run in campaign.runs:
        result = store.result(run)
        rows.append(campaign_row(run, result))
        if result is not None:
            store.link(run, run_name(run))
    (args.out / "campaign.json").write_text(json.dumps(rows, indent=2) + "\n")
    table = campaign_table(rows) + "".join(f"\n{note}\n" for note in notes)
    (args.out / "table.md").write_text(table)
    campaign_figure(args.out / "campaign.png", rows)
    print(table)
    _say(f"hil: {len(rows)} runs; {args.out / 'table.md'}, {args.out / 'campaign.png'}")
    # A safety stop is a finding of the campaign, not a failure of the command.
    return _campaign_status(progress, check)


def cmd_campaign_run(args: argparse.Namespace) -> int:
    """``hil campaign run FILE``: every run of the file without a result, on Dask."""
    from hil.campaigns.campaign_file import load_campaign

    campaign = load_campaign(args.file, args.rig)
    out = args.out or Path(campaign.out or args.file.stem)
    store, progress, check, _ = _execute_campaign(campaign, out, args)
    print((store.root / "summary.md").read_text())
    return _campaign_status(progress, check)


def _check_study_options(args: argparse.Namespace) -> None:
    """``--trials`` and ``--workers`` of a study (hil tune, hil calibrate)."""
    if args.trials < 1:
        raise ConfigError(f"--trials must be ≥ 1, got {args.trials}")
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be ≥ 1, got {args.workers}")


def _trials_in_flight(client, runs_per_trial: int) -> tuple[int, int]:
    """The client's worker threads, and how many trials to keep in flight: enough that
    every worker has a run, and one more, so that a trial's last runs do not leave
    workers idle."""
    slots = sum(client.nthreads().values())
    return slots, -(-slots // runs_per_trial) + 1


def cmd_calibrate(args: argparse.Namespace) -> int:
    """``hil calibrate``: a profile file's uncertain values fitted to measured figures with
    Optuna on the campaign's Dask executor; the calibrated file and a report."""
    from contract.profile import with_overrides
    from contract.profile_file import read_profile_file_with_uncertain
    from hil.campaigns.calibration import first_parameters, read_targets
    from hil.campaigns.calibration_report import calibration_markdown, write_calibrated_profile
    from hil.campaigns.calibrator import calibrate, open_calibration_study
    from hil.campaigns.campaign_runner import RunExecutor, dask_client
    from hil.campaigns.run_store import RunStore
    from hil.profile_check import check_profile

    _check_study_options(args)
    file = read_profile_file_with_uncertain(args.profile)
    targets = read_targets(args.targets)
    for value in file.uncertain:  # both ends of every range must make an arm, before a run
        for end in (value.low, value.high):
            changed = with_overrides(file.profile, {value.key: value.value(file.profile, end)})
            check_profile(changed, f"{file.path}: uncertain.{value.key} at {end:g}")
    out = args.out or Path(f"calibrate_{file.profile.name}")
    store = RunStore(out)
    study_path = args.study or out / "study.journal"
    study = open_calibration_study(study_path, file, args.sampler_seed)
    stop = StopSignal()
    stop.install()
    with dask_client(args.scheduler, args.workers) as client:
        slots, in_flight = _trials_in_flight(client, len(targets.runs))
        runs = len(targets.runs)
        _say(
            f"hil calibrate: {file.profile.name}, {len(file.uncertain)} value(s), "
            f"{args.trials} trials of {runs} run(s) each, {in_flight} at a time on {slots} "
            f"worker thread(s); study {study_path}"
        )
        executor = RunExecutor(client, store, False, stop)
        result = calibrate(study, file, targets, args.trials, executor, in_flight, _say)
        study.trials_dataframe().to_csv(out / "trials.csv", index=False)
    if result.stopped or result.best_values is None:
        _say(
            "hil calibrate: stopped; the same command goes on from the study"
            if result.stopped
            else "hil calibrate: no trial finished"
        )
        return 1
    calibrated = out / "calibrated.toml"
    write_calibrated_profile(calibrated, file, targets, result, study_path)
    report = calibration_markdown(file, targets, result, store, first_parameters(file))
    (out / "report.md").write_text(report)
    print(report)
    _say(f"hil calibrate: {calibrated} (hil run --profile {calibrated}); {out / 'report.md'}")
    return 0


def cmd_tune(args: argparse.Namespace) -> int:
    """``hil tune``: the law's gains searched with Optuna on the campaign's Dask executor;
    the best written as a gain file, then set against the paper's on the cases."""
    from hil.campaigns.campaign_file import campaign_from_table, read_campaign_table
    from hil.campaigns.campaign_runner import RunExecutor, dask_client, run_checked
    from hil.campaigns.gain_search import search_space
    from hil.campaigns.run_store import RunStore
    from hil.campaigns.tune_report import report_campaign, report_markdown, write_best_gains
    from hil.campaigns.tuner import open_study, tune

    search_space(args.law)
    _check_study_options(args)
    cases = [_case_argument(case.strip()) for case in args.report_cases.split(",") if case.strip()]
    table = read_campaign_table(args.mix) if args.mix else {"name": "the case", "rig": "inprocess"}
    base = table.setdefault("base", {})
    given = {
        "case": None if args.case is None else _case_argument(args.case),
        "duration_s": args.duration,
        "profile": args.profile,
        "model": args.model,
    }
    base.update({key: value for key, value in given.items() if value is not None})
    tables = [base, *table.get("grid", []), *table.get("draw", [])]
    if not any("case" in one or "trajectory" in one for one in tables if isinstance(one, dict)):
        base["case"] = "1"  # a mix that names no reference: the default case
    mix = campaign_from_table(table, str(args.mix or "hil tune"), args.rig)
    out = args.out or Path(f"tune_{args.law}")
    store = RunStore(out)
    study_path = args.study or out / "study.journal"
    study = open_study(study_path, args.law, args.sampler_seed)
    stop = StopSignal()
    stop.install()
    with dask_client(args.scheduler, args.workers) as client:
        slots, in_flight = _trials_in_flight(client, len(mix.runs))
        _say(
            f"hil tune: {args.law.upper()}, {args.trials} trials of {len(mix.runs)} run(s) "
            f"each, {in_flight} at a time on {slots} worker thread(s); study {study_path}"
        )
        executor = RunExecutor(client, store, False, stop)
        result = tune(study, args.law, mix, args.trials, args.metric, executor, in_flight, _say)
        study.trials_dataframe().to_csv(out / "trials.csv", index=False)
        if result.stopped or result.best_gains is None:
            _say(
                "hil tune: stopped; the same command goes on from the study"
                if result.stopped
                else "hil tune: no trial finished"
            )
            return 1
        gains_path = out / "gains.toml"
        write_best_gains(gains_path, args.law, result, study_path)
        _say(f"hil tune: best gains in {gains_path}; now the cases {', '.join(cases) or '—'}")
        report, runs = report_campaign(mix.runs[0], args.law, result.best_gains, cases)
        progress, check = run_checked(report, store, client, args.check_sample, _say, stop)
    notes = [f"{in_flight} trial(s) in flight; sampler seed {args.sampler_seed}."]
    notes += [check.line()] if args.check_sample and cases else []
    text = report_markdown(args.law, result, mix, args.metric, runs, cases, store, notes)
    (out / "report.md").write_text(text)
    print(text)
    return _campaign_status(progress, check)


def cmd_soak(args: argparse.Namespace) -> int:
    from contract.process import REALTIME_PRIORITIES
    from hil.machine_limit import cyclictest_available, read_cyclictest, start_cyclictest
    from hil.replay import lockstep_run
    from hil.soak import (
        SAMPLE_PERIOD_S,
        ProcessSampler,
        realtime_targets,
        recording_checks,
        state_ages,
        trace_fill_s,
        tracking_check,
        verdict,
    )

    stop = StopSignal()
    stop.install()
    if not args.duration > 0:
        raise ConfigError(f"--duration must be > 0 s, got {args.duration}")
    if not 0 < args.jitter_for_s <= args.duration / 2:
        raise ConfigError(
            f"--jitter-for-s must be in (0, duration/2 = {args.duration / 2:g}] s, "
            f"got {args.jitter_for_s}"
        )
    slaves = [int(v) for v in _positive_numbers(args.jitter_slaves, "--jitter-slaves")]
    start_s = (args.duration - args.jitter_for_s) / 2
    run_args = _experiment_args(
        args,
        args.out,
        duration=args.duration,
        mode=Pacing.REALTIME.value,
        drive_host=args.drive_host,
        record=args.out / "soak.mcap",
        faults=[
            f"{start_s:g} slave {slave} jitter model={args.injected_jitter} "
            f"duration_s={args.jitter_for_s:g}"
            for slave in slaves
        ],
    )
    run_args.statistics_dir = args.out / "statistics"
    _resolve(run_args)
    layout = "drive host" if args.drive_host else "one process per drive"
    print(
        f"hil soak: {args.duration:g} s realtime at {args.cycle_ms:g} ms, {layout}, "
        f"{args.law}; jitter {args.injected_jitter} on slaves {slaves} from "
        f"{start_s:g} s for {args.jitter_for_s:g} s; recording to {run_args.record}",
        file=sys.stderr,
    )
    interval_us = round(args.cycle_ms * 1e3)
    tester, histogram = None, args.out / "cyclictest.json"
    if cyclictest_available():
        # From before the rig starts to after it stops: the whole run under the same load.
        tester = start_cyclictest(
            interval_us, args.duration + 90, REALTIME_PRIORITIES["master"] + 1, histogram
        )
    else:
        print(
            "hil soak: cyclictest not found (Debian's rt-tests): the machine's own limit is "
            "not measured beside the run",
            file=sys.stderr,
        )
    # Some twelve samples even in a short soak: its second half needs three to be judged.
    processes = ProcessSampler(period_s=min(SAMPLE_PERIOD_S, args.duration / 12))
    try:
        status, result = _run_once(run_args, stop, observe=processes.observe)
    finally:
        machine = None
        if tester is not None:
            tester.terminate()
            tester.wait(timeout=30)
            with contextlib.suppress(OSError, ValueError, KeyError):
                machine = read_cyclictest(histogram, interval_us).to_dict()
    if result is None:
        return status or 1
    print("hil soak: the same timeline in lockstep, in-process, for the tracking…", file=sys.stderr)
    # The same timeline without the wall clock's disturbances (the law, the reference,
    # the injected jitter, the seed): what the law does on its own.
    tracking, worse = tracking_check(result, lockstep_run(run_args))
    checks = recording_checks(run_args.record, result["bus_cycles"])
    short = result["wkc_errors"] / max(1, result["bus_cycles"])
    ages = state_ages(run_args.statistics_dir)
    targets, missed = realtime_targets(short, machine["late_fraction"] if machine else None, ages)
    report = {
        "layout": "drive_host" if args.drive_host else "processes",
        "cycle_ms": args.cycle_ms,
        "result": {k: result[k] for k in ("cycles", "bus_cycles", "wkc_errors", "error")},
        "short_wkc_fraction": short,
        "mrmse_joint_deg": result["mrmse_joint_deg"],
        "cpu_shares": processes.cpu_shares(),
        "cyclictest": machine,
        "plant_state_age": ages,
        "targets": targets,
        "tracking": tracking,
        "memory": processes.report({"master": trace_fill_s(args.cycle_ms * 1e-3, result)}),
        "recording": checks,
    }
    report["problems"] = verdict(result, report["memory"], checks) + missed + worse
    (args.out / "soak.json").write_text(json.dumps(report, indent=2) + "\n")
    print(f"hil soak: {_summary(result)}", file=sys.stderr)
    if tracking["lockstep_mrmse_joint_deg"] is not None:
        print(
            f"hil soak:   tracking: MRMSE_J {_figure(tracking['realtime_mrmse_joint_deg'])}° "
            f"against {tracking['lockstep_mrmse_joint_deg']:.4g}° in lockstep on the same "
            f"timeline (at most {tracking['ratio_limit']:g}×)",
            file=sys.stderr,
        )
    shares = ", ".join(f"{role} {share:.2f}" for role, share in report["cpu_shares"].items())
    print(f"hil soak:   CPU (share of one CPU): {shares}", file=sys.stderr)
    if machine is not None:
        print(
            f"hil soak:   cyclictest beside it: {100 * machine['late_fraction']:.3f} % of "
            f"wake-ups later than half a cycle, max {machine['max_us']:.0f} µs",
            file=sys.stderr,
        )
    if ages["within_one_cycle_share"] is not None:
        print(
            f"hil soak:   plant state at Sync0: {100 * ages['fresh_share']:.2f} % of this "
            f"cycle, {100 * ages['within_one_cycle_share']:.2f} % at most one cycle old, "
            f"oldest {ages['oldest_cycles']} cycles",
            file=sys.stderr,
        )
    for role, figures in report["memory"].items():
        first, last, largest = (figures[k] / 1024 for k in ("first_kb", "last_kb", "max_kb"))
        print(
            f"hil soak:   {role}: {first:.0f} → {last:.0f} MB (max {largest:.0f}), "
            "growth "
            + (
                f"not judged ({figures['not_judged']})"
                if figures["growth_kb_per_min"] is None
                else f"{figures['growth_kb_per_min']:g} kB/min"
            ),
            file=sys.stderr,
        )
    if report["problems"]:
        for problem in report["problems"]:
            print(f"hil soak: FAILED: {problem}", file=sys.stderr)
        return 1
    print(f"hil soak: passed; {args.out / 'soak.json'}", file=sys.stderr)
    return status


def cmd_repeatability(args: argparse.Namespace) -> int:
    stop = StopSignal()
    stop.install()
    run_args = _experiment_args(args, args.out, repeatability=args.n)
    _resolve(run_args)
    status, result = _run_once(run_args, stop)
    if result is None:
        return status
    if "enclosing_circle_radius_mm" in result:
        print(
            f"hil repeatability: {args.n} stops, enclosing circle radius "
            f"{result['enclosing_circle_radius_mm'] * 1e3:.3f} µm "
            f"(true {result.get('enclosing_circle_radius_true_mm', float('nan')) * 1e3:.3f} µm), "
            f"ISO 9283 RP {result['iso_rp_mm'] * 1e3:.3f} µm",
            file=sys.stderr,
        )
    else:
        print(f"hil repeatability: {_summary(result)}", file=sys.stderr)
        status = status or 1
    return status


def cmd_identify(args: argparse.Namespace) -> int:
    from hil.identify import identify

    stop = StopSignal()
    stop.install()
    args.duration = None
    args.case = None
    args.repeatability = None
    args.seed = 0 if args.seed is None else args.seed
    if args.payload_kg not in (None, 0.0):
        raise ConfigError("identification runs without a payload (it is not part of the model)")
    args.profile = DEFAULT_PROFILE if args.profile is None else args.profile
    _resolve_layers(args, {})

    def run_experiment(run_args: argparse.Namespace) -> int:
        _resolve(run_args)
        status, result = _run_once(run_args, stop)
        if result is not None:
            print(f"hil identify:   {_summary(result)}", file=sys.stderr, flush=True)
        return status if not stop.is_set() else 130

    report = identify(args, run_experiment)
    print(
        f"hil identify: {report['base_parameter_count']} base parameters, condition number "
        f"{report['condition_number']:.1f}, validation torque error per joint "
        + " ".join(f"{100 * v:.2f}%" for v in report["validation_torque_rms_rel"])
        + f"; model in {report['model_file']}",
        file=sys.stderr,
    )
    print(json.dumps({k: report[k] for k in ("condition_number", "validation_torque_rms_rel")}))
    return 0


STATUS_QUERIES = 3 * 6 + 2
"""Queries of one ``hil status``: three per slave, the master's and the plant's."""

STATUS_MARGIN_S = CLIENT_MARGIN_S
"""What ``hil status`` may take beyond its queries' timeouts before it gives up [s]."""


def cmd_master_request(args: argparse.Namespace) -> int:
    """``hil start``, ``hil stop``, ``hil enable``: one request to the master."""
    request: dict = {"op": args.command}
    if args.command == "start":
        fields = {
            "law": args.law,
            "gains": args.gains,
            "case": args.case,
            "trajectory": args.trajectory,
            "duration_s": args.duration,
            "model": args.model,
            "profile": args.profile,
        }
        request.update({key: value for key, value in fields.items() if value is not None})
    layout = client_layout(args)
    keys = Keys(layout.prefix)
    shot = OneShot(
        f"hil {args.command}",
        keys.master_alive,
        f"master under '{layout.prefix}' on base port {layout.base_port}",
        keys.master_command,
        request,
    )
    return one_shot(lambda: _client_session(layout, tls=args.tls), shot, args.timeout)


def cmd_certs(args: argparse.Namespace) -> int:
    from hil.certificates import (
        IDENTITIES,
        PLACE_OF_IDENTITY,
        add_missing_identities,
        make_certificates,
    )

    deployment = _deployment(args)
    addresses = {}
    if deployment is not None:
        for identity in IDENTITIES:
            host = deployment.host_of(PLACE_OF_IDENTITY.get(identity, identity))
            if host is not None:
                addresses[identity] = [host.address]
    if args.add:
        if args.replace:
            raise ConfigError("--add keeps the directory's CA, --replace makes a new one: not both")
        written = add_missing_identities(args.out, addresses)
        added = sorted({path.stem for path in written})
        print(
            f"hil certs: {len(added)} identities added to the CA in {args.out} "
            f"({', '.join(added) or 'none was missing'}), valid as long as the CA",
            file=sys.stderr,
        )
        return 0
    written = make_certificates(args.out, addresses, days=args.days, replace=args.replace)
    print(
        f"hil certs: a CA and {len(IDENTITIES)} identities ({', '.join(IDENTITIES)}) in "
        f"{args.out}, valid {args.days} days; {len(written)} files, keys readable by their "
        "owner only. Start the rig with --tls "
        f"{args.out}; keep ca.key away from the rig's hosts once the files are handed out",
        file=sys.stderr,
    )
    return 0


def cmd_esi(args: argparse.Namespace) -> int:
    from drive_emulator.drive import DriveConfig
    from drive_emulator.ethercat.esi import esi_text

    DriveConfig(slave=1, cycle_s=args.cycle_ms * 1e-3)  # a clear error for a bad cycle
    try:
        args.out.write_text(esi_text(args.cycle_ms * 1e-3) + "\n", encoding="utf-8")
    except OSError as error:
        print(f"hil esi: cannot write {args.out}: {error.strerror}", file=sys.stderr)
        return 2
    print(
        f"hil esi: the emulated drive's ESI file in {args.out} (cycle {args.cycle_ms:g} ms); "
        "import it in your master's configuration tool",
        file=sys.stderr,
    )
    return 0


def cmd_status(args: argparse.Namespace) -> int:
    from contract.session import wait_for_links
    from hil.status import rig_status

    layout = client_layout(args)
    # Each query below has its own timeout, but a zenoh session's open or close does
    # not: once in CI one never returned. A status command must end, so it gets a
    # budget of its worst case (links, tokens, 3 queries per slave, master, plant).
    client_watchdog("hil status", (STATUS_QUERIES + 2) * args.timeout + STATUS_MARGIN_S)
    session = _client_session(layout, tls=args.tls)
    try:
        wait_for_links(session, len(layout.client_endpoints()), args.timeout)
        report = rig_status(session, Keys(layout.prefix), timeout_s=args.timeout)
    finally:
        session.close()
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(report["text"])
    return 0 if report["processes"] else 1


def _positive_numbers(text: str, option: str) -> list[float]:
    """``1,2,5`` → [1.0, 2.0, 5.0]; ConfigError unless every one is a number > 0."""
    try:
        values = [float(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise ConfigError(f"{option} must be numbers separated by commas, got {text!r}") from None
    if not values or any(not value > 0 for value in values):
        raise ConfigError(f"{option} must be numbers > 0, got {text!r}")
    return values


def cmd_bench(args: argparse.Namespace) -> int:
    from hil.bench import run_bench

    cycles = tuple(_positive_numbers(args.realtime_cycles_ms, "--realtime-cycles-ms"))
    for name in ("lockstep_s", "realtime_s", "messaging_s", "dashboard_cycle_ms"):
        if getattr(args, name) < 0:
            raise ConfigError(f"--{name.replace('_', '-')} must be ≥ 0, got {getattr(args, name)}")
    for name in ("dashboard_pairs", "profile_pairs"):
        if getattr(args, name) < 0:
            raise ConfigError(f"--{name.replace('_', '-')} must be ≥ 0, got {getattr(args, name)}")
    figures = run_bench(
        lockstep_s=args.lockstep_s,
        realtime_s=args.realtime_s,
        dashboard_pairs=args.dashboard_pairs,
        realtime_cycles_ms=cycles,
        messaging_s=args.messaging_s,
        dashboard_cycle_ms=args.dashboard_cycle_ms,
        ethercat_s=args.ethercat_s,
        ethercat_cycle_ms=args.ethercat_cycle_ms,
        profile_pairs=args.profile_pairs,
    )
    text = json.dumps(figures, indent=2)
    print(text)
    if args.json:
        Path(args.json).write_text(text + "\n")
    return 0


def _process_command(module: str):
    def run(args: argparse.Namespace) -> int:
        package = __import__(f"{module}.process", fromlist=["main"])
        return package.main(args)

    return run


def _add_drive_processes_option(parser: argparse.ArgumentParser) -> None:
    """Series of runs use the drive host unless told otherwise."""
    parser.add_argument(
        "--one-process-per-drive",
        dest="drive_host",
        action="store_false",
        help="six drive processes instead of the drive host (same numbers, about half as fast)",
    )
    parser.set_defaults(drive_host=True)


def _add_executor_options(parser: argparse.ArgumentParser) -> None:
    """Where a campaign's runs go: a Dask scheduler, or a LocalCluster of so many workers."""
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="a running Dask scheduler, e.g. tcp://10.0.0.5:8786 (default: a LocalCluster)",
    )
    parser.add_argument(
        "--workers", type=int, default=None, help="LocalCluster workers (default: one per core)"
    )


def _add_study_options(parser: argparse.ArgumentParser) -> None:
    """An Optuna study's journal and sampler seed (hil tune, hil calibrate)."""
    parser.add_argument(
        "--study",
        type=Path,
        default=None,
        help="the study's journal file, resumed if it exists (default OUT/study.journal)",
    )
    parser.add_argument(
        "--sampler-seed", type=int, default=0, help="the TPE sampler's seed (default 0)"
    )


def _add_campaign_options(parser: argparse.ArgumentParser) -> None:
    """Where a campaign's runs go (Dask) and how they are checked."""
    _add_executor_options(parser)
    parser.add_argument(
        "--rig",
        choices=RIGS,
        default=None,
        help="run every run on this rig (default: the file's; the shipped files: inprocess, "
        "bit-identical to the processes in lockstep and several times faster)",
    )
    parser.add_argument(
        "--check-sample",
        type=int,
        default=1,
        help="in-process runs also run on the drive-host rig and compared, bit for bit "
        "(default 1; 0: none)",
    )


def _add_shipped_options(parser: argparse.ArgumentParser, model: str | None = None) -> None:
    """What the shipped campaigns' wrappers let a user change in the file's base
    (``model``: the command's default model; None: the file's)."""
    parser.add_argument(
        "--seed", type=int, default=None, help="seed of every run (default: the case's)"
    )
    parser.add_argument(
        "--profile",
        default=None,
        metavar="NAME|FILE",
        help=f"the arm's and drives' non-idealities: {', '.join(PROFILE_NAMES)} or a profile "
        "file (default: the case's, or ideal)",
    )
    parser.add_argument(
        "--layers",
        default=None,
        metavar="JSON",
        help="some of the profile's values replaced (the keys of contract/profile.py)",
    )
    parser.add_argument(
        "--model",
        default=model,
        help="the controller's model: auto, nominal, identified or a model file (default: "
        + (model or "the file's, nominal")
        + ")",
    )
    parser.add_argument(
        "--gains",
        default=None,
        metavar="PRESET|FILE",
        help="gain preset (default, paper, stable) or gain file of every run",
    )


def _add_record_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--record",
        type=Path,
        default=None,
        metavar="FILE",
        help="record every message of the rig to this MCAP file (read it with hil log); "
        "opt-in, as it costs some throughput",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hil", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    commands = parser.add_subparsers(dest="command", required=True)

    up = commands.add_parser("up", help="start the whole rig until Ctrl-C")
    _add_rig_options(up, DEFAULT_BASE_PORT)
    up.add_argument(
        "--router",
        action="store_true",
        help="also start a zenoh router for clients that come and go (dashboards, recorders, "
        "hil status --router): the rig's processes dial it and each other",
    )
    up.add_argument(
        "--host",
        default=None,
        help="with --deployment: start only the processes of this host (run it on each host)",
    )
    up.add_argument(
        "--ethercat",
        default=None,
        metavar="INTERFACE",
        help="no master of ours: the six drives answer real EtherCAT frames on this Ethernet "
        "interface (your master's port, or a veth), in realtime; needs root",
    )
    up.add_argument(
        "--unpaced",
        dest="paced",
        action="store_false",
        help="lockstep as fast as the machine goes (default: paced to the wall clock, so "
        "that the arm moves at its true speed when the rig keeps up; the same bits)",
    )
    up.add_argument("--log-dir", default=None, help="where the processes' logs go")
    _add_record_option(up)
    up.add_argument(
        "--out",
        type=Path,
        default=None,
        help="keep each run's results (result.json, trace, figures) in a directory of its own here",
    )
    from dashboard.web_server import DEFAULT_HOST, DEFAULT_HTTP_PORT

    up.add_argument(
        "--no-dashboard",
        dest="dashboard",
        action="store_false",
        help="do not start the web dashboard",
    )
    up.add_argument(
        "--dashboard-port",
        type=int,
        default=DEFAULT_HTTP_PORT,
        help=f"HTTP port of the web dashboard (default {DEFAULT_HTTP_PORT})",
    )
    up.add_argument(
        "--dashboard-host",
        default=DEFAULT_HOST,
        help=f"address the dashboard is served on (default {DEFAULT_HOST})",
    )
    up.set_defaults(handler=cmd_up)

    run = commands.add_parser("run", help="start the rig, run one experiment, stop")
    _add_rig_options(run, None)
    run.add_argument(
        "--host",
        default=None,
        help="with --deployment: start only the processes of this host (run it on each host)",
    )
    run.add_argument(
        "--duration",
        type=float,
        default=None,
        help="run length [s] (default: the case's or the test's own; 10 s of joint_test)",
    )
    run.add_argument("--out", type=Path, required=True, help="directory for result.json and logs")
    _add_record_option(run)
    run.set_defaults(handler=cmd_run)

    reproduce = commands.add_parser(
        "reproduce",
        help="the paper's comparison: every law on every case, a table, figures (the shipped "
        "campaign reproduce.toml)",
    )
    reproduce.add_argument("--out", type=Path, required=True, help="directory for the results")
    reproduce.add_argument("--cases", default="1,2,3,4", help="cases to run (default 1,2,3,4)")
    reproduce.add_argument(
        "--laws", default="idc,ridc,dstc,nsc", help="laws to run (default idc,ridc,dstc,nsc)"
    )
    # auto, as before: hil identify, then hil reproduce, runs on the identified model.
    _add_shipped_options(reproduce, model="auto")
    _add_campaign_options(reproduce)
    reproduce.set_defaults(handler=cmd_reproduce)
    campaigns = commands.add_parser(
        "campaign", help="many runs: a campaign file on Dask (run), or the jitter sweep (jitter)"
    ).add_subparsers(dest="kind", required=True)
    sweep = campaigns.add_parser(
        "run", help="run a campaign file (TOML) on a Dask cluster; resumable, cached"
    )
    sweep.add_argument("file", type=Path, help="the campaign file (hil/campaigns/campaign_file.py)")
    sweep.add_argument(
        "--out",
        type=Path,
        default=None,
        help="where the runs and tables go (default: the file's name without .toml)",
    )
    _add_campaign_options(sweep)
    sweep.set_defaults(handler=cmd_campaign_run)
    campaign = campaigns.add_parser(
        "jitter",
        help="sweep Sync0 jitter and frame loss for each law: a table and a figure (the "
        "shipped campaign jitter.toml)",
    )
    campaign.add_argument("--out", type=Path, required=True, help="directory for the results")
    campaign.add_argument(
        "--laws", default="idc,ridc,dstc,nsc", help="laws to run (default idc,ridc,dstc,nsc)"
    )
    campaign.add_argument(
        "--case", default=None, help="tracking case 1–4 or a scenario file (default 1)"
    )
    campaign.add_argument(
        "--jitter-us", default=None, help="jitter σ levels [µs] (default 0,50,100,200,500)"
    )
    campaign.add_argument(
        "--loss-percent", default=None, help="frame-loss levels [%%] (default 0,1,5,10)"
    )
    campaign.add_argument(
        "--duration", type=float, default=None, help="cut each run after this long [s] (default 6)"
    )
    _add_shipped_options(campaign)
    _add_campaign_options(campaign)
    campaign.set_defaults(handler=cmd_campaign)

    calibration = commands.add_parser(
        "calibrate",
        help="fit a profile file's [uncertain] values to measured figures (MRMSE_J, MRMSE_C "
        "per law and case) with Optuna on Dask; the calibrated profile file and a report",
    )
    calibration.add_argument("profile", type=Path, help="the profile file (docs/profiles.md)")
    calibration.add_argument(
        "--targets", type=Path, required=True, help="the measured figures (TOML, docs/profiles.md)"
    )
    calibration.add_argument("--trials", type=int, default=30, help="trials (default 30)")
    calibration.add_argument(
        "--out",
        type=Path,
        default=None,
        help="where the runs, the study, calibrated.toml and report.md go (default calibrate_NAME)",
    )
    _add_study_options(calibration)
    _add_executor_options(calibration)
    calibration.set_defaults(handler=cmd_calibrate)

    tuning = commands.add_parser(
        "tune",
        help="search a law's gains with Optuna, each trial a run or a mix of runs on Dask; "
        "the best as a gain file (hil run --gains FILE), against the paper's on the cases",
    )
    tuning.add_argument("--law", required=True, help="the law whose gains are searched")
    tuning.add_argument(
        "--case", default=None, help="tracking case of every trial's runs (default 1)"
    )
    tuning.add_argument(
        "--duration", type=float, default=None, help="cut each trial run after this long [s]"
    )
    tuning.add_argument(
        "--mix",
        type=Path,
        default=None,
        help="a campaign file whose runs make up each trial, e.g. under jitter and frame "
        "loss (hil/campaigns/files/tune_mix.toml; default: the case alone)",
    )
    tuning.add_argument("--trials", type=int, default=40, help="trials in the study (default 40)")
    tuning.add_argument(
        "--metric",
        default="mrmse_joint_deg",
        help="the result key a trial minimises, averaged over its runs (default mrmse_joint_deg)",
    )
    tuning.add_argument(
        "--out",
        type=Path,
        default=None,
        help="where the runs, the study, gains.toml and report.md go (default tune_LAW)",
    )
    _add_study_options(tuning)
    tuning.add_argument(
        "--report-cases",
        default="1,2,3,4",
        help="cases the tuned, the paper's and the default gains are run on (default 1,2,3,4)",
    )
    tuning.add_argument("--profile", default=None, metavar="NAME|FILE", help="profile of every run")
    tuning.add_argument("--model", default=None, help="the controller's model (default nominal)")
    _add_campaign_options(tuning)
    tuning.set_defaults(handler=cmd_tune)

    repeatability = commands.add_parser(
        "repeatability", help="experiment 2: stop at one target N times, measure the spread"
    )
    _add_rig_options(repeatability, None)
    repeatability.add_argument("--n", type=int, default=6, help="stops (default 6; ISO 9283: 30)")
    repeatability.add_argument("--out", type=Path, required=True, help="directory for the result")
    repeatability.set_defaults(handler=cmd_repeatability)

    soak = commands.add_parser(
        "soak",
        help="a long realtime run (drive host) with jitter injected and the recorder on; "
        "checks the recording holds every cycle and memory stays flat",
    )
    _add_rig_options(soak, None)
    soak.add_argument("--out", type=Path, required=True, help="directory for the run and soak.json")
    soak.add_argument(
        "--duration", type=float, default=600.0, help="how long the run is [s] (default 600)"
    )
    soak.add_argument(
        "--jitter-slaves", default="2,5", help="slaves whose Sync0 gets jitter (default 2,5)"
    )
    soak.add_argument(
        "--injected-jitter",
        default="gaussian:std=100us",
        help="the jitter injected on those slaves (default gaussian:std=100us)",
    )
    soak.add_argument(
        "--jitter-for-s",
        type=float,
        default=60.0,
        help="how long the jitter lasts, in the middle of the run [s] (default 60)",
    )
    _add_drive_processes_option(soak)
    soak.set_defaults(handler=cmd_soak, law="nsc")

    identify = commands.add_parser(
        "identify", help="identify the arm's dynamics through the rig; write a model file"
    )
    _add_rig_options(identify, None)
    identify.add_argument(
        "--out",
        type=Path,
        default=Path("identified_model.json"),
        help="model file to write (default identified_model.json: what --model auto uses)",
    )
    _add_drive_processes_option(identify)
    identify.set_defaults(handler=cmd_identify)

    certs = commands.add_parser(
        "certs", help="make a secure rig's CA and one certificate per process (for --tls)"
    )
    certs.add_argument("--out", type=Path, required=True, help="directory for the files")
    certs.add_argument(
        "--deployment",
        type=Path,
        default=None,
        help="name each process's host address in its certificate (default: loopback only)",
    )
    certs.add_argument("--base-port", type=int, default=None, help=argparse.SUPPRESS)
    certs.add_argument(
        "--days", type=int, default=365, help="validity of the certificates (default 365)"
    )
    certs.add_argument("--replace", action="store_true", help="make a new CA over an existing one")
    certs.add_argument(
        "--add",
        action="store_true",
        help="issue only the identities the directory lacks, from its own CA (a directory "
        "an older hil certs made; what was handed out keeps working)",
    )
    certs.set_defaults(handler=cmd_certs)

    esi = commands.add_parser(
        "esi", help="write the emulated drive's ESI file (ETG.2000) for a master's tools"
    )
    esi.add_argument("out", type=Path, help="the XML file to write")
    esi.add_argument(
        "--cycle-ms", type=float, default=1.0, help="the SYNC0 cycle the drives run (0x1C32:02)"
    )
    esi.set_defaults(handler=cmd_esi)

    status = commands.add_parser("status", help="list the live processes and their states")
    add_client_options(status)
    status.add_argument("--timeout", type=float, default=2.0, help="per query [s]")
    status.add_argument("--json", action="store_true", help="print JSON")
    status.set_defaults(handler=cmd_status)

    for verb, text in (
        ("start", "ask a running rig's master for a run (refused while one is in progress)"),
        ("stop", "end the current run of a running rig (drives disabled, brakes on)"),
        ("enable", "fault reset and re-enable the drives of a running rig; hold the pose"),
    ):
        sub = commands.add_parser(verb, help=text)
        add_client_options(sub)
        sub.add_argument(
            "--timeout", type=float, default=10.0, help="for the master's answer [s] (default 10)"
        )
        if verb == "start":
            sub.add_argument(
                "--law", default=None, help="idc, ridc, dstc, nsc or package.module:Class"
            )
            sub.add_argument("--gains", default=None, help="gain preset: default, paper, stable")
            sub.add_argument("--case", default=None, help="tracking case 1–4 or a scenario file")
            sub.add_argument("--trajectory", default=None, help="joint_test or hold (no case)")
            sub.add_argument("--duration", type=float, default=None, help="run length [s]")
            sub.add_argument("--model", default=None, help="auto, nominal, identified or a file")
            sub.add_argument(
                "--profile",
                choices=PROFILE_NAMES,
                default=None,
                help="switch the plant and drives to this profile first (default: as they are)",
            )
        sub.set_defaults(handler=cmd_master_request)

    inject = commands.add_parser(
        "inject",
        help="inject a fault into a running rig's drive or plant (see contract.fault_request)",
    )
    from hil import inject as injection

    injection.add_arguments(inject)
    inject.set_defaults(handler=injection.main)

    log = commands.add_parser("log", help="summary of a recording; --csv exports it")
    from hil import log as log_command

    log_command.add_arguments(log)
    log.set_defaults(handler=log_command.main)

    compare = commands.add_parser(
        "compare", help="two runs' joint errors cycle by cycle: where they part, and why"
    )
    from hil import compare as compare_command

    compare_command.add_arguments(compare)
    compare.set_defaults(handler=compare_command.main)

    replay = commands.add_parser(
        "replay", help="a realtime run again in lockstep, with its disturbances imposed"
    )
    from hil import replay as replay_command

    replay_command.add_arguments(replay)
    replay.set_defaults(handler=replay_command.main)

    bench = commands.add_parser("bench", help="throughput and realtime timing figures")
    bench.add_argument("--json", default=None, help="also write the figures to this file")
    bench.add_argument(
        "--lockstep-s", type=float, default=10.0, help="length of the lockstep runs [s]"
    )
    bench.add_argument(
        "--realtime-s",
        type=float,
        default=30.0,
        help="length of each realtime run [s] (0 skips them; 600 for the 10-minute figures)",
    )
    bench.add_argument(
        "--realtime-cycles-ms",
        default="1,2,5",
        help="cycle times of the realtime runs, for each layout [ms] (default 1,2,5)",
    )
    bench.add_argument(
        "--messaging-s",
        type=float,
        default=3.0,
        help="length of each run of the messaging micro-benchmark [s] (0 skips it)",
    )
    bench.add_argument(
        "--dashboard-cycle-ms",
        type=float,
        default=2.0,
        help="cycle of the realtime runs without and with the dashboard [ms] (default 2)",
    )
    bench.add_argument(
        "--ethercat-s",
        type=float,
        default=60.0,
        help="length of the pysoem run against the EtherCAT segment [s] (0: skip it)",
    )
    bench.add_argument(
        "--ethercat-cycle-ms",
        type=float,
        default=1.0,
        help="cycle of the pysoem run against the EtherCAT segment [ms] (default 1)",
    )
    bench.add_argument(
        "--dashboard-pairs",
        type=int,
        default=5,
        help="pairs of lockstep runs without and with the dashboard (default 5; 0 skips)",
    )
    bench.add_argument(
        "--profile-pairs",
        type=int,
        default=3,
        help="pairs of lockstep runs with the ideal and the realistic profile (default 3; 0 skips)",
    )
    bench.set_defaults(handler=cmd_bench)

    for name, module, text in (
        ("dashboard", "dashboard", "the web dashboard of a running rig"),
        ("master", "controller.master", "the EtherCAT master and controller alone"),
        ("drive", "drive_emulator", "drive slave(s) alone"),
        ("plant", "plant", "the PyBullet arm alone"),
        ("record", "recorder", "a recorder of a running rig (MCAP)"),
    ):
        sub = commands.add_parser(name, help=f"start {text}")
        __import__(f"{module}.process", fromlist=["add_arguments"]).add_arguments(sub)
        sub.set_defaults(handler=_process_command(module))
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except HilError as error:
        print(f"hil {args.command}: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
