"""What the page's controls ask of the rig: the CLI's requests, sent the same way.

Each control sends one JSON request to the queryable of the process that serves it
(the master's commands, a drive's or the plant's injections) through
:func:`contract.json_request.json_request`, with a timeout, and gets back an
:class:`Outcome` to show: done, or refused and why. Nothing here touches another
process's state but through those requests.
"""

from __future__ import annotations

import html
import threading
from dataclasses import dataclass

import zenoh

from contract.arm import JOINT_COUNT
from contract.errors import ConfigError, HilError
from contract.fault_request import PLANT, describe_target, target_key
from contract.fault_text import parse_words
from contract.json_request import json_request
from contract.keys import Keys
from contract.profile import PROFILE_NAMES

COMMAND_TIMEOUT_S = 10.0
"""How long a control waits for an answer [s]: a start prepares its run first."""

CASES = {
    "Case I (figure-eight, 1×)": {"case": "1"},
    "Case II (space curve, 1×)": {"case": "2"},
    "Case III (figure-eight, 3×)": {"case": "3"},
    "Case IV (space curve, 3×)": {"case": "4"},
    "Joint test (until stopped)": {"trajectory": "joint_test"},
}
"""The references a user can start from the page, as start-request fields."""

LAWS = ("idc", "ridc", "dstc", "nsc")
"""The built-in laws offered on the page."""

KEEP_PROFILE = "as the rig runs"
"""The profile choice that leaves the plant's and drives' layers as they are."""

PROFILE_CHOICES = (KEEP_PROFILE, *PROFILE_NAMES)
"""The profiles offered on the page (:mod:`contract.profile`): switched at the start."""

TARGETS = (*(f"slave {slave}" for slave in range(1, JOINT_COUNT + 1)), PLANT)
"""Where a fault can be injected, as labelled on the page."""

FAULTS = {
    "frame_loss": "probability=0.2 duration_s=0.5",
    "jitter": "model=gaussian:std=100us duration_s=2",
    "encoder_noise": "std_counts=50 duration_s=2",
    "encoder_glitch": "counts=-20000",
    "encoder_resolution": "counts_per_step=256 duration_s=2",
    "latency": "latency_us=600 duration_s=0.5",
    "torque_limit": "per_mille=200 duration_s=1",
    "drive_fault": "error_code=0x2310",
    "push": "torques_nm=0,40,0,0,0,0 duration_s=0.2",
    "payload": "mass_kg=1.2",
    "clear": "",
}
"""The faults offered on the page, each with its parameters' default text (as for
``hil inject``; see :mod:`contract.fault_request`)."""


@dataclass(frozen=True)
class Outcome:
    """What became of one command, for the page."""

    ok: bool
    """Whether the rig did it."""
    text: str
    """What to tell the user: what was done, or why it was refused."""

    def html(self) -> str:
        """One line, green when done, red when refused."""
        color = "#2f9e44" if self.ok else "#c92a2a"
        mark = "✓" if self.ok else "✗"
        return f'<div style="font-size:0.85em;color:{color}">{mark} {html.escape(self.text)}</div>'


class RigCommands:
    """Sends the page's commands; one at a time, so that clicks cannot pile up."""

    def __init__(
        self,
        session: zenoh.Session,
        keys: Keys,
        timeout_s: float = COMMAND_TIMEOUT_S,
        identity: str | None = None,
    ) -> None:
        """``identity``: the TLS identity the session authenticates as (None: plain TCP)."""
        self._session = session
        self.identity = (
            f"{identity} (TLS, mutual authentication)"
            if identity
            else "no identity (plain TCP: anyone who reaches the rig can command it)"
        )
        self._keys = keys
        self._timeout_s = timeout_s
        self._busy = threading.Lock()
        self.laws = LAWS
        self.cases = tuple(CASES)
        self.profiles = PROFILE_CHOICES
        self.targets = TARGETS
        self.faults = dict(FAULTS)

    def _send(self, key: str, request: dict, done: str) -> Outcome:
        if not self._busy.acquire(blocking=False):
            return Outcome(False, "another command is still waiting for its answer")
        try:
            reply = json_request(self._session, key, request, self._timeout_s)
        except (HilError, zenoh.ZError) as error:
            return Outcome(False, str(error))
        finally:
            self._busy.release()
        if not reply.get("ok"):
            return Outcome(False, f"refused: {reply.get('error')}")
        return Outcome(True, done)

    def start(self, law: str, case_label: str, profile: str = KEEP_PROFILE) -> Outcome:
        """Start ``law`` on the reference labelled ``case_label`` (a key of :data:`CASES`),
        the rig switched to ``profile`` first (one of :data:`PROFILE_CHOICES`)."""
        if case_label not in CASES:
            return Outcome(False, f"unknown reference {case_label!r}; one of {list(CASES)}")
        if profile not in PROFILE_CHOICES:
            return Outcome(False, f"unknown profile {profile!r}; one of {list(PROFILE_CHOICES)}")
        request = {"op": "start", "law": law, **CASES[case_label]}
        done = f"started {law} on {case_label}"
        if profile != KEEP_PROFILE:
            request["profile"] = profile
            done += f", the {profile} profile"
        return self._send(self._keys.master_command, request, done)

    def stop(self) -> Outcome:
        """End the current run (drives disabled, brakes on)."""
        return self._send(self._keys.master_command, {"op": "stop"}, "run stopped")

    def enable(self) -> Outcome:
        """Fault reset and re-enable every drive; hold the pose."""
        return self._send(
            self._keys.master_command,
            {"op": "enable"},
            "fault reset, drives re-enabled, holding the pose",
        )

    def inject(self, target_label: str, fault: str, parameters: str) -> Outcome:
        """Inject ``fault`` with ``parameters`` (``key=value`` words) into the target."""
        try:
            target, request = parse_words(
                target_label.split()[0], [*target_label.split()[1:], fault, *parameters.split()]
            )
        except ConfigError as error:
            return Outcome(False, f"not sent: {error}")
        return self._send(
            target_key(self._keys, target),
            request.to_json(),
            f"injected {fault} into {describe_target(target)}",
        )
