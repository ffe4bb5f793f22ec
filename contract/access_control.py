"""Who may do what on a secure rig: zenoh's access control, by role.

Over TLS with mutual authentication (``--tls DIR``) every process knows the identity of
each peer from its certificate's common name; this table turns identities into roles
and roles into what they may *send*: which messages (a put, a query, a queryable's
declaration, a reply, a liveliness token) on which keys. Everything else is refused
(zenoh's ``default_permission: deny``). Every process of the rig enforces the same
table on what reaches it, so a peer cannot do more than its role by choosing whom it
dials, and a router forwards only what its clients may send.

Reading is open to every identity of the rig: any of them may subscribe and ask which
processes are alive (an observer, e.g. a read-only dashboard or a recorder, does nothing
else); what any process sends, it may send to every peer. Writing is by role:

- the master alone puts frames on ``ecat/out``, its telemetry, events and status, and
  asks the slaves' mailboxes and the plant's control;
- a drive speaks for its own slaves only: it puts their inputs and their joints' plant
  commands, answers their mailboxes and declares their liveliness, and no other drive
  may (a drive process is ``drive{N}``, a drive host ``drives{A}-{B}`` for slaves A..B,
  :func:`drive_identity`; its batches are keyed by that run, so the run itself is
  checked by zenoh and the batch's contents by its receiver);
- the EtherCAT segment (``segment``) speaks for the six drives behind it and publishes
  their telemetry (no master of the rig runs beside it);
- the plant alone puts its state and answers for the plant;
- the operator (the ``hil`` command, a dashboard with controls) alone commands the
  master and injects faults; it reads the slaves and the plant through their
  read-only queryables;
- a router forwards: it enforces the same table on what its clients and the rig's
  processes send it, so what it passes on was checked where it came in (a client of the
  router sees every message as the router's).

zenoh drops a refused message before the application sees it and logs it at its
``trace`` level only, so a process cannot count those; what it does log (see
:data:`SECURE_LOG_FILTER`) is each refused TLS handshake and each authenticated peer
that has no role here.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from contract.arm import JOINT_COUNT
from contract.errors import ConfigError
from contract.keys import Keys

OPERATOR_IDENTITY = "operator"
"""The identity of whoever commands the rig: the ``hil`` command's own sessions and a
dashboard with controls."""

OBSERVER_IDENTITY = "observer"
"""The identity of a client that only watches (a read-only dashboard)."""

SLAVES = range(1, JOINT_COUNT + 1)

SEGMENT_IDENTITY = "segment"
"""The identity of the EtherCAT segment (``hil up --ethercat``): the six drives on a wire."""


def drive_identity(slaves: Iterable[int]) -> str:
    """The identity of the drive process serving ``slaves``: ``drive{N}`` for one slave,
    ``drives{A}-{B}`` for a drive host serving the run A..B (a secure drive host serves
    consecutive slaves: its identity and its batches' keys name them)."""
    run = sorted(slaves)
    if not run or run != list(range(run[0], run[-1] + 1)) or not set(run) <= set(SLAVES):
        raise ConfigError(
            f"a drive process serves a run of consecutive slaves among 1..{JOINT_COUNT}, got {run}"
        )
    return f"drive{run[0]}" if len(run) == 1 else f"drives{run[0]}-{run[-1]}"


DRIVE_RUNS = tuple(range(a, b + 1) for a in SLAVES for b in SLAVES if a <= b)
"""Every run of consecutive slaves a drive process may serve (a table that does not
depend on the deployment: every process builds the same one)."""

DRIVE_HOST_IDENTITY = drive_identity(SLAVES)
"""The identity of the drive host that serves all six slaves (``--drive-host``)."""


def _slave_roles(run: range) -> tuple[str, ...]:
    """A drive process's roles: each of its slaves, and its batches."""
    return (*(f"slave{n}" for n in run), f"batches{run[0]}-{run[-1]}")


ROLES_OF_IDENTITY: dict[str, tuple[str, ...]] = {
    "master": ("master",),
    "plant": ("plant",),
    **{drive_identity(run): _slave_roles(run) for run in DRIVE_RUNS},
    SEGMENT_IDENTITY: (*_slave_roles(SLAVES), "segment"),
    OPERATOR_IDENTITY: ("operator",),
    OBSERVER_IDENTITY: ("observer",),
    "recorder": ("recorder",),
    "router": ("router",),
}
"""Each identity (a certificate's common name) of a rig and its roles."""

ROLES = tuple(dict.fromkeys(role for roles in ROLES_OF_IDENTITY.values() for role in roles))
"""Every role of the table."""

READ = ("declare_subscriber", "declare_liveliness_subscriber", "liveliness_query")
"""Messages that only read: every identity of the rig may send them on every key."""

SERVE = ("declare_queryable", "reply")
"""Messages of a process that answers queries on a key."""

MESSAGES = (
    "put",
    "delete",
    "declare_subscriber",
    "query",
    "declare_queryable",
    "reply",
    "liveliness_token",
    "declare_liveliness_subscriber",
    "liveliness_query",
)
"""Every kind of message zenoh's access control knows."""

SECURE_LOG_FILTER = (
    "error,zenoh_link_tls=warn,zenoh::net::routing::interceptor::access_control=info"
)
"""What zenoh logs (to standard output) in a secure process: errors, each refused TLS
handshake (``zenoh_link_tls`` warnings: another CA, an expired certificate, no
certificate, plain TCP) and each authenticated peer without a role (``access_control``
information). ``RUST_LOG`` overrides it."""


@dataclass(frozen=True)
class Grant:
    """One line of the table: ``role`` may send ``messages`` on ``keys``."""

    role: str
    """Who (one of :data:`ROLES`)."""
    messages: tuple[str, ...]
    """Which zenoh messages (of :data:`MESSAGES`)."""
    keys: tuple[str, ...]
    """Key expressions under the rig's prefix, e.g. ``ecat/out`` or ``inject/**``."""
    why: str
    """What the role does with them."""

    def __post_init__(self) -> None:
        if self.role not in ROLES:
            raise ValueError(f"role must be one of {ROLES}, got {self.role!r}")
        unknown = set(self.messages) - set(MESSAGES)
        if unknown:
            raise ValueError(f"messages must be among {MESSAGES}, got {sorted(unknown)}")


GRANTS: tuple[Grant, ...] = (
    Grant("master", ("put",), ("ecat/out",), "the output frame, each cycle"),
    Grant(
        "master",
        ("put",),
        ("telemetry/**", "events", "master/status"),
        "telemetry, events and its status, for displays and the recorder",
    ),
    Grant(
        "master",
        ("query",),
        ("ecat/sdo/*", "ecat/sdo/*/read", "plant/control", "plant/status", "inject/**"),
        "the slaves' mailboxes (bring-up), the plant's start of run, a case's faults",
    ),
    Grant("master", SERVE, ("master/cmd",), "its run control"),
    Grant("master", ("liveliness_token",), ("master/alive",), "its liveliness"),
    *(
        grant
        for n in SLAVES
        for grant in (
            Grant(
                f"slave{n}",
                ("put",),
                (f"ecat/in/{n}", f"plant/cmd/{n}", f"faults/slave/{n}"),
                f"slave {n}'s inputs, joint {n}'s plant command, its active faults",
            ),
            Grant(
                f"slave{n}",
                SERVE,
                (f"ecat/sdo/{n}", f"ecat/sdo/{n}/read", f"inject/slave/{n}"),
                f"slave {n}'s mailbox and fault injection",
            ),
            Grant(
                f"slave{n}", ("liveliness_token",), (f"ecat/alive/{n}",), f"slave {n}'s liveliness"
            ),
        )
    ),
    *(
        Grant(
            f"batches{run[0]}-{run[-1]}",
            ("put",),
            (f"ecat/inputs/{run[0]}-{run[-1]}", f"plant/cmds/{run[0]}-{run[-1]}"),
            f"the batched inputs and plant commands of slaves {run[0]}..{run[-1]}",
        )
        for run in DRIVE_RUNS
    ),
    Grant(
        "segment",
        ("put",),
        ("telemetry/slaves",),
        "the drives' states, for displays (no master of the rig runs beside it)",
    ),
    Grant("segment", ("query",), ("plant/status",), "the plant's cycle, to start from it"),
    Grant("plant", ("put",), ("plant/state", "faults/plant"), "its state, its active faults"),
    Grant(
        "plant",
        SERVE,
        ("plant/control", "plant/status", "inject/plant"),
        "its control, status and history, fault injection",
    ),
    Grant("plant", ("liveliness_token",), ("plant/alive",), "its liveliness"),
    Grant(
        "operator",
        ("query",),
        ("master/cmd", "inject/**", "ecat/sdo/*/read", "plant/status"),
        "master commands, fault injection, reading the slaves and the plant",
    ),
    Grant("recorder", ("liveliness_token",), ("recorder/alive",), "subscribed to every key"),
    Grant(
        "router",
        MESSAGES,
        ("**",),
        "what it forwards, checked against this table where it entered the router",
    ),
)
"""The whole table, beyond :data:`READ` for everyone."""


@dataclass(frozen=True)
class AccessControl:
    """The table for the rig under ``prefix``, as zenoh's ``access_control`` settings."""

    prefix: str = "hil"
    """The rig's key prefix (:class:`~contract.keys.Keys`)."""

    def __post_init__(self) -> None:
        Keys(self.prefix)  # a ConfigError for a bad prefix

    def key(self, relative: str) -> str:
        """A key expression of the table under the prefix."""
        return f"{self.prefix}/{relative}"

    def to_zenoh(self) -> dict:
        """The ``access_control`` settings: default deny; a rule per grant, one to read
        and one to send anything to a peer of the rig; a subject and a policy per
        identity."""
        rules = [
            _rule("read", READ, ("ingress",), [self.key("**")]),
            _rule("send to the rig", MESSAGES, ("egress",), [self.key("**")]),
        ]
        rule_ids: dict[str, list[str]] = {role: [] for role in ROLES}
        for number, grant in enumerate(GRANTS):
            rule_id = f"{grant.role} {number}"
            rules.append(
                _rule(rule_id, grant.messages, ("ingress",), [self.key(k) for k in grant.keys])
            )
            rule_ids[grant.role].append(rule_id)
        # A subject and a policy per identity: its roles' rules, beside reading and sending.
        subjects = [
            {"id": identity, "cert_common_names": [identity]} for identity in ROLES_OF_IDENTITY
        ]
        policies = [
            {
                "id": identity,
                "rules": [
                    "read",
                    "send to the rig",
                    *(r for role in roles for r in rule_ids[role]),
                ],
                "subjects": [identity],
            }
            for identity, roles in ROLES_OF_IDENTITY.items()
        ]
        return {
            "enabled": True,
            "default_permission": "deny",
            "rules": rules,
            "subjects": subjects,
            "policies": policies,
        }


def _rule(rule_id: str, messages, flows, key_exprs) -> dict:
    return {
        "id": rule_id,
        "permission": "allow",
        "flows": list(flows),
        "messages": list(messages),
        "key_exprs": list(key_exprs),
    }


def may_send(identity: str, message: str, key: str, prefix: str = "hil") -> bool:
    """Whether the table lets ``identity`` send ``message`` on ``key`` (a concrete key,
    no wildcards): what a process of the rig lets through from that peer."""
    # contract.session sets zenoh's runtime before zenoh is first imported.
    import contract.session  # noqa: F401, I001
    from zenoh import KeyExpr

    roles = ROLES_OF_IDENTITY.get(identity)
    if roles is None:
        return False
    table = AccessControl(prefix)
    grants = [Grant(roles[0], READ, ("**",), "read"), *(g for g in GRANTS if g.role in roles)]
    return any(
        message in grant.messages and KeyExpr(table.key(k)).includes(KeyExpr(key))
        for grant in grants
        for k in grant.keys
    )
