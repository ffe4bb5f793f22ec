"""The drives' Sync0 as one compiled call over their state rows.

What happens at a drive's Sync0 is :mod:`drive_emulator.drive`'s module docstring; this
module is its arithmetic and its state machines' cyclic steps, per drive in a loop
compiled by numba, over the rows of :mod:`drive_emulator.drive_state`. As Python, the
sixty-odd steps of one drive's Sync0 cost 4–5 µs (their calls and attribute lookups,
not their arithmetic); six drives, a sixth of an in-process bus cycle. The Python side
(:func:`drive_emulator.drive.sync0`) draws the random numbers, asks the injected faults
what they do this cycle and builds the messages from what this call writes.

The power state machine's steps are looked up in tables that
:mod:`drive_emulator.power_state_machine` builds from the standard's transitions (the one
place they are decoded), and that module's and the application layer's Python methods
call the functions here for what they share with the cycle (a step, a fault, a watchdog
expiry), so that each rule is written once. Every function the kernel calls lives in
this file: numba's cache notices an edit only in the file of the function it compiled.
The constants it takes from elsewhere (the rows' layout, the states' values) are
frozen into the compiled code, so :func:`load` compares their digest with the one the
cache was compiled with and compiles again when they differ.

Bits: the arithmetic is the Python code's, operation for operation, in IEEE double
precision; ``round`` rounds half to even as Python's does, and ``math.exp`` and
``math.sin`` are the C library's, as Python's are.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from contract.cia402 import PowerState
from contract.ethercat import (
    AL_STATUS_ERROR_FLAG,
    AL_STATUS_SYNC_MANAGER_WATCHDOG,
    LRW_WORKING_COUNTER_READ,
    LRW_WORKING_COUNTER_WRITE,
    AlState,
)
from drive_emulator import drive_state as layout

INT32_MIN = -(1 << 31)
INT32_MAX = (1 << 31) - 1

EVENT_INITIALISED = 0
EVENT_FAULT_REACTION_COMPLETED = 1
EVENT_QUICK_STOP_COMPLETED = 2
EVENT_FAULT_SIGNALLED = 3
EVENT_COUNT = 4

# Plain ints for the compiled code (numba takes module globals as constants).
POWER_NOT_READY_TO_SWITCH_ON = int(PowerState.NOT_READY_TO_SWITCH_ON)
POWER_SWITCHED_ON = int(PowerState.SWITCHED_ON)
POWER_OPERATION_ENABLED = int(PowerState.OPERATION_ENABLED)
POWER_QUICK_STOP_ACTIVE = int(PowerState.QUICK_STOP_ACTIVE)
POWER_FAULT_REACTION_ACTIVE = int(PowerState.FAULT_REACTION_ACTIVE)
AL_SAFE_OP = int(AlState.SAFE_OP)
AL_OP = int(AlState.OP)
WORKING_COUNTER_INCREMENT = LRW_WORKING_COUNTER_READ + LRW_WORKING_COUNTER_WRITE
"""What an LRW adds in SAFE-OP and OP (read + write)."""
WATCHDOG_ERROR_CODE = 0x8130
"""0x603F after a process-data watchdog expiry: CiA 301's "life guard or heartbeat
error", the communication-loss code drives report."""
MODE_CYCLIC_SYNCHRONOUS_TORQUE = 10
"""0x6060's value of CST."""
INTERNAL_LIMIT_BIT = 1 << 11
"""Statusword bit 11: the torque was clamped."""

# Per-drive fault values of one cycle (drive_emulator.fault_injection.CycleFaults).
FAULT_ACTIVE = 0
FAULT_FRAME_LOST = 1
FAULT_ENCODER_NOISE = 2
FAULT_TORQUE_LIMIT = 3
"""−1: none."""
FAULT_CODE = 4
"""0: none."""
FAULT_ENCODER_STEP = 5
FAULT_HAS_OFFSET = 6
FAULT_INTEGER_COUNT = 7
FAULT_OFFSET_S = 0
FAULT_ADDED_LATENCY_S = 1
FAULT_FLOAT_COUNT = 2

INPUT_FIELD_COUNT = 12
"""The fields of an InputFrame but its cycle, in order (contract.wire.InputFrame)."""
COMMAND_FIELD_COUNT = 3
"""slave, brake, Sync0 offset [ns] of a PlantCommand (its cycle and torque apart)."""


@njit(cache=True)
def take_event(integers, row, event, events):
    """Take the transition ``event`` fires from the drive's power state, if any."""
    option = integers[row, layout.QUICK_STOP_OPTION]
    target = events[option, integers[row, layout.POWER_STATE], event, 0]
    if target < 0:
        return False
    integers[row, layout.LAST_TRANSITION] = events[
        option, integers[row, layout.POWER_STATE], event, 1
    ]
    integers[row, layout.POWER_STATE] = target
    return True


@njit(cache=True)
def power_step(integers, row, controlword, standstill, commands, events):
    """One step of the power state machine with this cycle's controlword."""
    source = integers[row, layout.POWER_STATE]
    previous = integers[row, layout.PREVIOUS_CONTROLWORD]
    integers[row, layout.PREVIOUS_CONTROLWORD] = controlword
    if source == POWER_NOT_READY_TO_SWITCH_ON:
        integers[row, layout.LAST_TRANSITION] = -1
        take_event(integers, row, EVENT_INITIALISED, events)
    elif source == POWER_FAULT_REACTION_ACTIVE:
        # The fault reaction ignores the controlword; only its duration ends it.
        integers[row, layout.LAST_TRANSITION] = -1
        if integers[row, layout.FAULT_REACTION_STEPS_LEFT] > 0:
            integers[row, layout.FAULT_REACTION_STEPS_LEFT] -= 1
        else:
            take_event(integers, row, EVENT_FAULT_REACTION_COMPLETED, events)
    else:
        code = (controlword & 0xF) | (((controlword >> 7) & 1) << 4)
        option = integers[row, layout.QUICK_STOP_OPTION]
        edge = (previous >> 7) & 1
        integers[row, layout.POWER_STATE] = commands[option, source, code, edge, 0]
        integers[row, layout.LAST_TRANSITION] = commands[option, source, code, edge, 1]
        if commands[option, source, code, edge, 2]:
            integers[row, layout.ERROR_CODE] = 0
        # Tested on the state the step began in, so Quick stop active is reported for
        # at least one cycle even when the quick stop starts at standstill.
        if integers[row, layout.LAST_TRANSITION] < 0 and standstill:
            take_event(integers, row, EVENT_QUICK_STOP_COMPLETED, events)


@njit(cache=True)
def power_raise_fault(integers, row, error_code, events):
    """Transition 13 with ``error_code``; in the two fault states nothing changes."""
    integers[row, layout.LAST_TRANSITION] = -1
    if take_event(integers, row, EVENT_FAULT_SIGNALLED, events):
        integers[row, layout.ERROR_CODE] = error_code
        integers[row, layout.FAULT_REACTION_STEPS_LEFT] = integers[row, layout.FAULT_REACTION_STEPS]


@njit(cache=True)
def al_watchdog_expired(integers, row):
    """The sync manager watchdog expired: OP drops to SAFE-OP with error 0x001B; the
    outputs are no longer valid in any state."""
    integers[row, layout.OUTPUTS_VALID] = 0
    if integers[row, layout.AL_STATE] == AL_OP:
        integers[row, layout.AL_STATE] = AL_SAFE_OP
        integers[row, layout.AL_ERROR] = 1
        integers[row, layout.AL_STATUS_CODE] = AL_STATUS_SYNC_MANAGER_WATCHDOG


@njit(cache=True)
def communication_lost(integers, row, events):
    """The watchdog expired or the master vanished: leave OP, torque off, brake on."""
    al_watchdog_expired(integers, row)
    state = integers[row, layout.POWER_STATE]
    if state in (POWER_OPERATION_ENABLED, POWER_QUICK_STOP_ACTIVE, POWER_SWITCHED_ON):
        power_raise_fault(integers, row, WATCHDOG_ERROR_CODE, events)


@njit(cache=True)
def lagged_cycle(asked, previous_end, cycle_s, time_constant_s):
    """A first-order lag driven by a set-point held over one cycle: (the cycle's mean
    torque, the torque at its end), from the torque at the end of the previous one.

    Exact for a held input: y(t) = u + (y₀ − u)·e^(−t/τ), averaged over [0, T].
    """
    decay = math.exp(-cycle_s / time_constant_s)
    end = asked + (previous_end - asked) * decay
    mean = asked + (previous_end - asked) * (time_constant_s / cycle_s) * (1.0 - decay)
    return mean, end


@njit(cache=True)
def ripple(motor_angle_rad, amplitude_nm, periods_per_revolution):
    """Cogging and ripple torque at a motor angle [N·m]."""
    return amplitude_nm * math.sin(periods_per_revolution * motor_angle_rad)


@njit(cache=True)
def loop_torque(integers, floats, row, asked_nm, motor_angle_rad, enabled):
    """The joint torque the current loop makes over this cycle (mean) [N·m]
    (:class:`drive_emulator.current_loop.CurrentLoop`), its state advanced."""
    if integers[row, layout.LOOP_IDEAL]:
        return asked_nm
    if not enabled:
        floats[row, layout.LOOP_END_NM] = 0.0
        return 0.0
    made = asked_nm * (1.0 + floats[row, layout.TORQUE_CONSTANT_ERROR])
    if integers[row, layout.LOOP_HAS_LAG]:
        made, end = lagged_cycle(
            made,
            floats[row, layout.LOOP_END_NM],
            floats[row, layout.CYCLE_S],
            floats[row, layout.LOOP_TIME_CONSTANT_S],
        )
        floats[row, layout.LOOP_END_NM] = end
    else:
        floats[row, layout.LOOP_END_NM] = made
    amplitude = floats[row, layout.RIPPLE_AMPLITUDE_NM]
    if amplitude != 0.0:
        made += ripple(motor_angle_rad, amplitude, integers[row, layout.RIPPLE_PERIODS])
    return made


@njit(cache=True)
def _int32(value):
    return max(INT32_MIN, min(INT32_MAX, value))


@njit(cache=True)
def position_counts(position_rad, counts_per_rad):
    """Position actual value (0x6064) [counts] for a true joint position [rad].

    Rounds to the nearest count, so the quantisation error is at most half a count,
    and saturates at the int32 range (a real multi-turn encoder would wrap; the arm's
    joint limits keep it far from either end: J6 at 360° is 6.6·10⁶ counts).
    """
    return _int32(round(position_rad * counts_per_rad))


@njit(cache=True)
def velocity_counts_per_s(previous_counts, counts, cycle_s):
    """Velocity actual value (0x606C) [counts/s]: the backward difference over one cycle.

    This is what a drive computes from its own encoder; it is quantised to one count
    per cycle (1000 counts/s at 1 ms).
    """
    return _int32(round((counts - previous_counts) / cycle_s))


@njit(cache=True)
def latch_position(position_rad, velocity_rad_s, offset_s):
    """True position at ``offset_s`` after the state's instant [rad].

    The plant reports its state at the cycle boundary k·T; a Sync0 that fires at
    k·T + offset latches the encoder then. The first-order extrapolation errs by
    ½·q̈·offset²: a few counts at the arm's acceleration limits and 0.5 ms, far
    below the tracking errors of interest, and exact at constant velocity.
    """
    return position_rad + velocity_rad_s * offset_s


@njit(cache=True)
def drives_sync0(
    integers,
    floats,
    rows,
    cycle,
    received,
    positions_rad,
    velocities_rad_s,
    ages_s,
    offsets_s,
    encoder_noise,
    fault_integers,
    fault_floats,
    commands,
    events,
    statuswords,
    inputs_out,
    commands_out,
    torques_out,
):
    """Run Sync0 of ``cycle`` on the drives of ``rows`` (one per entry ``k``).

    Per drive k: ``received[k]`` the controlword, target torque and mode of its
    frame and 1, or 0s if it never came; the plant's joint position [rad] and velocity
    [rad/s] ``ages_s[k]`` before k·T [s]; the jitter model's Sync0 offset [s]; the
    encoder noise drawn [counts]; this cycle's injected faults (``FAULT_*``). Writes each
    drive's TxPDO fields but the cycle (``inputs_out[k]``, an InputFrame's in order),
    its command's (``commands_out[k]``) and torque [N·m] (``torques_out[k]``).
    """
    for k in range(rows.shape[0]):
        row = rows[k]
        faults = fault_integers[k]
        offset_s = offsets_s[k]
        if faults[FAULT_HAS_OFFSET]:
            offset_s = fault_floats[k, FAULT_OFFSET_S]
        on_the_wire = integers[row, layout.FAULTS_ON_THE_WIRE] != 0
        frame = received[k, 3] != 0 and not (faults[FAULT_FRAME_LOST] and not on_the_wire)
        al_state = integers[row, layout.AL_STATE]
        if frame:
            integers[row, layout.CYCLES_WITHOUT_FRAME] = 0
            # Only a frame the sync managers exchange (SAFE-OP, OP) validates the outputs.
            if al_state in (AL_OP, AL_SAFE_OP):
                integers[row, layout.OUTPUTS_VALID] = 1
        else:
            integers[row, layout.CYCLES_WITHOUT_FRAME] += 1
            if integers[row, layout.CYCLES_WITHOUT_FRAME] >= integers[row, layout.WATCHDOG_CYCLES]:
                communication_lost(integers, row, events)
                al_state = integers[row, layout.AL_STATE]
        in_op = al_state == AL_OP
        if integers[row, layout.WAS_OP] and not in_op:
            # Out of OP: no command survives it, by PDO or SDO.
            integers[row, layout.CONTROLWORD] = 0
            integers[row, layout.TARGET_TORQUE] = 0
        integers[row, layout.WAS_OP] = 1 if in_op else 0
        if in_op:
            latency_s = floats[row, layout.BUS_LATENCY_S]
            if not on_the_wire:
                latency_s += fault_floats[k, FAULT_ADDED_LATENCY_S]
            if frame and -floats[row, layout.OUTPUT_LEAD_S] + latency_s <= offset_s:
                integers[row, layout.CONTROLWORD] = received[k, 0]
                integers[row, layout.TARGET_TORQUE] = received[k, 1]
                integers[row, layout.REQUESTED_MODE] = received[k, 2]
            else:
                integers[row, layout.MISSED_SYNC_EVENTS] = (
                    integers[row, layout.MISSED_SYNC_EVENTS] + 1
                ) & 0xFFFF
        # Outside OP the outputs are not applied: what is in force is an SDO value, no
        # command unless a master wrote one (nothing survives leaving OP).
        controlword = integers[row, layout.CONTROLWORD]

        sampled_s = ages_s[k] + offset_s - floats[row, layout.ENCODER_LATENCY_S]
        counts = position_counts(
            latch_position(positions_rad[k], velocities_rad_s[k], sampled_s),
            floats[row, layout.COUNTS_PER_RAD],
        )
        counts = _int32(counts + encoder_noise[k])
        if faults[FAULT_ACTIVE]:
            step = faults[FAULT_ENCODER_STEP]
            if step > 1:
                counts = (counts // step) * step
            if faults[FAULT_ENCODER_NOISE]:
                counts = _int32(counts + faults[FAULT_ENCODER_NOISE])
            if faults[FAULT_CODE]:
                power_raise_fault(integers, row, faults[FAULT_CODE], events)
        if integers[row, layout.HAS_COUNTS]:
            integers[row, layout.VELOCITY] = velocity_counts_per_s(
                integers[row, layout.COUNTS], counts, floats[row, layout.CYCLE_S]
            )
        integers[row, layout.COUNTS] = counts
        integers[row, layout.HAS_COUNTS] = 1
        power_step(
            integers,
            row,
            controlword,
            abs(integers[row, layout.VELOCITY]) < floats[row, layout.STANDSTILL_COUNTS_S],
            commands,
            events,
        )

        if integers[row, layout.REQUESTED_MODE] == MODE_CYCLIC_SYNCHRONOUS_TORQUE:
            integers[row, layout.MODE_DISPLAY] = integers[row, layout.REQUESTED_MODE]
        limited = False
        driving = (
            integers[row, layout.POWER_STATE] == POWER_OPERATION_ENABLED
            and integers[row, layout.MODE_DISPLAY] == MODE_CYCLIC_SYNCHRONOUS_TORQUE
        )
        if driving:
            torque = integers[row, layout.TARGET_TORQUE]
            maximum = integers[row, layout.MAX_TORQUE]
            if faults[FAULT_ACTIVE] and faults[FAULT_TORQUE_LIMIT] >= 0:
                maximum = min(maximum, faults[FAULT_TORQUE_LIMIT])
            limited = abs(torque) > maximum
            integers[row, layout.TORQUE_ACTUAL] = max(-maximum, min(maximum, torque))
        else:
            integers[row, layout.TORQUE_ACTUAL] = 0
        statusword = statuswords[integers[row, layout.POWER_STATE]]
        if limited:
            statusword |= INTERNAL_LIMIT_BIT

        offset_ns = _int32(round(offset_s * 1e9))
        al_state = integers[row, layout.AL_STATE]
        out = inputs_out[k]
        out[0] = integers[row, layout.SLAVE]
        out[1] = al_state | (AL_STATUS_ERROR_FLAG if integers[row, layout.AL_ERROR] else 0)
        out[2] = integers[row, layout.AL_STATUS_CODE]
        out[3] = statusword
        out[4] = integers[row, layout.MODE_DISPLAY]
        out[5] = counts
        out[6] = integers[row, layout.VELOCITY]
        out[7] = integers[row, layout.TORQUE_ACTUAL]
        out[8] = integers[row, layout.ERROR_CODE]
        sends_inputs = al_state in (AL_SAFE_OP, AL_OP)
        out[9] = WORKING_COUNTER_INCREMENT if frame and sends_inputs else 0
        out[10] = integers[row, layout.MISSED_SYNC_EVENTS]
        out[11] = offset_ns
        command = commands_out[k]
        command[0] = integers[row, layout.SLAVE]
        # No torque without CST: the brake holds the joint then, too.
        command[1] = 0 if driving else 1
        command[2] = offset_ns
        torques_out[k] = loop_torque(
            integers,
            floats,
            row,
            integers[row, layout.TORQUE_ACTUAL] * floats[row, layout.RATED_TORQUE_NM] / 1000.0,
            floats[row, layout.GEAR_RATIO] * positions_rad[k],  # the motor's true angle
            driving,
        )


def empty_outputs(count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Arrays for :func:`drives_sync0` to write ``count`` drives' messages into."""
    return (
        np.zeros((count, INPUT_FIELD_COUNT), dtype=np.int64),
        np.zeros((count, COMMAND_FIELD_COUNT), dtype=np.int64),
        np.zeros(count),
    )


def _constants() -> int:
    """A digest of the constants the compiled code took from other modules: the rows'
    layout and the state values (numba freezes them in at compile time)."""
    names = [name for name in vars(layout) if name.isupper()]
    ours = [
        POWER_NOT_READY_TO_SWITCH_ON,
        POWER_SWITCHED_ON,
        POWER_OPERATION_ENABLED,
        POWER_QUICK_STOP_ACTIVE,
        POWER_FAULT_REACTION_ACTIVE,
        AL_SAFE_OP,
        AL_OP,
        AL_STATUS_ERROR_FLAG,
        AL_STATUS_SYNC_MANAGER_WATCHDOG,
        WORKING_COUNTER_INCREMENT,
    ]
    # Ints hash alike in every process (only strings' hashes are salted).
    return hash((*(getattr(layout, name) for name in sorted(names)), *ours))


CONSTANTS = _constants()


@njit(cache=True)
def _constants_compiled_with():
    return CONSTANTS


def load() -> None:
    """Load the compiled code now (numba's cache, a few tenths of a second; a first run
    compiles it, some seconds more), not in a realtime process's first cycles, where it
    made the replies late: the cycle's, and those a drive process calls from Python, with
    the types they are called with.

    numba's cache notices an edit only in this file; compiled code that took the rows'
    layout (:mod:`drive_emulator.drive_state`) or a state's value before it changed is
    compiled again here."""
    global _loaded
    if _loaded:
        return
    if _constants_compiled_with() != CONSTANTS:
        for function in _COMPILED:
            function.recompile()
    integers = np.zeros((1, layout.INTEGER_COUNT), dtype=np.int64)
    floats = np.zeros((1, layout.FLOAT_COUNT))
    integers[0, layout.LOOP_IDEAL] = 1
    floats[0, layout.CYCLE_S] = 1e-3
    options, states = 8, 8
    commands = np.zeros((options, states, 32, 2, 3), dtype=np.int64)
    events = np.full((options, states, EVENT_COUNT, 2), -1, dtype=np.int64)
    inputs, commands_out, torques = empty_outputs(1)
    one, scratch = np.zeros(1), np.zeros((1, FAULT_INTEGER_COUNT), dtype=np.int64)
    drives_sync0(
        integers,
        floats,
        np.zeros(1, dtype=np.int64),
        0,
        np.zeros((1, 4), dtype=np.int64),
        one,
        one,
        one,
        one,
        np.zeros(1, dtype=np.int64),
        scratch,
        np.zeros((1, FAULT_FLOAT_COUNT)),
        commands,
        events,
        np.zeros(states, dtype=np.int64),
        inputs,
        commands_out,
        torques,
    )
    # What a drive process calls from Python in a run (a stale plant state, a lost master).
    power_raise_fault(integers, 0, 1, events)
    al_watchdog_expired(integers, 0)
    communication_lost(integers, 0, events)
    _loaded = True


_loaded = False

_COMPILED = (
    _constants_compiled_with,
    take_event,
    power_step,
    power_raise_fault,
    al_watchdog_expired,
    communication_lost,
    lagged_cycle,
    ripple,
    loop_torque,
    _int32,
    position_counts,
    velocity_counts_per_s,
    latch_position,
    drives_sync0,
)
"""Every compiled function of this module."""
