"""The ``hil`` command: start the rig, run experiments, inspect, benchmark.

hil up                      start the whole rig; Ctrl-C stops it
hil run --out DIR           start the rig, run, write DIR/result.json, stop
hil status                  list the live processes and their states
hil bench [--json FILE]     throughput and timing figures
hil master|drive|plant ...  start one process on its own (the rig can span hosts)
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

from controller.trajectory import TRAJECTORIES
from hil.errors import ConfigError, HilError
from hil.keys import Keys
from hil.launcher import DEFAULT_BASE_PORT, Launcher, RigLayout, free_base_port
from hil.pacing import Pacing
from hil.process import StopSignal

STATUS_PERIOD_S = 0.5
"""How often ``hil up`` and ``hil run`` refresh their status line on a terminal."""

MASTER_REACTION_S = 30.0
"""How long the master may take to stop the drives and report after a peer died."""

LOG_PERIOD_S = 5.0
"""How often ``hil run`` writes a status line when its output is not a terminal."""


def _add_rig_options(parser: argparse.ArgumentParser, default_base_port: int | None) -> None:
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
        default=Pacing.LOCKSTEP.value,
        help="pacing (default: lockstep)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of every random draw")
    parser.add_argument("--cycle-ms", type=float, default=1.0, help="bus cycle [ms] (default 1)")
    parser.add_argument(
        "--trajectory", choices=sorted(TRAJECTORIES), default="joint_test", help="reference"
    )
    parser.add_argument(
        "--jitter", default="none", help="drives' Sync0 jitter, e.g. gaussian:std=20us"
    )
    parser.add_argument("--payload-kg", type=float, default=0.0, help="payload on the flange [kg]")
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


def _validate(args: argparse.Namespace, duration: float | None) -> None:
    """Check every option the processes will get, so a bad one fails here, clearly."""
    from controller.master import MasterConfig
    from drive_emulator.drive import DriveConfig
    from drive_emulator.jitter import parse_jitter

    cycle_s = args.cycle_ms * 1e-3
    DriveConfig(slave=1, cycle_s=cycle_s, jitter=parse_jitter(args.jitter))
    MasterConfig(cycle_s=cycle_s, duration_s=duration, trajectory=args.trajectory)
    if args.max_consecutive_failures < 0:
        raise ConfigError(
            f"max consecutive failures must be ≥ 0, got {args.max_consecutive_failures}"
        )
    if not 0.0 <= args.payload_kg <= 10.0:
        raise ConfigError(f"payload must be in [0, 10] kg, got {args.payload_kg}")


def _layout(args: argparse.Namespace) -> RigLayout:
    base = args.base_port if args.base_port is not None else free_base_port()
    return RigLayout(base_port=base, prefix=args.prefix)


def _client_session(layout: RigLayout, endpoint: str | None = None):
    from hil.session import SessionConfig, open_session

    return open_session(
        SessionConfig(listen=(endpoint,) if endpoint else (), connect=tuple(layout.all_endpoints()))
    )


def _launch(args: argparse.Namespace, layout: RigLayout, log_dir: Path, duration: float | None):
    launcher = Launcher(layout, log_dir)
    launcher.start_peers(
        args.mode,
        args.seed,
        args.cycle_ms,
        plant_args=["--payload-kg", repr(args.payload_kg)],
        drive_args=["--jitter", args.jitter],
        drive_host=args.drive_host,
    )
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
    if duration is not None:
        master_args += ["--duration", repr(duration)]
    if getattr(args, "out", None) is not None:
        master_args += ["--out", str(args.out)]
    master = launcher.start("master", "controller", master_args)
    return launcher, master


def _supervise(launcher: Launcher, master, layout: RigLayout, stop: StopSignal, live: bool) -> int:
    """Show the status line until the master exits, a child dies, or Ctrl-C; then stop all."""
    from hil.monitor import TelemetryMonitor

    session = _client_session(layout, layout.dashboard_endpoint)
    monitor = TelemetryMonitor(session, Keys(layout.prefix))
    status = 0
    last_line = time.monotonic()
    try:
        while master.process.poll() is None:
            dead = launcher.unexpected_exits()
            if dead:
                print(
                    f"\nhil: {', '.join(f'{r} exited with {c}' for r, c in dead)}", file=sys.stderr
                )
                status = 1
                break
            if stop.wait(STATUS_PERIOD_S):
                break
            # A terminal gets a live line; a log gets one line every few seconds.
            if sys.stderr.isatty():
                print(monitor.line(), end="\r", file=sys.stderr, flush=True)
            elif time.monotonic() - last_line > (STATUS_PERIOD_S if live else LOG_PERIOD_S):
                print(monitor.line(), file=sys.stderr, flush=True)
                last_line = time.monotonic()
        print(file=sys.stderr)
    finally:
        monitor.close()
        session.close()
        # The master first: it disables the drives (brakes on) before the others go.
        launcher.stop("master")
        launcher.stop()
    if master.process.returncode not in (0, None) and not stop.is_set():
        status = status or master.process.returncode
    for role, code in launcher.unexpected_exits():
        if role != "master" and code != 0:
            status = status or 1
    return status


def cmd_up(args: argparse.Namespace) -> int:
    stop = StopSignal()
    stop.install()
    _validate(args, duration=None)
    layout = _layout(args)
    log_dir = Path(args.log_dir) if args.log_dir else Path(tempfile.mkdtemp(prefix="hil-up-"))
    print(
        f"hil: rig on tcp/127.0.0.1:{layout.base_port}..{layout.base_port + 7}, "
        f"prefix {layout.prefix!r}, logs in {log_dir}; Ctrl-C stops it",
        file=sys.stderr,
    )
    args.out = None
    launcher, master = _launch(args, layout, log_dir, duration=None)
    return _supervise(launcher, master, layout, stop, live=True)


def cmd_run(args: argparse.Namespace) -> int:
    stop = StopSignal()
    stop.install()
    _validate(args, duration=args.duration)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "result.json").unlink(missing_ok=True)
    layout = _layout(args)
    launcher, master = _launch(args, layout, args.out / "logs", duration=args.duration)
    status = _supervise(launcher, master, layout, stop, live=False)
    result_path = args.out / "result.json"
    if result_path.exists():
        result = json.loads(result_path.read_text())
        print(
            f"hil run: {result['cycles']} cycles, MRMSE_J {result['mrmse_joint_deg']} deg, "
            f"wkc errors {result['wkc_errors']}, missed {result['missed_cycles']}"
            + (f", error: {result['error']}" if result["error"] else ""),
            file=sys.stderr,
        )
    else:
        print(f"hil run: no result written; see the logs in {args.out / 'logs'}", file=sys.stderr)
        status = status or 1
    return status


def cmd_status(args: argparse.Namespace) -> int:
    from hil.session import wait_for_links
    from hil.status import rig_status

    layout = RigLayout(base_port=args.base_port, prefix=args.prefix)
    session = _client_session(layout)
    try:
        wait_for_links(session, len(layout.all_endpoints()), args.timeout)
        report = rig_status(session, Keys(layout.prefix), timeout_s=args.timeout)
    finally:
        session.close()
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(report["text"])
    return 0 if report["processes"] else 1


def cmd_bench(args: argparse.Namespace) -> int:
    from hil.bench import run_bench

    figures = run_bench(lockstep_s=args.lockstep_s, realtime_s=args.realtime_s)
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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hil", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    commands = parser.add_subparsers(dest="command", required=True)

    up = commands.add_parser("up", help="start the whole rig until Ctrl-C")
    _add_rig_options(up, DEFAULT_BASE_PORT)
    up.add_argument("--log-dir", default=None, help="where the processes' logs go")
    up.set_defaults(handler=cmd_up)

    run = commands.add_parser("run", help="start the rig, run one experiment, stop")
    _add_rig_options(run, None)
    run.add_argument("--duration", type=float, default=10.0, help="run length [s] (default 10)")
    run.add_argument("--out", type=Path, required=True, help="directory for result.json and logs")
    run.set_defaults(handler=cmd_run)

    status = commands.add_parser("status", help="list the live processes and their states")
    status.add_argument("--base-port", type=int, default=DEFAULT_BASE_PORT)
    status.add_argument("--prefix", default="hil")
    status.add_argument("--timeout", type=float, default=2.0, help="per query [s]")
    status.add_argument("--json", action="store_true", help="print JSON")
    status.set_defaults(handler=cmd_status)

    bench = commands.add_parser("bench", help="throughput and realtime timing figures")
    bench.add_argument("--json", default=None, help="also write the figures to this file")
    bench.add_argument(
        "--lockstep-s", type=float, default=10.0, help="length of the lockstep runs [s]"
    )
    bench.add_argument(
        "--realtime-s", type=float, default=30.0, help="length of the realtime run [s]"
    )
    bench.set_defaults(handler=cmd_bench)

    for name, module, text in (
        ("master", "controller", "the EtherCAT master and controller alone"),
        ("drive", "drive_emulator", "drive slave(s) alone"),
        ("plant", "plant", "the PyBullet arm alone"),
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
