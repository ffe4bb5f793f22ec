"""The EtherCAT master's bus cycle, with the motion controller inside it.

Cycle k: wait for the cycle's start (realtime) → take the slaves' replies to frame
k−1 → count the working counter → step the phase (bring-up, run, stop) → compute the
set-points → send frame k. Mailbox requests (application-layer changes) happen only
between taking the replies and sending the next frame, when no frame is in flight, so
a lockstep run is the same every time.

The same code runs over zenoh (:class:`~controller.master.zenoh_bus.ZenohBus`) and
in-process (:class:`~hil.local_rig.LocalBus`).
"""

from __future__ import annotations

import contextlib
import itertools
import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from contract import __version__
from contract.cia402 import (
    CONTROLWORD_QUICK_STOP,
    CONTROLWORD_SHUTDOWN,
    InvalidStatuswordError,
    PowerState,
    next_enabling_controlword,
    power_state_from_statusword,
    reports_operation_enabled,
)
from contract.cycle_record import CycleRecord
from contract.errors import ConfigError, HilError
from contract.ethercat import (
    AL_STATE_MASK,
    LRW_WORKING_COUNTER_READ,
    LRW_WORKING_COUNTER_WRITE,
    AlState,
)
from contract.fault_timeline import FaultTimeline, TimedFault
from contract.following_error import DEFAULT_WINDOW, OFF, FollowingErrorWindow
from contract.pacing import Pacing
from contract.profile import PROFILE_NAMES, PROFILE_OBJECT
from contract.stop_signal import StopSignal
from contract.wire import (
    InputFrame,
    MasterPhase,
    OutputFrame,
    RxPdo,
    SlaveStatus,
    SlaveTelemetry,
    Telemetry,
    trusted_builder,
)
from controller.laws.law import ControlInput, ControlLaw, Reference
from controller.master.bringup import (
    configure_slave,
    read_slave_state,
    request_state,
    write_object,
)
from controller.master.bus import Bus
from controller.master.following_error_supervisor import FollowingErrorSupervisor
from controller.master.pacer import LockstepPacer, RealtimePacer
from controller.master.recent_values import RecentValues
from controller.master.run_trace import RunTrace
from controller.master.scaling import (
    BusScaling,
    SlaveScaling,
    positions_rad,
    torques_nm,
    torques_per_mille,
)
from controller.model.dynamics_model import DynamicsModel
from controller.references.trajectory import (
    TRAJECTORIES,
    HoldPose,
    PointToPoint,
    Trajectory,
    move_duration,
)

MODE_CST = 10
"""Modes of operation: cyclic synchronous torque."""

_new_rx_pdo = trusted_builder(RxPdo)
_new_output_frame = trusted_builder(OutputFrame)

SLAVE_WORKING_COUNTER = LRW_WORKING_COUNTER_READ + LRW_WORKING_COUNTER_WRITE
"""What each slave in SAFE-OP or OP adds to the cyclic LRW's working counter."""

STANDSTILL_RAD_PER_CYCLE = 2e-6
"""An encoder that moved at most this in a cycle stands still [rad] (2 to 3 counts)."""

STANDSTILL_CYCLES = 50
"""Cycles of standstill after a stop before the master leaves OP."""

APPROACH_TOLERANCE_RAD = 0.02
"""A run starting farther than this from its reference first moves there smoothly."""


@dataclass(frozen=True)
class MasterConfig:
    """How the master runs a bus and a run."""

    slave_count: int = 6
    """Slaves expected on the bus."""
    cycle_s: float = 1e-3
    """Bus cycle T [s]."""
    pacing: Pacing = Pacing.LOCKSTEP
    """Virtual or wall-clock time."""
    seed: int = 0
    """Seed of the run (recorded; the master itself draws nothing)."""
    trajectory: str = "joint_test"
    """Name of the reference trajectory: one of
    :data:`controller.references.trajectory.TRAJECTORIES`, or the name of the trajectory
    object handed to :class:`Master`."""
    duration_s: float | None = 10.0
    """Length of the run along the trajectory [s]; None runs a trajectory object to its
    own end, or until stopped."""
    safe_op_cycles: int = 10
    """Cycles of complete SAFE-OP exchange before requesting OP."""
    enable_timeout_cycles: int = 3000
    """Cycles allowed for OP and Operation enabled on every slave."""
    stop_timeout_cycles: int = 2000
    """Cycles allowed for the drives to report disabled at the end."""
    telemetry_every: int = 10
    """Publish telemetry every this many cycles (decimation for display)."""
    max_consecutive_failures: int = 10
    """Cycles in a row with a short working counter before a safety stop."""
    mailbox_timeout_s: float = 2.0
    """Timeout of one mailbox exchange [s]."""
    paced: bool = False
    """Lockstep only: never run ahead of the wall clock (cycle k no earlier than k·T
    after the first), so that bus time advances at the clock's speed when the rig keeps
    up; the bits are those of an unpaced run (:class:`LockstepPacer`)."""
    following_error: FollowingErrorWindow | None = DEFAULT_WINDOW
    """Each joint's following-error window and time-out, supervised from the approach to
    the end of the run (:mod:`contract.following_error`); None: not supervised."""

    def __post_init__(self) -> None:
        if not 1 <= self.slave_count <= 255:
            raise ConfigError(f"slave count must be 1..255, got {self.slave_count}")
        if not 1e-4 <= self.cycle_s <= 0.1:
            raise ConfigError(f"cycle must be in [0.1, 100] ms, got {self.cycle_s * 1e3} ms")
        if self.duration_s is not None and not 0 < self.duration_s <= 86400:
            raise ConfigError(f"duration must be in (0, 86400] s, got {self.duration_s}")
        if self.paced and self.pacing is not Pacing.LOCKSTEP:
            raise ConfigError("pacing to the wall clock is for lockstep; realtime keeps it anyway")
        for name in (
            "safe_op_cycles",
            "enable_timeout_cycles",
            "stop_timeout_cycles",
            "telemetry_every",
            "max_consecutive_failures",
        ):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be ≥ 1, got {getattr(self, name)}")


@dataclass
class BusStatistics:
    """Counters of the cyclic exchange."""

    cycles: int = 0
    """Cycles exchanged so far (all phases)."""
    wkc_errors: int = 0
    """Cycles whose working counter was short."""
    missed_cycles: int = 0
    """Cycles in which some slave's reply was missing or late, or the master overran."""
    consecutive_failures: int = 0
    """Short working counters in a row, now."""
    slave_wkc_errors: list[int] = field(default_factory=list)
    """Per slave (slave 1 first), cycles whose reply was missing or did not add its
    share to the working counter."""
    execution_ns: RecentValues = field(default_factory=RecentValues)
    """Master execution time per cycle [ns], the latest cycles'."""
    lateness_ns: RecentValues = field(default_factory=RecentValues)
    """Master wake-up lateness per cycle [ns], the latest cycles'."""


def _percentiles_us(values: RecentValues) -> dict[str, float]:
    """p50, p99, p99.9 and max [µs] of the latest values [ns]."""
    if not len(values):
        return {"p50": 0.0, "p99": 0.0, "p99.9": 0.0, "max": 0.0}
    array = values.values().astype(float) / 1e3
    return {
        "p50": float(np.percentile(array, 50)),
        "p99": float(np.percentile(array, 99)),
        "p99.9": float(np.percentile(array, 99.9)),
        "max": float(array.max()),
    }


def _cycles(count: int) -> str:
    return f"{count} cycle" if count == 1 else f"{count} cycles"


def _describe(law: ControlLaw) -> dict:
    """The law's own account of its configuration (gains, preset), if it gives one."""
    describe = getattr(law, "describe", None)
    return describe() if describe else {}


class Master:
    """Runs one bus from bring-up to disabled drives; :meth:`run` returns the result."""

    def __init__(
        self,
        bus: Bus,
        law: ControlLaw,
        model: DynamicsModel,
        config: MasterConfig,
        stop: StopSignal | None = None,
        scheduling: str = "default",
        trajectory: Trajectory | None = None,
        first_cycle: int = 0,
        faults: Sequence[TimedFault] = (),
        profile: str | None = None,
    ) -> None:
        """``first_cycle`` numbers the run's first frame: a master serving several runs
        goes on counting where the previous run ended, as a real master's cycle counter
        and DC time do, so that the slaves and the plant never see time go back.
        ``faults``: the run's fault timeline (:mod:`contract.fault_timeline`), injected as the
        tracked run time reaches each. ``profile``: switch the drives and the plant to it
        at bring-up (:mod:`contract.profile`; None: leave them as they are)."""
        if first_cycle < 0:
            raise ConfigError(f"first cycle must be ≥ 0, got {first_cycle}")
        self.bus = bus
        self.profile = profile
        self.law = law
        self.model = model
        self.config = config
        self.stop = stop or StopSignal()
        self.phase = MasterPhase.BRINGING_UP
        self.stats = BusStatistics(slave_wkc_errors=[0] * config.slave_count)
        self.scalings: list[SlaveScaling] = []
        self._bus_scaling = BusScaling.of([])
        self.inputs: dict[int, InputFrame] = {}
        self.error: str | None = None
        self.error_cycle: int | None = None
        self.bring_up_cycles = 0
        self.pacer = (
            LockstepPacer(config.cycle_s if config.paced else None)
            if config.pacing is Pacing.LOCKSTEP
            else RealtimePacer(config.cycle_s, scheduling=scheduling)
        )
        n = config.slave_count
        self._controlwords = [0] * n
        self._torques_nm = np.zeros(n)
        self._per_mille = [0] * n
        self._reply_missing: list[bool] = [False] * n
        """Per slave, whether this cycle's reply was missing or short (for the trace)."""
        self._first_cycle = first_cycle
        self._cycle = first_cycle
        self._phase_cycle = first_cycle
        self._op_requested = 0
        """Slaves asked for OP so far (1, 2, … in order)."""
        self._run_start_cycle = 0
        if trajectory is None:
            if config.trajectory not in TRAJECTORIES:
                raise ConfigError(
                    f"trajectory must be one of {sorted(TRAJECTORIES)}, got {config.trajectory!r}"
                )
            trajectory = TRAJECTORIES[config.trajectory](config.duration_s)
        self.trajectory: Trajectory = trajectory
        self.trace = RunTrace()
        """The tracked cycles, for reports after the run (:mod:`controller.master.run_trace`)."""
        self.reply_record = (
            CycleRecord([f"reply_absent_{slave}" for slave in self._slaves()])
            if config.pacing is Pacing.REALTIME
            else None
        )
        """Realtime: per bus cycle and slave, whether its reply was not there at the
        deadline (what the wall clock did; ``hil replay`` imposes it in lockstep)."""
        self._approach: PointToPoint | None = None
        self._hold_reference: Reference | None = None
        self._squared_error = np.zeros(n)
        self._run_cycles = 0
        self._run_time_s = 0.0
        self._last_reference = np.zeros(n)
        self._last_measured = np.zeros(n)
        self._loop_start: float | None = None
        self._loop_cpu_start = 0.0
        self._timeline = FaultTimeline(faults)
        self.stop_cycle: int | None = None
        """Cycle whose frame first commanded the stop (shutdown or quick stop)."""
        self.standstill_cycle: int | None = None
        """First cycle of the stop from which the encoders stood still."""
        self._previous_measured: np.ndarray | None = None
        self._still_cycles = 0
        self.events: list[dict] = []
        """What happened at which cycle (phases, injections, the safety stop), in order;
        each is also published (:meth:`controller.master.bus.Bus.publish_event`)."""
        self._following = (
            FollowingErrorSupervisor(config.following_error, config.cycle_s)
            if config.following_error is not None
            else None
        )
        self.following_error_trip: dict | None = None
        """The joint, error and cycle that tripped the following-error window (None: it
        did not)."""

    # ------------------------------------------------------------------ helpers

    def _expected_wkc(self) -> int:
        return SLAVE_WORKING_COUNTER * self.config.slave_count

    def _measured(self) -> np.ndarray:
        """The encoders' positions of the latest replies [rad] (0 where none came yet);
        their torque actual values are read in the same pass (:meth:`_torque_actual`)."""
        replies = [self.inputs.get(slave) for slave in self._slaves()]
        counts = [0 if reply is None else reply.position_counts for reply in replies]
        self._per_mille = [0 if reply is None else reply.torque_per_mille for reply in replies]
        return positions_rad(np.array(counts, dtype=float), self._bus_scaling)

    def _bus_record(self) -> tuple[list, list, list]:
        """This cycle's reply-missing flags and, from the latest replies, the drives'
        Sync0 offsets [ns] and missed set-points, per slave, for the trace."""
        replies = [self.inputs.get(slave) for slave in self._slaves()]
        return (
            self._reply_missing,
            [0 if reply is None else reply.sync0_offset_ns for reply in replies],
            [0 if reply is None else reply.missed_sync_events for reply in replies],
        )

    def _torque_actual(self) -> np.ndarray:
        """The drives' torque actual values of the latest replies [N·m] (those
        :meth:`_measured` read)."""
        return torques_nm(np.array(self._per_mille, dtype=float), self._bus_scaling)

    def _slaves(self) -> range:
        return range(1, self.config.slave_count + 1)

    def power_states(self) -> list[PowerState | None]:
        """Each slave's CiA 402 state from its latest statusword (None if unknown)."""
        states = []
        for slave in self._slaves():
            try:
                states.append(power_state_from_statusword(self.inputs[slave].statusword))
            except (KeyError, InvalidStatuswordError):
                states.append(None)
        return states

    def al_states(self) -> list[int | None]:
        """Each slave's AL state from its latest TxPDO (None if unknown)."""
        return [
            self.inputs[s].al_state & AL_STATE_MASK if s in self.inputs else None
            for s in self._slaves()
        ]

    def _event(self, kind: str, text: str) -> None:
        """Remember and publish one event of this cycle."""
        event = {
            "cycle": self._cycle,
            "time_s": round(self._tracked_time_s(), 9),
            "source": "master",
            "kind": kind,
            "text": text,
        }
        self.events.append(event)
        self.bus.publish_event(json.dumps(event).encode())

    def _tracked_time_s(self) -> float:
        """Time along the tracked trajectory in this cycle [s]; 0 before the run."""
        if self.phase is MasterPhase.BRINGING_UP and not self._run_cycles:
            return 0.0
        approach = self._approach.duration_s if self._approach else 0.0
        return (self._cycle - 1 - self._run_start_cycle) * self.config.cycle_s - approach

    def _fail(self, message: str) -> None:
        """Enter the safety stop (once), remembering why."""
        if self.error is None:
            self.error = message
            self.error_cycle = self._cycle
            self._event("error", message)
        if self.phase not in (MasterPhase.SAFETY_STOP, MasterPhase.STOPPED):
            self._enter(MasterPhase.SAFETY_STOP)

    def _enter(self, phase: MasterPhase) -> None:
        self.phase = phase
        self._phase_cycle = self._cycle
        if phase in (MasterPhase.STOPPING, MasterPhase.SAFETY_STOP) and self.stop_cycle is None:
            self.stop_cycle = self._cycle
        self._event("phase", phase.name)

    def _cycles_in_phase(self) -> int:
        return self._cycle - self._phase_cycle

    def reference_at(self, t: float) -> Reference:
        """The reference at run time ``t`` [s], the approach move included."""
        if self._approach is not None:
            if t < self._approach.duration_s:
                return self._approach.sample(t)
            t -= self._approach.duration_s
        return self.trajectory.sample(t)

    def tracked_length_s(self) -> float | None:
        """How long the run follows its trajectory after the approach [s] (None: forever)."""
        if self.config.duration_s is not None:
            return self.config.duration_s
        return self.trajectory.duration_s

    def _run_length_s(self) -> float | None:
        length = self.tracked_length_s()
        if length is None:
            return None
        return length + (self._approach.duration_s if self._approach else 0.0)

    # ------------------------------------------------------------------- phases

    def _step_bring_up(self, measured: np.ndarray) -> None:
        cycles = self._cycles_in_phase()
        if self._op_requested < self.config.slave_count:
            # One slave per cycle: a mailbox exchange stalls the cycle it is made in, and
            # six in a row could outlast the first slave's watchdog in realtime.
            if self.stats.consecutive_failures == 0 and cycles >= self.config.safe_op_cycles:
                slave = self._op_requested + 1
                request_state(self.bus, slave, AlState.OP, self.config.mailbox_timeout_s)
                self._op_requested += 1
        else:
            states = self.power_states()
            for i, slave in enumerate(self._slaves()):
                if slave in self.inputs:
                    self._controlwords[i] = next_enabling_controlword(
                        self.inputs[slave].statusword, self._controlwords[i]
                    )
            if all(state is PowerState.OPERATION_ENABLED for state in states):
                self._start_run(measured)
                return
        if cycles > self.config.enable_timeout_cycles:
            described = ", ".join(
                f"{slave}: AL {al} {state.name if state else '?'}"
                for slave, al, state in zip(
                    self._slaves(), self.al_states(), self.power_states(), strict=True
                )
            )
            self._fail(
                f"bring-up: drives not in Operation enabled after {cycles} cycles ({described})"
                + self._too_slow_hint()
            )
            return
        self._hold(measured)

    def _too_slow_hint(self) -> str:
        """Realtime, most cycles short: what the replies measured, and a cycle to try."""
        short = self.stats.wkc_errors / max(1, self.stats.cycles)
        if self.config.pacing is not Pacing.REALTIME or short <= 0.5:
            return ""
        cycle_ms = self.config.cycle_s * 1e3
        hint = (
            f"; {100 * short:.0f} % of the cycles had a short working counter: the slaves' "
            f"replies did not come back within the {cycle_ms:g} ms cycle on this machine"
        )
        replies = self.bus.reply_statistics()
        loop_s = time.perf_counter() - self._loop_start if self._loop_start else 0.0
        if replies is not None and replies.taken and loop_s > 0:
            # The slaves answered this many cycles a second: a cycle at least that long
            # is what they could keep up with (loaded as they were here).
            answered_per_s = replies.taken / self.config.slave_count / loop_s
            suggestion_ms = max(2 * cycle_ms, math.ceil(1e3 / max(answered_per_s, 1e-3)))
            half, most = replies.delay_percentile_cycles(50), replies.delay_percentile_cycles(90)
            hint += (
                f" (half of them came within {_cycles(half)} of their frame, 90 % within "
                f"{_cycles(most)}; the slaves "
                f"answered {answered_per_s:.0f} cycles a second against the bus's "
                f"{1e3 / cycle_ms:.0f}): try --cycle-ms {suggestion_ms:g}, or measure what this "
                "machine holds with hil bench"
            )
        else:
            hint += " (measure what it holds with hil bench, or try a longer --cycle-ms)"
        return hint

    def _hold(self, measured: np.ndarray) -> None:
        """Hold the first measured pose while enabling, so releasing a brake drops nothing."""
        if self._hold_reference is None:
            zero = np.zeros_like(measured)
            self._hold_reference = Reference(measured.copy(), zero, zero)
            self.law.reset(self.model, self.config.cycle_s, measured)
            # What telemetry shows as the reference while the drives are enabled.
            self._last_reference = self._hold_reference.position_rad
        self._torques_nm = self._law_torques(ControlInput(0.0, self._hold_reference, measured))

    def _start_run(self, measured: np.ndarray) -> None:
        self.bring_up_cycles = self._cycle - self._first_cycle
        if isinstance(self.trajectory, HoldPose) and self.trajectory.position_rad is None:
            self.trajectory = HoldPose(tuple(float(v) for v in measured))
        start = self.trajectory.sample(0.0).position_rad
        if np.max(np.abs(start - measured)) > APPROACH_TOLERANCE_RAD:
            self._approach = PointToPoint(
                tuple(measured), tuple(start), move_duration(measured, start)
            )
        self.law.reset(self.model, self.config.cycle_s, measured)
        # The replies just taken were latched at the previous cycle's Sync0: t = 0.
        self._run_start_cycle = self._cycle - 1
        self._enter(MasterPhase.RUNNING)
        self._step_run(measured)

    def _step_run(self, measured: np.ndarray) -> None:
        t = (self._cycle - 1 - self._run_start_cycle) * self.config.cycle_s
        length = self._run_length_s()
        if length is not None and t > length + 1e-12:
            self._enter(MasterPhase.STOPPING)
            self._step_stop(measured)
            return
        reference = self.reference_at(t)
        if self._following is not None:
            trip = self._following.update(measured - reference.position_rad)
            if trip is not None:
                self.following_error_trip = trip.as_dict(self._cycle - 1)
                self._fail(trip.message(self.config.cycle_s))
                self._step_stop(measured)  # the quick stop goes out in this cycle's frame
                return
        self._torques_nm = self._law_torques(ControlInput(t, reference, measured))
        approach = self._approach.duration_s if self._approach else 0.0
        if t >= approach:
            for fault in self._timeline.due(t - approach):
                self._inject(fault)
            self._squared_error += (measured - reference.position_rad) ** 2
            self._run_cycles += 1
            self._run_time_s = t - approach
            estimates = getattr(self.law, "estimates", None)
            self.trace.append(
                self._cycle - 1,
                t - approach,
                reference,
                measured,
                self._torques_nm,
                estimates() if estimates else None,
                self._torque_actual(),
                self._bus_record(),
            )
        self._last_reference = reference.position_rad
        inputs = self.inputs
        if len(inputs) == self.config.slave_count and all(
            reports_operation_enabled(reply.statusword) for reply in inputs.values()
        ):
            return
        left = [
            f"slave {slave} {state.name if state else 'in an unknown state'}"
            + (
                f" (error code 0x{self.inputs[slave].error_code:04X})"
                if slave in self.inputs
                else ""
            )
            for slave, state in zip(self._slaves(), self.power_states(), strict=True)
            if state is not PowerState.OPERATION_ENABLED
        ]
        if left:
            self._fail(f"a drive left Operation enabled: {', '.join(left)}")

    def _law_torques(self, control_input: ControlInput) -> np.ndarray:
        """The law's torques for this cycle [N·m], checked where the master takes them (the
        frame is built from them unchecked): one finite value per slave, else zero
        torque and a safety stop naming what came."""
        torques = np.asarray(self.law.compute(control_input), dtype=float)
        n = self.config.slave_count
        # One sum instead of a test per value; a sum that overflows is looked at closely.
        if torques.shape == (n,) and (
            math.isfinite(sum(torques.tolist())) or np.isfinite(torques).all()
        ):
            return torques
        self._fail(
            f"the control law {self.law.name!r} gave torques {torques.tolist()!r}: "
            f"expected {n} finite values [N·m]"
        )
        return np.zeros(n)

    def _inject(self, fault: TimedFault) -> None:
        """Send a timed fault to its target now, before this cycle's frame (so it acts
        from this cycle on); the outcome is an event."""
        try:
            reply = self.bus.inject(fault.target, fault.request, self.config.mailbox_timeout_s)
        except HilError as error:
            reply = {"ok": False, "error": str(error)}
        if reply.get("ok"):
            self._event("injection", fault.describe())
        else:
            self._event("injection_refused", f"{fault.describe()}: {reply.get('error')}")

    def _step_stop(self, measured: np.ndarray) -> None:
        """Disable every drive (brakes on); leave OP once they report it."""
        quick = self.phase is MasterPhase.SAFETY_STOP
        word = CONTROLWORD_QUICK_STOP if quick else CONTROLWORD_SHUTDOWN
        self._controlwords = [word] * self.config.slave_count
        self._torques_nm = np.zeros(self.config.slave_count)
        settled = {
            PowerState.READY_TO_SWITCH_ON,
            PowerState.SWITCH_ON_DISABLED,
            PowerState.FAULT,
            None,
        }
        lost = self._lost_slaves()
        done = all(
            state in settled
            for slave, state in zip(self._slaves(), self.power_states(), strict=True)
            if slave not in lost  # a vanished drive is made safe by its own watchdog
        )
        timed_out = self._cycles_in_phase() > self.config.stop_timeout_cycles
        if done and not timed_out and not self._standing_still(measured):
            # Drives disabled, brakes on: the bus runs on, as a real master's does, until
            # the encoders say the arm stands still (and the plant has simulated it).
            return
        if done or timed_out:
            for slave in self._slaves():
                if slave in self.inputs and slave not in lost:
                    # A slave that cannot answer is already safe by its own watchdog.
                    with contextlib.suppress(HilError):
                        request_state(
                            self.bus, slave, AlState.PRE_OP, self.config.mailbox_timeout_s
                        )
            self._enter(MasterPhase.STOPPED)

    def _standing_still(self, measured: np.ndarray) -> bool:
        """Whether no encoder moved more than a count or two for a while (counts cycles)."""
        if self._previous_measured is not None and np.all(
            np.abs(measured - self._previous_measured) <= STANDSTILL_RAD_PER_CYCLE
        ):
            self._still_cycles += 1
        else:
            self._still_cycles = 0
        self._previous_measured = measured.copy()
        if self._still_cycles >= STANDSTILL_CYCLES and self.standstill_cycle is None:
            self.standstill_cycle = self._cycle - STANDSTILL_CYCLES
        return self._still_cycles >= STANDSTILL_CYCLES

    def _lost_slaves(self) -> set[int]:
        lost = set()
        for key in self.bus.lost_peers():
            chunks = key.split("/")
            if len(chunks) >= 2 and chunks[-2] == "alive" and chunks[-1].isdigit():
                lost.add(int(chunks[-1]))
        return lost

    # -------------------------------------------------------------------- cycle

    def _account(self, replies: dict[int, InputFrame]) -> None:
        wkc = sum(reply.working_counter for reply in replies.values())
        self._wkc = wkc
        for slave, reply in replies.items():
            if reply.working_counter:
                self.inputs[slave] = reply
        missing, absent = [], []
        for index, slave in enumerate(self._slaves()):
            reply = replies.get(slave)
            short = reply is None or reply.working_counter < SLAVE_WORKING_COUNTER
            if short:
                self.stats.slave_wkc_errors[index] += 1
            missing.append(short)
            absent.append(reply is None)
        self._reply_missing = missing
        if self.reply_record is not None:
            self.reply_record.append(self._cycle - 1, absent)
        if wkc < self._expected_wkc():
            self.stats.wkc_errors += 1
            self.stats.consecutive_failures += 1
        else:
            self.stats.consecutive_failures = 0
        if len(replies) < self.config.slave_count:
            self.stats.missed_cycles += 1

    def _check_faults(self) -> None:
        lost = self.bus.lost_peers()
        if lost:
            last_replies = "".join(
                f"; slave {slave}'s last reply: cycle {self.inputs[slave].cycle}"
                for slave in sorted(self._lost_slaves())
                if slave in self.inputs
            )
            self._fail(f"lost {', '.join(sorted(lost))}{last_replies}")
        elif (
            self.phase is MasterPhase.RUNNING
            and self.stats.consecutive_failures >= self.config.max_consecutive_failures
        ):
            # Bring-up has its own timeout: a bus still settling is not a fault.
            self._fail(
                f"{self.stats.consecutive_failures} cycles in a row with a short working counter"
            )
        if self.stop.is_set() and self.phase in (MasterPhase.RUNNING, MasterPhase.BRINGING_UP):
            self._enter(MasterPhase.STOPPING)

    def _frame(self) -> OutputFrame:
        torques = torques_per_mille(self._torques_nm, self._bus_scaling)
        # The master's own words and the law's torques, checked when taken, in range
        # after torques_per_mille's clamp.
        outputs = tuple(map(_new_rx_pdo, self._controlwords, itertools.repeat(MODE_CST), torques))
        return _new_output_frame(
            self._cycle, round(self._cycle * self.config.cycle_s * 1e9), outputs
        )

    def _publish_telemetry(self, lateness_ns: int, execution_ns: int) -> None:
        n = self.config.slave_count
        run_time = (self._cycle - 1 - self._run_start_cycle) * self.config.cycle_s
        message = Telemetry(
            cycle=self._cycle,
            time_ns=round(run_time * 1e9) if self.phase is MasterPhase.RUNNING else 0,
            phase=self.phase,
            working_counter=min(self._wkc, 0xFFFF),
            expected_working_counter=self._expected_wkc(),
            wkc_errors=self.stats.wkc_errors,
            missed_cycles=self.stats.missed_cycles,
            lateness_ns=max(-(1 << 31), min((1 << 31) - 1, lateness_ns)),
            execution_ns=max(-(1 << 31), min((1 << 31) - 1, execution_ns)),
            reference_rad=tuple(float(v) for v in self._last_reference[:n]),
            measured_rad=tuple(float(v) for v in self._last_measured[:n]),
            torque_nm=tuple(float(v) for v in self._torques_nm[:n]),
        )
        self.bus.publish_telemetry(message.encode())
        # The slaves' states from the replies already in hand, so that a display never
        # has to query a drive's mailbox (acyclic traffic on the bus) during a run.
        if self.inputs:
            slaves = tuple(SlaveStatus.from_input(self.inputs[s]) for s in sorted(self.inputs))
            self.bus.publish_slave_telemetry(SlaveTelemetry(self._cycle, slaves).encode())

    @property
    def next_cycle(self) -> int:
        """The number the next frame would carry: where a following run starts counting."""
        return self._cycle

    def publish_idle(self) -> None:
        """Between runs: telemetry saying IDLE, with the slaves' states (no frame is sent).

        The last replies predate the end of the run (the drives left OP after them), so
        the states shown are read anew over the mailbox; a slave that does not answer
        keeps its last reply's.
        """
        self.phase = MasterPhase.IDLE
        for slave, reply in list(self.inputs.items()):
            try:
                state = read_slave_state(self.bus, slave, self.config.mailbox_timeout_s)
            except HilError:
                continue
            self.inputs[slave] = replace(reply, **state)
        self._publish_telemetry(0, 0)

    def run(self) -> dict:
        """Bring the bus up, run the trajectory, disable the drives; return the result."""
        config = self.config
        self._wkc = 0
        wall_start = time.perf_counter()
        try:
            self.scalings = [
                configure_slave(self.bus, slave, config.mailbox_timeout_s)
                for slave in self._slaves()
            ]
            self._bus_scaling = BusScaling.of(self.scalings)
            if self.profile is not None:
                number = bytes([PROFILE_NAMES.index(self.profile)])
                for slave in self._slaves():
                    write_object(
                        self.bus, slave, PROFILE_OBJECT, 0, number, config.mailbox_timeout_s
                    )
            self.bus.sync_plant(self._first_cycle, config.mailbox_timeout_s, self.profile)
        except HilError as error:
            self.error = f"bring-up: {error}"
            return self.result(time.perf_counter() - wall_start)
        self._enter(MasterPhase.BRINGING_UP)
        self.pacer.start()
        self._loop_start = time.perf_counter()
        self._loop_cpu_start = time.process_time()
        try:
            while self.phase is not MasterPhase.STOPPED:
                lateness = self.pacer.wait(self._cycle)
                woke = time.perf_counter_ns()
                if self._cycle > self._first_cycle:
                    self._account(self.bus.receive(self._cycle - 1, self.pacer.reply_deadline()))
                    self._check_faults()
                measured = self._measured() if self.inputs else np.zeros(config.slave_count)
                self._last_measured = measured
                if self._cycle > self._first_cycle:
                    if self.phase is MasterPhase.BRINGING_UP:
                        self._step_bring_up(measured)
                    elif self.phase is MasterPhase.RUNNING:
                        self._step_run(measured)
                    else:
                        self._step_stop(measured)
                if self.phase is MasterPhase.STOPPED:
                    break
                self.bus.send(self._frame())
                execution = time.perf_counter_ns() - woke
                if config.pacing is Pacing.REALTIME:
                    self.stats.lateness_ns.append(lateness)
                    if lateness + execution > config.cycle_s * 1e9:
                        self.stats.missed_cycles += 1
                self.stats.execution_ns.append(execution)
                if self._cycle % config.telemetry_every == 0 and self.bus.telemetry_wanted:
                    self._publish_telemetry(lateness, execution)
                self._cycle += 1
                self.stats.cycles = self._cycle - self._first_cycle
        except HilError as error:
            self.error = self.error or str(error)
            self.error_cycle = self.error_cycle if self.error_cycle is not None else self._cycle
        return self.result(time.perf_counter() - wall_start)

    # ------------------------------------------------------------------- result

    def result(self, wall_s: float) -> dict:
        """The run's result as written to result.json.

        Everything outside ``timing`` is determined by the seed in lockstep.
        """
        if self._run_cycles:
            rms = np.degrees(np.sqrt(self._squared_error / self._run_cycles))
        else:
            rms = np.full(self.config.slave_count, float("nan"))
        loop_s = time.perf_counter() - self._loop_start if self._loop_start else 0.0
        loop_cpu_s = time.process_time() - self._loop_cpu_start if self._loop_start else 0.0
        return {
            "version": __version__,
            "law": self.law.name,
            "law_config": _describe(self.law),
            "trajectory": self.config.trajectory,
            "model": self.model.name,
            "mode": self.config.pacing.value,
            "paced": self.config.paced,
            "seed": self.config.seed,
            "cycle_s": self.config.cycle_s,
            "cycles": self._run_cycles,
            "duration_s": round(self._run_time_s, 9),
            "bus_cycles": self.stats.cycles,
            "bring_up_cycles": self.bring_up_cycles,
            "approach_s": self._approach.duration_s if self._approach else 0.0,
            "mrmse_joint_deg": float(np.max(rms)) if self._run_cycles else None,
            "rms_joint_deg": [float(v) for v in rms] if self._run_cycles else None,
            "wkc_errors": self.stats.wkc_errors,
            "slave_wkc_errors": list(self.stats.slave_wkc_errors),
            "missed_cycles": self.stats.missed_cycles,
            "error": self.error,
            "error_cycle": self.error_cycle,
            "following_error": self.following_error_trip,
            "following_error_window": (
                self.config.following_error.as_dict()
                if self.config.following_error is not None
                else OFF
            ),
            "events": list(self.events),
            "stop_cycle": self.stop_cycle,
            "standstill_cycle": self.standstill_cycle,
            "last_cycle": self._cycle - 1,
            "timing": {
                "wall_s": wall_s,
                "loop_s": loop_s,
                "cycles_per_s": self.stats.cycles / loop_s if loop_s > 0 else 0.0,
                # The master process's CPU (every thread) over the loop, as a share of
                # one CPU: what keeping time and running the cycle cost.
                "cpu_share": loop_cpu_s / loop_s if loop_s > 0 else 0.0,
                "execution_us": _percentiles_us(self.stats.execution_ns),
                "lateness_us": _percentiles_us(self.stats.lateness_ns),
                "scheduling": getattr(self.pacer, "scheduling", "lockstep"),
                "skipped_deadlines": getattr(self.pacer, "skipped_deadlines", 0),
                **self._reply_timing(),
            },
        }

    def _reply_timing(self) -> dict:
        """Realtime: how the replies came back (late ones are short working counters)."""
        replies = self.bus.reply_statistics()
        if self.config.pacing is not Pacing.REALTIME or replies is None:
            return {}
        return {
            "replies_taken": replies.taken,
            "late_replies": replies.late,
            "reply_delay_cycles": {
                f"p{percent:g}": replies.delay_percentile_cycles(percent)
                for percent in (50, 99, 99.9, 100)
            },
        }
