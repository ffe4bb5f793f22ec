"""The master process: finds the slaves, brings them up, runs the controller, reports.

Waits for the slaves' and the plant's liveliness tokens, runs one
:class:`~controller.master.bus_cycle.Master` over zenoh and writes its record of the run
(``master_result.json`` and ``trace.npz``, :mod:`controller.experiments.run_record`) to
``--out``; scoring it against the plant's truth is the referee's (``hil run`` does it).
Serves ``{prefix}/master/cmd`` (:mod:`controller.master.run_control`). With ``--serve`` it
stays after the first run, idle, and runs what start commands ask for, until Ctrl-C or a
lost peer. Exit status: 0 for a clean run, 1 when the run ended in an error (safety stop,
lost peer, failed bring-up), 2 for bad options; serving, 1 only for a lost peer (each
run's error is in its result).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

import zenoh

from contract import cycle_record
from contract.arm import JOINT_COUNT
from contract.errors import HilError
from contract.fault_request import PayloadRequest
from contract.fault_timeline import parse_timed_fault
from contract.following_error import DEFAULT_TIME_MS, DEFAULT_WINDOW_DEG
from contract.json_request import json_request
from contract.pacing import Pacing
from contract.process import (
    add_common_arguments,
    freeze_garbage_collector,
    open_rig_session,
    request_realtime_priority,
)
from contract.scenario import load_case
from contract.session import close_session
from contract.stop_signal import StopSignal
from controller.experiments.master_report import master_report
from controller.experiments.run_record import write_record
from controller.experiments.spec import ExperimentSpec, prepare
from controller.master.bus_cycle import Master, MasterConfig
from controller.master.run_control import RunControl
from controller.master.status_publisher import StatusPublisher
from controller.master.zenoh_bus import ZenohBus
from controller.references.trajectory import TRAJECTORIES

PAYLOAD_TIMEOUT_S = 5.0
"""How long the plant may take to load a case's payload [s]."""

IDLE_TELEMETRY_PERIOD_S = 0.5
"""How often a serving master says it is idle, between runs [s]."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of the master process."""
    add_common_arguments(parser)
    add_experiment_arguments(parser)
    parser.add_argument(
        "--duration",
        type=float,
        default=None,
        help="run length along the trajectory [s] (default: until Ctrl-C or a stop command)",
    )
    parser.add_argument("--out", type=Path, default=None, help="directory for result.json")
    parser.add_argument(
        "--serve",
        action="store_true",
        help="after the run, stay and take start, enable and stop commands on "
        "{prefix}/master/cmd (until Ctrl-C); with --out, each run gets a directory",
    )
    parser.add_argument(
        "--wait-s", type=float, default=30.0, help="how long to wait for the slaves and the plant"
    )
    parser.add_argument(
        "--telemetry-every", type=int, default=10, help="publish telemetry every N cycles"
    )
    parser.add_argument(
        "--paced",
        action="store_true",
        help="lockstep: never run ahead of the wall clock (bus time at the clock's speed "
        "when the rig keeps up); the same bits as unpaced",
    )
    parser.add_argument(
        "--max-consecutive-failures",
        type=int,
        default=10,
        help="short working counters in a row before a safety stop (0: never stop)",
    )


def add_following_error_arguments(parser: argparse.ArgumentParser) -> None:
    """The following-error window's options (shared with ``hil run``)."""
    parser.add_argument(
        "--following-error",
        default=None,
        metavar="DEG|DEG,…|off",
        help="each joint's following-error window around its reference [deg]: one width, "
        "six, or off (default: the case's, else "
        f"±{DEFAULT_WINDOW_DEG:g}°); a joint outside it for longer than the time-out "
        "stops the run (quick stop, brakes on)",
    )
    parser.add_argument(
        "--following-error-time-ms",
        type=float,
        default=None,
        help=f"the window's time-out [ms] (default: the case's, else {DEFAULT_TIME_MS:g})",
    )


def add_experiment_arguments(parser: argparse.ArgumentParser) -> None:
    """What to run: the law, its gains, the reference, its supervision (shared with
    ``hil run``)."""
    parser.add_argument(
        "--law",
        default=None,
        help="control law: idc, ridc, dstc, nsc, or yours as package.module:Class "
        "(default: the case's, or idc)",
    )
    parser.add_argument(
        "--gains",
        default=None,
        metavar="PRESET|FILE",
        help="gain preset of a built-in law, default, paper or stable (default: the paper's "
        "where its observer check passes, the stable variant where not), or a gain file "
        "(TOML, as hil tune writes it)",
    )
    parser.add_argument(
        "--observer-integration",
        default=None,
        metavar="SCHEME",
        help="how NSC integrates its observer over a cycle: euler (one step, the default), "
        "euler:N (N steps), rk4 or rk4:N (default: the case's, else the gains')",
    )
    parser.add_argument(
        "--case", default=None, help="tracking case 1–4 (I–IV) or a scenario file (TOML)"
    )
    parser.add_argument(
        "--repeatability",
        type=int,
        default=None,
        metavar="N",
        help="run the repeatability test with N stops instead of tracking",
    )
    parser.add_argument(
        "--fault",
        dest="faults",
        action="append",
        default=[],
        metavar="'AT_S slave N|plant FAULT [key=value ...]'",
        help="a fault on the run's timeline, e.g. '2.0 slave 3 frame_loss probability=0.2 "
        "duration_s=0.5' (repeatable; after the case's own [[faults]])",
    )
    parser.add_argument(
        "--excitation",
        default=None,
        metavar="FILE",
        help="follow an excitation trajectory file (written by hil identify)",
    )
    parser.add_argument(
        "--model",
        default="auto",
        help="the controller's model: auto (identified if identified_model.json exists, "
        "else nominal), nominal, identified, or a model file (default auto)",
    )
    parser.add_argument(
        "--trajectory",
        choices=sorted(TRAJECTORIES),
        default="joint_test",
        help="joint-space reference when there is no case (default joint_test)",
    )
    add_following_error_arguments(parser)


def experiment_spec(args: argparse.Namespace) -> ExperimentSpec:
    """The experiment the options describe (raises ConfigError).

    A law or gain preset left out on the command line comes from the case, if it names
    one, else the default (IDC, the default preset).
    """
    case = load_case(args.case) if args.case is not None else None
    law = args.law or (case.law if case else None) or "idc"
    gains = args.gains or (case.gains if case else None) or "default"
    return ExperimentSpec(
        law=law,
        gains=gains,
        case=args.case,
        trajectory=args.trajectory,
        repeatability=args.repeatability,
        duration_s=args.duration,
        model=args.model,
        excitation=args.excitation,
        faults=tuple(parse_timed_fault(text) for text in args.faults),
        following_error=args.following_error,
        following_error_time_ms=args.following_error_time_ms,
        observer_integration=args.observer_integration
        or (case.observer_integration if case else None),
    )


def _command_handler(control: RunControl, keys):
    def on_query(query: zenoh.Query) -> None:
        try:
            request = json.loads(query.payload.to_bytes()) if query.payload else {}
        except (ValueError, UnicodeDecodeError) as error:
            reply = {"ok": False, "error": f"request is not JSON: {error}"}
        else:
            reply = control.handle(request)
        query.reply(keys.master_command, json.dumps(reply))
        query.drop()

    return on_query


def _report_law(prepared) -> None:
    """Say at start-up which law runs with which gains, and its observer check."""
    describe = getattr(prepared.law, "describe", None)
    config = describe() if describe else {}
    line = f"master: law {prepared.law.name}"
    if "preset" in config:
        line += f", gains {config['preset']}"
    line += f", {prepared.model.name} model"
    if "model_file" in prepared.extras:
        line += f" from {prepared.extras['model_file']}"
    print(f"{line}, reference {prepared.name}", file=sys.stderr, flush=True)
    check = config.get("observer_check")
    if check:
        print(f"master: {check['summary']}", file=sys.stderr, flush=True)


def _master_config(args: argparse.Namespace, prepared, duration_s: float | None) -> MasterConfig:
    return MasterConfig(
        slave_count=JOINT_COUNT,
        cycle_s=args.cycle_ms * 1e-3,
        pacing=Pacing(args.mode),
        seed=args.seed,
        trajectory=prepared.name,
        duration_s=duration_s,
        telemetry_every=args.telemetry_every,
        max_consecutive_failures=args.max_consecutive_failures or 2**31,
        paced=args.paced,
    )


def _run_directory(args: argparse.Namespace, run: int, prepared) -> Path | None:
    """Where a run's files go: ``--out`` itself, or one directory per run when serving."""
    if args.out is None:
        return None
    if not args.serve:
        return args.out
    return args.out / f"run-{run:03d}-{prepared.law.name}-{prepared.name}"


def main(args: argparse.Namespace) -> int:
    """Run one experiment (or, with ``--serve``, runs until Ctrl-C); return the exit status."""
    stop = StopSignal()
    stop.install()
    try:
        spec = experiment_spec(args)
        cycle_s = args.cycle_ms * 1e-3
        prepared = prepare(spec, cycle_s)
        config = _master_config(args, prepared, args.duration)
        scheduling = "default"
        if config.pacing is Pacing.REALTIME:
            scheduling = request_realtime_priority("master")
        session, keys = open_rig_session(args, "master")
    except HilError as error:
        print(f"master: {error}", file=sys.stderr)
        return 2
    bus = ZenohBus(session, keys, JOINT_COUNT)
    stop.add_waker(bus.wake)
    control = RunControl(
        serving=args.serve,
        defaults=spec,
        prepare=lambda request: prepare(request, cycle_s),
        process_stop=stop,
        mode=args.mode,
        cycle_s=cycle_s,
        paced=args.paced,
    )
    queryable = session.declare_queryable(keys.master_command, _command_handler(control, keys))
    status_publisher = StatusPublisher(
        session, keys.master_status, lambda: control.handle({"op": "status"})
    )
    token = session.liveliness().declare_token(keys.master_alive)
    status = 0
    try:
        missing = bus.wait_for_peers(args.wait_s, stop)
        if stop.is_set():
            print(f"master: stopped ({stop.reason}) before the rig was up", file=sys.stderr)
            return 1
        if missing:
            print(f"master: not found within {args.wait_s} s: {sorted(missing)}", file=sys.stderr)
            return 1
        freeze_garbage_collector()
        next_cycle = 0
        run = 0
        while True:
            run += 1
            _report_law(prepared)
            master = Master(
                bus,
                prepared.law,
                prepared.model,
                replace(config, following_error=prepared.following_error),
                control.run_stop(),
                scheduling,
                trajectory=prepared.trajectory,
                first_cycle=next_cycle,
                faults=prepared.faults,
                profile=prepared.profile,
            )
            control.begin(master, prepared)
            if run > 1:
                _load_case_payload(session, keys, prepared)
            result = master.run()
            next_cycle = master.next_cycle
            record = master_report(result, master.trace.arrays(), prepared, prepared.model)
            result = record.result
            directory = _run_directory(args, run, prepared)
            if directory is not None:
                if master.reply_record is not None:
                    master.reply_record.write(
                        directory / cycle_record.DIRECTORY / cycle_record.MASTER_FILE
                    )
                write_record(directory, record)
            control.finish(result)
            _report_result(result)
            if not args.serve:
                status = 1 if result["error"] else 0
                break
            # Serving, a run's error is in its result; the master ends in error only
            # when the rig is broken (a lost peer).
            if stop.is_set():
                break
            lost = bus.lost_peers()
            if lost:
                print(f"master: lost {', '.join(sorted(lost))}; exiting", file=sys.stderr)
                status = 1
                break
            request = _idle(master, control, bus, stop)
            if request is None:
                status = 0 if stop.is_set() else 1
                break
            prepared = request.prepared
            config = _master_config(args, prepared, request.spec.duration_s)
    finally:
        token.undeclare()
        status_publisher.close()
        queryable.undeclare()
        bus.close()
        close_session(session, "master")
    return status


def _load_case_payload(session: zenoh.Session, keys, prepared) -> None:
    """A case started while serving carries its payload: the plant is told before the run.

    (The first run's payload is the plant's own, given at its start.) A refusal or no
    answer is reported and the run goes on with the payload the arm has.
    """
    mass = prepared.extras.get("payload_kg")
    if mass is None:
        return
    request = PayloadRequest(mass, tuple(prepared.extras["payload_offset_m"]))
    try:
        reply = json_request(session, keys.inject_plant, request.to_json(), PAYLOAD_TIMEOUT_S)
    except HilError as error:
        reply = {"ok": False, "error": str(error)}
    if reply.get("ok"):
        print(
            f"master: payload {mass} kg on the flange for case {prepared.extras['case']}",
            file=sys.stderr,
            flush=True,
        )
    else:
        print(
            f"master: the plant did not take the case's payload: {reply.get('error')}",
            file=sys.stderr,
            flush=True,
        )


def _idle(master: Master, control: RunControl, bus: ZenohBus, stop: StopSignal):
    """Serve between runs until a start (returned), Ctrl-C or a lost peer (None)."""
    print("master: idle; waiting for a start command", file=sys.stderr, flush=True)
    while not stop.is_set():
        master.publish_idle()
        request = control.wait_for_start(IDLE_TELEMETRY_PERIOD_S)
        if request is not None:
            return request
        lost = bus.lost_peers()
        if lost:
            print(f"master: lost {', '.join(sorted(lost))} while idle; exiting", file=sys.stderr)
            return None
    return None


def _report_result(result: dict) -> None:
    summary = (
        f"master: {result['cycles']} cycles, MRMSE_J {result['mrmse_joint_deg']} deg, "
        f"MRMSE_C {result['mrmse_cart_mm']} mm, wkc errors {result['wkc_errors']}, "
        f"missed {result['missed_cycles']}"
    )
    print(summary, file=sys.stderr, flush=True)
    if result["error"]:
        print(f"master: run ended in error: {result['error']}", file=sys.stderr, flush=True)
