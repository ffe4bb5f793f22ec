"""The drive's CiA 402 power state machine against the standard, written out independently.

The expectations below are transcribed from IEC 61800-7-201 / CiA 402 (state coding of the
statusword, command coding of the controlword, transitions 0..16), not derived from the
module's own tables, so a slip in either shows as a disagreement.
"""

from __future__ import annotations

import itertools
import random

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from contract.cia402 import (
    Command,
    InvalidStatuswordError,
    PowerState,
    next_enabling_controlword,
    power_state_from_statusword,
    statusword_for,
)
from drive_emulator.drive_state import FLOAT_COUNT, INTEGER_COUNT, StateRows
from drive_emulator.power_state_machine import (
    COMMAND_TABLE,
    SUPPORTED_QUICK_STOP_OPTIONS,
    TRANSITIONS,
    Event,
    PowerStateMachine,
    UnsupportedQuickStopOptionError,
    _command_step,
    _transitions_for,
)

NRTSO = PowerState.NOT_READY_TO_SWITCH_ON
SOD = PowerState.SWITCH_ON_DISABLED
RTSO = PowerState.READY_TO_SWITCH_ON
SO = PowerState.SWITCHED_ON
OE = PowerState.OPERATION_ENABLED
QSA = PowerState.QUICK_STOP_ACTIVE
FRA = PowerState.FAULT_REACTION_ACTIVE
FAULT = PowerState.FAULT

# --- The standard, transcribed ---------------------------------------------------------

# Statusword state coding: (mask, value).
STANDARD_STATE_CODING = {
    NRTSO: (0b0100_1111, 0b0000_0000),
    SOD: (0b0100_1111, 0b0100_0000),
    RTSO: (0b0110_1111, 0b0010_0001),
    SO: (0b0110_1111, 0b0010_0011),
    OE: (0b0110_1111, 0b0010_0111),
    QSA: (0b0110_1111, 0b0000_0111),
    FRA: (0b0100_1111, 0b0000_1111),
    FAULT: (0b0100_1111, 0b0000_1000),
}

# Transition table: (number, from, to, trigger); None = Start.
STANDARD_TRANSITIONS = {
    (0, None, NRTSO, "power on"),
    (1, NRTSO, SOD, "initialised"),
    (2, SOD, RTSO, "shutdown"),
    (3, RTSO, SO, "switch on"),
    (4, SO, OE, "enable operation"),
    (5, OE, SO, "disable operation"),
    (6, SO, RTSO, "shutdown"),
    (7, RTSO, SOD, "quick stop"),
    (7, RTSO, SOD, "disable voltage"),
    (8, OE, RTSO, "shutdown"),
    (9, OE, SOD, "disable voltage"),
    (10, SO, SOD, "disable voltage"),
    (10, SO, SOD, "quick stop"),
    (11, OE, QSA, "quick stop"),
    (12, QSA, SOD, "quick stop completed"),
    (12, QSA, SOD, "disable voltage"),
    *((13, state, FRA, "fault") for state in (NRTSO, SOD, RTSO, SO, OE, QSA)),
    (14, FRA, FAULT, "fault reaction completed"),
    (15, FAULT, SOD, "fault reset"),
    (16, QSA, OE, "enable operation"),
}
STANDARD_EDGES = {(number, source, target) for number, source, target, _ in STANDARD_TRANSITIONS}

TRIGGER_NAMES = {
    Event.POWER_ON: "power on",
    Event.INITIALISED: "initialised",
    Event.QUICK_STOP_COMPLETED: "quick stop completed",
    Event.FAULT_SIGNALLED: "fault",
    Event.FAULT_REACTION_COMPLETED: "fault reaction completed",
    Command.SHUTDOWN: "shutdown",
    Command.SWITCH_ON: "switch on",
    Command.ENABLE_OPERATION: "enable operation",
    Command.DISABLE_OPERATION: "disable operation",
    Command.DISABLE_VOLTAGE: "disable voltage",
    Command.QUICK_STOP: "quick stop",
    Command.FAULT_RESET: "fault reset",
}

# Representative controlwords of the command codes; "held bit 7" repeats 0x80.
SHUTDOWN, SWITCH_ON, ENABLE, DISABLE_VOLTAGE, QUICK_STOP, FAULT_RESET = (
    0x06,
    0x07,
    0x0F,
    0x00,
    0x02,
    0x80,
)
CASES = ("shutdown", "switch on", "enable", "disable voltage", "quick stop", "reset", "held 7")
CASE_WORD = {
    "shutdown": SHUTDOWN,
    "switch on": SWITCH_ON,
    "enable": ENABLE,
    "disable voltage": DISABLE_VOLTAGE,
    "quick stop": QUICK_STOP,
    "reset": FAULT_RESET,
    "held 7": FAULT_RESET,
}


def standard_case(controlword: int) -> str:
    """The command class of a controlword with bit 7 clear, by the standard's table."""
    if not controlword & 0b0010:
        return "disable voltage"  # 0xxx xx0x
    if not controlword & 0b0100:
        return "quick stop"  # 0xxx x01x
    if not controlword & 0b0001:
        return "shutdown"  # 0xxx x110
    if not controlword & 0b1000:
        return "switch on"  # 0xxx 0111 (also disable operation)
    return "enable"  # 0xxx 1111 (also switch on + enable operation)


# Expected (next state, transition number) per (state, case), standstill False.
STAY = None
EXPECTED: dict[tuple[PowerState, str], tuple[PowerState, int] | None] = {
    **{(NRTSO, case): (SOD, 1) for case in CASES},
    **{(SOD, case): STAY for case in CASES},
    (SOD, "shutdown"): (RTSO, 2),
    **{(RTSO, case): STAY for case in CASES},
    (RTSO, "switch on"): (SO, 3),
    (RTSO, "enable"): (OE, 4),  # switch on + enable operation: 3 then 4
    (RTSO, "disable voltage"): (SOD, 7),
    (RTSO, "quick stop"): (SOD, 7),
    **{(SO, case): STAY for case in CASES},
    (SO, "shutdown"): (RTSO, 6),
    (SO, "enable"): (OE, 4),
    (SO, "disable voltage"): (SOD, 10),
    (SO, "quick stop"): (SOD, 10),
    **{(OE, case): STAY for case in CASES},
    (OE, "shutdown"): (RTSO, 8),
    (OE, "switch on"): (SO, 5),  # the code of disable operation
    (OE, "disable voltage"): (SOD, 9),
    (OE, "quick stop"): (QSA, 11),
    **{(QSA, case): STAY for case in CASES},
    (QSA, "disable voltage"): (SOD, 12),
    **{(FRA, case): STAY for case in CASES},
    **{(FAULT, case): STAY for case in CASES},
    (FAULT, "reset"): (SOD, 15),
}
THEN_DISABLED_OPTIONS = (1, 2)
THEN_STAY_OPTIONS = (5, 6)


def expected(state: PowerState, case: str, option: int) -> tuple[PowerState, int] | None:
    if (state, case) == (QSA, "enable") and option in THEN_STAY_OPTIONS:
        return (OE, 16)
    return EXPECTED[(state, case)]


# --- Helpers ---------------------------------------------------------------------------


def machine_in(state: PowerState, *, option: int = 2, hold_bit7: bool = False) -> PowerStateMachine:
    """A machine brought to ``state`` by valid commands; its last word has bit 7 = hold_bit7."""
    machine = PowerStateMachine(quick_stop_option_code=option, fault_reaction_cycles=3)
    paths = {
        NRTSO: [],
        SOD: [DISABLE_VOLTAGE],
        RTSO: [DISABLE_VOLTAGE, SHUTDOWN],
        SO: [DISABLE_VOLTAGE, SHUTDOWN, SWITCH_ON],
        OE: [DISABLE_VOLTAGE, SHUTDOWN, SWITCH_ON, ENABLE],
        QSA: [DISABLE_VOLTAGE, SHUTDOWN, SWITCH_ON, ENABLE, QUICK_STOP],
        FRA: [DISABLE_VOLTAGE],
        FAULT: [DISABLE_VOLTAGE],
    }
    for word in paths[state]:
        machine.step(word, standstill=False)
    if state in (FRA, FAULT):
        machine.raise_fault(0x5530)
    if state is FAULT:
        # Bit 7 raised during Fault reaction active, where it is ignored.
        word = FAULT_RESET if hold_bit7 else DISABLE_VOLTAGE
        while machine.state is not FAULT:
            machine.step(word, standstill=False)
    elif hold_bit7 and state is not NRTSO:
        machine.step(FAULT_RESET, standstill=False)  # no command outside Fault
    assert machine.state is state
    return machine


def decodes_to(statusword: int, state: PowerState) -> bool:
    mask, value = STANDARD_STATE_CODING[state]
    return statusword & mask == value


# --- The transition table --------------------------------------------------------------


def test_module_table_is_the_standard_table() -> None:
    rows = {(t.number, t.source, t.target, TRIGGER_NAMES[t.trigger]) for t in TRANSITIONS}
    assert rows == STANDARD_TRANSITIONS
    assert {t.number for t in TRANSITIONS} == set(range(17))


def test_starts_in_not_ready_and_initialises_on_first_step() -> None:
    machine = PowerStateMachine()
    assert machine.state is NRTSO
    assert machine.last_transition == 0
    assert machine.error_code == 0
    assert machine.step(SHUTDOWN, standstill=True) is SOD  # the word is not a command yet
    assert machine.last_transition == 1


@pytest.mark.parametrize("option", THEN_DISABLED_OPTIONS + THEN_STAY_OPTIONS)
@pytest.mark.parametrize("state", list(PowerState))
@pytest.mark.parametrize("case", CASES)
def test_every_command_from_every_state(state: PowerState, case: str, option: int) -> None:
    machine = machine_in(state, option=option, hold_bit7=case == "held 7")
    result = machine.step(CASE_WORD[case], standstill=False)
    outcome = expected(state, case, option)
    if outcome is None:
        assert result is state
        assert machine.last_transition is None
    else:
        target, number = outcome
        assert result is target
        assert machine.last_transition == number
        if number != 1:
            assert (number, state, target) in STANDARD_EDGES or (state, number) == (RTSO, 4)


@pytest.mark.parametrize("state", [SOD, RTSO, SO, OE, QSA])
def test_irrelevant_bits_do_not_change_the_command(state: PowerState) -> None:
    # Bits 4, 5, 6 and 8..15 are x in every command of the table.
    for low, high in itertools.product(range(0x80), (0x0000, 0x0100, 0x7F00, 0xFF00)):
        machine = machine_in(state)
        machine.step(low | high, standstill=False)
        outcome = expected(state, standard_case(low), 2)
        assert machine.state is (state if outcome is None else outcome[0]), hex(low | high)


# --- Fault reset on the rising edge of bit 7 -------------------------------------------


def test_fault_reset_needs_a_rising_edge() -> None:
    machine = machine_in(FAULT, hold_bit7=True)
    for _ in range(5):
        assert machine.step(FAULT_RESET, standstill=False) is FAULT  # held high: nothing
    assert machine.step(DISABLE_VOLTAGE, standstill=False) is FAULT
    assert machine.step(FAULT_RESET, standstill=False) is SOD
    assert machine.last_transition == 15


def test_a_held_bit_7_resets_only_once() -> None:
    machine = machine_in(FAULT)
    assert machine.step(FAULT_RESET, standstill=False) is SOD
    machine.raise_fault(0x2310)
    while machine.state is not FAULT:
        machine.step(FAULT_RESET, standstill=False)
    assert machine.step(FAULT_RESET, standstill=False) is FAULT


def test_edge_during_fault_reaction_is_lost() -> None:
    machine = machine_in(FRA)
    machine.step(FAULT_RESET, standstill=False)  # the edge falls in Fault reaction active
    while machine.state is not FAULT:
        machine.step(FAULT_RESET, standstill=False)
    assert machine.step(FAULT_RESET, standstill=False) is FAULT


def test_fault_reset_with_other_bits_set() -> None:
    machine = machine_in(FAULT)
    assert machine.step(0x008F, standstill=False) is SOD


# --- Faults ----------------------------------------------------------------------------


@pytest.mark.parametrize("state", [NRTSO, SOD, RTSO, SO, OE, QSA])
def test_fault_from_every_state(state: PowerState) -> None:
    machine = machine_in(state)
    assert machine.raise_fault(0x7500) is FRA
    assert machine.last_transition == 13
    assert machine.error_code == 0x7500


@pytest.mark.parametrize("state", [FRA, FAULT])
def test_second_fault_keeps_the_first_code(state: PowerState) -> None:
    machine = machine_in(state)
    assert machine.raise_fault(0x1234) is state
    assert machine.last_transition is None
    assert machine.error_code == 0x5530


@pytest.mark.parametrize("cycles", [0, 1, 4])
def test_fault_reaction_lasts_the_configured_steps(cycles: int) -> None:
    machine = PowerStateMachine(fault_reaction_cycles=cycles)
    machine.step(DISABLE_VOLTAGE, standstill=False)
    machine.raise_fault(0x4310)
    for _ in range(cycles):
        assert machine.step(ENABLE, standstill=True) is FRA
    assert machine.step(ENABLE, standstill=True) is FAULT
    assert machine.last_transition == 14
    assert machine.error_code == 0x4310


def test_fault_reset_clears_the_error_code() -> None:
    machine = machine_in(FAULT)
    machine.step(FAULT_RESET, standstill=False)
    assert machine.error_code == 0


@pytest.mark.parametrize("code", [0, -1, 0x10000])
def test_fault_code_must_be_a_nonzero_16_bit_value(code: int) -> None:
    with pytest.raises(ValueError):
        PowerStateMachine().raise_fault(code)


# --- Quick stop ------------------------------------------------------------------------


@pytest.mark.parametrize("option", THEN_DISABLED_OPTIONS)
def test_quick_stop_then_switch_on_disabled(option: int) -> None:
    machine = machine_in(OE, option=option)
    # Already at rest: Quick stop active still shows for one cycle.
    assert machine.step(QUICK_STOP, standstill=True) is QSA
    assert machine.step(QUICK_STOP, standstill=False) is QSA
    assert machine.step(ENABLE, standstill=False) is QSA  # no transition 16 for 1..4
    assert machine.step(QUICK_STOP, standstill=True) is SOD
    assert machine.last_transition == 12


@pytest.mark.parametrize("option", THEN_STAY_OPTIONS)
def test_quick_stop_then_stay(option: int) -> None:
    machine = machine_in(QSA, option=option)
    for _ in range(3):
        assert machine.step(QUICK_STOP, standstill=True) is QSA
    assert machine.step(ENABLE, standstill=True) is OE
    assert machine.last_transition == 16


@pytest.mark.parametrize("option", THEN_DISABLED_OPTIONS + THEN_STAY_OPTIONS)
def test_disable_voltage_ends_quick_stop(option: int) -> None:
    machine = machine_in(QSA, option=option)
    assert machine.step(DISABLE_VOLTAGE, standstill=False) is SOD
    assert machine.last_transition == 12


@pytest.mark.parametrize("option", [-1, 0, 3, 4, 7, 8, 9, 0x7FFF])
def test_unsupported_quick_stop_options_are_rejected(option: int) -> None:
    with pytest.raises(UnsupportedQuickStopOptionError, match=str(option)) as info:
        PowerStateMachine(quick_stop_option_code=option)
    assert isinstance(info.value, ValueError)


def test_negative_fault_reaction_cycles_are_rejected() -> None:
    with pytest.raises(ValueError):
        PowerStateMachine(fault_reaction_cycles=-1)


# --- Statusword ------------------------------------------------------------------------


@pytest.mark.parametrize("state", list(PowerState))
def test_statusword_pattern_per_state(state: PowerState) -> None:
    machine = machine_in(state)
    statusword = machine.statusword
    assert [s for s in PowerState if decodes_to(statusword, s)] == [state]
    assert statusword & (1 << 9)  # remote
    assert bool(statusword & (1 << 12)) == (state is OE)  # drive follows the command value


def test_statusword_values() -> None:
    # Bit 4 (voltage enabled) where the standard has high power on; don't-care bits 0.
    assert statusword_for(NRTSO) == 0x0200
    assert statusword_for(SOD) == 0x0240
    assert statusword_for(RTSO) == 0x0221
    assert statusword_for(SO) == 0x0233
    assert statusword_for(OE, follows_command=True) == 0x1237
    assert statusword_for(QSA) == 0x0217
    assert statusword_for(FRA) == 0x021F
    assert statusword_for(FAULT) == 0x0208
    assert statusword_for(OE, voltage_enabled=False, remote=False) == 0x0027


FLAG_NAMES = (
    "voltage_enabled",
    "remote",
    "warning",
    "target_reached",
    "internal_limit",
    "follows_command",
)


@pytest.mark.parametrize("state", list(PowerState))
def test_statusword_round_trip_for_all_flags(state: PowerState) -> None:
    for values in itertools.product((False, True), repeat=len(FLAG_NAMES)):
        flags = dict(zip(FLAG_NAMES, values, strict=True))
        statusword = statusword_for(state, **flags)
        assert power_state_from_statusword(statusword) is state
        assert decodes_to(statusword, state)
        bits = {"warning": 7, "remote": 9, "target_reached": 10, "internal_limit": 11}
        for name, bit in bits.items():
            assert bool(statusword & (1 << bit)) == flags[name]
        assert bool(statusword & (1 << 12)) == flags["follows_command"]


@given(st.integers(0, 0xFFFF))
def test_statusword_decoding_matches_the_standard(statusword: int) -> None:
    matching = [state for state in PowerState if decodes_to(statusword, state)]
    assert len(matching) <= 1
    if matching:
        assert power_state_from_statusword(statusword) is matching[0]
    else:
        with pytest.raises(InvalidStatuswordError, match=f"0x{statusword:04X}"):
            power_state_from_statusword(statusword)


@pytest.mark.parametrize("statusword", [0x0041, 0x0048, 0x0001, 0x0003, 0x0002, 0x0009, 0x004F])
def test_patterns_that_are_no_state(statusword: int) -> None:
    with pytest.raises(ValueError):
        power_state_from_statusword(statusword)


# --- Torque and brake ------------------------------------------------------------------


@pytest.mark.parametrize("state", list(PowerState))
def test_torque_and_brake_per_state(state: PowerState) -> None:
    machine = machine_in(state)
    assert machine.torque_enabled == (state is OE)
    assert machine.brake_engaged == (state is not OE)


# --- The master's enabling sequence ----------------------------------------------------


def enable(machine: PowerStateMachine, previous: int, limit: int) -> int:
    """Run the master's enabling loop; the number of cycles it took to Operation enabled."""
    for cycle in range(1, limit + 1):
        previous = next_enabling_controlword(machine.statusword, previous)
        machine.step(previous, standstill=True)
        if machine.state is OE:
            return cycle
    raise AssertionError(f"not enabled after {limit} cycles, in {machine.state.name}")


def run_delayed(machine: PowerStateMachine, previous: int, limit: int) -> int:
    """As :func:`enable`, the master seeing the statusword of the cycle before (the bus)."""
    statuswords = [machine.statusword]
    for cycle in range(1, limit + 1):
        previous = next_enabling_controlword(statuswords[-1], previous)
        statuswords.append(machine.statusword)  # what the master reads next: one cycle old
        machine.step(previous, standstill=True)
        if machine.state is OE:
            return cycle
    raise AssertionError(f"not enabled after {limit} cycles, in {machine.state.name}")


@pytest.mark.parametrize(
    ("state", "hold_bit7", "cycles"),
    [
        (NRTSO, False, 4),
        (SOD, False, 3),
        (RTSO, False, 2),
        (SO, False, 1),
        (QSA, False, 4),
        (FAULT, False, 4),
        (FAULT, True, 5),
        (FRA, False, 8),
    ],
)
def test_enabling_sequence_reaches_operation_enabled(
    state: PowerState, hold_bit7: bool, cycles: int
) -> None:
    machine = machine_in(state, hold_bit7=hold_bit7)
    previous = FAULT_RESET if hold_bit7 else DISABLE_VOLTAGE
    assert enable(machine, previous, limit=cycles) <= cycles


@pytest.mark.parametrize("state", list(PowerState))
@pytest.mark.parametrize("option", THEN_DISABLED_OPTIONS + THEN_STAY_OPTIONS)
def test_enabling_with_one_cycle_old_statuswords(state: PowerState, option: int) -> None:
    machine = machine_in(state, option=option, hold_bit7=state is FAULT)
    run_delayed(machine, FAULT_RESET if state is FAULT else DISABLE_VOLTAGE, limit=20)


def test_enabling_controlwords() -> None:
    assert next_enabling_controlword(statusword_for(SOD), 0x0000) == 0x0006
    assert next_enabling_controlword(statusword_for(RTSO), 0x0006) == 0x0007
    assert next_enabling_controlword(statusword_for(SO), 0x0007) == 0x000F
    assert next_enabling_controlword(statusword_for(OE), 0x000F) == 0x000F
    assert next_enabling_controlword(statusword_for(QSA), 0x0002) == 0x0000
    assert next_enabling_controlword(statusword_for(FAULT), 0x000F) == 0x0080
    assert next_enabling_controlword(statusword_for(FAULT), 0x0080) == 0x0000
    assert next_enabling_controlword(statusword_for(NRTSO), 0x0000) == 0x0000
    assert next_enabling_controlword(statusword_for(FRA), 0x000F) == 0x0000
    with pytest.raises(InvalidStatuswordError):
        next_enabling_controlword(0x0041, 0x0000)


# --- Properties over random command sequences ------------------------------------------

operations = st.lists(
    st.one_of(
        st.tuples(st.just("step"), st.integers(0, 0xFFFF), st.booleans()),
        st.tuples(st.just("step"), st.sampled_from(sorted(set(CASE_WORD.values()))), st.booleans()),
        st.tuples(st.just("fault"), st.integers(1, 0xFFFF), st.just(False)),
    ),
    max_size=60,
)


@given(
    st.sampled_from(THEN_DISABLED_OPTIONS + THEN_STAY_OPTIONS),
    st.integers(0, 3),
    operations,
)
def test_random_sequences_keep_the_invariants(
    option: int, fault_reaction_cycles: int, ops: list[tuple[str, int, bool]]
) -> None:
    machine = PowerStateMachine(option, fault_reaction_cycles)
    for kind, value, standstill in ops:
        before = machine.state
        if kind == "step":
            machine.step(value, standstill=standstill)
        else:
            machine.raise_fault(value)
        after = machine.state
        statusword = machine.statusword
        assert power_state_from_statusword(statusword) is after
        assert machine.torque_enabled == (after is OE)
        assert machine.brake_engaged == (after is not OE)
        assert (machine.error_code != 0) == (after in (FRA, FAULT))
        number = machine.last_transition
        if after is before:
            assert number is None
        else:
            edge = (number, before, after)
            assert edge in STANDARD_EDGES or edge == (4, RTSO, OE), edge


def test_the_tables_are_the_transitions_decoded_for_every_controlword() -> None:
    """The machine steps by table (what the drives' compiled Sync0 looks up): for every
    quick stop option, state and controlword of bits 0–9, and 3,000 random words, with
    the previous word's bit 7 clear and set (its other bits random), the table's step is
    the one decoded afresh from the transitions."""
    rng = random.Random(7)
    words = list(range(0x400)) + [rng.randrange(0x10000) for _ in range(3000)]
    for option in SUPPORTED_QUICK_STOP_OPTIONS:
        transitions = _transitions_for(option)
        for state in PowerState:
            if state in (PowerState.NOT_READY_TO_SWITCH_ON, PowerState.FAULT_REACTION_ACTIVE):
                continue  # they end by themselves, whatever the word
            for word in words:
                for previous in (rng.randrange(0x10000) & ~0x80, rng.randrange(0x10000) | 0x80):
                    target, number, reset = _command_step(transitions, state, word, previous)
                    code = (word & 0xF) | (((word >> 7) & 1) << 4)
                    row = COMMAND_TABLE[option, state, code, (previous >> 7) & 1]
                    assert tuple(row) == (target, -1 if number is None else number, reset), (
                        option,
                        state,
                        hex(word),
                        hex(previous),
                    )


def test_a_machine_in_a_drive_and_one_alone_step_alike() -> None:
    """A machine whose state lives in a bank's rows steps as one of its own (the same
    words, a fault and its reset, a quick stop at standstill)."""
    words = [0x00, 0x06, 0x07, 0x0F, 0x0F, 0x0F, 0x02, 0x00, 0x80, 0x80, 0x06, 0x0F, 0x0F]
    words += [0x06, 0x07, 0x0F] * 3 + [0x0B, 0x0F, 0x00, 0x06]
    rows = StateRows()
    rows.move(np.zeros((3, INTEGER_COUNT), dtype=np.int64), np.zeros((3, FLOAT_COUNT)), 2)
    alone, in_rows = PowerStateMachine(), PowerStateMachine(rows=rows)
    for index, word in enumerate(words):
        if index == 5:
            alone.raise_fault(0x2310)
            in_rows.raise_fault(0x2310)
        for machine in (alone, in_rows):
            machine.step(word, standstill=index % 3 == 0)
        assert (alone.state, alone.last_transition, alone.error_code, alone.statusword) == (
            in_rows.state,
            in_rows.last_transition,
            in_rows.error_code,
            in_rows.statusword,
        ), f"after word {index} (0x{word:02X})"
    assert not rows.integers[:2].any()  # the other rows untouched
