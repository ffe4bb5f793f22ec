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

Faults and keys are those of :mod:`contract.fault_request`. A value is read as a whole
number (``100``, ``0x5530``), a number (``0.2``), a list of numbers (``0,5,0,0,0,0``)
or else as text (``gaussian:std=100us``); the request is then checked in full, and a
bad one is never sent. Exit status: 0 applied (the reply is printed), 1 refused by the
rig (the reason is printed), 2 bad input, 3 nobody answered.
"""

from __future__ import annotations

import argparse
import sys

import zenoh

from contract.errors import FaultRequestError, HilError
from contract.fault_request import (
    PLANT,
    FaultRequest,
    Target,
    check_target,
    describe_target,
    target_key,
)
from contract.fault_text import parse_words
from contract.json_request import json_request
from contract.keys import Keys
from hil.deployment import add_client_options, client_layout, client_session_config
from hil.one_shot import (
    EXIT_BAD_INPUT,
    OneShot,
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


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options and operands of ``hil inject``."""
    add_client_options(parser)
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
    from contract.session import open_session

    command = "hil inject"
    try:
        target, request = parse_words(args.target, args.words)
        layout = client_layout(args)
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
        lambda: open_session(client_session_config(layout, args.tls)),
        shot,
        args.timeout,
    )


if __name__ == "__main__":
    # ``python -m hil.inject …``: the same command without the ``hil`` front end.
    _parser = argparse.ArgumentParser(prog="hil inject", description=__doc__.split("\n")[0])
    add_arguments(_parser)
    sys.exit(main(_parser.parse_args()))
