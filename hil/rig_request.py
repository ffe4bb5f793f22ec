"""JSON requests to a running rig's queryables: the master's commands, injections.

One request, one JSON reply ``{"ok": true, ...}`` or ``{"ok": false, "error": why}``.
The CLI (``hil start``, ``hil stop``, ``hil enable``, ``hil inject``) and the dashboard
send them the same way, through :func:`json_request`.
"""

from __future__ import annotations

import json
import os
import sys
import threading
from collections.abc import Callable

import zenoh

from hil.errors import RigTimeoutError

CLIENT_MARGIN_S = 5.0
"""What a one-shot client may take beyond its links' and query's timeouts [s]."""

EXIT_OK = 0
"""The request was done."""
EXIT_REFUSED = 1
"""The rig refused the request (the reason is printed)."""
EXIT_BAD_INPUT = 2
"""The request was malformed and never sent."""
EXIT_NO_ANSWER = 3
"""Nobody answered within the timeout."""


def json_request(session: zenoh.Session, key: str, request: dict, timeout_s: float) -> dict:
    """Send ``request`` to the queryable on ``key``; its reply (raises RigTimeoutError)."""
    payload = json.dumps(request).encode()
    for reply in session.get(key, payload=payload, timeout=timeout_s):
        if reply.ok is None:
            return {"ok": False, "error": reply.err.payload.to_string()}
        try:
            answer = json.loads(reply.ok.payload.to_bytes())
        except (ValueError, UnicodeDecodeError) as error:
            return {"ok": False, "error": f"the reply is not JSON: {error}"}
        if isinstance(answer, dict):
            return answer
        return {"ok": False, "error": f"the reply is not a JSON object: {answer!r}"}
    raise RigTimeoutError(f"no answer on {key} within {timeout_s:g} s")


def one_shot(
    open_client: Callable[[], zenoh.Session],
    links: int,
    key: str,
    request: dict,
    timeout_s: float,
    command: str,
) -> int:
    """Open a client session, send one request, print the reply; the exit status.

    A zenoh session's open or close has no timeout of its own, so the whole exchange
    gets a budget, after which the command says so and exits with :data:`EXIT_NO_ANSWER`.
    """
    from hil.session import wait_for_links

    watchdog = client_watchdog(command, 2 * timeout_s + CLIENT_MARGIN_S)
    session = open_client()
    try:
        wait_for_links(session, links, timeout_s)
        reply = json_request(session, key, request, timeout_s)
    except RigTimeoutError as error:
        print(f"{command}: {error}", file=sys.stderr)
        return EXIT_NO_ANSWER
    finally:
        session.close()
        watchdog.cancel()
    if not reply.get("ok"):
        print(f"{command}: refused: {reply.get('error')}", file=sys.stderr)
        return EXIT_REFUSED
    print(json.dumps(reply))
    return EXIT_OK


def client_watchdog(command: str, budget_s: float) -> threading.Timer:
    """A started timer that ends the process, saying so, after ``budget_s`` [s]."""
    watchdog = threading.Timer(budget_s, _give_up, args=(command, budget_s))
    watchdog.daemon = True
    watchdog.start()
    return watchdog


def _give_up(command: str, budget_s: float) -> None:
    print(
        f"{command}: no answer within {budget_s:.0f} s (the zenoh session did not return)",
        file=sys.stderr,
        flush=True,
    )
    os._exit(EXIT_NO_ANSWER)
