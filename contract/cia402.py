"""CiA 402 (IEC 61800-7-201) vocabulary shared by the master and the drives.

Pure functions and constants only: the power states, the statusword and controlword bits,
the standard's state coding of the statusword and its command coding of the controlword,
and the master's side of the enabling sequence. The drive's state machine that acts on
these lives in :mod:`drive_emulator.power_state_machine`.

Bit masks are named ``STATUSWORD_*`` (object 0x6041) and ``CONTROLWORD_BIT_*`` (object
0x6040); ``CONTROLWORD_<COMMAND>`` are the canonical controlword values of the commands.
"""

from __future__ import annotations

from enum import IntEnum
from typing import Final


class PowerState(IntEnum):
    """State of the CiA 402 power drive system finite state automaton (PDS FSA).

    The values are this project's numbering (the standard numbers no states); the
    statusword carries a state as the bit pattern given for each member, with bits 6, 5,
    3, 2, 1, 0 significant and ``x`` meaning "either".
    """

    NOT_READY_TO_SWITCH_ON = 0
    """Statusword ``xxxx xxxx x0xx 0000``: initialising, self-test; brake applied."""
    SWITCH_ON_DISABLED = 1
    """Statusword ``xxxx xxxx x1xx 0000``: initialised, high power off, parameters settable."""
    READY_TO_SWITCH_ON = 2
    """Statusword ``xxxx xxxx x01x 0001``: shutdown accepted, high power may be applied."""
    SWITCHED_ON = 3
    """Statusword ``xxxx xxxx x01x 0011``: high power applied, drive function disabled."""
    OPERATION_ENABLED = 4
    """Statusword ``xxxx xxxx x01x 0111``: drive function enabled, power to the motor."""
    QUICK_STOP_ACTIVE = 5
    """Statusword ``xxxx xxxx x00x 0111``: the quick stop function is being executed."""
    FAULT_REACTION_ACTIVE = 6
    """Statusword ``xxxx xxxx x0xx 1111``: a fault occurred; its reaction is executed."""
    FAULT = 7
    """Statusword ``xxxx xxxx x0xx 1000``: a fault occurred; drive function disabled."""


class Command(IntEnum):
    """Device control command of the controlword, as named in the standard's table.

    Two pairs share a bit pattern (``0xxx 0111``: switch on / disable operation;
    ``0xxx 1111``: switch on + enable operation / enable operation); which one a pattern
    means depends on the state, see :func:`decode_controlword`.
    """

    NONE = 0
    """No command: bit 7 held at 1 without a rising edge (the table requires bit 7 = 0)."""
    SHUTDOWN = 1
    """``0xxx x110``: transitions 2, 6, 8."""
    SWITCH_ON = 2
    """``0xxx 0111``: transition 3."""
    SWITCH_ON_AND_ENABLE_OPERATION = 3
    """``0xxx 1111`` in Ready to switch on: transitions 3 then 4 in one go."""
    DISABLE_VOLTAGE = 4
    """``0xxx xx0x``: transitions 7, 9, 10, 12."""
    QUICK_STOP = 5
    """``0xxx x01x``: transitions 7, 10, 11."""
    DISABLE_OPERATION = 6
    """``0xxx 0111`` in Operation enabled: transition 5."""
    ENABLE_OPERATION = 7
    """``0xxx 1111``: transitions 4, 16."""
    FAULT_RESET = 8
    """Rising edge 0 → 1 of bit 7, other bits irrelevant: transition 15."""


class QuickStopOption(IntEnum):
    """Quick stop option code, object 0x605A: how a quick stop ends (standard values)."""

    DISABLE_DRIVE_FUNCTION = 0
    """Disable the drive function at once (the motor coasts)."""
    SLOW_DOWN_RAMP_THEN_DISABLED = 1
    """Stop on the slow down ramp, then Switch on disabled (transition 12)."""
    QUICK_STOP_RAMP_THEN_DISABLED = 2
    """Stop on the quick stop ramp, then Switch on disabled (transition 12)."""
    CURRENT_LIMIT_THEN_DISABLED = 3
    """Stop at the current limit, then Switch on disabled (transition 12)."""
    VOLTAGE_LIMIT_THEN_DISABLED = 4
    """Stop at the voltage limit, then Switch on disabled (transition 12)."""
    SLOW_DOWN_RAMP_THEN_STAY = 5
    """Stop on the slow down ramp, stay in Quick stop active (transition 16 possible)."""
    QUICK_STOP_RAMP_THEN_STAY = 6
    """Stop on the quick stop ramp, stay in Quick stop active (transition 16 possible)."""
    CURRENT_LIMIT_THEN_STAY = 7
    """Stop at the current limit, stay in Quick stop active (transition 16 possible)."""
    VOLTAGE_LIMIT_THEN_STAY = 8
    """Stop at the voltage limit, stay in Quick stop active (transition 16 possible)."""


QUICK_STOP_OPTIONS_THEN_DISABLED: Final = frozenset(
    {
        QuickStopOption.SLOW_DOWN_RAMP_THEN_DISABLED,
        QuickStopOption.QUICK_STOP_RAMP_THEN_DISABLED,
        QuickStopOption.CURRENT_LIMIT_THEN_DISABLED,
        QuickStopOption.VOLTAGE_LIMIT_THEN_DISABLED,
    }
)
"""Option codes after whose stop the drive goes to Switch on disabled (transition 12)."""
QUICK_STOP_OPTIONS_THEN_STAY: Final = frozenset(
    {
        QuickStopOption.SLOW_DOWN_RAMP_THEN_STAY,
        QuickStopOption.QUICK_STOP_RAMP_THEN_STAY,
        QuickStopOption.CURRENT_LIMIT_THEN_STAY,
        QuickStopOption.VOLTAGE_LIMIT_THEN_STAY,
    }
)
"""Option codes after whose stop the drive stays in Quick stop active (transition 16)."""

# --- Statusword (0x6041) bit masks -------------------------------------------------------

STATUSWORD_READY_TO_SWITCH_ON: Final = 1 << 0
"""Bit 0: ready to switch on."""
STATUSWORD_SWITCHED_ON: Final = 1 << 1
"""Bit 1: switched on."""
STATUSWORD_OPERATION_ENABLED: Final = 1 << 2
"""Bit 2: operation enabled."""
STATUSWORD_FAULT: Final = 1 << 3
"""Bit 3: fault."""
STATUSWORD_VOLTAGE_ENABLED: Final = 1 << 4
"""Bit 4: voltage enabled, high voltage is applied to the drive."""
STATUSWORD_QUICK_STOP: Final = 1 << 5
"""Bit 5: quick stop, active LOW (1 = quick stop NOT active)."""
STATUSWORD_SWITCH_ON_DISABLED: Final = 1 << 6
"""Bit 6: switch on disabled."""
STATUSWORD_WARNING: Final = 1 << 7
"""Bit 7: warning (a condition that is no fault, e.g. a temperature limit approached)."""
STATUSWORD_REMOTE: Final = 1 << 9
"""Bit 9: remote, the controlword is processed (the drive obeys the fieldbus)."""
STATUSWORD_TARGET_REACHED: Final = 1 << 10
"""Bit 10: target reached (operation-mode specific)."""
STATUSWORD_INTERNAL_LIMIT_ACTIVE: Final = 1 << 11
"""Bit 11: internal limit active (e.g. the torque set-point was clipped to 0x6072)."""
STATUSWORD_OPERATION_MODE_SPECIFIC_12: Final = 1 << 12
"""Bit 12, operation-mode specific; in CST: drive follows the command value (target torque)."""
STATUSWORD_OPERATION_MODE_SPECIFIC_13: Final = 1 << 13
"""Bit 13, operation-mode specific; reserved in CST (following error in CSP)."""

STATUSWORD_FOLLOWS_COMMAND: Final = STATUSWORD_OPERATION_MODE_SPECIFIC_12
"""Bit 12 under its CST meaning: 1 = the target torque is used as the torque set-point."""

_STATE_MASK_SHORT: Final = 0x4F
"""Bits 6, 3..0: enough for the states whose bit 5 is irrelevant."""
_STATE_MASK_LONG: Final = 0x6F
"""Bits 6, 5, 3..0: for the states told apart by bit 5."""

_STATE_CODING: Final[dict[PowerState, tuple[int, int]]] = {
    PowerState.NOT_READY_TO_SWITCH_ON: (_STATE_MASK_SHORT, 0x00),
    PowerState.SWITCH_ON_DISABLED: (_STATE_MASK_SHORT, 0x40),
    PowerState.READY_TO_SWITCH_ON: (_STATE_MASK_LONG, 0x21),
    PowerState.SWITCHED_ON: (_STATE_MASK_LONG, 0x23),
    PowerState.OPERATION_ENABLED: (_STATE_MASK_LONG, 0x27),
    PowerState.QUICK_STOP_ACTIVE: (_STATE_MASK_LONG, 0x07),
    PowerState.FAULT_REACTION_ACTIVE: (_STATE_MASK_SHORT, 0x0F),
    PowerState.FAULT: (_STATE_MASK_SHORT, 0x08),
}
"""The standard's state coding: state -> (mask, value) of the statusword. Bits the mask
leaves out (bit 5 in four states) are emitted as 0 by :func:`statusword_for`."""

HIGH_POWER_STATES: Final = frozenset(
    {
        PowerState.SWITCHED_ON,
        PowerState.OPERATION_ENABLED,
        PowerState.QUICK_STOP_ACTIVE,
        PowerState.FAULT_REACTION_ACTIVE,
    }
)
"""States in which the standard has the high power switched on (transition 3 switches it
on; 6, 8, 9, 10, 12 switch it off; after 14 "may be switched off", which this rig does)."""


class InvalidStatuswordError(ValueError):
    """A statusword whose bits 6, 5, 3..0 match none of the standard's state patterns."""


def statusword_for(
    state: PowerState,
    *,
    voltage_enabled: bool = True,
    remote: bool = True,
    warning: bool = False,
    target_reached: bool = False,
    internal_limit: bool = False,
    follows_command: bool = False,
) -> int:
    """Statusword (0x6041) reporting ``state`` with the given flags.

    ``voltage_enabled`` says whether the drive's supply is present; bit 4 is set only if it
    is and ``state`` is one of :data:`HIGH_POWER_STATES`, since the state coding leaves bit
    4 free and the standard defines it as "high voltage applied". Bits 8, 13, 14, 15 are 0.
    """
    _, value = _STATE_CODING[state]
    flags = (
        (voltage_enabled and state in HIGH_POWER_STATES, STATUSWORD_VOLTAGE_ENABLED),
        (warning, STATUSWORD_WARNING),
        (remote, STATUSWORD_REMOTE),
        (target_reached, STATUSWORD_TARGET_REACHED),
        (internal_limit, STATUSWORD_INTERNAL_LIMIT_ACTIVE),
        (follows_command, STATUSWORD_FOLLOWS_COMMAND),
    )
    for is_set, mask in flags:
        if is_set:
            value |= mask
    return value


_ENABLED_MASK, _ENABLED_VALUE = _STATE_CODING[PowerState.OPERATION_ENABLED]


def reports_operation_enabled(statusword: int) -> bool:
    """Whether ``statusword`` reports Operation enabled: the test of
    :func:`power_state_from_statusword` for that one state (the patterns are disjoint),
    which a master makes for every slave every cycle."""
    return statusword & _ENABLED_MASK == _ENABLED_VALUE


def power_state_from_statusword(statusword: int) -> PowerState:
    """The state a statusword reports, by the standard's masks 0x4F and 0x6F.

    Raises :class:`InvalidStatuswordError` for a pattern that codes no state (e.g. bit 6
    set together with any of bits 0..3).
    """
    for state, (mask, value) in _STATE_CODING.items():
        if statusword & mask == value:
            return state
    raise InvalidStatuswordError(
        f"statusword 0x{statusword:04X} codes no CiA 402 state "
        f"(bits 6,5,3..0 = 0x{statusword & _STATE_MASK_LONG:02X}; see PowerState)"
    )


# --- Controlword (0x6040) ----------------------------------------------------------------

CONTROLWORD_BIT_SWITCH_ON: Final = 1 << 0
"""Bit 0: switch on."""
CONTROLWORD_BIT_ENABLE_VOLTAGE: Final = 1 << 1
"""Bit 1: enable voltage."""
CONTROLWORD_BIT_QUICK_STOP: Final = 1 << 2
"""Bit 2: quick stop, active LOW (0 = quick stop requested)."""
CONTROLWORD_BIT_ENABLE_OPERATION: Final = 1 << 3
"""Bit 3: enable operation."""
CONTROLWORD_BIT_FAULT_RESET: Final = 1 << 7
"""Bit 7: fault reset, acts on its rising edge."""
CONTROLWORD_BIT_HALT: Final = 1 << 8
"""Bit 8: halt (not interpreted by the power state machine)."""

CONTROLWORD_SHUTDOWN: Final = 0x0006
"""Shutdown."""
CONTROLWORD_SWITCH_ON: Final = 0x0007
"""Switch on (same code as disable operation)."""
CONTROLWORD_ENABLE_OPERATION: Final = 0x000F
"""Enable operation (same code as switch on + enable operation)."""
CONTROLWORD_DISABLE_VOLTAGE: Final = 0x0000
"""Disable voltage."""
CONTROLWORD_QUICK_STOP: Final = 0x0002
"""Quick stop."""
CONTROLWORD_DISABLE_OPERATION: Final = 0x0007
"""Disable operation (same code as switch on)."""
CONTROLWORD_FAULT_RESET: Final = 0x0080
"""Fault reset; only its rising edge counts, so the word before it must have bit 7 clear."""

_COMMAND_CODING: Final[tuple[tuple[int, int, Command], ...]] = (
    (0x82, CONTROLWORD_DISABLE_VOLTAGE, Command.DISABLE_VOLTAGE),
    (0x86, CONTROLWORD_QUICK_STOP, Command.QUICK_STOP),
    (0x87, CONTROLWORD_SHUTDOWN, Command.SHUTDOWN),
    (0x8F, CONTROLWORD_SWITCH_ON, Command.SWITCH_ON),
    (0x8F, CONTROLWORD_ENABLE_OPERATION, Command.ENABLE_OPERATION),
)
"""The standard's command coding, (mask over bits 7, 3..0, value, command); the patterns
are disjoint and cover every word with bit 7 clear."""

_SHARED_CODE_IN_STATE: Final[dict[tuple[PowerState, Command], Command]] = {
    (PowerState.OPERATION_ENABLED, Command.SWITCH_ON): Command.DISABLE_OPERATION,
    (PowerState.READY_TO_SWITCH_ON, Command.ENABLE_OPERATION): (
        Command.SWITCH_ON_AND_ENABLE_OPERATION
    ),
}
"""Where a shared code means its other command: 0111 disables operation only in Operation
enabled, 1111 switches on and enables only in Ready to switch on."""


def decode_controlword(controlword: int, previous_controlword: int, state: PowerState) -> Command:
    """The command a controlword gives a drive in ``state``.

    Decodes bits 7, 3, 2, 1, 0 by the standard's table; bit 7 is a fault reset on its rising
    edge from ``previous_controlword`` (whatever the other bits) and, while it stays high,
    makes the word no command. The state only resolves the two shared codes; whether the
    command is valid in ``state`` is the state machine's business.
    """
    if controlword & CONTROLWORD_BIT_FAULT_RESET:
        rising = not previous_controlword & CONTROLWORD_BIT_FAULT_RESET
        return Command.FAULT_RESET if rising else Command.NONE
    for mask, value, command in _COMMAND_CODING:
        if controlword & mask == value:
            return _SHARED_CODE_IN_STATE.get((state, command), command)
    raise AssertionError("unreachable: the command patterns cover every word with bit 7 clear")


_ENABLING_CONTROLWORD: Final[dict[PowerState, int]] = {
    PowerState.NOT_READY_TO_SWITCH_ON: CONTROLWORD_DISABLE_VOLTAGE,
    PowerState.SWITCH_ON_DISABLED: CONTROLWORD_SHUTDOWN,
    PowerState.READY_TO_SWITCH_ON: CONTROLWORD_SWITCH_ON,
    PowerState.SWITCHED_ON: CONTROLWORD_ENABLE_OPERATION,
    PowerState.OPERATION_ENABLED: CONTROLWORD_ENABLE_OPERATION,
    PowerState.QUICK_STOP_ACTIVE: CONTROLWORD_DISABLE_VOLTAGE,
    PowerState.FAULT_REACTION_ACTIVE: CONTROLWORD_DISABLE_VOLTAGE,
}
"""Next step towards Operation enabled; Fault needs the edge logic of the function."""


def next_enabling_controlword(statusword: int, previous_controlword: int) -> int:
    """Controlword a master sends next to walk a drive to Operation enabled.

    One step of the enabling sequence from the state ``statusword`` reports. Fault: a fault
    reset, preceded by one word with bit 7 clear if ``previous_controlword`` had it set (the
    drive acts on the rising edge only). Quick stop active: disable voltage (transition 12,
    valid for every quick stop option code). Not ready to switch on and Fault reaction
    active end by themselves, so the master waits sending disable voltage. Raises
    :class:`InvalidStatuswordError` for a statusword that codes no state.
    """
    state = power_state_from_statusword(statusword)
    if state is PowerState.FAULT:
        if previous_controlword & CONTROLWORD_BIT_FAULT_RESET:
            return CONTROLWORD_DISABLE_VOLTAGE
        return CONTROLWORD_FAULT_RESET
    return _ENABLING_CONTROLWORD[state]
