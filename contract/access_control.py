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
- the drives alone put their inputs and the plant's commands and answer as slaves;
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

from dataclasses import dataclass

from contract.arm import JOINT_COUNT
from contract.keys import Keys

OPERATOR_IDENTITY = "operator"
"""The identity of whoever commands the rig: the ``hil`` command's own sessions and a
dashboard with controls."""

OBSERVER_IDENTITY = "observer"
"""The identity of a client that only watches (a read-only dashboard)."""

ROLE_OF_IDENTITY: dict[str, str] = {
    "master": "master",
    "plant": "plant",
    **{f"drive{slave}": "drives" for slave in range(1, JOINT_COUNT + 1)},
    OPERATOR_IDENTITY: "operator",
    OBSERVER_IDENTITY: "observer",
    "recorder": "recorder",
    "router": "router",
}
"""Each identity (a certificate's common name) of a rig and its role."""

ROLES = tuple(dict.fromkeys(ROLE_OF_IDENTITY.values()))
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
    Grant(
        "drives",
        ("put",),
        ("ecat/in/*", "ecat/inputs/*", "plant/cmd/*", "plant/cmds/*", "faults/slave/*"),
        "each slave's inputs and plant command, its active faults",
    ),
    Grant(
        "drives",
        SERVE,
        ("ecat/sdo/*", "ecat/sdo/*/read", "inject/slave/*"),
        "each slave's mailbox and fault injection",
    ),
    Grant("drives", ("liveliness_token",), ("ecat/alive/*",), "each slave's liveliness"),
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
        and one to send anything to a peer of the rig; a subject per role."""
        rules = [
            _rule("read", READ, ("ingress",), [self.key("**")]),
            _rule("send to the rig", MESSAGES, ("egress",), [self.key("**")]),
        ]
        policies: dict[str, list[str]] = {role: ["read", "send to the rig"] for role in ROLES}
        for number, grant in enumerate(GRANTS):
            rule_id = f"{grant.role} {number}"
            rules.append(
                _rule(rule_id, grant.messages, ("ingress",), [self.key(k) for k in grant.keys])
            )
            policies[grant.role].append(rule_id)
        subjects = [
            {
                "id": role,
                "cert_common_names": [i for i, r in ROLE_OF_IDENTITY.items() if r == role],
            }
            for role in ROLES
        ]
        return {
            "enabled": True,
            "default_permission": "deny",
            "rules": rules,
            "subjects": subjects,
            "policies": [
                {"id": role, "rules": rule_ids, "subjects": [role]}
                for role, rule_ids in policies.items()
            ],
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

    role = ROLE_OF_IDENTITY.get(identity)
    if role is None:
        return False
    table = AccessControl(prefix)
    grants = [Grant(role, READ, ("**",), "read"), *(g for g in GRANTS if g.role == role)]
    return any(
        message in grant.messages and KeyExpr(table.key(k)).includes(KeyExpr(key))
        for grant in grants
        for k in grant.keys
    )
