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

The sequence's arithmetic runs compiled, for every drive a host has in one call
(:mod:`drive_emulator.sync0`), over the drives' state rows
(:mod:`drive_emulator.drive_state`); :func:`sync0` here draws the random numbers and
asks the injected faults first, and :func:`messages` or :func:`bodies` take the replies.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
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
from drive_emulator import drive_state as layout
from drive_emulator import sync0 as compiled
from drive_emulator.application_layer import ApplicationLayer
from drive_emulator.current_loop import CurrentLoop, CurrentLoopConfig
from drive_emulator.drive_state import StateRows
from drive_emulator.encoder import EncoderConfig
from drive_emulator.fault_injection import NO_FAULTS, CycleFaults, InjectedFaults
from drive_emulator.layers import current_loop_for, encoder_for
from drive_emulator.object_dictionary import DataType, ObjectDictionary, SdoAbort
from drive_emulator.pdo_mapping import RECEIVE_PDO, SYNC_MANAGER_ASSIGNMENT, TRANSMIT_PDO, Pdo
from drive_emulator.power_state_machine import (
    COMMAND_TABLE,
    EVENT_TABLE,
    STATUSWORD_TABLE,
    PowerStateMachine,
)

MODE_CYCLIC_SYNCHRONOUS_TORQUE = compiled.MODE_CYCLIC_SYNCHRONOUS_TORQUE
"""Modes of operation value of CST (0x6060)."""

WATCHDOG_ERROR_CODE = compiled.WATCHDOG_ERROR_CODE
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
        self.rows = StateRows()
        """Where the drive's cyclic state lives (:mod:`drive_emulator.drive_state`)."""
        self.application_layer = ApplicationLayer(self.rows)
        self.power = PowerStateMachine(
            quick_stop_option_code=config.quick_stop_option_code, rows=self.rows
        )
        self._rng = np.random.default_rng(np.random.SeedSequence([config.seed, 0x64, config.slave]))
        rows = self.rows
        rows.set(layout.WATCHDOG_CYCLES, max(1, round(config.watchdog_s / config.cycle_s)))
        rows.set(layout.SLAVE, config.slave)
        rows.set(layout.FAULTS_ON_THE_WIRE, int(config.faults_on_the_wire))
        # 0x6040 and 0x6071 in force: an SDO value until the first RxPDO applied in OP,
        # then each applied RxPDO's; cleared on leaving OP (all fields start at 0).
        rows.set(layout.MAX_TORQUE, self.joint.max_torque_per_mille)
        rows.set_float(layout.COUNTS_PER_RAD, self.joint.counts_per_rad)
        rows.set_float(
            layout.STANDSTILL_COUNTS_S, config.standstill_rad_s * self.joint.counts_per_rad
        )
        rows.set_float(layout.RATED_TORQUE_NM, self.joint.rated_torque_nm)
        rows.set_float(layout.GEAR_RATIO, self.joint.gear_ratio)
        rows.set_float(layout.CYCLE_S, config.cycle_s)
        rows.set_float(layout.BUS_LATENCY_S, config.bus_latency_s)
        rows.set_float(layout.OUTPUT_LEAD_S, config.output_lead_s)
        self.injected = InjectedFaults(config.slave, config.cycle_s, config.seed)
        """Faults injected at run time (:meth:`InjectedFaults.apply`), applied each cycle."""
        self.cycle_faults = NO_FAULTS
        """What the injected faults did to the latest cycle."""
        self._buffers: Sync0Buffers | None = None
        """The arrays of :meth:`cycle_at`'s Sync0 (made at its first call)."""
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
        self.rows.set_float(layout.ENCODER_LATENCY_S, config.encoder.latency_s)
        self.current_loop = CurrentLoop(
            config.current_loop, config.cycle_s, self.joint.rated_torque_nm, self.rows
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
        velocity [rad/s] at the state's instant, ``age_s`` before this cycle's k·T [s]."""
        rows = self.rows
        if self._buffers is None:
            self._buffers = Sync0Buffers(1)
        sync0(
            (self,),
            rows.integers,
            rows.floats,
            rows.selection,
            self._buffers,
            cycle,
            (output,),
            (position_rad,),
            (velocity_rad_s,),
            (age_s,),
        )
        inputs, commands = messages(self._buffers, cycle)
        return inputs[0], commands[0]

    def communication_lost(self) -> None:
        """The watchdog expired or the master vanished: leave OP, torque off, brake on."""
        compiled.communication_lost(self.rows.integers, self.rows.index, EVENT_TABLE)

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
                lambda: self.rows.get(layout.MISSED_SYNC_EVENTS),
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
            get=lambda: self.rows.get(layout.CONTROLWORD),
            set=lambda value: self._write_in_force(layout.CONTROLWORD, value),
        )
        od.add_live(0x6041, 0, "Statusword", u16, lambda: self.power.statusword)
        od.constant(0x605A, 0, "Quick stop option code", i16, self.config.quick_stop_option_code)
        od.add_writable(
            0x6060,
            0,
            "Modes of operation",
            i8,
            get=lambda: self.rows.get(layout.REQUESTED_MODE),
            set=self._write_mode,
        )
        od.add_live(
            0x6061, 0, "Modes of operation display", i8, lambda: self.rows.get(layout.MODE_DISPLAY)
        )
        od.add_live(0x6064, 0, "Position actual value [counts]", i32, self._position_actual)
        od.add_live(
            0x606C,
            0,
            "Velocity actual value [counts/s]",
            i32,
            lambda: self.rows.get(layout.VELOCITY),
        )
        od.add_writable(
            0x6071,
            0,
            "Target torque [per mille]",
            i16,
            get=lambda: self.rows.get(layout.TARGET_TORQUE),
            set=lambda value: self._write_in_force(layout.TARGET_TORQUE, value),
        )
        od.add_writable(
            0x6072,
            0,
            "Max torque [per mille]",
            u16,
            get=lambda: self.rows.get(layout.MAX_TORQUE),
            set=self._set_max_torque,
            maximum=joint.max_torque_per_mille,
        )
        od.constant(
            0x6076, 0, "Motor rated torque [mN·m]", u32, round(joint.motor_rated_torque_nm * 1000)
        )
        od.add_live(
            0x6077,
            0,
            "Torque actual value [per mille]",
            i16,
            lambda: self.rows.get(layout.TORQUE_ACTUAL),
        )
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

    def _write_in_force(self, field: int, value: int) -> SdoAbort:
        """An SDO write of an RxPDO object: in force now (in OP, until the next RxPDO)."""
        self.rows.set(field, value)
        return SdoAbort.OK

    def _position_actual(self) -> int:
        """0x6064: the latched position [counts] (0 before the first Sync0)."""
        return self.rows.get(layout.COUNTS) if self.rows.get(layout.HAS_COUNTS) else 0

    def _write_mode(self, value: int) -> SdoAbort:
        if value not in MODES_OF_OPERATION:
            return SdoAbort.VALUE_RANGE
        self.rows.set(layout.REQUESTED_MODE, value)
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
        self.rows.set(layout.MAX_TORQUE, value)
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


class Sync0Buffers:
    """The arrays one caller's :func:`sync0` fills and reads for ``count`` drives, made
    once (a cycle's allocations would cost a tenth of its Sync0)."""

    def __init__(self, count: int) -> None:
        self.offsets_s = np.zeros(count)
        """The jitter models' Sync0 offsets [s]."""
        self.encoder_noise = np.zeros(count, dtype=np.int64)
        """The noisy encoders' draws [counts]."""
        self.fault_integers = np.zeros((count, compiled.FAULT_INTEGER_COUNT), dtype=np.int64)
        """The injected faults of the cycle (``FAULT_*``; all 0: none)."""
        self.fault_floats = np.zeros((count, compiled.FAULT_FLOAT_COUNT))
        self.faulted = False
        """Whether a fault row may be set (cleared before the next cycle)."""
        self.inputs, self.commands, self.torques_nm = compiled.empty_outputs(count)
        """What the compiled Sync0 writes: the TxPDOs' and commands' fields, the torques."""


_NO_OUTPUT = (0, 0, 0, 0)


def sync0(
    drives: Sequence[Drive],
    integers: np.ndarray,
    floats: np.ndarray,
    rows: np.ndarray,
    buffers: Sync0Buffers,
    cycle: int,
    outputs: Sequence[RxPdo | None],
    positions_rad: Sequence[float],
    velocities_rad_s: Sequence[float],
    ages_s: Sequence[float],
) -> None:
    """Run Sync0 of ``cycle`` on ``drives``, whose state is row ``rows[k]`` of
    ``integers`` and ``floats``: drive k's output (None: its frame never came), its
    joint's position [rad] and velocity [rad/s] ``ages_s[k]`` before k·T [s]. Their
    TxPDOs and plant commands are in ``buffers`` then (:func:`messages`, :func:`bodies`).

    The random draws and the injected faults' bookkeeping here, every drive's Sync0 in
    one compiled call (:func:`drive_emulator.sync0.drives_sync0`)."""
    if buffers.faulted:
        buffers.fault_integers[:] = 0
        buffers.fault_floats[:] = 0.0
        buffers.faulted = False
    offsets, noise = buffers.offsets_s, buffers.encoder_noise
    for k, drive in enumerate(drives):
        config = drive.config
        # Drawn every cycle, so the random stream is the same whatever else happens.
        if type(config.jitter) is not NoJitter:
            offsets[k] = config.jitter.draw(drive._rng, cycle)
        if drive._encoder_rng is not None:
            noise[k] = round(float(drive._encoder_rng.normal(0.0, config.encoder.noise_counts)))
        injected = drive.injected
        faults = injected.next_cycle(cycle) if injected.active else NO_FAULTS
        drive.cycle_faults = faults
        if faults is not NO_FAULTS:
            _put_faults(faults, buffers.fault_integers[k], buffers.fault_floats[k])
            buffers.faulted = True
    received = np.array(
        [
            _NO_OUTPUT
            if output is None
            else (output.controlword, output.target_torque_per_mille, output.mode_of_operation, 1)
            for output in outputs
        ],
        dtype=np.int64,
    )
    compiled.drives_sync0(
        integers,
        floats,
        rows,
        cycle,
        received,
        np.array(positions_rad, dtype=float),
        np.array(velocities_rad_s, dtype=float),
        np.array(ages_s, dtype=float),
        offsets,
        noise,
        buffers.fault_integers,
        buffers.fault_floats,
        COMMAND_TABLE,
        EVENT_TABLE,
        STATUSWORD_TABLE,
        buffers.inputs,
        buffers.commands,
        buffers.torques_nm,
    )


def bodies(buffers: Sync0Buffers) -> tuple[list[list[int]], list[tuple]]:
    """The last :func:`sync0`'s TxPDOs and plant commands as message bodies (every field
    but the cycle, in order): what :func:`contract.wire.pack_input_batch` and its kin
    send, in range by construction (clamped where they are computed)."""
    commands = [
        (slave, brake, offset_ns, torque)
        for (slave, brake, offset_ns), torque in zip(
            buffers.commands.tolist(), buffers.torques_nm.tolist(), strict=True
        )
    ]
    return buffers.inputs.tolist(), commands


def messages(buffers: Sync0Buffers, cycle: int) -> tuple[list[InputFrame], list[PlantCommand]]:
    """The last :func:`sync0`'s TxPDOs and plant commands, built from the drives' own
    values without their checks (:func:`contract.wire.trusted`)."""
    inputs, commands = bodies(buffers)
    return (
        [_new_input_frame(cycle, *body) for body in inputs],
        [
            _new_plant_command(cycle, slave, brake == 1, offset_ns, torque)
            for slave, brake, offset_ns, torque in commands
        ],
    )


def _put_faults(faults: CycleFaults, integers: np.ndarray, floats: np.ndarray) -> None:
    """One drive's faults of a cycle as :func:`drive_emulator.sync0.drives_sync0` takes them."""
    integers[compiled.FAULT_ACTIVE] = 1
    integers[compiled.FAULT_FRAME_LOST] = faults.frame_lost
    integers[compiled.FAULT_ENCODER_NOISE] = faults.encoder_noise_counts
    limit = faults.torque_limit_per_mille
    integers[compiled.FAULT_TORQUE_LIMIT] = -1 if limit is None else limit
    integers[compiled.FAULT_CODE] = 0 if faults.fault_code is None else faults.fault_code
    integers[compiled.FAULT_ENCODER_STEP] = faults.encoder_step_counts
    integers[compiled.FAULT_HAS_OFFSET] = faults.sync0_offset_s is not None
    if faults.sync0_offset_s is not None:
        floats[compiled.FAULT_OFFSET_S] = faults.sync0_offset_s
    floats[compiled.FAULT_ADDED_LATENCY_S] = faults.added_latency_s


def _gear_fraction(ratio: float) -> tuple[int, int]:
    """Gear ratio as motor : shaft revolutions in whole numbers (72.857 → 72857 : 1000)."""
    for shaft in (1, 10, 100, 1000, 10000):
        motor = ratio * shaft
        if math.isclose(motor, round(motor), abs_tol=1e-9):
            return round(motor), shaft
    return round(ratio * 10000), 10000
