"""What the page says about whom the rig takes its commands from."""

from __future__ import annotations

from contract.keys import Keys
from dashboard.commands import KEEP_PROFILE, Outcome, RigCommands


def test_the_page_names_the_identity_it_commands_with_or_that_it_has_none():
    secure = RigCommands(session=None, keys=Keys("hil"), identity="operator")
    assert secure.identity == "operator (TLS, mutual authentication)"
    plain = RigCommands(session=None, keys=Keys("hil"))
    assert "no identity" in plain.identity and "anyone who reaches the rig" in plain.identity


class RecordingCommands(RigCommands):
    """The page's commands with the request kept instead of sent."""

    def _send(self, key, request, done):
        self.sent = (key, request)
        return Outcome(True, done)


def test_the_start_names_the_profile_chosen_and_none_to_keep_the_rigs() -> None:
    commands = RecordingCommands(session=None, keys=Keys("hil"))
    assert commands.profiles == (KEEP_PROFILE, "ideal", "realistic")
    outcome = commands.start("nsc", "Case I (figure-eight, 1×)", "realistic")
    assert outcome.ok and "realistic profile" in outcome.text
    assert commands.sent == (
        "hil/master/cmd",
        {"op": "start", "law": "nsc", "case": "1", "profile": "realistic"},
    )
    commands.start("idc", "Case I (figure-eight, 1×)")
    assert "profile" not in commands.sent[1]
    refused = commands.start("idc", "Case I (figure-eight, 1×)", "rough")
    assert not refused.ok and "unknown profile" in refused.text
