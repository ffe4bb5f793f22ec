"""A fault in words, as a command line or a timeline says it.

``slave 3 frame_loss probability=0.2 duration_s=0.5``, ``plant push torques_nm=0,5,0,0,0,0``:
a target (``slave N`` or ``plant``), a fault, and ``key=value`` parameters. A value is read
as a whole number (``100``, ``0x5530``), a number (``0.2``), a list of numbers
(``0,5,0,0,0,0``) or else as text (``gaussian:std=100us``); the request is then checked in
full by :func:`contract.fault_request.parse_fault_request`. ``hil inject``, the dashboard
and fault timelines (``--fault``, a scenario's ``[[faults]]``) read faults this way.
"""

from __future__ import annotations

from collections.abc import Sequence

from contract.arm import JOINT_COUNT
from contract.errors import FaultRequestError
from contract.fault_request import (
    PLANT,
    FaultRequest,
    Target,
    check_target,
    describe_target,
    parse_fault_request,
)


def parse_value(text: str) -> object:
    """A ``key=value`` value as JSON would hold it: int, float, list of floats or text."""
    try:
        return int(text, 0)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        pass
    if "," in text:
        try:
            return [float(part) for part in text.split(",")]
        except ValueError:
            pass
    return text


def take_target(words: Sequence[str]) -> tuple[Target, list[str]]:
    """The target the first words name (``slave 3`` or ``plant``) and the words after it."""
    words = list(words)
    target_word = words.pop(0) if words else ""
    if target_word == "slave":
        if not words:
            raise FaultRequestError(f"'slave' needs a slave number 1..{JOINT_COUNT}")
        number = words.pop(0)
        if not number.isdigit() or not 1 <= int(number) <= JOINT_COUNT:
            raise FaultRequestError(f"slave must be a number 1..{JOINT_COUNT}, got {number!r}")
        return int(number), words
    if target_word == PLANT:
        return PLANT, words
    raise FaultRequestError(f"target must be 'slave N' or 'plant', got {target_word!r}")


def parse_words(target_word: str, words: Sequence[str]) -> tuple[Target, FaultRequest]:
    """``slave 3 frame_loss probability=0.2`` or ``plant push …`` → target and request.

    ``target_word`` is ``slave`` or ``plant``; ``words`` are the rest of the command
    line. Raises FaultRequestError with what was expected and what came.
    """
    target, words = take_target([target_word, *words])
    if not words:
        raise FaultRequestError(f"{describe_target(target)}: which fault? (after the target)")
    fault, *assignments = words
    request: dict[str, object] = {"fault": fault}
    for assignment in assignments:
        key, sep, value = assignment.partition("=")
        if not sep or not key:
            raise FaultRequestError(f"{fault}: parameters are key=value, got {assignment!r}")
        if key in request:
            raise FaultRequestError(f"{fault}: {key} given twice")
        request[key] = parse_value(value)
    parsed = parse_fault_request(request)
    check_target(parsed, target)
    return target, parsed
