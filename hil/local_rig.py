"""The whole rig in one process: the same master, drive and plant code, no zenoh.

:class:`LocalBus` is a :class:`~controller.master.bus.Bus` that hands each output frame to
the six :class:`~drive_emulator.drive.Drive` objects and their commands to the
:class:`~plant.arm.ArmPlant` as the message objects the processes would decode, without
the bytes in between: the codec is the wire's (each value checked where it enters a
process, :mod:`contract.wire`), and nothing enters here. It is the benchmark's reference
(what the distributed rig costs on top of the work itself), the campaigns' rig, and a
fast, exact stand-in for unit tests of the master; the fingerprint tests hold it to the
processes' bits.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from contract.arm import HOME_POSE_DEG, JOINT_COUNT
from contract.errors import HilError
from contract.fault_request import (
    PLANT,
    FaultRequest,
    Target,
    accepted_reply,
    check_target,
    parse_fault_request,
    refused_reply,
)
from contract.fault_timeline import TimedFault
from contract.jitter import JitterModel, NoJitter
from contract.profile import DEFAULT_PROFILE, profile_named, profile_number, with_overrides
from contract.profile_file import load_profile
from contract.scenario import DEFAULT_PAYLOAD_OFFSET_M
from contract.wire import (
    InputFrame,
    MailboxRequest,
    MailboxResponse,
    OutputFrame,
)
from controller.experiments.master_report import master_report
from controller.experiments.spec import ExperimentSpec, prepare
from controller.laws.computed_torque import ComputedTorque
from controller.laws.law import ControlLaw
from controller.master.bus_cycle import Master, MasterConfig
from controller.model.dynamics_model import DynamicsModel
from controller.references.trajectory import Trajectory
from drive_emulator.drive import Drive, DriveConfig
from drive_emulator.drive_bank import DriveBank
from drive_emulator.layers import current_loop_for, encoder_for
from hil.referee.referee import referee, write_refereed
from plant.arm import ArmPlant, JointCommand
from plant.command import from_wire
from plant.fault_injection import InjectedPlantFaults, step_with_faults
from plant.history import StateHistory
from plant.layers import plant_layers, switch_profile
from plant.truth import build_true_robot


class LocalBus:
    """Drives and plant called in-process, in the lockstep order of the real rig."""

    telemetry_wanted = False
    """Nobody listens in-process."""

    def __init__(self, drives: list[Drive], arm: ArmPlant, profile: str = DEFAULT_PROFILE) -> None:
        self.drives = drives
        self.bank = DriveBank(drives)
        self.arm = arm
        self.profile = profile
        """The profile whose layers the arm has."""
        self.slave_count = len(drives)
        self._positions, self._velocities = (v.tolist() for v in arm.encoder_state())
        truth_positions, truth_velocities = arm.joint_state()
        self._replies: dict[int, dict[int, InputFrame]] = {}
        self.history = StateHistory(len(drives))
        self.history.record(0, truth_positions, truth_velocities, np.zeros(len(drives)))
        self.plant_faults = InjectedPlantFaults(
            arm.cycle_s, arm.robot.payload_kg, arm.robot.payload_offset_m
        )
        """What the plant process's injection service would hold."""
        self.events: list[dict] = []
        """The master's events, as published (decoded)."""

    def send(self, frame: OutputFrame) -> None:
        inputs, commands = self.bank.cycle(
            frame.cycle, frame.outputs, self._positions, self._velocities, 0.0
        )
        self._step_plant(
            frame.cycle,
            [from_wire(c.torque_nm, c.offset_ns, c.brake_engaged) for c in commands.commands],
        )
        self._replies = {frame.cycle: {reply.slave: reply for reply in inputs.frames}}

    def _step_plant(self, cycle: int, commands: list[JointCommand]) -> None:
        """Integrate ``cycle`` under ``commands``: the state the drives latch next, and the
        truth of cycle + 1."""
        result = step_with_faults(self.arm, self.plant_faults, commands)
        self._positions = result.motor_positions_rad.tolist()
        self._velocities = result.motor_velocities_rad_s.tolist()
        self.history.record(
            cycle + 1, result.positions_rad, result.velocities_rad_s, result.applied_torques_nm
        )

    def receive(self, cycle: int, deadline: float | None) -> dict[int, InputFrame]:
        return self._replies.pop(cycle, {})

    def mailbox(self, slave: int, request: MailboxRequest, timeout_s: float) -> MailboxResponse:
        request = MailboxRequest.decode(request.encode())
        return MailboxResponse.decode(self.drives[slave - 1].mailbox(request).encode())

    def lost_peers(self) -> list[str]:
        return []

    def reply_statistics(self) -> None:
        """None: every frame is answered in the call that sends it."""
        return None

    def sync_plant(self, cycle: int, timeout_s: float, profile: str | None = None) -> None:
        """The plant's state is read directly; a profile other than the arm's switches its
        layers, as the plant process does."""
        if profile is not None and profile != self.profile:
            switch_profile(self.arm, profile_named(profile))
            self.profile = profile
            self._positions, self._velocities = (v.tolist() for v in self.arm.encoder_state())

    def publish_telemetry(self, payload: bytes) -> None:
        """Nobody listens in-process."""

    def publish_slave_telemetry(self, payload: bytes) -> None:
        """Nobody listens in-process."""

    def inject(self, target: Target, request: FaultRequest, timeout_s: float) -> dict:
        request = parse_fault_request(json.loads(json.dumps(request.to_json())))
        try:
            check_target(request, target)
            if target == PLANT:
                self.plant_faults.apply(request)
            else:
                self.drives[int(target) - 1].injected.apply(request)
        except HilError as error:
            return refused_reply(str(error))
        return accepted_reply(request, None)

    def publish_event(self, payload: bytes) -> None:
        self.events.append(json.loads(payload))


def local_master(
    config: MasterConfig,
    law: ControlLaw | None = None,
    jitter: JitterModel | None = None,
    payload_kg: float = 0.0,
    substeps: int = 4,
    trajectory: Trajectory | None = None,
    model: DynamicsModel | None = None,
    faults: Sequence[TimedFault] = (),
    profile: str = DEFAULT_PROFILE,
    layers: dict | None = None,
    payload_offset_m: tuple[float, float, float] = DEFAULT_PAYLOAD_OFFSET_M,
    warm_k: float | None = None,
    bus_factory: Callable[[list[Drive], ArmPlant, str], LocalBus] = LocalBus,
) -> tuple[Master, LocalBus]:
    """A master over a local bus with the rig's defaults (the plant at home), the plant
    and drives with ``profile``'s layers (:mod:`contract.profile`), ``layers`` replacing
    some of its values, the joints ``warm_k`` above ambient [K]; ``bus_factory`` makes
    the bus from the drives, the arm and the profile's name (a :class:`LocalBus`, or one
    that imposes a realtime run's disturbances, :mod:`hil.replay`)."""
    chosen = with_overrides(load_profile(profile), layers or {})
    drives = [
        Drive(
            DriveConfig(
                slave=slave,
                cycle_s=config.cycle_s,
                jitter=jitter or NoJitter(),
                seed=config.seed,
                profile_number=profile_number(chosen),
                current_loop=current_loop_for(chosen, slave),
                encoder=encoder_for(chosen),
            )
        )
        for slave in range(1, JOINT_COUNT + 1)
    ]
    plant = plant_layers(chosen, warm_k=warm_k)
    arm = ArmPlant(
        build_true_robot(
            seed=config.seed,
            payload_kg=payload_kg,
            payload_offset_m=payload_offset_m,
            hard_stop_overtravel_rad=plant.hard_stop_overtravel_rad,
        ),
        cycle_s=config.cycle_s,
        substeps=substeps,
        **plant.arm_options(),
    )
    arm.reset(np.radians(HOME_POSE_DEG))
    bus = bus_factory(drives, arm, profile)
    model = model or DynamicsModel()
    master = Master(
        bus, law or ComputedTorque(), model, config, trajectory=trajectory, faults=faults
    )
    return master, bus


def local_experiment(
    config: MasterConfig,
    spec: ExperimentSpec | None = None,
    jitter: JitterModel | None = None,
    payload_kg: float = 0.0,
    profile: str = DEFAULT_PROFILE,
    layers: dict | None = None,
    payload_offset_m: tuple[float, float, float] = DEFAULT_PAYLOAD_OFFSET_M,
    out: Path | None = None,
    warm_k: float | None = None,
    bus_factory: Callable[[list[Drive], ArmPlant, str], LocalBus] = LocalBus,
) -> dict:
    """The full result of one experiment in-process: what ``hil run`` would write.

    ``spec`` defaults to the configuration's trajectory and duration with IDC. With
    ``out``, the run's files go there as ``hil run`` writes them (``trace.npz`` with the
    truth, ``tracking.png``, ``result.json``). ``warm_k`` and ``bus_factory`` as
    :func:`local_master` takes them.
    """
    spec = spec or ExperimentSpec(
        trajectory=config.trajectory, duration_s=config.duration_s, model="nominal"
    )
    prepared = prepare(spec, config.cycle_s)
    master, bus = local_master(
        replace(config, trajectory=prepared.name, following_error=prepared.following_error),
        law=prepared.law,
        jitter=jitter,
        payload_kg=payload_kg,
        trajectory=prepared.trajectory,
        model=prepared.model,
        faults=prepared.faults,
        profile=profile,
        layers=layers,
        payload_offset_m=payload_offset_m,
        warm_k=warm_k,
        bus_factory=bus_factory,
    )
    try:
        record = master_report(master.run(), master.trace.arrays(), prepared, master.model)
        result, truth = referee(record, master.model, bus.history.window)
        result["profile"] = bus.profile  # as hil run says it
        if result.get("case") is not None:
            result["payload_kg"] = payload_kg  # the plant's, which may replace the case's
        if layers:
            result["layers"] = layers
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            write_refereed(out, record, result, truth, master.model)
    finally:
        bus.arm.close()
    return result
