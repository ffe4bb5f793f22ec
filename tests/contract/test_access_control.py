"""The access-control table: what it lets each identity send, and zenoh's form of it."""

from __future__ import annotations

import pytest

from contract.access_control import (
    DRIVE_HOST_IDENTITY,
    DRIVE_RUNS,
    GRANTS,
    MESSAGES,
    READ,
    ROLES_OF_IDENTITY,
    SEGMENT_IDENTITY,
    AccessControl,
    Grant,
    drive_identity,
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
        ("put", KEYS.input_batch(3, 3)),
        ("put", KEYS.plant_command(3)),
        ("put", KEYS.plant_command_batch(3, 3)),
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
    DRIVE_HOST_IDENTITY: [
        ("put", KEYS.input_batch(1, 6)),
        ("put", KEYS.plant_command_batch(1, 6)),
        *(
            use
            for s in SLAVES
            for use in (("reply", KEYS.mailbox(s)), ("put", KEYS.input_frame(s)))
        ),
        *(("liveliness_token", KEYS.slave_alive(s)) for s in SLAVES),
    ],
    SEGMENT_IDENTITY: [
        ("put", KEYS.plant_command_batch(1, 6)),
        ("put", KEYS.slave_telemetry),
        *(("reply", KEYS.mailbox_read(s)) for s in SLAVES),
        *(("reply", KEYS.inject_slave(s)) for s in SLAVES),
        *(("put", KEYS.active_faults_slave(s)) for s in SLAVES),
        *(("liveliness_token", KEYS.slave_alive(s)) for s in SLAVES),
    ],
    "recorder": [("liveliness_token", KEYS.recorder_alive)],
    "router": [(m, KEYS.telemetry) for m in MESSAGES],
}


@pytest.mark.parametrize("identity", USES)
def test_every_process_may_send_what_it_uses(identity):
    refused = [use for use in USES[identity] if not may_send(identity, *use, KEYS.prefix)]
    assert refused == []


@pytest.mark.parametrize("identity", ROLES_OF_IDENTITY)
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
    ("put", KEYS.plant_state): {"plant", "router"},
    ("reply", KEYS.plant_control): {"plant", "router"},
    ("declare_queryable", KEYS.plant_control): {"plant", "router"},
    ("query", KEYS.master_command): {"operator", "router"},
    ("reply", KEYS.master_command): {"master", "router"},
    ("query", KEYS.inject_slave(1)): {"master", "operator", "router"},
    ("query", KEYS.inject_plant): {"master", "operator", "router"},
    ("put", KEYS.telemetry): {"master", "router"},
    ("liveliness_token", KEYS.master_alive): {"master", "router"},
}


@pytest.mark.parametrize(("message", "key"), WRITES)
def test_only_its_roles_may_write(message, key):
    allowed = {i for i in ROLES_OF_IDENTITY if may_send(i, message, key, KEYS.prefix)}
    assert allowed == WRITES[(message, key)]


def slave_keys(slave: int) -> list[tuple[str, str]]:
    """Everything a drive sends for ``slave``."""
    return [
        ("put", KEYS.input_frame(slave)),
        ("put", KEYS.plant_command(slave)),
        ("put", KEYS.active_faults_slave(slave)),
        ("declare_queryable", KEYS.mailbox(slave)),
        ("reply", KEYS.mailbox(slave)),
        ("reply", KEYS.mailbox_read(slave)),
        ("declare_queryable", KEYS.inject_slave(slave)),
        ("reply", KEYS.inject_slave(slave)),
        ("liveliness_token", KEYS.slave_alive(slave)),
    ]


@pytest.mark.parametrize("slave", SLAVES)
def test_every_key_of_a_slave_is_its_drives_and_nobody_elses(slave):
    """Nobody but slave N's identity (its drive, a drive host or the segment serving it,
    and a router, which forwards what it checked) may speak for slave N."""
    speakers = {drive_identity(run) for run in DRIVE_RUNS if slave in run}
    speakers |= {SEGMENT_IDENTITY, "router"}
    for use in slave_keys(slave):
        allowed = {i for i in ROLES_OF_IDENTITY if may_send(i, *use, KEYS.prefix)}
        assert allowed == speakers, use
    assert drive_identity([slave]) in speakers and DRIVE_HOST_IDENTITY in speakers


@pytest.mark.parametrize("run", DRIVE_RUNS, ids=str)
def test_a_batch_key_is_its_runs_alone(run):
    for key in (KEYS.input_batch(run[0], run[-1]), KEYS.plant_command_batch(run[0], run[-1])):
        allowed = {i for i in ROLES_OF_IDENTITY if may_send(i, "put", key, KEYS.prefix)}
        whole = {SEGMENT_IDENTITY} if len(run) == 6 else set()  # it serves all six
        assert allowed == {drive_identity(run), "router", *whole}, key


def test_a_drive_identity_is_a_run_of_slaves():
    assert drive_identity([3]) == "drive3"
    assert drive_identity([2, 3, 4]) == drive_identity([4, 3, 2]) == "drives2-4"
    for bad in ([1, 3], [], [0, 1], [6, 7]):
        with pytest.raises(ConfigError, match="run of consecutive slaves"):
            drive_identity(bad)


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
    names = [n for s in settings["subjects"] for n in s["cert_common_names"]]
    assert (
        sorted(names) == sorted(ROLES_OF_IDENTITY) == sorted(s["id"] for s in settings["subjects"])
    )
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
