"""``python -m hil.router``: a zenoh router for the clients of a served rig.

Dashboards, recorders and ``hil status`` come and go; without a router each dials every
process of the rig, and each process keeps a link and the declarations of every client.
With ``hil up --router`` the rig's processes dial this router besides each other (their
cycle path stays peer to peer, no extra hop) and a client dials the router alone
(``--connect`` its endpoint, or ``--router`` on the hil commands). It routes, holds
nothing and takes no part in a cycle: a router that stops cuts the clients off, never
the rig.
"""

from __future__ import annotations

import argparse
import sys

from contract.errors import HilError
from contract.process import add_common_arguments, session_config
from contract.rig_layout import ROUTER_ROLE
from contract.session import close_session, open_session
from contract.stop_signal import StopSignal


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_common_arguments(parser)


def main(args: argparse.Namespace) -> int:
    """Route until SIGINT or SIGTERM."""
    stop = StopSignal()
    stop.install()
    try:
        config = session_config(args, ROUTER_ROLE, "router")
        session = open_session(config)
    except HilError as error:
        print(f"router: {error}", file=sys.stderr)
        return 2
    print(
        f"router: routing for the rig under {args.prefix!r} on {', '.join(args.listen)}",
        file=sys.stderr,
        flush=True,
    )
    try:
        while not stop.wait(1.0):
            pass
    finally:
        close_session(session, "router")
    print(f"router: stopped ({stop.reason})", file=sys.stderr)
    return 0


if __name__ == "__main__":
    from contract.stop_signal import hold_stop_signals

    hold_stop_signals()
    from contract.process import run_process

    sys.exit(run_process("python -m hil.router", __doc__, add_arguments, main))
