"""What the page says about whom the rig takes its commands from."""

from __future__ import annotations

from contract.keys import Keys
from dashboard.commands import RigCommands


def test_the_page_names_the_identity_it_commands_with_or_that_it_has_none():
    secure = RigCommands(session=None, keys=Keys("hil"), identity="operator")
    assert secure.identity == "operator (TLS, mutual authentication)"
    plain = RigCommands(session=None, keys=Keys("hil"))
    assert "no identity" in plain.identity and "anyone who reaches the rig" in plain.identity
