"""One CiA 402 servo drive in cyclic synchronous torque mode, as pure logic.

No zenoh here: :class:`Drive` takes a cycle's output frame and the plant's state and
returns its TxPDO and the torque for the plant; the process layer
(:mod:`drive_emulator.process`) moves bytes.

What happens at cycle k (see the README, "Time"):

1. The drive draws its Sync0 offset j_k from its jitter model (every cycle, so the
   random stream is the same whatever else happens).
2. The output frame left the master ``output_lead_s`` before k·T and reaches this
   slave ``bus_latency_s`` later. If it arrives after Sync0 (k·T + j_k), the set-point
   missed its Sync0: the drive keeps the previous one and counts a missed SM event
   (object 0x1C32:0B). A frame that never came also resets nothing: the watchdog
   counts the cycles without one and, after ``watchdog_s``, drops the slave out of OP
   with torque off and the brake on.
3. At Sync0 the encoder is latched (true position extrapolated to k·T + j_k,
   quantised to motor counts) and the new torque takes effect in the plant.

Faults injected at run time (:mod:`drive_emulator.fault_injection`, ``Drive.injected``)
act inside this same sequence: an injected jitter model replaces j_k, a lost frame is
a frame that never came (working counter 0, the watchdog counting), encoder noise is
added to the latched counts, a torque limit clamps as 0x6072 does, and a drive fault
is raised in the power state machine before it steps.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from contract.arm import ENCODER_COUNTS_PER_MOTOR_REV, JOINT_COUNT, JOINTS
from contract.cia402 import PowerState
from contract.errors import ConfigError
from contract.ethercat import AlState
from contract.jitter import JitterModel, NoJitter
from contract.profile import LAUNCH_PROFILE_NUMBER, PROFILE_NAMES, PROFILE_OBJECT, profile_named
from contract.wire import (
    InputFrame,
    MailboxRequest,
    MailboxResponse,
    MailboxService,
    PlantCommand,
    RxPdo,
    trusted_builder,
)
from drive_emulator.application_layer import ApplicationLayer
from drive_emulator.current_loop import CurrentLoop, CurrentLoopConfig
from drive_emulator.encoder import (
    INT32_MAX,
    INT32_MIN,
    EncoderConfig,
    latch_position,
    position_counts,
    velocity_counts_per_s,
)
from drive_emulator.fault_injection import NO_FAULTS, InjectedFaults
from drive_emulator.layers import current_loop_for, encoder_for
from drive_emulator.object_dictionary import DataType, ObjectDictionary, SdoAbort
from drive_emulator.pdo_mapping import RECEIVE_PDO, SYNC_MANAGER_ASSIGNMENT, TRANSMIT_PDO, Pdo
from drive_emulator.power_state_machine import PowerStateMachine

MODE_CYCLIC_SYNCHRONOUS_TORQUE = 10
"""Modes of operation value of CST (0x6060)."""

WATCHDOG_ERROR_CODE = 0x8130
"""Error code (0x603F) after a process-data watchdog expiry: CiA 301's
"life guard or heartbeat error", the communication-loss code drives report."""

DEVICE_TYPE = 0x00020192
"""Object 0x1000: CiA 402 profile (0x192), servo drive (type 2)."""

VENDOR_ID = 0x00000E4B
"""Object 0x1018:01 of the emulated drives (an unassigned-looking emulator id)."""

PRODUCT_CODE = 0x00584234
"""Object 0x1018:02 ("XB4" in ASCII)."""

REVISION = 1
"""Object 0x1018:03."""

DEVICE_NAME = "XB4 CST servo drive"
"""Object 0x1008, and the name a master shows for the slave."""

SYNC_MANAGER_TYPES = (1, 2, 3, 4)
"""Object 0x1C00: SM0 mailbox out, SM1 mailbox in, SM2 outputs, SM3 inputs."""

SYNCHRONIZATION_FREE_RUN = 0
"""0x1C32:01 / 0x1C33:01 (ETG.1020): the drive cycles on its own timer."""
SYNCHRONIZATION_DC_SYNC0 = 2
"""0x1C32:01 / 0x1C33:01 (ETG.1020): the drive cycles at the distributed clock's SYNC0."""
MODES_OF_OPERATION = (0, MODE_CYCLIC_SYNCHRONOUS_TORQUE)
"""What 0x6060 takes: no mode, or CST (the one mode 0x6502 lists)."""

_INTERNAL_LIMIT_BIT = 1 << 11

_new_input_frame = trusted_builder(InputFrame)
_new_plant_command = trusted_builder(PlantCommand)


@dataclass(frozen=True)
class DriveConfig:
    """How one emulated drive behaves."""

    slave: int
    """Bus position 1 to 6; slave j drives joint j."""
    cycle_s: float = 1e-3
    """Bus cycle T [s]."""
    jitter: JitterModel = field(default_factory=NoJitter)
    """Distribution of the Sync0 offset from k·T."""
    output_lead_s: float = 0.5e-3
    """How long before k·T the master sends cycle k's frame [s]."""
    bus_latency_s: float = 5e-6
    """Frame transit from the master to this slave [s]."""
    watchdog_s: float = 0.1
    """Process-data watchdog: time without a frame before leaving OP [s]."""
    quick_stop_option_code: int = 2
    """Object 0x605A: what quick stop does (2: stop, then Switch on disabled)."""
    standstill_rad_s: float = 0.01
    """Joint speed under which a quick stop counts as completed [rad/s]."""
    seed: int = 0
    """Seed of this drive's random draws (combined with the slave number)."""
    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    """The encoder's noise and latency (:class:`~drive_emulator.encoder.EncoderConfig`);
    ideal by default."""
    profile_number: int = 0
    """The profile ``current_loop`` and ``encoder`` come from, as 0x2000 reports it (the
    index in :data:`contract.profile.PROFILE_NAMES`, 0: ideal; or
    :data:`contract.profile.LAUNCH_PROFILE_NUMBER` for a profile file of the user's)."""
    current_loop: CurrentLoopConfig = field(default_factory=CurrentLoopConfig)
    """The current loop and motor between the torque asked and the joint's (lag, ripple,
    torque-constant error; :mod:`drive_emulator.current_loop`); ideal by default."""
    faults_on_the_wire: bool = False
    """Injected frame loss and latency happen in the transport, not here (the EtherCAT
    segment cuts frames and delays replies on the wire; :attr:`Drive.cycle_faults` tells it
    when): the drive then sees only what comes, or does not."""

    def __post_init__(self) -> None:
        if not isinstance(self.slave, int) or not 1 <= self.slave <= JOINT_COUNT:
            raise ConfigError(f"slave must be 1 to {JOINT_COUNT}, got {self.slave!r}")
        if not (
            0 <= self.profile_number < len(PROFILE_NAMES)
            or self.profile_number == LAUNCH_PROFILE_NUMBER
        ):
            raise ConfigError(
                f"profile number must be 0..{len(PROFILE_NAMES) - 1} or "
                f"{LAUNCH_PROFILE_NUMBER}, got {self.profile_number}"
            )
        if not 1e-4 <= self.cycle_s <= 0.1:
            raise ConfigError(f"cycle must be in [0.1, 100] ms, got {self.cycle_s * 1e3} ms")
        if not 0.0 <= self.output_lead_s <= self.cycle_s:
            raise ConfigError(
                f"the master sends each frame {self.output_lead_s * 1e3:g} ms before its "
                f"Sync0 (the output lead), which must fit in the cycle: a "
                f"{self.cycle_s * 1e3:g} ms cycle is too short (use a cycle of at least "
                f"{self.output_lead_s * 1e3:g} ms)"
            )
        if not 0.0 <= self.bus_latency_s <= 1.0:
            raise ConfigError(f"bus latency must be in [0, 1] s, got {self.bus_latency_s}")
        if not self.cycle_s <= self.watchdog_s <= 60.0:
            raise ConfigError(f"watchdog must be in [T, 60] s, got {self.watchdog_s}")
        if not self.standstill_rad_s > 0:
            raise ConfigError(f"standstill speed must be > 0, got {self.standstill_rad_s}")


@dataclass(frozen=True)
class SyncInput:
    """What the plant told the drive, for the encoder latch at Sync0."""

    position_rad: float
    """True joint position at the state's instant [rad]."""
    velocity_rad_s: float
    """True joint velocity at the state's instant [rad/s]."""
    age_s: float
    """How long before this cycle's k·T the state was taken (0 in lockstep) [s]."""


class Drive:
    """A CST drive: AL and CiA 402 state machines, object dictionary, encoder, Sync0."""

    def __init__(self, config: DriveConfig) -> None:
        self.config = config
        self.joint = JOINTS[config.slave - 1]
        self.application_layer = ApplicationLayer()
        self.power = PowerStateMachine(quick_stop_option_code=config.quick_stop_option_code)
        self._rng = np.random.default_rng(np.random.SeedSequence([config.seed, 0x64, config.slave]))
        self._watchdog_cycles = max(1, round(config.watchdog_s / config.cycle_s))
        self._cycles_without_frame = 0
        self._controlword = 0
        """0x6040 in force: an SDO value until the first RxPDO applied in OP, then each
        applied RxPDO's; cleared on leaving OP."""
        self._target_torque = 0
        """0x6071 in force [per mille], by the same rule."""
        self._was_op = False
        self._requested_mode = 0
        self._mode_display = 0
        self._torque_actual = 0
        self._counts: int | None = None
        self._velocity_counts_s = 0
        self._missed_sync_events = 0
        self._cycles = 0
        self._max_torque = self.joint.max_torque_per_mille
        self._counts_per_rad = self.joint.counts_per_rad
        self._standstill_counts = config.standstill_rad_s * self.joint.counts_per_rad
        """Speed under which a quick stop counts as completed [counts/s]."""
        self._rated_torque_nm = self.joint.rated_torque_nm
        self._gear_ratio = self.joint.gear_ratio
        self.injected = InjectedFaults(config.slave, config.cycle_s, config.seed)
        """Faults injected at run time (:meth:`InjectedFaults.apply`), applied each cycle."""
        self.cycle_faults = NO_FAULTS
        """What the injected faults did to the latest cycle."""
        self.profile_number = config.profile_number
        """Which profile's layers the drive has (:data:`contract.profile.PROFILE_NAMES`)."""
        self._launch_layers = (config.current_loop, config.encoder)
        """The layers it was started with: what :data:`LAUNCH_PROFILE_NUMBER` restores."""
        self._make_layers()
        self.pdo_assigned = {2: True, 3: True}
        """Sync manager → whether its one PDO is assigned (0x1C12:00, 0x1C13:00 = 1)."""
        self.synchronizations_supported: tuple[int, ...] = (SYNCHRONIZATION_DC_SYNC0,)
        """The synchronisation types a master may choose (0x1C32:01): what the drive's
        trigger can do (the rig's master emulates SYNC0; an EtherCAT segment runs free
        too, :mod:`drive_emulator.ethercat.firmware`)."""
        self.synchronization_chosen: int | None = None
        """A master's written choice of 0x1C32:01 / 0x1C33:01 (None: none written)."""
        self.synchronization_source: Callable[[], int] = lambda: SYNCHRONIZATION_DC_SYNC0
        """What the drive's cycle is synchronised to now, as what triggers it says (the
        rig's master: its SYNC0 instants; a segment: its ESC's SYNC0 activation)."""
        self.od = self._build_dictionary()

    def _make_layers(self) -> None:
        config = self.config
        # Its own stream, made only for a noisy encoder: the ideal drive's draws stay as
        # they were.
        self._encoder_rng = (
            np.random.default_rng(np.random.SeedSequence([config.seed, 0x65, config.slave]))
            if config.encoder.noise_counts
            else None
        )
        self.current_loop = CurrentLoop(
            config.current_loop, config.cycle_s, self.joint.rated_torque_nm
        )
        """Turns the torque asked into the joint's (:mod:`drive_emulator.current_loop`)."""

    # ------------------------------------------------------------- cyclic exchange

    def cycle(
        self, cycle: int, output: RxPdo | None, sync: SyncInput
    ) -> tuple[InputFrame, PlantCommand]:
        """Run Sync0 of cycle ``cycle``; ``output`` is None when the frame never came."""
        return self.cycle_at(cycle, output, sync.position_rad, sync.velocity_rad_s, sync.age_s)

    def cycle_at(
        self,
        cycle: int,
        output: RxPdo | None,
        position_rad: float,
        velocity_rad_s: float,
        age_s: float,
    ) -> tuple[InputFrame, PlantCommand]:
        """:meth:`cycle` with the plant's state as numbers: the joint's position [rad] and
        velocity [rad/s] at the state's instant, ``age_s`` before this cycle's k·T [s].

        The cycle path of every drive host: the messages it returns are built from the
        drive's own values, in range by construction (clamped where they are computed),
        so their checks are not run again (:func:`contract.wire.trusted`)."""
        config = self.config
        self._cycles += 1
        offset_s = config.jitter.draw(self._rng, cycle)
        faults = self.injected.next_cycle(cycle)
        if faults.sync0_offset_s is not None:
            offset_s = faults.sync0_offset_s
        self.cycle_faults = faults
        if faults.frame_lost and not config.faults_on_the_wire:
            output = None
        al = self.application_layer
        al_state = al.state
        if output is not None:
            self._cycles_without_frame = 0
            # Only a frame the sync managers exchange (SAFE-OP, OP) validates the outputs.
            if al_state is AlState.OP or al_state is AlState.SAFE_OP:
                al.outputs_valid = True
        else:
            self._cycles_without_frame += 1
            if self._cycles_without_frame >= self._watchdog_cycles:
                self.communication_lost()
                al_state = al.state
        in_op = al_state is AlState.OP
        if self._was_op and not in_op:
            self._leave_op()
        self._was_op = in_op

        if al_state is AlState.OP:
            latency_s = config.bus_latency_s
            if not config.faults_on_the_wire:
                latency_s += faults.added_latency_s
            if output is not None and -config.output_lead_s + latency_s <= offset_s:
                self._controlword = output.controlword
                self._target_torque = output.target_torque_per_mille
                self._requested_mode = output.mode_of_operation
            else:
                self._missed_sync_events = (self._missed_sync_events + 1) & 0xFFFF
        # Outside OP the outputs are not applied: what is in force is an SDO value, no
        # command unless a master wrote one (nothing survives leaving OP).
        controlword = self._controlword

        sampled_s = age_s + offset_s - config.encoder.latency_s
        counts = position_counts(
            latch_position(position_rad, velocity_rad_s, sampled_s), self._counts_per_rad
        )
        if self._encoder_rng is not None:
            noise = round(float(self._encoder_rng.normal(0.0, config.encoder.noise_counts)))
            counts = max(INT32_MIN, min(INT32_MAX, counts + noise))
        if faults is not NO_FAULTS:
            if faults.encoder_step_counts > 1:
                counts = (counts // faults.encoder_step_counts) * faults.encoder_step_counts
            if faults.encoder_noise_counts:
                counts = max(INT32_MIN, min(INT32_MAX, counts + faults.encoder_noise_counts))
            if faults.fault_code is not None:
                self.power.raise_fault(faults.fault_code)
        if self._counts is not None:
            self._velocity_counts_s = velocity_counts_per_s(self._counts, counts, config.cycle_s)
        self._counts = counts
        power = self.power
        power.step(controlword, standstill=abs(self._velocity_counts_s) < self._standstill_counts)

        if self._requested_mode == MODE_CYCLIC_SYNCHRONOUS_TORQUE:
            self._mode_display = self._requested_mode
        limited = False
        driving = power.torque_enabled and self._mode_display == MODE_CYCLIC_SYNCHRONOUS_TORQUE
        if driving:
            torque = self._target_torque
            maximum = self._max_torque
            if faults.torque_limit_per_mille is not None:
                maximum = min(maximum, faults.torque_limit_per_mille)
            limited = abs(torque) > maximum
            self._torque_actual = max(-maximum, min(maximum, torque))
        else:
            self._torque_actual = 0
        statusword = power.statusword | (_INTERNAL_LIMIT_BIT if limited else 0)

        offset_ns = _ns(offset_s)
        inputs = _new_input_frame(
            cycle,
            config.slave,
            al.al_status_register,
            al.status_code,
            statusword,
            self._mode_display,
            counts,
            self._velocity_counts_s,
            self._torque_actual,
            power.error_code,
            al.working_counter_increment if output is not None else 0,
            self._missed_sync_events,
            offset_ns,
        )
        command = _new_plant_command(
            cycle,
            config.slave,
            # No torque without CST: the brake holds the joint then, too.
            not driving,
            offset_ns,
            self.current_loop.torque(
                self._torque_actual * self._rated_torque_nm / 1000.0,
                self._gear_ratio * position_rad,  # the motor's true angle
                driving,
            ),
        )
        return inputs, command

    def _leave_op(self) -> None:
        """Out of OP: no command survives it, by PDO or SDO."""
        self._was_op = False
        self._controlword = 0
        self._target_torque = 0

    def communication_lost(self) -> None:
        """The watchdog expired or the master vanished: leave OP, torque off, brake on."""
        if self.application_layer.state == AlState.OP:
            self.application_layer.watchdog_expired()
        self.application_layer.outputs_valid = False
        if self.power.state in (
            PowerState.OPERATION_ENABLED,
            PowerState.QUICK_STOP_ACTIVE,
            PowerState.SWITCHED_ON,
        ):
            self.power.raise_fault(WATCHDOG_ERROR_CODE)

    # -------------------------------------------------------------------- mailbox

    def mailbox(self, request: MailboxRequest) -> MailboxResponse:
        """Answer an SDO or application-layer request; never raises on bad content."""
        al = self.application_layer
        if request.service in (MailboxService.AL_CONTROL, MailboxService.AL_STATUS):
            if request.service is MailboxService.AL_CONTROL:
                al.request(request.index, acknowledge_error=bool(request.subindex & 1))
            return MailboxResponse(
                request.service,
                al.al_status_register,
                request.subindex,
                al.status_code,
                b"",
                request.cycle,
            )
        if not al.sdo_available:
            abort, data = SdoAbort.DEVICE_STATE, b""
        elif request.service is MailboxService.SDO_UPLOAD:
            abort, data = self.od.upload(request.index, request.subindex)
        else:
            abort, data = self.od.download(request.index, request.subindex, request.data), b""
        return MailboxResponse(
            request.service, request.index, request.subindex, int(abort), data, request.cycle
        )

    # ---------------------------------------------------------- object dictionary

    def _build_dictionary(self) -> ObjectDictionary:
        od = ObjectDictionary()
        joint = self.joint
        u8, u16, u32 = DataType.UNSIGNED8, DataType.UNSIGNED16, DataType.UNSIGNED32
        i8, i16, i32 = DataType.INTEGER8, DataType.INTEGER16, DataType.INTEGER32
        text = DataType.VISIBLE_STRING
        od.constant(0x1000, 0, "Device type", u32, DEVICE_TYPE)
        od.add_live(0x1001, 0, "Error register", u8, lambda: 1 if self.power.error_code else 0)
        od.constant(0x1008, 0, "Device name", text, DEVICE_NAME)
        od.constant(0x1009, 0, "Hardware version", text, "1")
        od.constant(0x100A, 0, "Software version", text, "1")
        od.constant(0x1018, 0, "Identity: highest subindex", u8, 4)
        od.constant(0x1018, 1, "Vendor ID", u32, VENDOR_ID)
        od.constant(0x1018, 2, "Product code", u32, PRODUCT_CODE)
        od.constant(0x1018, 3, "Revision number", u32, REVISION)
        od.constant(0x1018, 4, "Serial number", u32, self.config.slave)
        for pdo in (RECEIVE_PDO, TRANSMIT_PDO):
            self._add_pdo(od, pdo)
        od.constant(0x1C00, 0, "Sync manager types: highest subindex", u8, 4)
        for number, kind in enumerate(SYNC_MANAGER_TYPES, start=1):
            od.constant(0x1C00, number, f"SM{number - 1} type", u8, kind)
        for index, direction in ((0x1C32, "Output"), (0x1C33, "Input")):
            od.constant(index, 0, f"{direction} sync manager parameter: highest subindex", u8, 0x20)
            od.add_writable(
                index,
                1,
                "Sync type (0 free run, 2 DC SYNC0)",
                u16,
                get=lambda: self.synchronization_source(),
                set=self._choose_synchronization,
            )
            od.constant(index, 2, "Cycle time [ns]", u32, round(self.config.cycle_s * 1e9))
            od.add_live(index, 4, "Sync modes supported", u16, self._synchronizations_word)
            od.add_live(
                index,
                0x0B,
                "SM event missed counter",
                u16,
                lambda: self._missed_sync_events,
            )
            od.add_live(index, 0x20, "Sync error", DataType.BOOLEAN, lambda: 0)
        od.add_live(0x603F, 0, "Error code", u16, lambda: self.power.error_code)
        # 0x6040, 0x6060 and 0x6071 are read-write (CiA 402) and mapped in the RxPDO: an
        # SDO value is in force until the first RxPDO applied in OP, and again outside OP.
        od.add_writable(
            0x6040,
            0,
            "Controlword",
            u16,
            get=lambda: self._controlword,
            set=lambda value: self._write_in_force("_controlword", value),
        )
        od.add_live(0x6041, 0, "Statusword", u16, lambda: self.power.statusword)
        od.constant(0x605A, 0, "Quick stop option code", i16, self.config.quick_stop_option_code)
        od.add_writable(
            0x6060,
            0,
            "Modes of operation",
            i8,
            get=lambda: self._requested_mode,
            set=self._write_mode,
        )
        od.add_live(0x6061, 0, "Modes of operation display", i8, lambda: self._mode_display)
        od.add_live(0x6064, 0, "Position actual value [counts]", i32, lambda: self._counts or 0)
        od.add_live(
            0x606C, 0, "Velocity actual value [counts/s]", i32, lambda: self._velocity_counts_s
        )
        od.add_writable(
            0x6071,
            0,
            "Target torque [per mille]",
            i16,
            get=lambda: self._target_torque,
            set=lambda value: self._write_in_force("_target_torque", value),
        )
        od.add_writable(
            0x6072,
            0,
            "Max torque [per mille]",
            u16,
            get=lambda: self._max_torque,
            set=self._set_max_torque,
            maximum=joint.max_torque_per_mille,
        )
        od.constant(
            0x6076, 0, "Motor rated torque [mN·m]", u32, round(joint.motor_rated_torque_nm * 1000)
        )
        od.add_live(0x6077, 0, "Torque actual value [per mille]", i16, lambda: self._torque_actual)
        od.constant(0x608F, 0, "Position encoder resolution: highest subindex", u8, 2)
        od.constant(0x608F, 1, "Encoder increments", u32, ENCODER_COUNTS_PER_MOTOR_REV)
        od.constant(0x608F, 2, "Motor revolutions", u32, 1)
        motor_revolutions, shaft_revolutions = _gear_fraction(joint.gear_ratio)
        od.constant(0x6091, 0, "Gear ratio: highest subindex", u8, 2)
        od.constant(0x6091, 1, "Gear ratio: motor revolutions", u32, motor_revolutions)
        od.constant(0x6091, 2, "Gear ratio: shaft revolutions", u32, shaft_revolutions)
        od.constant(0x6502, 0, "Supported drive modes (bit 9: CST)", u32, 1 << 9)
        od.add_writable(
            PROFILE_OBJECT,
            0,
            # SDO information carries 40 characters of a name: the numbers are in 0x2000's
            # docs (contract.profile.PROFILE_NAMES, LAUNCH_PROFILE_NUMBER).
            f"Emulation profile ({LAUNCH_PROFILE_NUMBER}: as started)",
            u8,
            get=lambda: self.profile_number,
            set=self._set_profile,
            maximum=LAUNCH_PROFILE_NUMBER,
        )
        return od

    def _add_pdo(self, od: ObjectDictionary, pdo: Pdo) -> None:
        """The PDO's mapping object (fixed) and its sync manager's assignment object,
        which a master may clear and set again in PRE-OP (to the one PDO there is)."""
        u8, u16, u32 = DataType.UNSIGNED8, DataType.UNSIGNED16, DataType.UNSIGNED32
        od.constant(pdo.index, 0, f"{pdo.name}: entries", u8, len(pdo.entries))
        for number, entry in enumerate(pdo.entries, start=1):
            od.constant(pdo.index, number, f"{pdo.name}: {entry.name}", u32, entry.mapping_value)
        sync_manager = pdo.sync_manager
        assignment = SYNC_MANAGER_ASSIGNMENT[sync_manager]

        def assign(count: int) -> SdoAbort:
            if self.application_layer.state is not AlState.PRE_OP:
                return SdoAbort.DEVICE_STATE
            self.pdo_assigned[sync_manager] = bool(count)
            return SdoAbort.OK

        def keep(_index: int) -> SdoAbort:
            if self.application_layer.state is not AlState.PRE_OP:
                return SdoAbort.DEVICE_STATE
            return SdoAbort.OK

        od.add_writable(
            assignment,
            0,
            f"SM{sync_manager} PDO assignment: count",
            u8,
            get=lambda: int(self.pdo_assigned[sync_manager]),
            set=assign,
            maximum=1,
        )
        od.add_writable(
            assignment,
            1,
            f"SM{sync_manager} PDO assignment: PDO 1",
            u16,
            get=lambda: pdo.index,
            set=keep,
            minimum=pdo.index,
            maximum=pdo.index,
        )

    def _write_in_force(self, attribute: str, value: int) -> SdoAbort:
        """An SDO write of an RxPDO object: in force now (in OP, until the next RxPDO)."""
        setattr(self, attribute, value)
        return SdoAbort.OK

    def _write_mode(self, value: int) -> SdoAbort:
        if value not in MODES_OF_OPERATION:
            return SdoAbort.VALUE_RANGE
        self._requested_mode = value
        return SdoAbort.OK

    def _synchronizations_word(self) -> int:
        """0x1C32:04 / 0x1C33:04 (ETG.1020): bit 0 free run, bits 2–3 = 01 DC SYNC0."""
        supported = self.synchronizations_supported
        free_run = SYNCHRONIZATION_FREE_RUN in supported
        return int(free_run) | (int(SYNCHRONIZATION_DC_SYNC0 in supported) << 2)

    def _choose_synchronization(self, value: int) -> SdoAbort:
        """0x1C32:01 / 0x1C33:01 written: in PRE-OP, a type the drive supports."""
        if self.application_layer.state is not AlState.PRE_OP:
            return SdoAbort.DEVICE_STATE
        if value not in self.synchronizations_supported:
            return SdoAbort.VALUE_RANGE
        self.synchronization_chosen = value
        return SdoAbort.OK

    def _set_max_torque(self, value: int) -> SdoAbort:
        self._max_torque = value
        return SdoAbort.OK

    def _set_profile(self, number: int) -> SdoAbort:
        """0x2000: take another profile's current loop and encoder (not in motion)."""
        if self.power.state is PowerState.OPERATION_ENABLED:
            return SdoAbort.DEVICE_STATE
        if not (number < len(PROFILE_NAMES) or number == LAUNCH_PROFILE_NUMBER):
            return SdoAbort.VALUE_RANGE
        self.set_layers(number)
        return SdoAbort.OK

    def set_layers(self, profile_number: int) -> None:
        """The current loop and encoder of profile ``PROFILE_NAMES[profile_number]`` (or
        those the drive was started with, :data:`LAUNCH_PROFILE_NUMBER`), from a fresh
        state (:mod:`drive_emulator.layers`)."""
        if profile_number == LAUNCH_PROFILE_NUMBER:
            current_loop, encoder = self._launch_layers
        else:
            profile = profile_named(PROFILE_NAMES[profile_number])
            current_loop = current_loop_for(profile, self.config.slave)
            encoder = encoder_for(profile)
        self.config = replace(self.config, current_loop=current_loop, encoder=encoder)
        self.profile_number = profile_number
        self._make_layers()


def _gear_fraction(ratio: float) -> tuple[int, int]:
    """Gear ratio as motor : shaft revolutions in whole numbers (72.857 → 72857 : 1000)."""
    for shaft in (1, 10, 100, 1000, 10000):
        motor = ratio * shaft
        if math.isclose(motor, round(motor), abs_tol=1e-9):
            return round(motor), shaft
    return round(ratio * 10000), 10000


def _ns(seconds: float) -> int:
    return max(-(1 << 31), min((1 << 31) - 1, round(seconds * 1e9)))
