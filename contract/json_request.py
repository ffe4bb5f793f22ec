"""JSON requests to a running rig's queryables: the master's commands, injections.

One request, one JSON reply ``{"ok": true, ...}`` or ``{"ok": false, "error": why}``.
The CLI (``hil start``, ``hil stop``, ``hil enable``, ``hil inject``), the dashboard and
the master (a case's payload for the plant) send them the same way.
"""

from __future__ import annotations

import json

import zenoh

from contract.errors import RigTimeoutError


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
