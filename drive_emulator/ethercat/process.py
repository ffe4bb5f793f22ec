"""The EtherCAT segment process: six drives answering a real master on an interface.

The process opens a raw socket on ``--interface`` (:mod:`~drive_emulator.ethercat.link`)
and answers every EtherCAT frame that arrives as the line of six slaves
(:mod:`~drive_emulator.ethercat.segment`). At each SYNC0 — the distributed clock's, once the
master configured it, else every ``--cycle-ms`` (free run) — every drive latches its
encoder from the plant's latest state and sends its torque and brake to the plant over
zenoh, as the zenoh drives do in realtime. The master is the user's: the process never
waits for one, and runs in realtime only.

The drives answer fault injections (``hil inject``) and reads of their mailboxes
(``hil status``) on zenoh as the zenoh drives do, and publish their states for displays
(:class:`~contract.wire.SlaveTelemetry`, 50 times a second), which the master does on a
rig of its own. A frame is answered within the same
loop turn that receives it; malformed frames are counted and dropped. The process stops
on SIGINT or SIGTERM, and faults the enabled drives when the plant goes.
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from collections import deque

import zenoh

from contract.access_control import SEGMENT_IDENTITY
from contract.arm import JOINT_COUNT
from contract.errors import HilError, RigTimeoutError, WireError
from contract.inbox import Inbox
from contract.json_request import json_request
from contract.keys import Keys
from contract.pacing import Pacing
from contract.process import (
    DropCounter,
    PeerWatch,
    add_common_arguments,
    freeze_garbage_collector,
    open_rig_session,
    request_realtime_priority,
)
from contract.session import close_session
from contract.stop_signal import StopSignal
from contract.wire import PlantCommandBatch, PlantState, SlaveStatus, SlaveTelemetry
from drive_emulator.drive import Drive, DriveConfig, SyncInput
from drive_emulator.ethercat.link import EthernetLink
from drive_emulator.ethercat.segment import Segment
from drive_emulator.process import (
    PLANT_LOST_ERROR_CODE,
    STALE_STATE_S,
    DriveInjections,
    add_layer_arguments,
    fault_enabled_drives,
    fault_on_stale_state,
    layer_options,
    mailbox_handler,
    report_safe,
)
from drive_emulator.state_age import StateAges

WATCH_S = 0.005
"""The longest the loop waits for a frame before it looks at the plant, the watchdogs and
the stop [s]."""

SLAVE_TELEMETRY_PERIOD_S = 0.02
"""How often the drives' states go to displays (:class:`~contract.wire.SlaveTelemetry`) [s]."""

SUMMARY_PREFIX = "segment summary: "
"""Start of the log line, written at the end, that holds the summary as JSON."""

DRIVE_WATCHDOG_S = 60.0
"""The drive's own frame watchdog, left to the ESC's SM watchdog (registers 0x0400,
0x0420) here: this only bounds it."""


class SegmentNode:
    """The segment on a link, its drives' plant commands and zenoh services."""

    def __init__(
        self,
        segment: Segment,
        link: EthernetLink,
        session: zenoh.Session,
        keys: Keys,
        stop: StopSignal,
    ) -> None:
        self.segment = segment
        self.link = link
        self.keys = keys
        self.stop = stop
        self.drives = segment.drives
        self.dropped = DropCounter("segment")
        self._session = session
        self._lock = threading.Lock()
        self._cycle = 0
        self._state: PlantState | None = None
        self._plant_lost = False
        self._said_stale: set[int] = set()
        self._publisher = session.declare_publisher(
            keys.plant_command_batch(1, JOINT_COUNT), express=True
        )
        # What the drives report, for displays: no master of ours publishes it here.
        self._slave_publisher = session.declare_publisher(keys.slave_telemetry)
        self._telemetry_every = max(1, round(SLAVE_TELEMETRY_PERIOD_S / segment.cycle_ns * 1e9))
        self._states = Inbox(session, keys.plant_state)
        self._queryables = [
            session.declare_queryable(
                keys.mailbox_read(drive.config.slave),
                mailbox_handler(
                    drive, keys.mailbox_read(drive.config.slave), True, self._lock, self.dropped
                ),
            )
            for drive in self.drives
        ]
        self._injections = DriveInjections(
            session, keys, self.drives, self._lock, self.dropped, lambda: self._cycle
        )
        self._plant_watch = PeerWatch(session, keys.plant_alive, self._on_plant)
        self._tokens: list = []
        self._delayed: deque[tuple[int, bytes]] = deque()
        """Replies an injected latency holds back: (when to send [ns], frame)."""
        self.processing_ns: list[int] = []
        """Time the segment took for each frame, from receipt to reply [ns] (bounded)."""
        self.state_ages = StateAges()
        """How many cycles old the plant's latest state was at each SYNC0."""

    def announce(self, timeout_s: float) -> bool:
        """Take the plant's current cycle and state, then declare the slaves' tokens
        (False if the plant never came)."""
        if self._plant_watch.wait_for({self.keys.plant_alive}, timeout_s, self.stop):
            return False
        status = json_request(self._session, self.keys.plant_status, {"op": "status"}, 5.0)
        if not status.get("ok"):
            raise RigTimeoutError(f"the plant refused its status: {status.get('error')}")
        self._cycle = int(status["cycle"])
        self._state = PlantState(
            cycle=self._cycle,
            sim_time_ns=0,
            positions_rad=tuple(status["positions_rad"]),
            velocities_rad_s=tuple(status["velocities_rad_s"]),
            applied_torques_nm=(0.0,) * JOINT_COUNT,
        )
        self._tokens = [
            self._session.liveliness().declare_token(self.keys.slave_alive(drive.config.slave))
            for drive in self.drives
        ]
        return True

    def serve(self) -> None:
        """Answer frames and run SYNC0s until the stop."""
        segment, link = self.segment, self.link
        clock = segment.clock
        while not self.stop.is_set():
            due_ns = min(segment.due_ns, self._delayed[0][0]) if self._delayed else segment.due_ns
            wait_s = min(WATCH_S, (due_ns - clock()) * 1e-9)
            if link.wait(wait_s):
                while (raw := link.receive()) is not None:
                    received = time.perf_counter_ns()
                    with self._lock:
                        reply = segment.handle(raw)
                    if reply is None:
                        continue
                    if segment.reply_delay_ns:
                        self._delayed.append((clock() + segment.reply_delay_ns, reply))
                        continue
                    link.send(reply)
                    self._note_processing(time.perf_counter_ns() - received)
            while self._delayed and self._delayed[0][0] <= clock():
                link.send(self._delayed.popleft()[1])
            while (sample := self._states.take()) is not None:
                self._on_state(sample)
            if clock() >= segment.due_ns:
                with self._lock:
                    self._tick()
            with self._lock:
                for drive in segment.check_watchdogs():
                    report_safe(drive, "SM watchdog expired")

    def _note_processing(self, elapsed_ns: int) -> None:
        if len(self.processing_ns) < 1_000_000:
            self.processing_ns.append(elapsed_ns)

    def _on_state(self, sample: zenoh.Sample) -> None:
        try:
            state = PlantState.decode(sample.payload.to_bytes())
            if len(state.positions_rad) < JOINT_COUNT:
                raise WireError(f"plant state has {len(state.positions_rad)} joints")
        except (WireError, ValueError) as error:
            self.dropped.drop("plant state", error)
            return
        if self._state is None or state.cycle >= self._state.cycle:
            self._state = state

    def _tick(self) -> None:
        """SYNC0: every drive latches the latest state; their commands go to the plant."""
        state = self._state
        if state is None:
            return
        cycle = self._cycle
        cycle_s = self.drives[0].config.cycle_s
        self.state_ages.record(cycle - state.cycle)
        age_s = max(0, cycle - state.cycle) * cycle_s
        if age_s > STALE_STATE_S and not self._plant_lost:
            fault_on_stale_state(self.drives, cycle - state.cycle, age_s, self._said_stale)
        syncs = [
            SyncInput(state.positions_rad[i], state.velocities_rad_s[i], age_s)
            for i in range(len(self.drives))
        ]
        answers = self.segment.tick(cycle, syncs)
        self._cycle = cycle + 1
        if not self._plant_lost:
            self._publisher.put(PlantCommandBatch(cycle, tuple(a[1] for a in answers)).encode())
        if cycle % self._telemetry_every == 0:
            slaves = tuple(SlaveStatus.from_input(a[0]) for a in answers)
            self._slave_publisher.put(SlaveTelemetry(cycle, slaves).encode())
        self._injections.announce(self._cycle)

    def _on_plant(self, _key: str, alive: bool) -> None:
        with self._lock:
            self._plant_lost = not alive
            if not alive:
                fault_enabled_drives(self.drives, PLANT_LOST_ERROR_CODE)

    def summary(self) -> dict:
        """Frames answered and dropped, SYNC0s run and skipped, processing time from
        receipt to reply [µs], and the plant state's age at SYNC0 [cycles]."""
        times = sorted(self.processing_ns)
        ages = self.state_ages.summary()
        summary: dict = {
            "interface": self.link.interface,
            "frames": self.segment.frames,
            "frames_lost": self.segment.frames_lost,
            "dropped": dict(self.segment.dropped) | dict(self.dropped),
            "sync0s": ages["sync0s"],
            "late_sync0s": self.segment.late_ticks,
            "fresh_state_share": ages["fresh_share"],
            "state_within_one_cycle_share": ages["within_one_cycle_share"],
            "oldest_state_cycles": ages["oldest_cycles"],
        }
        if times:
            summary["processing_us"] = {
                "p50": round(times[len(times) // 2] / 1e3, 1),
                "p99": round(times[min(len(times) - 1, len(times) * 99 // 100)] / 1e3, 1),
                "max": round(times[-1] / 1e3, 1),
            }
        return summary

    def close(self) -> None:
        for drive in self.drives:
            report_safe(drive, "stopped")
        for entity in (*self._tokens, *self._queryables):
            entity.undeclare()
        self._states.close()
        self._injections.close()
        self._plant_watch.close()
        self._publisher.undeclare()
        self._slave_publisher.undeclare()


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of the segment process."""
    add_common_arguments(parser)
    add_layer_arguments(parser)
    parser.add_argument(
        "--interface",
        required=True,
        help="Ethernet interface the master's port is connected to (e.g. eth1, a veth)",
    )
    parser.add_argument(
        "--wait-s", type=float, default=60.0, help="how long to wait for the plant at start [s]"
    )


def main(args: argparse.Namespace) -> int:
    """Run the segment until SIGINT or SIGTERM."""
    stop = StopSignal()
    stop.install()
    try:
        if Pacing(args.mode) is not Pacing.REALTIME:
            raise HilError(
                "the EtherCAT segment runs in realtime only (a real master keeps wall-clock "
                "time): pass --mode realtime"
            )
        configs = [
            DriveConfig(
                slave=slave,
                cycle_s=args.cycle_ms * 1e-3,
                output_lead_s=0.0,
                bus_latency_s=0.0,
                watchdog_s=DRIVE_WATCHDOG_S,
                faults_on_the_wire=True,
                seed=args.seed,
                **layer_options(args, slave),
            )
            for slave in range(1, JOINT_COUNT + 1)
        ]
        link = EthernetLink(args.interface)
    except HilError as error:
        print(f"segment: {error}", file=sys.stderr)
        return 2
    request_realtime_priority("drive")
    try:
        session, keys = open_rig_session(args, SEGMENT_IDENTITY)
    except HilError as error:
        link.close()
        print(f"segment: {error}", file=sys.stderr)
        return 2
    origin = time.monotonic_ns()
    segment = Segment([Drive(c) for c in configs], lambda: time.monotonic_ns() - origin)
    node = SegmentNode(segment, link, session, keys, stop)
    try:
        if not node.announce(args.wait_s) and not stop.is_set():
            print(f"segment: no plant within {args.wait_s} s", file=sys.stderr)
            return 1
        print(
            f"segment: six drives on {args.interface}, cycle {args.cycle_ms:g} ms",
            file=sys.stderr,
            flush=True,
        )
        freeze_garbage_collector()
        node.serve()
    except HilError as error:
        print(f"segment: {error}", file=sys.stderr)
        return 1
    finally:
        print(f"{SUMMARY_PREFIX}{json.dumps(node.summary())}", file=sys.stderr, flush=True)
        node.close()
        close_session(session, "segment")
        link.close()
    return 0
