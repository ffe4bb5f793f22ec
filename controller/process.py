"""The master process: finds the slaves, brings them up, runs the controller, reports.

Waits for the slaves' and the plant's liveliness tokens, runs one
:class:`~controller.master.Master` over zenoh and writes ``result.json`` to ``--out``.
Serves ``{prefix}/master/cmd`` (JSON: ``{"op": "status"}``, ``{"op": "stop"}``).
Exit status: 0 for a clean run, 1 when the run ended in an error (safety stop, lost
peer, failed bring-up), 2 for bad options.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import zenoh

from controller.laws.computed_torque import ComputedTorque
from controller.master import Master, MasterConfig
from controller.model import DynamicsModel
from controller.trajectory import TRAJECTORIES
from controller.zenoh_bus import ZenohBus
from hil.arm import JOINT_COUNT
from hil.errors import HilError
from hil.pacing import Pacing
from hil.process import (
    MASTER_PRIORITY,
    StopSignal,
    add_common_arguments,
    freeze_garbage_collector,
    open_rig_session,
    pin_realtime_cpus,
    request_realtime_priority,
)

LAWS = {"idc": ComputedTorque}
"""Control laws by name for ``--law``."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of the master process."""
    add_common_arguments(parser)
    parser.add_argument("--law", choices=sorted(LAWS), default="idc", help="control law")
    parser.add_argument(
        "--trajectory", choices=sorted(TRAJECTORIES), default="joint_test", help="reference"
    )
    parser.add_argument(
        "--duration",
        type=float,
        default=None,
        help="run length along the trajectory [s] (default: until Ctrl-C or a stop command)",
    )
    parser.add_argument("--out", type=Path, default=None, help="directory for result.json")
    parser.add_argument(
        "--wait-s", type=float, default=30.0, help="how long to wait for the slaves and the plant"
    )
    parser.add_argument(
        "--telemetry-every", type=int, default=10, help="publish telemetry every N cycles"
    )
    parser.add_argument(
        "--max-consecutive-failures",
        type=int,
        default=10,
        help="short working counters in a row before a safety stop (0: never stop)",
    )


def _command_handler(master: Master, stop: StopSignal, keys):
    def on_query(query: zenoh.Query) -> None:
        try:
            request = json.loads(query.payload.to_bytes()) if query.payload else {}
            operation = request.get("op") if isinstance(request, dict) else None
            if operation == "status":
                reply = {
                    "ok": True,
                    "phase": master.phase.name,
                    "cycle": master.stats.cycles,
                    "law": master.law.name,
                    "trajectory": master.config.trajectory,
                    "mode": master.config.pacing.value,
                    "cycle_s": master.config.cycle_s,
                    "wkc_errors": master.stats.wkc_errors,
                    "missed_cycles": master.stats.missed_cycles,
                    "error": master.error,
                }
            elif operation == "stop":
                stop.set("stop command")
                reply = {"ok": True}
            else:
                reply = {"ok": False, "error": f"op must be 'status' or 'stop', got {operation!r}"}
        except (ValueError, UnicodeDecodeError) as error:
            reply = {"ok": False, "error": f"request is not JSON: {error}"}
        query.reply(keys.master_command, json.dumps(reply))
        query.drop()

    return on_query


def main(args: argparse.Namespace) -> int:
    """Run one master session; write the result; return the exit status."""
    stop = StopSignal()
    stop.install()
    try:
        config = MasterConfig(
            slave_count=JOINT_COUNT,
            cycle_s=args.cycle_ms * 1e-3,
            pacing=Pacing(args.mode),
            seed=args.seed,
            trajectory=args.trajectory,
            duration_s=args.duration,
            telemetry_every=args.telemetry_every,
            max_consecutive_failures=args.max_consecutive_failures or 2**31,
        )
        scheduling = "default"
        if config.pacing is Pacing.REALTIME:
            scheduling = request_realtime_priority("master", MASTER_PRIORITY)
            scheduling += ", " + pin_realtime_cpus(master=True)
        session, keys = open_rig_session(args)
    except HilError as error:
        print(f"master: {error}", file=sys.stderr)
        return 2
    bus = ZenohBus(session, keys, JOINT_COUNT)
    master = Master(bus, LAWS[args.law](), DynamicsModel(), config, stop, scheduling)
    queryable = session.declare_queryable(keys.master_command, _command_handler(master, stop, keys))
    token = session.liveliness().declare_token(keys.master_alive)
    try:
        missing = bus.wait_for_peers(args.wait_s, stop)
        if stop.is_set():
            return 1
        if missing:
            print(f"master: not found within {args.wait_s} s: {sorted(missing)}", file=sys.stderr)
            return 1
        freeze_garbage_collector()
        result = master.run()
    finally:
        token.undeclare()
        queryable.undeclare()
        bus.close()
        session.close()
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "result.json").write_text(json.dumps(result, indent=2) + "\n")
    summary = (
        f"master: {result['cycles']} cycles, MRMSE_J {result['mrmse_joint_deg']} deg, "
        f"wkc errors {result['wkc_errors']}, missed {result['missed_cycles']}"
    )
    print(summary, file=sys.stderr)
    if result["error"]:
        print(f"master: run ended in error: {result['error']}", file=sys.stderr)
        return 1
    return 0
