"""The access-control table: what it lets each identity send, and zenoh's form of it."""

from __future__ import annotations

import pytest

from contract.access_control import (
    GRANTS,
    MESSAGES,
    READ,
    ROLE_OF_IDENTITY,
    ROLES,
    AccessControl,
    Grant,
    may_send,
)
from contract.errors import ConfigError
from contract.keys import Keys

KEYS = Keys("lab/rig2")
SLAVES = range(1, 7)

# What each process of the rig sends, from the keys it uses: a process the table did
# not let do its job would stop a secure rig.
USES = {
    "master": [
        ("put", KEYS.output_frame),
        ("put", KEYS.telemetry),
        ("put", KEYS.slave_telemetry),
        ("put", KEYS.events),
        ("put", KEYS.master_status),
        ("query", KEYS.plant_control),
        ("query", KEYS.inject_plant),
        ("declare_queryable", KEYS.master_command),
        ("reply", KEYS.master_command),
        ("liveliness_token", KEYS.master_alive),
        *(("query", KEYS.mailbox(s)) for s in SLAVES),
        *(("query", KEYS.inject_slave(s)) for s in SLAVES),
    ],
    "drive3": [
        ("put", KEYS.input_frame(3)),
        ("put", KEYS.input_batch(1)),
        ("put", KEYS.plant_command(3)),
        ("put", KEYS.plant_command_batch(1)),
        ("put", KEYS.active_faults_slave(3)),
        ("declare_queryable", KEYS.mailbox(3)),
        ("reply", KEYS.mailbox(3)),
        ("reply", KEYS.mailbox_read(3)),
        ("reply", KEYS.inject_slave(3)),
        ("liveliness_token", KEYS.slave_alive(3)),
    ],
    "plant": [
        ("put", KEYS.plant_state),
        ("put", KEYS.active_faults_plant),
        ("reply", KEYS.plant_control),
        ("reply", KEYS.plant_status),
        ("reply", KEYS.inject_plant),
        ("liveliness_token", KEYS.plant_alive),
    ],
    "operator": [
        ("query", KEYS.master_command),
        ("query", KEYS.inject_plant),
        ("query", KEYS.inject_slave(2)),
        ("query", KEYS.mailbox_read(2)),
        ("query", KEYS.plant_status),
    ],
    "recorder": [("liveliness_token", KEYS.recorder_alive)],
    "router": [(m, KEYS.telemetry) for m in MESSAGES],
}


@pytest.mark.parametrize("identity", USES)
def test_every_process_may_send_what_it_uses(identity):
    refused = [use for use in USES[identity] if not may_send(identity, *use, KEYS.prefix)]
    assert refused == []


@pytest.mark.parametrize("identity", ROLE_OF_IDENTITY)
def test_every_identity_may_read_everything(identity):
    for message in READ:
        assert may_send(identity, message, KEYS.output_frame, KEYS.prefix)
        assert may_send(identity, message, KEYS.slave_alive(4), KEYS.prefix)


# The rules, as an attacker would try them: each write, and who may do it.
WRITES = {
    # A router may send everything: it forwards what it checked where it came in.
    ("put", KEYS.output_frame): {"master", "router"},
    ("query", KEYS.mailbox(1)): {"master", "router"},
    ("query", KEYS.plant_control): {"master", "router"},
    ("put", KEYS.input_frame(1)): {"drives", "router"},
    ("put", KEYS.input_batch(1)): {"drives", "router"},
    ("put", KEYS.plant_command(1)): {"drives", "router"},
    ("reply", KEYS.mailbox(1)): {"drives", "router"},
    ("declare_queryable", KEYS.mailbox(1)): {"drives", "router"},
    ("put", KEYS.plant_state): {"plant", "router"},
    ("reply", KEYS.plant_control): {"plant", "router"},
    ("declare_queryable", KEYS.plant_control): {"plant", "router"},
    ("query", KEYS.master_command): {"operator", "router"},
    ("reply", KEYS.master_command): {"master", "router"},
    ("query", KEYS.inject_slave(1)): {"master", "operator", "router"},
    ("query", KEYS.inject_plant): {"master", "operator", "router"},
    ("put", KEYS.telemetry): {"master", "router"},
    ("liveliness_token", KEYS.master_alive): {"master", "router"},
    ("liveliness_token", KEYS.slave_alive(1)): {"drives", "router"},
}


@pytest.mark.parametrize(("message", "key"), WRITES)
def test_only_its_roles_may_write(message, key):
    allowed = {
        ROLE_OF_IDENTITY[i] for i in ROLE_OF_IDENTITY if may_send(i, message, key, KEYS.prefix)
    }
    assert allowed == WRITES[(message, key)]


def test_the_observer_may_read_and_nothing_else():
    writes = [m for m in MESSAGES if m not in READ]
    for message in writes:
        for key in (KEYS.output_frame, KEYS.master_command, KEYS.inject_plant, "lab/rig2/x"):
            assert not may_send("observer", message, key, KEYS.prefix), (message, key)


def test_an_identity_without_a_role_may_do_nothing():
    assert not any(may_send("mallory", m, KEYS.telemetry, KEYS.prefix) for m in MESSAGES)


def test_nothing_outside_the_prefix():
    assert not may_send("master", "put", "other/ecat/out", KEYS.prefix)
    assert not may_send("master", "declare_subscriber", "other/ecat/out", KEYS.prefix)


def test_the_zenoh_settings_deny_by_default_and_name_every_role():
    settings = AccessControl(KEYS.prefix).to_zenoh()
    assert settings["enabled"] and settings["default_permission"] == "deny"
    rule_ids = [rule["id"] for rule in settings["rules"]]
    assert len(rule_ids) == len(set(rule_ids)) == len(GRANTS) + 2
    assert {s["id"] for s in settings["subjects"]} == set(ROLES)
    names = [n for s in settings["subjects"] for n in s["cert_common_names"]]
    assert sorted(names) == sorted(ROLE_OF_IDENTITY)
    for policy in settings["policies"]:
        assert set(policy["rules"]) <= set(rule_ids)
    for rule in settings["rules"]:
        assert all(k.startswith("lab/rig2/") for k in rule["key_exprs"])
        assert rule["permission"] == "allow" and set(rule["messages"]) <= set(MESSAGES)


def test_bad_grants_and_prefixes_are_refused():
    with pytest.raises(ValueError, match="role must be one of"):
        Grant("attacker", ("put",), ("x",), "")
    with pytest.raises(ValueError, match="messages must be among"):
        Grant("master", ("publish",), ("x",), "")
    with pytest.raises(ConfigError, match="key prefix"):
        AccessControl("bad prefix")
