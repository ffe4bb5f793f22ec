"""``hil inject``: inject a fault into a running rig, on the process that applies it.

::

    hil inject [--prefix P] [--base-port N] [--timeout S] slave N FAULT [key=value ...]
    hil inject [--prefix P] [--base-port N] [--timeout S] plant FAULT [key=value ...]

    hil inject slave 3 frame_loss probability=0.2 duration_s=0.5
    hil inject slave 3 jitter model=gaussian:std=100us duration_s=2
    hil inject slave 2 drive_fault error_code=0x5530
    hil inject slave 1 clear
    hil inject plant push torques_nm=0,5,0,0,0,0 duration_s=0.2
    hil inject plant payload mass_kg=1.2 offset_m=0,0,0.05

Faults and keys are those of :mod:`hil.fault_request`. A value is read as a whole
number (``100``, ``0x5530``), a number (``0.2``), a list of numbers (``0,5,0,0,0,0``)
or else as text (``gaussian:std=100us``); the request is then checked in full, and a
bad one is never sent. Exit status: 0 applied (the reply is printed), 1 refused by the
rig (the reason is printed), 2 bad input, 3 nobody answered.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import zenoh

from hil.arm import JOINT_COUNT
from hil.errors import FaultRequestError, HilError
from hil.fault_request import (
    PLANT,
    FaultRequest,
    Target,
    check_target,
    describe_target,
    parse_fault_request,
    target_key,
)
from hil.keys import Keys
from hil.launcher import DEFAULT_BASE_PORT, RigLayout
from hil.rig_request import (
    EXIT_BAD_INPUT,
    OneShot,
    json_request,
    one_shot,
)


def send_fault_request(
    session: zenoh.Session, keys: Keys, target: Target, request: FaultRequest, timeout_s: float
) -> dict:
    """Send ``request`` to ``target`` (a slave 1..6 or ``"plant"``); the JSON reply.

    The reply is ``{"ok": true, "fault": ..., "cycle": ...}`` or ``{"ok": false,
    "error": ...}``. Raises FaultRequestError, before sending, if ``target`` cannot take
    the request, and RigTimeoutError if nobody answers within ``timeout_s`` [s].
    """
    check_target(request, target)
    return json_request(session, target_key(keys, target), request.to_json(), timeout_s)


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


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options and operands of ``hil inject``."""
    parser.add_argument("--prefix", default="hil", help="key-expression prefix (default: hil)")
    parser.add_argument("--base-port", type=int, default=DEFAULT_BASE_PORT)
    parser.add_argument(
        "--timeout",
        type=float,
        default=2.0,
        help="for the target to show up, and for its answer [s]",
    )
    parser.add_argument("target", choices=["slave", PLANT], help="'slave N' or 'plant'")
    parser.add_argument(
        "words",
        nargs="+",
        metavar="…",
        help="[N] FAULT [key=value ...], e.g. 3 frame_loss probability=0.2 duration_s=0.5",
    )


def main(args: argparse.Namespace) -> int:
    """Send one injection request and print the reply; the exit status (module docstring)."""
    from hil.session import SessionConfig, open_session

    command = "hil inject"
    try:
        target, request = parse_words(args.target, args.words)
        layout = RigLayout(base_port=args.base_port, prefix=args.prefix)
        keys = Keys(layout.prefix)
        if not args.timeout > 0:
            raise FaultRequestError(f"--timeout must be > 0 s, got {args.timeout}")
    except HilError as error:
        print(f"{command}: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    shot = OneShot(
        command,
        keys.plant_alive if target == PLANT else keys.slave_alive(int(target)),
        f"{describe_target(target)} under '{layout.prefix}' on base port {layout.base_port}",
        target_key(keys, target),
        request.to_json(),
    )
    return one_shot(
        lambda: open_session(SessionConfig(connect=tuple(layout.all_endpoints()))),
        shot,
        args.timeout,
    )


if __name__ == "__main__":
    # ``python -m hil.inject …``: the same command without the ``hil`` front end.
    _parser = argparse.ArgumentParser(prog="hil inject", description=__doc__.split("\n")[0])
    add_arguments(_parser)
    sys.exit(main(_parser.parse_args()))
