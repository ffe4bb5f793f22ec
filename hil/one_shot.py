"""One-shot command-line clients of a running rig: ``hil start``, ``stop``, ``enable``,
``inject``.

Each opens a client session, waits for its target's liveliness token, sends one JSON
request (:func:`contract.json_request.json_request`, as the dashboard does), prints the
reply and exits with a status that says what happened, within a bounded time.
"""

from __future__ import annotations

import json
import os
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import zenoh

from contract.errors import RigTimeoutError
from contract.json_request import json_request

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


TOKEN_POLL_S = 0.05
"""How often a one-shot client looks for its target's liveliness token [s]."""

LIVELINESS_QUERY_S = 0.25
"""How long one liveliness query waits for answers [s]."""


def wait_for_token(session: zenoh.Session, token_key: str, timeout_s: float) -> bool:
    """Wait until the liveliness token ``token_key`` is seen (False after ``timeout_s``).

    A fresh client session learns of each process only once its link is up; a query
    sent before would find no queryable and come back empty. Every process declares its
    token after its queryables, so seeing the token means the query can be answered.
    """
    deadline = time.monotonic() + timeout_s
    while True:
        for reply in session.liveliness().get(token_key, timeout=LIVELINESS_QUERY_S):
            if reply.ok is not None:
                return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(TOKEN_POLL_S)


@dataclass(frozen=True)
class OneShot:
    """One request of a command-line client to one process of a rig."""

    command: str
    """The command, for messages (``hil inject``)."""
    token_key: str
    """The liveliness token of the process that answers."""
    target: str
    """That process, for messages (``slave 3``, ``the master``)."""
    key: str
    """Its queryable."""
    request: dict
    """The JSON request."""


def one_shot(open_client: Callable[[], zenoh.Session], shot: OneShot, timeout_s: float) -> int:
    """Open a client session, wait for the target, send the request, print the reply.

    Returns the exit status (:data:`EXIT_OK`, :data:`EXIT_REFUSED`,
    :data:`EXIT_NO_ANSWER`). A zenoh session's open or close has no timeout of its own,
    so the whole exchange gets a budget, after which the command says so and exits.
    """
    watchdog = client_watchdog(shot.command, 2 * timeout_s + CLIENT_MARGIN_S)
    session = open_client()
    try:
        if not wait_for_token(session, shot.token_key, timeout_s):
            print(f"{shot.command}: no {shot.target} within {timeout_s:g} s", file=sys.stderr)
            return EXIT_NO_ANSWER
        reply = json_request(session, shot.key, shot.request, timeout_s)
    except RigTimeoutError as error:
        print(f"{shot.command}: {error}", file=sys.stderr)
        return EXIT_NO_ANSWER
    finally:
        session.close()
        watchdog.cancel()
    print(json.dumps(reply))
    if not reply.get("ok"):
        print(f"{shot.command}: refused: {reply.get('error')}", file=sys.stderr)
        return EXIT_REFUSED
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
