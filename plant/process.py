"""The plant process: the true robot in PyBullet, stepped by the drives' commands.

Reactive: the plant integrates cycle k once it has every live drive's command for k
(lockstep), or as soon as a later cycle's command shows that one is late (realtime:
the late joint keeps its previous command). It then publishes the true state at
(k+1)·T. A drive whose liveliness token disappears no longer holds the plant up: its
joint is held by its brake from then on.

The master synchronises the plant before its first frame (``sync`` on the control
queryable): the plant labels its current state as the master's first cycle and
publishes it, so the drives have a state to latch at that cycle's Sync0. A ``sync``
that names a ``profile`` other than the plant's switches the arm to that profile's
layers first (:mod:`contract.profile`), the arm reset where it stands.

The plant answers fault-injection requests on ``{prefix}/inject/plant`` (JSON,
:mod:`contract.fault_request`; pushes and payload changes, :mod:`plant.fault_injection`):
a valid one is applied under the lock from the next cycle integrated and logged; a bad
one is counted, answered with the reason, and changes nothing.
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from typing import TYPE_CHECKING

import numpy as np
import zenoh

from contract import cycle_record
from contract.arm import HOME_POSE_DEG, JOINT_COUNT, JOINTS
from contract.errors import ConfigError, FaultRequestError, HilError, WireError
from contract.fault_request import PLANT, FaultRequest
from contract.inbox import Inbox
from contract.injection_service import InjectionService
from contract.keys import Keys, trailing_number, trailing_run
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
from contract.profile import DEFAULT_PROFILE, PROFILE_NAMES, Profile, profile_named
from contract.session import close_session
from contract.stop_signal import StopSignal
from contract.wire import MessageType, PlantCommand, PlantCommandBatch, PlantState

if TYPE_CHECKING:
    from plant.arm import ArmPlant
from plant.command import HOLD, JointCommand, from_wire, held_over
from plant.fault_injection import InjectedPlantFaults, step_with_faults
from plant.history import HistoryUnavailableError, StateHistory, encode_window

BEHIND_WARNING_S = 0.02
"""Realtime: the plant says so when it integrates this far behind the wall clock [s]."""

REPUBLISH_AFTER_S = 0.2
"""Lockstep: an idle plant publishes its latest state again after this long [s]."""


def _check_joint(joint: int) -> None:
    if not 1 <= joint <= JOINT_COUNT:
        raise WireError(f"joint must be 1..{JOINT_COUNT}, got {joint}")


class PlantNode:
    """The PyBullet arm behind zenoh."""

    def __init__(
        self,
        arm: ArmPlant,
        session: zenoh.Session,
        keys: Keys,
        pacing: Pacing,
        profile: str = DEFAULT_PROFILE,
    ) -> None:
        self.arm = arm
        self.profile = profile
        """The profile whose layers the arm has (:mod:`contract.profile`)."""
        self.keys = keys
        self.pacing = pacing
        self.dropped = DropCounter("plant")
        self.cycles = 0
        self._lock = threading.Lock()
        self._cycle = 0
        self._pending: dict[int, dict[int, JointCommand]] = {}
        self._last = [HOLD] * JOINT_COUNT
        self._applied = np.zeros(JOINT_COUNT)
        self.history = StateHistory(JOINT_COUNT)
        self.injected = InjectedPlantFaults(
            arm.cycle_s, arm.robot.payload_kg, arm.robot.payload_offset_m
        )
        """Pushes and payload changes injected at run time."""
        self.injections_applied: list[dict] = []
        """Each request applied, with the cycle it acts from (for the run's record)."""
        self._drive_keys = {keys.slave_alive(j + 1): j for j in range(JOINT_COUNT)}
        self._live_joints: set[int] = set()
        self._latest: bytes | None = None
        self._last_publish = time.monotonic()
        self._publisher = session.declare_publisher(keys.plant_state, express=True)
        self._pace: tuple[float, int] | None = None
        """Realtime: (wall time [s], cycle) of the latest sync, what the pace is checked
        against."""
        self._behind_said = False
        self.cycle_record = (
            cycle_record.CycleRecord(
                [f"late_{joint + 1}" for joint in range(JOINT_COUNT)] + ["behind_us"]
            )
            if pacing is Pacing.REALTIME
            else None
        )
        """Realtime: per cycle integrated, which joints' commands were late, and how far
        behind the bus's wall clock it ended (:data:`contract.cycle_record.PLANT_FILE`)."""
        self._step_wall_s = 0.0
        self._steps_timed = 0
        self._commands = Inbox(session, keys.all_plant_commands, wake_key=keys.plant_commands_wake)
        self._closed = False
        self._stopping = False
        """A stop was asked: integrate no more (a realtime plant far behind the bus
        would otherwise work through its backlog before it looks at the stop)."""
        # The master's start of run on one key, what others may read on another: the
        # rig's access control lets only the master ask the first (contract.access_control).
        self._queryables = [
            session.declare_queryable(keys.plant_control, self._on_control),
            session.declare_queryable(keys.plant_status, self._on_control),
        ]
        self._injection = InjectionService(
            session, keys, PLANT, self._inject, self.injected.describe, self.dropped
        )
        self._drive_watch = PeerWatch(session, keys.slaves_alive, self._on_drive)
        self._token = session.liveliness().declare_token(keys.plant_alive)

    def wake(self) -> None:
        """Stop integrating and end the main loop's wait, so that it looks at the stop."""
        self._stopping = True
        self._commands.wake()

    def serve(self, stop) -> None:
        """Take the drives' commands as they come and integrate each cycle whose commands
        are complete, until ``stop``; an idle lockstep plant republishes its state."""
        while not stop.is_set():
            sample = self._commands.wait(REPUBLISH_AFTER_S / 2)
            if sample is None:
                self.republish_if_idle()
                continue
            payload = sample.payload.to_bytes()
            # Byte 3 of the header names the message type (contract.wire).
            if len(payload) > 3 and payload[3] == MessageType.PLANT_COMMAND_BATCH:
                self._on_command_batch(str(sample.key_expr), payload)
            else:
                self._on_command(str(sample.key_expr), payload)

    def _on_command(self, key: str, payload: bytes) -> None:
        try:
            command = PlantCommand.decode(payload)
            _check_joint(command.joint)
            if trailing_number(key) != command.joint:
                raise WireError(f"command for joint {command.joint} on {key}")
        except (WireError, ValueError) as error:
            self.dropped.drop("plant command", error)
            return
        self._take((command,))

    def _on_command_batch(self, key: str, payload: bytes) -> None:
        try:
            batch = PlantCommandBatch.decode(payload)
            # The key's run is what the access control checked: the batch must be it.
            joints = [command.joint for command in batch.commands]
            if joints != list(trailing_run(key)):
                raise WireError(f"batch of joints {joints} on {key}")
            for command in batch.commands:
                _check_joint(command.joint)
        except (WireError, ValueError) as error:
            self.dropped.drop("plant command batch", error)
            return
        self._take(batch.commands)

    def _take(self, commands) -> None:
        with self._lock:
            if self._closed:
                return
            cycle = commands[0].cycle
            if cycle < self._cycle:
                self.dropped.drop("plant command", f"late, cycle {cycle}")
                return
            pending = self._pending.setdefault(cycle, {})
            for command in commands:
                pending[command.joint - 1] = from_wire(
                    command.torque_nm, command.offset_ns, command.brake_engaged
                )
            self._step_ready_cycles()

    def _step_ready_cycles(self) -> None:
        """Integrate every cycle whose commands are complete (lock held)."""
        while not self._stopping:
            commands = self._pending.get(self._cycle, {})
            complete = self._live_joints <= commands.keys() and bool(self._live_joints)
            overtaken = self.pacing is Pacing.REALTIME and any(
                c > self._cycle for c in self._pending
            )
            if not (complete or overtaken):
                return
            self._pending.pop(self._cycle, None)
            joint_commands = []
            late = [0] * JOINT_COUNT
            for joint in range(JOINT_COUNT):
                if joint not in self._live_joints:
                    joint_commands.append(HOLD)
                elif joint in commands:
                    joint_commands.append(commands[joint])
                else:  # late in realtime
                    joint_commands.append(held_over(self._last[joint]))
                    late[joint] = 1
            self._last = joint_commands
            started = time.perf_counter()
            result = step_with_faults(self.arm, self.injected, joint_commands)
            if self.pacing is Pacing.REALTIME:
                behind_s = self._check_pace(time.perf_counter() - started)
                self.cycle_record.append(
                    self._cycle, [*late, max(-(2**31) + 1, min(2**31 - 1, round(behind_s * 1e6)))]
                )
            self._applied = result.applied_torques_nm
            self._cycle += 1
            self.cycles += 1
            self._publish(
                result.positions_rad,
                result.velocities_rad_s,
                result.motor_positions_rad,
                result.motor_velocities_rad_s,
            )
            if self.injected.active or self._injection.announced:
                self._injection.announce_if_changed(self._cycle)

    def _check_pace(self, step_s: float) -> float:
        """Realtime: how far behind the bus's wall clock the cycle just integrated ended
        [s] (0 before the master's sync); said once when too far (the drives fault on
        states that come too late)."""
        self._step_wall_s += step_s
        self._steps_timed += 1
        if self._pace is None:
            return 0.0
        origin_s, origin_cycle = self._pace
        behind_s = time.monotonic() - origin_s - (self._cycle + 1 - origin_cycle) * self.arm.cycle_s
        if behind_s > BEHIND_WARNING_S and not self._behind_said:
            self._behind_said = True
            print(
                f"plant: integrating {behind_s * 1e3:.0f} ms behind the bus at cycle "
                f"{self._cycle}: a step takes {1e3 * self._step_wall_s / self._steps_timed:.2f} "
                f"ms of wall time here against a {self.arm.cycle_s * 1e3:g} ms cycle; this "
                "machine cannot integrate the arm in real time at this cycle (try a longer "
                "--cycle-ms, or lockstep)",
                file=sys.stderr,
                flush=True,
            )
        return behind_s

    def _publish(self, positions, velocities, motor_positions, motor_velocities) -> None:
        """Publish what the encoders see; keep the links' truth for the referee."""
        cycle_ns = round(self.arm.cycle_s * 1e9)
        state = PlantState(
            cycle=self._cycle,
            sim_time_ns=self._cycle * cycle_ns,
            positions_rad=tuple(motor_positions.tolist()),
            velocities_rad_s=tuple(motor_velocities.tolist()),
            applied_torques_nm=tuple(self._applied.tolist()),
        )
        self.history.record(self._cycle, positions, velocities, self._applied)
        self._latest = state.encode()
        self._last_publish = time.monotonic()
        self._publisher.put(self._latest)

    def republish_if_idle(self) -> None:
        """Lockstep: publish the latest state again if no cycle ran for a while.

        A drive whose link to the plant came up after a state was published would
        otherwise wait for it forever; drives take a state per cycle number, so a
        repeat changes nothing else.
        """
        if self.pacing is not Pacing.LOCKSTEP or self._latest is None:
            return
        with self._lock:
            if time.monotonic() - self._last_publish > REPUBLISH_AFTER_S:
                self._publisher.put(self._latest)
                self._last_publish = time.monotonic()

    def _on_control(self, query: zenoh.Query) -> None:
        """``sync`` (on :attr:`~contract.keys.Keys.plant_control` only), ``status``,
        ``history``."""
        key = str(query.key_expr)
        try:
            request = json.loads(query.payload.to_bytes()) if query.payload else {}
            if not isinstance(request, dict):
                raise ValueError("request must be a JSON object")
            operation = request.get("op")
            if operation == "sync" and key != self.keys.plant_control:
                raise ValueError(f"sync is asked on {self.keys.plant_control}, not on {key}")
            if operation == "history":
                self._reply_history(query, request)
                return
            if operation == "sync":
                cycle = request.get("cycle")
                if not isinstance(cycle, int) or cycle < 0:
                    raise ValueError(f"sync needs a cycle ≥ 0, got {cycle!r}")
                profile = request.get("profile")
                if profile is not None and profile not in PROFILE_NAMES:
                    raise ValueError(f"sync: profile must be one of {list(PROFILE_NAMES)}")
                with self._lock:
                    self._check_open()
                    if profile is not None and profile != self.profile:
                        self._switch(profile_named(profile))
                    self._cycle = cycle
                    self._pending.clear()
                    self._pace = (time.monotonic(), cycle)
                    self._publish(*self.arm.joint_state(), *self.arm.encoder_state())
                reply = {"ok": True, "cycle": cycle}
            elif operation == "status":
                with self._lock:
                    self._check_open()
                    positions, velocities = self.arm.joint_state()
                    reply = {
                        "ok": True,
                        "cycle": self._cycle,
                        "cycles": self.cycles,
                        "positions_rad": positions.tolist(),
                        "velocities_rad_s": velocities.tolist(),
                        "live_joints": sorted(j + 1 for j in self._live_joints),
                        "profile": self.profile,
                        "payload_kg": self.arm.robot.payload_kg,
                        "payload_offset_m": list(self.arm.robot.payload_offset_m),
                        "injected": self.injected.describe(),
                        "dropped": dict(self.dropped),
                    }
            else:
                raise ValueError(f"op must be 'sync', 'status' or 'history', got {operation!r}")
        except (ValueError, TypeError, HilError) as error:
            self.dropped.drop("control request", error)
            reply = {"ok": False, "error": str(error)}
        query.reply(key, json.dumps(reply))
        query.drop()

    def _switch(self, profile: Profile) -> None:
        """Take ``profile``'s layers (lock held), the arm reset where it stands."""
        from plant.layers import switch_profile

        switch_profile(self.arm, profile)
        print(f"plant: profile {self.profile} → {profile.name}", file=sys.stderr, flush=True)
        self.profile = profile.name

    def _check_open(self) -> None:
        """Raise ValueError once the node is closed (lock held): a query still in flight
        on zenoh's thread must not reach a physics client that is gone."""
        if self._closed:
            raise ValueError("the plant is stopping")

    def _inject(self, request: FaultRequest) -> tuple[int, list[str]]:
        with self._lock:
            if self._closed:
                raise FaultRequestError("the plant is stopping")
            self.injected.apply(request)
            self.injections_applied.append(
                {"cycle": self._cycle, "target": PLANT, "request": request.to_json()}
            )
            return self._cycle, self.injected.describe()

    def _reply_history(self, query: zenoh.Query, request: dict) -> None:
        """Reply with the true states of cycles ``first``..``last`` as ``.npy`` bytes.

        For reports only (see :mod:`plant.history`); errors come back as a zenoh error
        reply with the reason.
        """
        first, last = request.get("first"), request.get("last")
        try:
            if not isinstance(first, int) or not isinstance(last, int):
                raise HistoryUnavailableError(
                    f"history needs integer first and last cycles, got {first!r}, {last!r}"
                )
            with self._lock:
                rows = self.history.window(first, last)
            query.reply(query.key_expr, encode_window(rows))
        except HistoryUnavailableError as error:
            self.dropped.drop("history request", error)
            query.reply_err(str(error))
        query.drop()

    def _on_drive(self, key: str, alive: bool) -> None:
        joint = self._drive_keys.get(key)
        if joint is None:
            return
        with self._lock:
            if self._closed:
                return
            if alive:
                self._live_joints.add(joint)
            else:
                self._live_joints.discard(joint)
                self._step_ready_cycles()

    def close(self) -> None:
        """Undeclare everything; a callback still running on zenoh's threads after this
        finds the node closed and leaves the arm alone, so the arm may be closed next."""
        with self._lock:
            self._closed = True
        self._token.undeclare()
        for queryable in self._queryables:
            queryable.undeclare()
        self._injection.close()
        self._commands.close()
        self._drive_watch.close()


WARM_UP_CYCLES = 300
"""Realtime: cycles integrated before the rig starts and then forgotten (the arm is reset)."""


def warm_up(arm, home) -> None:
    """Integrate the arm, braked at ``home``, for :data:`WARM_UP_CYCLES`: a cold plant's
    first steps took 5 ms each here (first calls, memory first touched), enough to start a
    realtime run behind the bus. Lockstep skips it: its bits must not depend on it."""
    arm.reset(home)
    braked = [JointCommand(0.0, 0.0, True)] * JOINT_COUNT
    for _ in range(WARM_UP_CYCLES):
        arm.step(braked)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of the plant process."""
    add_common_arguments(parser)
    parser.add_argument("--payload-kg", type=float, default=0.0, help="payload on the flange [kg]")
    parser.add_argument(
        "--payload-offset-m",
        type=float,
        nargs=3,
        default=(0.0, 0.0, 0.03),
        metavar=("X", "Y", "Z"),
        help="payload centre of mass in the flange frame [m]",
    )
    parser.add_argument("--substeps", type=int, default=4, help="physics sub-steps per cycle")
    add_profile_argument(parser)
    parser.add_argument(
        "--brake-engage-ms",
        type=float,
        default=None,
        help="the holding brakes' engagement delay [ms] (default: the profile's; ideal: 0)",
    )
    parser.add_argument(
        "--brake-release-ms",
        type=float,
        default=None,
        help="the holding brakes' release delay [ms] (default: the profile's; ideal: 0)",
    )
    parser.add_argument(
        "--warm-k",
        type=float,
        default=None,
        help="the joints start this far above ambient [K]: friction at that temperature "
        "(default 0, a cold arm)",
    )
    cycle_record.add_disturbance_argument(
        parser, "the plant's", "late commands, how far behind the wall clock, injections"
    )
    parser.add_argument(
        "--home-deg",
        type=float,
        nargs=JOINT_COUNT,
        default=HOME_POSE_DEG,
        help="start pose [deg]",
    )


def _seconds(milliseconds: float | None) -> float | None:
    return None if milliseconds is None else milliseconds * 1e-3


def main(args: argparse.Namespace) -> int:
    """Run the plant until SIGINT or SIGTERM."""
    # PyBullet prints a banner on import, and the layers load numba (some 0.2 s): both are
    # kept out of commands that only parse options.
    from plant.arm import ArmPlant
    from plant.layers import plant_layers
    from plant.truth import build_true_robot

    stop = StopSignal()
    stop.install()
    try:
        layers = plant_layers(
            profile_from_arguments(args),
            brake_engage_s=_seconds(args.brake_engage_ms),
            brake_release_s=_seconds(args.brake_release_ms),
            warm_k=args.warm_k,
        )
        robot = build_true_robot(
            seed=args.seed,
            payload_kg=args.payload_kg,
            payload_offset_m=tuple(args.payload_offset_m),
            hard_stop_overtravel_rad=layers.hard_stop_overtravel_rad,
        )
        arm = ArmPlant(
            robot, cycle_s=args.cycle_ms * 1e-3, substeps=args.substeps, **layers.arm_options()
        )
        home = np.radians(args.home_deg)
        for spec, q in zip(JOINTS, home, strict=True):
            if not spec.position_min_rad <= q <= spec.position_max_rad:
                raise ConfigError(f"{spec.name}: home {np.degrees(q):.1f}° is outside its limits")
        if Pacing(args.mode) is Pacing.REALTIME:
            warm_up(arm, home)
            request_realtime_priority("plant")
        arm.reset(home)
        session, keys = open_rig_session(args, "plant")
    except HilError as error:
        print(f"plant: {error}", file=sys.stderr)
        return 2
    node = PlantNode(arm, session, keys, Pacing(args.mode), args.profile)
    stop.add_waker(node.wake)
    try:
        freeze_garbage_collector()
        node.serve(stop)
    finally:
        node.close()
        close_session(session, "plant")
        arm.close()
        if args.disturbance_dir is not None and node.cycle_record is not None:
            cycle_record.write_process_records(
                args.disturbance_dir,
                cycle_record.PLANT_FILE,
                node.cycle_record,
                node.injections_applied,
            )
    return 0
