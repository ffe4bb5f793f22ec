"""The drive process: one or several :class:`~drive_emulator.drive.Drive` on zenoh.

Reactive: a drive runs cycle k when it has the master's frame for k and, in lockstep,
the plant's state at k·T (in realtime, the latest state it has). It answers with its
TxPDO to the master and its torque to the plant. The frames and the states come into two
:class:`~contract.inbox.Inbox` that the process's main thread reads (:meth:`DriveNode.serve`);
the mailbox, injections and liveliness changes come on zenoh's threads and take the
node's lock. Malformed messages are counted and
dropped. If the master's liveliness token disappears, or (realtime) no frame comes for
the watchdog time, the drive leaves OP with torque off and its brake on, and waits for
a master to bring it up again.

Each hosted drive also answers fault-injection requests on ``{prefix}/inject/slave/{n}``
(JSON, :mod:`contract.fault_request`): a valid one is applied under the node's lock from
the next cycle on and logged; a bad one is counted, answered with the reason, and
changes nothing.
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import zenoh

from contract import cycle_record
from contract.access_control import drive_identity
from contract.arm import JOINT_COUNT
from contract.errors import ConfigError, HilError, WireError
from contract.ethercat import AlState
from contract.fault_request import FaultRequest
from contract.inbox import Inbox
from contract.injection_service import InjectionService
from contract.jitter import parse_jitter
from contract.keys import Keys
from contract.pacing import Pacing
from contract.process import (
    DropCounter,
    PeerWatch,
    add_common_arguments,
    add_profile_argument,
    freeze_garbage_collector,
    open_rig_session,
    profile_from_arguments,
    request_realtime_priority,
)
from contract.profile import profile_number
from contract.session import close_session
from contract.stop_signal import StopSignal
from contract.wire import (
    READ_SERVICES,
    MailboxRequest,
    MailboxService,
    OutputFrame,
    PlantState,
)
from drive_emulator.state_age import StateAges
from drive_emulator.wall_watchdog import WallWatchdog

if TYPE_CHECKING:  # the drives' Sync0 loads numba (some 0.2 s): not for building a parser
    from drive_emulator.drive import Drive

WATCH_S = 0.01
"""The longest the main loop waits for a message before it looks at the watchdog and
the stop [s] (within the 100 ms process-data watchdog)."""

REPLY_CACHE_CYCLES = 8
"""Cycles of replies kept to answer a retransmitted frame identically."""

PLANT_LOST_ERROR_CODE = 0x7300
"""Error code (0x603F) when the encoder's source, the plant, vanishes or falls behind:
"sensor"."""

STALE_STATE_S = 0.2
"""Realtime: a plant state older than this at Sync0 is stale encoder data, and a drive
that is enabled faults (:data:`PLANT_LOST_ERROR_CODE`) [s]. The plant then integrates the
arm slower than the bus runs, and its delay grows without bound: no controller's result
would mean anything. Not less: a 2 ms run here was stopped by one 52 ms stall of the
machine (cyclictest, beside the rig, saw stalls of up to 36 ms), which the plant then
made up."""


class DriveNode:
    """One or several drives behind one zenoh session (a drive host).

    Every hosted drive runs cycle k together, when the frame for k (and, in lockstep,
    the plant's state at k·T) is here. With ``batch`` the host answers with one
    :class:`~contract.wire.InputBatch` and one :class:`~contract.wire.PlantCommandBatch` per cycle
    instead of one message per slave and joint: each message received costs a Python
    process far more than its content (docs/benchmark.md).
    """

    def __init__(
        self,
        drives: list[Drive],
        session: zenoh.Session,
        keys: Keys,
        pacing: Pacing,
        stop: StopSignal,
        batch: bool = False,
    ) -> None:
        from drive_emulator.drive_bank import DriveBank

        self.drives = drives
        self.bank = DriveBank(drives)
        self.keys = keys
        self.pacing = pacing
        self.stop = stop
        self.batch = batch
        self.slaves = [drive.config.slave for drive in drives]
        self._session = session
        self._needed = max(self.slaves)
        name = f"drive {self.slaves[0]}" if len(drives) == 1 else f"drives {self.slaves}"
        self.dropped = DropCounter(name)
        self._lock = threading.Lock()
        self._frames_by_cycle: dict[int, tuple] = {}
        self._states_by_cycle: dict[int, PlantState] = {}
        self._latest_state: PlantState | None = None
        self._next_cycle: int | None = None
        self._replies: dict[int, list[tuple[object, bytes]]] = {}
        self._watchdog = WallWatchdog(time.monotonic())
        self._plant_lost = False
        self._said_stale: set[int] = set()
        self.state_ages = StateAges()
        """The plant state's age at each cycle's Sync0 (:mod:`drive_emulator.state_age`)."""
        self.cycle_record = (
            cycle_record.CycleRecord(("state_age", "frame_absent", "watchdog"))
            if pacing is Pacing.REALTIME
            else None
        )
        """Realtime: per cycle, the plant state's age at Sync0 [cycles], whether the frame
        was absent, whether the wall-clock watchdog had fired before it
        (:func:`contract.cycle_record.drives_file`; ``hil replay`` imposes them)."""
        self._watchdog_fired = False
        if batch:
            self._input_publishers = [
                session.declare_publisher(
                    keys.input_batch(self.slaves[0], self.slaves[-1]), express=True
                )
            ]
            self._plant_publishers = [
                session.declare_publisher(
                    keys.plant_command_batch(self.slaves[0], self.slaves[-1]), express=True
                )
            ]
        else:
            self._input_publishers = [
                session.declare_publisher(keys.input_frame(slave), express=True)
                for slave in self.slaves
            ]
            self._plant_publishers = [
                session.declare_publisher(keys.plant_command(slave), express=True)
                for slave in self.slaves
            ]
        self._frames = Inbox(session, keys.output_frame)
        self._states = Inbox(session, keys.plant_state)
        stop.add_waker(self.wake)
        # Writes on one key, reads on another: the rig's access control lets only the
        # master write a slave's mailbox (contract.access_control).
        self._queryables = [
            session.declare_queryable(
                key, mailbox_handler(drive, key, read_only, self._lock, self.dropped)
            )
            for drive in drives
            for key, read_only in (
                (keys.mailbox(drive.config.slave), False),
                (keys.mailbox_read(drive.config.slave), True),
            )
        ]
        self._injections = DriveInjections(
            session, keys, drives, self._lock, self.dropped, lambda: self._next_cycle
        )
        self._master_watch = PeerWatch(session, keys.master_alive, self._on_master)
        self._plant_watch = PeerWatch(session, keys.plant_alive, self._on_plant)
        self._tokens: list = []

    @property
    def injections_applied(self) -> list[dict]:
        """The fault injections applied so far, each with the cycle it acts from (None:
        before the first frame)."""
        return self._injections.applied

    def announce(self, timeout_s: float) -> bool:
        """Declare the slaves' tokens once the plant is reachable (False if it never was).

        The master starts the bus when it sees every slave's token; a slave that shows
        it before its link to the plant is up could miss the plant's first state.
        """
        missing = self._plant_watch.wait_for({self.keys.plant_alive}, timeout_s, self.stop)
        if missing:
            return False
        self._tokens = [
            self._session.liveliness().declare_token(self.keys.slave_alive(slave))
            for slave in self.slaves
        ]
        return True

    # ------------------------------------------------------------------ inputs

    def wake(self) -> None:
        """End the main loop's wait, so that it looks at the stop and its peers."""
        self._frames.wake()
        self._states.wake()

    def serve(self) -> None:
        """Take frames and plant states as they come and run each cycle whose inputs are
        here, until the stop; every wait is bounded by :data:`WATCH_S`, after which the
        realtime watchdog is looked at."""
        while not self.stop.is_set():
            # States first: in realtime a frame's cycle takes the latest state there is.
            progressed = self._take_states()
            while (sample := self._frames.take()) is not None:
                self._on_frame(sample)
                progressed = True
            if not progressed:
                inbox = self._states if self._waiting_for_a_state() else self._frames
                sample = inbox.wait(WATCH_S)
                if sample is not None and inbox is self._states:
                    self._on_state(sample)
                elif sample is not None:
                    # Woken by a frame: the states that came while the loop slept go in
                    # first, or Sync0 latches the state of a cycle before (in realtime,
                    # at every cycle the loop had time to sleep in).
                    self._take_states()
                    self._on_frame(sample)
            self.check_wall_watchdog()

    def _take_states(self) -> bool:
        """Take every plant state that has come; whether there was one."""
        took = False
        while (sample := self._states.take()) is not None:
            self._on_state(sample)
            took = True
        return took

    def _waiting_for_a_state(self) -> bool:
        """Lockstep: the next cycle's frame is here and its plant state is not."""
        with self._lock:
            return (
                self.pacing is Pacing.LOCKSTEP
                and not self._plant_lost
                and self._next_cycle in self._frames_by_cycle
                and self._next_cycle not in self._states_by_cycle
            )

    def _on_frame(self, sample: zenoh.Sample) -> None:
        try:
            frame = OutputFrame.decode(sample.payload.to_bytes())
            if len(frame.outputs) < self._needed:
                raise WireError(f"frame has {len(frame.outputs)} slaves, {self._needed} needed")
        except (WireError, ValueError) as error:
            self.dropped.drop("output frame", error)
            return
        with self._lock:
            self._watchdog.frame(time.monotonic())
            cached = self._replies.get(frame.cycle)
            if cached is not None:
                # A retransmission: answer exactly as the first time.
                for publisher, payload in cached:
                    publisher.put(payload)
                return
            if self._next_cycle is not None and frame.cycle < self._next_cycle:
                if self._next_cycle - frame.cycle <= REPLY_CACHE_CYCLES:
                    self.dropped.drop("output frame", f"stale cycle {frame.cycle}")
                    return
                # A new master counting from the start: follow it.
                self._next_cycle = None
                self._frames_by_cycle.clear()
                self._replies.clear()
            self._frames_by_cycle[frame.cycle] = frame.outputs
            if self._next_cycle is None:
                self._next_cycle = frame.cycle
            self._run_ready_cycles()

    def _on_state(self, sample: zenoh.Sample) -> None:
        try:
            state = PlantState.decode(sample.payload.to_bytes())
            if len(state.positions_rad) < self._needed:
                raise WireError(f"plant state has {len(state.positions_rad)} joints")
        except (WireError, ValueError) as error:
            self.dropped.drop("plant state", error)
            return
        with self._lock:
            self._latest_state = state
            self._states_by_cycle[state.cycle] = state
            if len(self._states_by_cycle) > 2 * REPLY_CACHE_CYCLES:
                for cycle in sorted(self._states_by_cycle)[:REPLY_CACHE_CYCLES]:
                    del self._states_by_cycle[cycle]
            self._run_ready_cycles()

    def _run_ready_cycles(self) -> None:
        """Run every cycle whose inputs are here (lock held)."""
        while self._next_cycle is not None and self._frames_by_cycle:
            if self.pacing is Pacing.LOCKSTEP and not self._plant_lost:
                cycle = self._next_cycle
                state = self._states_by_cycle.get(cycle)
                if cycle not in self._frames_by_cycle or state is None:
                    return
            else:
                state = self._latest_state
                if state is None:
                    return
                cycle = min(self._frames_by_cycle)
                # Frames that never came: Sync0 fires anyway, without a set-point.
                for missing in range(self._next_cycle, min(cycle, self._next_cycle + 100)):
                    self._run_cycle(missing, None, state)
            self._run_cycle(cycle, self._frames_by_cycle.pop(cycle), state)
            self._next_cycle = cycle + 1
            self._injections.announce(self._next_cycle)

    def _run_cycle(self, cycle: int, outputs: tuple | None, state: PlantState) -> None:
        self.state_ages.record(cycle - state.cycle)
        if self.cycle_record is not None:
            self.cycle_record.append(
                cycle, (cycle - state.cycle, outputs is None, self._watchdog_fired)
            )
            self._watchdog_fired = False
        age_s = (cycle - state.cycle) * self.drives[0].config.cycle_s
        if age_s > STALE_STATE_S and self.pacing is Pacing.REALTIME:
            fault_on_stale_state(self.drives, cycle - state.cycle, age_s, self._said_stale)
        self.bank.run(cycle, outputs or None, state.positions_rad, state.velocities_rad_s, age_s)
        # Sent as they come out of the drives, without making the messages.
        inputs, commands = self.bank.payloads(self.batch)
        publishers = self._input_publishers + self._plant_publishers
        replies = list(zip(publishers, inputs + commands, strict=True))
        self._replies[cycle] = replies
        self._replies.pop(cycle - REPLY_CACHE_CYCLES, None)
        for publisher, payload in replies:
            publisher.put(payload)

    def _on_master(self, _key: str, alive: bool) -> None:
        if alive:
            return
        self._frames.wake()
        with self._lock:
            for drive in self.drives:
                if drive.application_layer.outputs_valid:
                    was_operational = drive.application_layer.state == AlState.OP
                    drive.communication_lost()
                    if was_operational:
                        report_safe(drive, "master lost")

    def _on_plant(self, _key: str, alive: bool) -> None:
        self._states.wake()
        with self._lock:
            # Without a plant no fresh state will come: latch the last one, and fault.
            self._plant_lost = not alive
            if not alive:
                fault_enabled_drives(self.drives, PLANT_LOST_ERROR_CODE)
                self._run_ready_cycles()

    # ---------------------------------------------------------------- watchdog

    def check_wall_watchdog(self) -> None:
        """Realtime: no frame for the watchdog time means the master is gone (the drive
        process's own stalls not counted: :mod:`drive_emulator.wall_watchdog`)."""
        if self.pacing is not Pacing.REALTIME:
            return
        with self._lock:
            silent = self._watchdog.silent_s(time.monotonic())
            for drive in self.drives:
                if silent > drive.config.watchdog_s and drive.application_layer.outputs_valid:
                    drive.communication_lost()
                    self._watchdog_fired = True
                    report_safe(drive, f"no frame for {silent * 1e3:.0f} ms")

    def close(self) -> None:
        for drive in self.drives:
            report_safe(drive, "stopped")
        for entity in (*self._tokens, *self._queryables):
            entity.undeclare()
        self._frames.close()
        self._states.close()
        self._injections.close()
        self._master_watch.close()
        self._plant_watch.close()


class DriveInjections:
    """Each hosted drive's fault-injection service (``{prefix}/inject/slave/{n}``): a
    request is applied under ``lock`` and takes effect at ``next_cycle()``."""

    def __init__(
        self,
        session: zenoh.Session,
        keys: Keys,
        drives: list[Drive],
        lock: threading.Lock,
        dropped: DropCounter,
        next_cycle: Callable[[], int | None],
    ) -> None:
        self._drives = drives
        self._lock = lock
        self._next_cycle = next_cycle
        self.applied: list[dict] = []
        """Each request applied: the cycle it acts from, the slave, the request (JSON), for
        the run's record (:func:`contract.cycle_record.write_injections`)."""
        self._services = [
            InjectionService(
                session,
                keys,
                drive.config.slave,
                self._injector(drive),
                drive.injected.describe,
                dropped,
            )
            for drive in drives
        ]

    def _injector(self, drive: Drive):
        def apply(request: FaultRequest) -> tuple[int | None, list[str]]:
            with self._lock:
                drive.injected.apply(request)
                cycle = self._next_cycle()
                self.applied.append(
                    {"cycle": cycle, "target": drive.config.slave, "request": request.to_json()}
                )
                return cycle, drive.injected.describe()

        return apply

    def announce(self, cycle: int | None) -> None:
        """From the cycle loop (lock held): announce the drives' active faults if changed."""
        for drive, service in zip(self._drives, self._services, strict=True):
            if drive.injected.active or service.announced:
                service.announce_if_changed(cycle)

    def close(self) -> None:
        for service in self._services:
            service.close()


def fault_enabled_drives(drives: list[Drive], error_code: int) -> None:
    """Raise a CiA 402 fault with ``error_code`` in every drive that has torque on."""
    for drive in drives:
        if drive.power.torque_enabled:
            drive.power.raise_fault(error_code)


def mailbox_handler(
    drive: Drive, key: str, read_only: bool, lock: threading.Lock, dropped: DropCounter
):
    """The queryable callback that answers ``drive``'s mailbox on ``key`` under ``lock``;
    with ``read_only``, only :data:`~contract.wire.READ_SERVICES`. Bad requests are
    counted in ``dropped`` and answered with the reason."""
    slave = drive.config.slave

    def on_query(query: zenoh.Query) -> None:
        try:
            payload = query.payload
            if payload is None:
                raise WireError("mailbox request without payload")
            request = MailboxRequest.decode(payload.to_bytes())
            if read_only and request.service not in READ_SERVICES:
                raise WireError(
                    f"{key} only reads (SDO upload, AL status), got "
                    f"{MailboxService(request.service).name}"
                )
        except (WireError, ValueError) as error:
            dropped.drop("mailbox request", error)
            query.reply_err(f"slave {slave}: {error}")
            query.drop()
            return
        with lock:
            response = drive.mailbox(request)
        query.reply(key, response.encode())
        query.drop()

    return on_query


def fault_on_stale_state(drives: list[Drive], cycles: int, age_s: float, said: set[int]) -> None:
    """The plant's latest state is too old to latch: fault every enabled drive, and say so
    once per drive (the slaves in ``said`` have said it)."""
    for drive in drives:
        if drive.power.torque_enabled:
            drive.power.raise_fault(PLANT_LOST_ERROR_CODE)
            if drive.config.slave in said:
                continue
            said.add(drive.config.slave)
            print(
                f"drive {drive.config.slave}: the plant's latest state is {cycles} cycles "
                f"({age_s * 1e3:.0f} ms) old: the plant integrates the arm slower than the "
                "bus runs (see its log); fault 0x7300",
                file=sys.stderr,
                flush=True,
            )


def report_safe(drive: Drive, why: str) -> None:
    """Log a drive's safety-relevant state: AL, CiA 402, error code, brake."""
    print(
        f"drive {drive.config.slave}: {why}: AL {drive.application_layer.state.name}, "
        f"{drive.power.state.name}, error code 0x{drive.power.error_code:04X}, "
        f"brake {'on' if drive.power.brake_engaged else 'off'}",
        file=sys.stderr,
        flush=True,
    )


def add_layer_arguments(parser: argparse.ArgumentParser) -> None:
    """The profile and the options of single layers (:mod:`drive_emulator.layers`)."""
    add_profile_argument(parser)
    for option, what, ideal in (
        ("--encoder-noise-counts", "standard deviation of the encoder's noise [counts]", 0),
        ("--encoder-latency-us", "the encoder's own latency before the latch [µs]", 0),
        (
            "--current-loop-hz",
            "bandwidth of the drive's current loop, a first-order torque lag [Hz]",
            "none",
        ),
        ("--torque-ripple", "torque ripple amplitude, a fraction of rated torque", 0),
        ("--torque-constant-error", "relative error of the torque constant", 0),
    ):
        parser.add_argument(
            option,
            type=float,
            default=None,
            help=f"{what} (default: the profile's; ideal: {ideal})",
        )


def layer_options(args: argparse.Namespace, slave: int) -> dict:
    """:class:`~drive_emulator.drive.DriveConfig`'s layers for ``slave`` from the options."""
    from drive_emulator.layers import current_loop_for, encoder_for

    profile = profile_from_arguments(args)
    latency_us = args.encoder_latency_us
    return {
        "profile_number": profile_number(profile),
        "current_loop": current_loop_for(
            profile,
            slave,
            bandwidth_hz=args.current_loop_hz,
            ripple_fraction=args.torque_ripple,
            torque_constant_error=args.torque_constant_error,
        ),
        "encoder": encoder_for(
            profile,
            noise_counts=args.encoder_noise_counts,
            latency_s=None if latency_us is None else latency_us * 1e-6,
        ),
    }


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of the drive process."""
    add_common_arguments(parser)
    parser.add_argument(
        "--slave",
        type=int,
        action="append",
        required=True,
        help=f"slave number 1..{JOINT_COUNT} (repeat to host several drives in one process)",
    )
    parser.add_argument(
        "--jitter",
        default="none",
        help="Sync0 jitter model, e.g. none, gaussian:std=20us, uniform:half_width=50us, "
        "heavy:scale=10us,dof=3, spike:period=100,spike=300us",
    )
    parser.add_argument(
        "--watchdog-ms", type=float, default=100.0, help="process-data watchdog [ms]"
    )
    parser.add_argument(
        "--latency-us", type=float, default=5.0, help="frame transit master → slave [µs]"
    )
    parser.add_argument(
        "--wait-s", type=float, default=60.0, help="how long to wait for the plant at start [s]"
    )
    add_layer_arguments(parser)
    parser.add_argument(
        "--batch",
        action="store_true",
        help="answer with one batched message per cycle for all hosted slaves",
    )
    parser.add_argument(
        "--statistics-dir",
        type=Path,
        default=None,
        help="at exit, write what the drives measured (the plant state's age at Sync0) to "
        "drives-FIRST-LAST.json here",
    )
    cycle_record.add_disturbance_argument(
        parser, "the drives'", "the plant state's age, absent frames, injections"
    )


def main(args: argparse.Namespace) -> int:
    """Run the drive(s) until SIGINT or SIGTERM."""
    from drive_emulator.drive import Drive, DriveConfig

    stop = StopSignal()
    stop.install()
    try:
        jitter = parse_jitter(args.jitter)
        configs = [
            DriveConfig(
                slave=slave,
                cycle_s=args.cycle_ms * 1e-3,
                jitter=jitter,
                watchdog_s=args.watchdog_ms * 1e-3,
                bus_latency_s=args.latency_us * 1e-6,
                seed=args.seed,
                **layer_options(args, slave),
            )
            for slave in args.slave
        ]
        if len(set(args.slave)) != len(args.slave):
            raise ConfigError(f"each slave once, got {args.slave}")
        # A batch's key names the run of slaves it carries; a secure process's identity
        # names the slaves it may speak for (both a ConfigError if they are not a run).
        identity = drive_identity(args.slave) if args.batch or args.tls else "drive"
        if args.batch and args.slave != sorted(args.slave):
            raise ConfigError(f"--batch: the slaves in order, got {args.slave}")
        if Pacing(args.mode) is Pacing.REALTIME:
            request_realtime_priority("drive host" if len(args.slave) > 1 else "drive")
        session, keys = open_rig_session(args, identity)
    except HilError as error:
        print(f"drive: {error}", file=sys.stderr)
        return 2
    pacing = Pacing(args.mode)
    node = DriveNode([Drive(c) for c in configs], session, keys, pacing, stop, args.batch)
    try:
        if not node.announce(args.wait_s) and not stop.is_set():
            print(f"drives {node.slaves}: no plant within {args.wait_s} s", file=sys.stderr)
            return 1
        freeze_garbage_collector()
        node.serve()
    finally:
        node.close()
        close_session(session, "drive")
        name = f"drives {node.slaves}" if len(node.slaves) > 1 else f"drive {node.slaves[0]}"
        if node.pacing is Pacing.REALTIME:
            print(f"{name}: {node.state_ages.describe()}", file=sys.stderr)
        if args.statistics_dir is not None:
            write_statistics(args.statistics_dir, node)
        if args.disturbance_dir is not None and node.cycle_record is not None:
            cycle_record.write_process_records(
                args.disturbance_dir,
                cycle_record.drives_file(node.slaves),
                node.cycle_record,
                node.injections_applied,
                slaves=node.slaves,
            )
    return 0


def write_statistics(directory: Path, node: DriveNode) -> Path:
    """``drives-FIRST-LAST.json`` in ``directory``: the slaves and the plant state's age
    at their Sync0s (:meth:`StateAges.summary`)."""
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"drives-{min(node.slaves)}-{max(node.slaves)}.json"
    figures = {"slaves": node.slaves, "plant_state_age": node.state_ages.summary()}
    path.write_text(json.dumps(figures, indent=2) + "\n")
    return path
