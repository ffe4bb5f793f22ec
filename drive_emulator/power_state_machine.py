"""The drive's CiA 402 power state machine (IEC 61800-7-201 PDS FSA, transitions 0..16).

The machine is driven by :data:`TRANSITIONS`, the standard's transition table written as
data: the logic only looks transitions up in it, so the table is the one statement of the
standard's rules. Commands are decoded by :func:`contract.cia402.decode_controlword`.

Timing, once per bus cycle: :meth:`PowerStateMachine.step` takes at most one transition
from the state the step starts in (the one exception being the standard's compound "switch
on + enable operation", transitions 3 then 4). Automatic transitions therefore show in the
statusword for at least one cycle: quick stop active before 12, fault reaction active
before 14, not ready to switch on before 1.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum, auto
from typing import Final

import numpy as np

from contract.cia402 import (
    CONTROLWORD_DISABLE_VOLTAGE,
    QUICK_STOP_OPTIONS_THEN_DISABLED,
    QUICK_STOP_OPTIONS_THEN_STAY,
    Command,
    PowerState,
    QuickStopOption,
    decode_controlword,
    statusword_for,
)
from drive_emulator import drive_state as layout
from drive_emulator import sync0
from drive_emulator.drive_state import StateRows


# Not an IntEnum: an event must never compare equal to a Command in the transition lookup.
class Event(Enum):
    """What fires a transition that no controlword command asks for."""

    POWER_ON = auto()
    """Power-on or reset of the drive (transition 0)."""
    INITIALISED = auto()
    """Self-test and initialisation done (transition 1)."""
    QUICK_STOP_COMPLETED = auto()
    """The quick stop function brought the motor to standstill (transition 12)."""
    FAULT_SIGNALLED = auto()
    """The drive detected a fault (transition 13)."""
    FAULT_REACTION_COMPLETED = auto()
    """The configured fault reaction is done (transition 14)."""


@dataclass(frozen=True)
class Transition:
    """One row of the standard's transition table."""

    number: int
    """The standard's transition number, 0..16."""
    source: PowerState | None
    """State the transition leaves; None is the standard's "Start" (before power-on)."""
    target: PowerState
    """State the transition enters."""
    trigger: Command | Event
    """The command or event that fires it."""
    quick_stop_options: frozenset[QuickStopOption] | None = None
    """Quick stop option codes (0x605A) for which the row holds; None: all."""

    def holds_for(self, option: QuickStopOption) -> bool:
        """Whether this row applies to a drive configured with quick stop ``option``."""
        return self.quick_stop_options is None or option in self.quick_stop_options


_S = PowerState
TRANSITIONS: Final[tuple[Transition, ...]] = (
    Transition(0, None, _S.NOT_READY_TO_SWITCH_ON, Event.POWER_ON),
    Transition(1, _S.NOT_READY_TO_SWITCH_ON, _S.SWITCH_ON_DISABLED, Event.INITIALISED),
    Transition(2, _S.SWITCH_ON_DISABLED, _S.READY_TO_SWITCH_ON, Command.SHUTDOWN),
    Transition(3, _S.READY_TO_SWITCH_ON, _S.SWITCHED_ON, Command.SWITCH_ON),
    Transition(4, _S.SWITCHED_ON, _S.OPERATION_ENABLED, Command.ENABLE_OPERATION),
    Transition(5, _S.OPERATION_ENABLED, _S.SWITCHED_ON, Command.DISABLE_OPERATION),
    Transition(6, _S.SWITCHED_ON, _S.READY_TO_SWITCH_ON, Command.SHUTDOWN),
    Transition(7, _S.READY_TO_SWITCH_ON, _S.SWITCH_ON_DISABLED, Command.QUICK_STOP),
    Transition(7, _S.READY_TO_SWITCH_ON, _S.SWITCH_ON_DISABLED, Command.DISABLE_VOLTAGE),
    Transition(8, _S.OPERATION_ENABLED, _S.READY_TO_SWITCH_ON, Command.SHUTDOWN),
    Transition(9, _S.OPERATION_ENABLED, _S.SWITCH_ON_DISABLED, Command.DISABLE_VOLTAGE),
    Transition(10, _S.SWITCHED_ON, _S.SWITCH_ON_DISABLED, Command.DISABLE_VOLTAGE),
    Transition(10, _S.SWITCHED_ON, _S.SWITCH_ON_DISABLED, Command.QUICK_STOP),
    Transition(11, _S.OPERATION_ENABLED, _S.QUICK_STOP_ACTIVE, Command.QUICK_STOP),
    Transition(
        12,
        _S.QUICK_STOP_ACTIVE,
        _S.SWITCH_ON_DISABLED,
        Event.QUICK_STOP_COMPLETED,
        QUICK_STOP_OPTIONS_THEN_DISABLED,
    ),
    Transition(12, _S.QUICK_STOP_ACTIVE, _S.SWITCH_ON_DISABLED, Command.DISABLE_VOLTAGE),
    *(
        Transition(13, source, _S.FAULT_REACTION_ACTIVE, Event.FAULT_SIGNALLED)
        for source in PowerState
        if source not in (_S.FAULT_REACTION_ACTIVE, _S.FAULT)
    ),
    Transition(14, _S.FAULT_REACTION_ACTIVE, _S.FAULT, Event.FAULT_REACTION_COMPLETED),
    Transition(15, _S.FAULT, _S.SWITCH_ON_DISABLED, Command.FAULT_RESET),
    Transition(
        16,
        _S.QUICK_STOP_ACTIVE,
        _S.OPERATION_ENABLED,
        Command.ENABLE_OPERATION,
        QUICK_STOP_OPTIONS_THEN_STAY,
    ),
)
"""The standard's transitions. A number appears once per (source, trigger): 7 and 10 fire
on quick stop or disable voltage, 12 on a completed quick stop (option codes 1..4) or
disable voltage, 13 ("all states") from every state but the two fault states, in which a
further fault changes nothing. Any command without a row leaves the state unchanged."""
del _S

COMPOUND_COMMANDS: Final[dict[Command, tuple[Command, ...]]] = {
    Command.SWITCH_ON_AND_ENABLE_OPERATION: (Command.SWITCH_ON, Command.ENABLE_OPERATION),
}
"""Commands the standard defines as a sequence of others (transitions 3 + 4)."""

SUPPORTED_QUICK_STOP_OPTIONS: Final = frozenset(
    {
        QuickStopOption.SLOW_DOWN_RAMP_THEN_DISABLED,
        QuickStopOption.QUICK_STOP_RAMP_THEN_DISABLED,
        QuickStopOption.SLOW_DOWN_RAMP_THEN_STAY,
        QuickStopOption.QUICK_STOP_RAMP_THEN_STAY,
    }
)
"""Quick stop option codes this drive implements: ramps only (a torque drive emulator has
no current or voltage limit stop to offer, and code 0 would let the arm coast)."""


_STATUSWORDS: Final[dict[PowerState, int]] = {
    state: statusword_for(state, follows_command=state is PowerState.OPERATION_ENABLED)
    for state in PowerState
}
"""Statusword of each state (bit 12 set while torque is followed): a function of the state
alone, so computed once."""


class UnsupportedQuickStopOptionError(ValueError):
    """A quick stop option code (0x605A) this drive does not implement."""


def _transitions_for(
    option: QuickStopOption,
) -> dict[tuple[PowerState | None, Command | Event], Transition]:
    """The rows of :data:`TRANSITIONS` that hold for quick stop ``option``, by (source, trigger)."""
    return {(row.source, row.trigger): row for row in TRANSITIONS if row.holds_for(option)}


def _command_step(
    transitions: dict, source: PowerState, controlword: int, previous: int
) -> tuple[PowerState, int | None, bool]:
    """A controlword's command from ``source``: (new state, last transition taken or None,
    whether a fault reset was taken)."""
    command = decode_controlword(controlword, previous, source)
    state, number = source, None
    taken = False
    for part in COMPOUND_COMMANDS.get(command, (command,)):
        row = transitions.get((state, part))
        taken = row is not None
        if not taken:
            break
        state, number = row.target, row.number
    return state, number, taken and command is Command.FAULT_RESET


_EVENTS: Final = {
    Event.INITIALISED: sync0.EVENT_INITIALISED,
    Event.FAULT_REACTION_COMPLETED: sync0.EVENT_FAULT_REACTION_COMPLETED,
    Event.QUICK_STOP_COMPLETED: sync0.EVENT_QUICK_STOP_COMPLETED,
    Event.FAULT_SIGNALLED: sync0.EVENT_FAULT_SIGNALLED,
}

CONTROLWORD_CODES: Final = 32
"""What of a controlword decides its command: bits 0–3 and bit 7 (a fault reset, or no
command while it stays set), :func:`contract.cia402.decode_controlword`; bit 7 of the
previous word makes the edge."""


def _tables() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The power state machine as lookup tables, for every quick stop option code:

    * commands[option, state, code, previous bit 7] = (new state, transition or −1,
      fault reset taken), code = bits 0–3 of the controlword | bit 7 << 4;
    * events[option, state, event] = (new state or −1, transition);
    * statuswords[state].

    Decoded once here from :data:`TRANSITIONS` (a test checks the tables against the
    decoding for every controlword)."""
    states = len(PowerState)
    options = max(int(option) for option in QuickStopOption) + 1
    commands = np.full((options, states, CONTROLWORD_CODES, 2, 3), -1, dtype=np.int64)
    events = np.full((options, states, sync0.EVENT_COUNT, 2), -1, dtype=np.int64)
    for option in SUPPORTED_QUICK_STOP_OPTIONS:
        transitions = _transitions_for(option)
        for state in PowerState:
            for code in range(CONTROLWORD_CODES):
                controlword = (code & 0xF) | ((code >> 4) << 7)
                for edge in (0, 1):
                    target, number, reset = _command_step(
                        transitions, state, controlword, edge << 7
                    )
                    commands[option, state, code, edge] = (
                        target,
                        -1 if number is None else number,
                        int(reset),
                    )
            for event, column in _EVENTS.items():
                row = transitions.get((state, event))
                if row is not None:
                    events[option, state, column] = (row.target, row.number)
    statuswords = np.array([_STATUSWORDS[state] for state in PowerState], dtype=np.int64)
    return commands, events, statuswords


COMMAND_TABLE, EVENT_TABLE, STATUSWORD_TABLE = _tables()
"""The machine's tables (:func:`_tables`), which the drives' compiled Sync0 steps with."""


class PowerStateMachine:
    """A drive's CiA 402 power state machine.

    Transition 0 is taken at construction (the machine starts in Not ready to switch on);
    transition 1 on the first :meth:`step`, whatever its controlword, which is not
    interpreted as a command (it still counts as the previous word for the bit 7 edge).
    Its state lives in ``rows`` (:mod:`drive_emulator.drive_state`), its drive's when it
    has one.
    """

    def __init__(
        self,
        quick_stop_option_code: int = 2,
        fault_reaction_cycles: int = 1,
        rows: StateRows | None = None,
    ) -> None:
        """Create the machine of a freshly powered drive.

        ``quick_stop_option_code`` is object 0x605A, one of
        :data:`SUPPORTED_QUICK_STOP_OPTIONS`; ``fault_reaction_cycles`` [steps] is how many
        steps after a fault still report Fault reaction active: the next step after those
        takes transition 14 (0: the first step after the fault does).
        """
        if quick_stop_option_code not in SUPPORTED_QUICK_STOP_OPTIONS:
            supported = ", ".join(str(int(code)) for code in sorted(SUPPORTED_QUICK_STOP_OPTIONS))
            raise UnsupportedQuickStopOptionError(
                f"quick stop option code (0x605A) {quick_stop_option_code} is not supported; "
                f"this drive implements {supported}"
            )
        if fault_reaction_cycles < 0:
            raise ValueError(f"fault_reaction_cycles must be >= 0, got {fault_reaction_cycles}")
        self._quick_stop_option = QuickStopOption(quick_stop_option_code)
        sync0.load()
        self._rows = StateRows() if rows is None else rows
        start = _transitions_for(self._quick_stop_option)[(None, Event.POWER_ON)]
        rows = self._rows
        rows.set(layout.QUICK_STOP_OPTION, int(self._quick_stop_option))
        rows.set(layout.FAULT_REACTION_STEPS, fault_reaction_cycles)
        rows.set(layout.FAULT_REACTION_STEPS_LEFT, 0)
        rows.set(layout.ERROR_CODE, 0)
        rows.set(layout.PREVIOUS_CONTROLWORD, CONTROLWORD_DISABLE_VOLTAGE)
        rows.set(layout.POWER_STATE, int(start.target))
        rows.set(layout.LAST_TRANSITION, start.number)

    @property
    def state(self) -> PowerState:
        """Current state."""
        return _POWER_STATES[self._rows.get(layout.POWER_STATE)]

    @property
    def error_code(self) -> int:
        """Error code, object 0x603F, of the fault being handled; 0 = no error."""
        return self._rows.get(layout.ERROR_CODE)

    @property
    def last_transition(self) -> int | None:
        """Number of the latest transition the last step() or raise_fault() took, or None."""
        number = self._rows.get(layout.LAST_TRANSITION)
        return None if number < 0 else number

    @property
    def quick_stop_option(self) -> QuickStopOption:
        """Configured quick stop option code (0x605A); the ramp kind is the caller's job."""
        return self._quick_stop_option

    @property
    def statusword(self) -> int:
        """Statusword (0x6041) of the current state; bit 12 set while torque is followed."""
        return _STATUSWORDS[self.state]

    @property
    def torque_enabled(self) -> bool:
        """Whether the target torque reaches the motor (Operation enabled only)."""
        return self.state is PowerState.OPERATION_ENABLED

    @property
    def brake_engaged(self) -> bool:
        """Whether the holding brake is engaged (everywhere but Operation enabled)."""
        return not self.torque_enabled

    def step(self, controlword: int, *, standstill: bool) -> PowerState:
        """Advance one bus cycle with the controlword (0x6040) of this cycle's RxPDO.

        ``standstill`` says whether the motor is at rest; it completes a quick stop of
        option code 1 or 2 (transition 12). Returns the new state.
        """
        if not 0 <= controlword <= 0xFFFF:
            raise ValueError(f"controlword must be a 16-bit unsigned value, got {controlword}")
        rows = self._rows
        sync0.power_step(
            rows.integers, rows.index, controlword, bool(standstill), COMMAND_TABLE, EVENT_TABLE
        )
        return self.state

    def raise_fault(self, error_code: int) -> PowerState:
        """Signal a fault with ``error_code`` (0x603F, nonzero): transition 13.

        In Fault reaction active or Fault nothing changes and the first error code is kept.
        Returns the new state.
        """
        if not 0 < error_code <= 0xFFFF:
            raise ValueError(f"error code must be in 0x0001..0xFFFF, got {error_code:#x}")
        rows = self._rows
        sync0.power_raise_fault(rows.integers, rows.index, error_code, EVENT_TABLE)
        return self.state


_POWER_STATES: Final = tuple(PowerState)
"""The states by value (a test checks that the values are 0 to 7)."""
