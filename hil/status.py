"""``hil status``: which processes of a rig are alive, and in which states."""

from __future__ import annotations

import json
import time

import zenoh

from contract.cia402 import InvalidStatuswordError, power_state_from_statusword
from contract.errors import HilError
from contract.ethercat import AL_STATE_MASK, AL_STATUS_ERROR_FLAG, AlState
from contract.keys import Keys
from contract.wire import MailboxRequest, MailboxResponse, MailboxService

LIVELINESS_QUERY_S = 0.25
"""How long one liveliness query waits for answers [s]."""


def _query(session: zenoh.Session, key: str, payload: bytes, timeout_s: float) -> bytes | None:
    for reply in session.get(key, payload=payload, timeout=timeout_s):
        if reply.ok is not None:
            return reply.ok.payload.to_bytes()
    return None


def _mailbox(session, keys: Keys, slave: int, request: MailboxRequest, timeout_s: float):
    payload = _query(session, keys.mailbox_read(slave), request.encode(), timeout_s)
    return MailboxResponse.decode(payload) if payload is not None else None


def _slave_status(session, keys: Keys, slave: int, timeout_s: float) -> dict:
    status: dict = {"slave": slave}
    try:
        al = _mailbox(
            session, keys, slave, MailboxRequest(MailboxService.AL_STATUS, 0, 0), timeout_s
        )
        if al is None:
            return {**status, "error": "no answer"}
        state = al.index & AL_STATE_MASK
        status["al_state"] = (
            AlState(state).name if state in AlState._value2member_map_ else hex(state)
        )
        status["al_error"] = bool(al.index & AL_STATUS_ERROR_FLAG)
        status["al_status_code"] = f"0x{al.abort_code:04X}"
        for name, index in (("statusword", 0x6041), ("error_code", 0x603F)):
            reply = _mailbox(
                session, keys, slave, MailboxRequest(MailboxService.SDO_UPLOAD, index, 0), timeout_s
            )
            if reply is not None and reply.abort_code == 0:
                status[name] = int.from_bytes(reply.data, "little")
        if "statusword" in status:
            try:
                status["cia402_state"] = power_state_from_statusword(status["statusword"]).name
            except InvalidStatuswordError as error:
                status["cia402_state"] = str(error)
            status["statusword"] = f"0x{status['statusword']:04X}"
        if "error_code" in status:
            status["error_code"] = f"0x{status['error_code']:04X}"
    except (HilError, ValueError) as error:
        status["error"] = str(error)
    return status


def _alive_tokens(session: zenoh.Session, keys: Keys) -> list[str]:
    return sorted(
        str(reply.ok.key_expr)
        for reply in session.liveliness().get(keys.all_alive, timeout=LIVELINESS_QUERY_S)
        if reply.ok is not None
    )


def rig_status(
    session: zenoh.Session, keys: Keys, timeout_s: float = 2.0, expected_processes: int = 8
) -> dict:
    """Live tokens, each slave's AL and CiA 402 state, the master's and plant's status.

    A fresh session learns the peers' liveliness tokens only as its links come up, one
    peer at a time, so the token query is repeated until ``expected_processes`` tokens
    are seen or ``timeout_s`` passes; a rig with fewer processes costs one timeout.
    """
    deadline = time.monotonic() + timeout_s
    alive = _alive_tokens(session, keys)
    while len(alive) < expected_processes and time.monotonic() < deadline:
        time.sleep(0.05)
        alive = _alive_tokens(session, keys)
    report: dict = {"processes": alive, "slaves": [], "master": None, "plant": None}
    for key in alive:
        chunks = key.split("/")
        if chunks[-2:-1] == ["alive"] and chunks[-1].isdigit():
            report["slaves"].append(_slave_status(session, keys, int(chunks[-1]), timeout_s))
    for name, key in (("master", keys.master_command), ("plant", keys.plant_status)):
        if any(key.rsplit("/", 1)[0] + "/alive" == token for token in alive):
            payload = _query(session, key, json.dumps({"op": "status"}).encode(), timeout_s)
            report[name] = json.loads(payload) if payload else {"error": "no answer"}
    lines = [f"{len(alive)} process(es) alive under '{keys.prefix}'"]
    if report["master"]:
        m = report["master"]
        lines.append(
            f"  master  {m.get('phase')}  cycle {m.get('cycle')}  law {m.get('law')}  "
            f"{m.get('mode')}  wkc errors {m.get('wkc_errors')}  missed {m.get('missed_cycles')}"
        )
    if report["plant"]:
        p = report["plant"]
        lines.append(
            f"  plant   cycle {p.get('cycle')}  live joints {p.get('live_joints')}  "
            f"profile {p.get('profile')}"
        )
    for s in report["slaves"]:
        if "error" in s:
            lines.append(f"  slave {s['slave']}  {s['error']}")
        else:
            lines.append(
                f"  slave {s['slave']}  AL {s['al_state']}{' (error)' if s['al_error'] else ''}"
                f"  {s.get('cia402_state', '?')}  statusword {s.get('statusword', '?')}"
                f"  error code {s.get('error_code', '?')}"
            )
    report["text"] = "\n".join(lines)
    return report
