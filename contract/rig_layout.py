"""Where each process of a rig listens, and whom it dials.

Every process listens on its own port, base port + its index in :data:`ROLES`, at its
host's address (loopback on one machine; a deployment file, ``hil.deployment``, gives
each process the address of the host it runs on); together they form a full mesh of
zenoh peers with explicit endpoints (no router, no multicast, no gossip). Clients that
join a running rig (the dashboard, a recorder, ``hil status``) dial every process at
``--base-port``. The launcher (``hil.launcher``) starts processes with these options; a
client process reads them here.
"""

from __future__ import annotations

import ipaddress
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from contract.arm import JOINT_COUNT
from contract.errors import ConfigError
from contract.session import LOOPBACK_ADDRESS, tcp_endpoint

ROLES = ("master", "plant", *(f"drive{slave}" for slave in range(1, JOINT_COUNT + 1)))
"""The rig's processes, in port order: base port + index."""

DASHBOARD_ROLE = "dashboard"
"""The web dashboard: launched beside the rig, but not one of :data:`ROLES`. It only
dials the others (they never dial it), listens on nothing and declares no liveliness
token, so the rig's processes, ports and start-up do not change with it."""

RECORDER_ROLE = "recorder"
"""The recorder (``recorder/``): launched beside the rig like the dashboard, before the
master, which it does not hold up (nobody waits for it once started, and a recorder
that dies never stops a run). It dials the rig's processes, listens on
:attr:`RigLayout.recorder_endpoint` so that the launcher can see its token, and is
stopped last, so that it records the others stopping."""

DEFAULT_BASE_PORT = 7460
"""Port of the master; the plant and the drives take the next seven, the launcher's client
and a recorder the two after. Not 7447, the port of a zenoh router a user may already run."""


def add_base_port_argument(group) -> None:
    """``--base-port`` of a client process (dashboard, recorder) joining a local rig."""
    group.add_argument(
        "--base-port",
        type=int,
        default=DEFAULT_BASE_PORT,
        help="the rig's first port, to connect to every process on loopback when no "
        f"--connect is given (default {DEFAULT_BASE_PORT})",
    )


def add_router_argument(group) -> None:
    """``--via-router`` of a client process (dashboard, recorder)."""
    group.add_argument(
        "--via-router",
        action="store_true",
        help="the --connect endpoint is the rig's router (hil up --router): dial it as a "
        "zenoh client, which the router serves",
    )


def client_mode(args) -> str:
    """zenoh's mode for a client process: a client of the router, or a peer of the rig."""
    return "client" if getattr(args, "via_router", False) else "peer"


def client_endpoints(args) -> tuple[str, ...]:
    """Where a client process dials: its ``--connect`` endpoints, or every process of
    the local rig at ``--base-port``."""
    transport = "tls" if getattr(args, "tls", None) else "tcp"
    return tuple(args.connect) or tuple(
        RigLayout(base_port=args.base_port, prefix=args.prefix, transport=transport).all_endpoints()
    )


def check_address(what: str, address: object) -> None:
    """ConfigError unless ``address`` is an IPv4 or IPv6 address (``what`` names it)."""
    try:
        if not isinstance(address, str):
            raise TypeError(address)
        ipaddress.ip_address(address)
    except (ValueError, TypeError):
        raise ConfigError(f"{what} must be an IPv4 or IPv6 address, got {address!r}") from None


ROUTER_ROLE = "router"
"""A zenoh router for clients that come and go (``hil up --router``): the rig's processes
dial it besides each other (the cycle path stays peer to peer), and a client dials it
alone instead of every process."""

LISTENING_ROLES = (*ROLES, RECORDER_ROLE, ROUTER_ROLE)
"""Every role that listens at an address of its own host: the rig's processes and a
recorder. (The dashboard only dials; the launcher's own client listens on the loopback
of the machine it runs on, :attr:`RigLayout.dashboard_endpoint`.)"""


@dataclass(frozen=True)
class RigLayout:
    """Where each process of a rig listens."""

    base_port: int = DEFAULT_BASE_PORT
    """Port of the master; role i listens on base + i."""
    prefix: str = "hil"
    """Key-expression prefix."""
    addresses: Mapping[str, str] = field(default_factory=dict)
    """IP address of the host each role runs on (a role of :data:`LISTENING_ROLES`);
    a role not named here runs on this machine's loopback."""
    transport: str = "tcp"
    """``"tcp"``, or ``"tls"`` for a secure rig (every process with ``--tls DIR``)."""
    router: bool = False
    """The rig has a router (:data:`ROUTER_ROLE`) at :attr:`router_endpoint`."""

    def __post_init__(self) -> None:
        if not 1024 <= self.base_port <= 65535 - len(ROLES) - 2:
            raise ConfigError(
                f"base port must be in [1024, {65535 - len(ROLES) - 2}], got {self.base_port}"
            )
        if self.transport not in ("tcp", "tls"):
            raise ConfigError(f"transport must be 'tcp' or 'tls', got {self.transport!r}")
        for role, address in self.addresses.items():
            if role not in LISTENING_ROLES:
                raise ConfigError(f"role must be one of {list(LISTENING_ROLES)}, got {role!r}")
            check_address(role, address)

    def address(self, role: str) -> str:
        """The IP address of the host ``role`` runs on."""
        return self.addresses.get(role, LOOPBACK_ADDRESS)

    def endpoint(self, role: str) -> str:
        """The endpoint ``role`` listens on."""
        return tcp_endpoint(self.address(role), self.base_port + ROLES.index(role), self.transport)

    @property
    def dashboard_endpoint(self) -> str:
        """Endpoint for a client joining the rig (the launcher's status line listens here; a
        recorder has :attr:`recorder_endpoint`)."""
        return tcp_endpoint(LOOPBACK_ADDRESS, self.base_port + len(ROLES), self.transport)

    @property
    def recorder_endpoint(self) -> str:
        """Endpoint a recorder launched with the rig listens on (for its launcher only)."""
        return tcp_endpoint(
            self.address(RECORDER_ROLE), self.base_port + len(ROLES) + 1, self.transport
        )

    @property
    def router_endpoint(self) -> str:
        """Endpoint of the rig's router, the one a client dials (``hil up --router``)."""
        return tcp_endpoint(
            self.address(ROUTER_ROLE), self.base_port + len(ROLES) + 3, self.transport
        )

    def client_endpoints(self) -> tuple[str, ...]:
        """What a client joining the rig dials: its router if it has one, else every process."""
        return (self.router_endpoint,) if self.router else tuple(self.all_endpoints())

    def recorder_arguments(self, roles: Sequence[str]) -> list[str]:
        """A recorder's zenoh options: it listens on its own port (for its launcher) and,
        like a late joiner, dials ``roles``; none of them dials it."""
        arguments = ["--prefix", self.prefix, "--listen", self.recorder_endpoint]
        for role in roles:
            arguments += ["--connect", self.endpoint(role)]
        return arguments

    def all_endpoints(self) -> list[str]:
        """Every process's endpoint."""
        return [self.endpoint(role) for role in ROLES]

    def zenoh_arguments(self, role: str) -> list[str]:
        """``--listen``/``--connect`` options of ``role`` (one of :data:`ROLES`, or the dashboard).

        Each pair of processes has one dialer: a process connects to the roles before
        it in :data:`ROLES` and is dialled by those after it. Two peers dialling each
        other at once was seen to leave some pairs unconnected for good.
        """
        if role == RECORDER_ROLE:
            return self.recorder_arguments(ROLES)
        if role == DASHBOARD_ROLE:
            # A late joiner like ``hil status``: it dials the router, or every process.
            arguments = ["--prefix", self.prefix, *(["--via-router"] if self.router else [])]
            for endpoint in self.client_endpoints():
                arguments += ["--connect", endpoint]
            return arguments
        if role == ROUTER_ROLE:
            return ["--prefix", self.prefix, "--listen", self.router_endpoint]
        arguments = ["--prefix", self.prefix, "--listen", self.endpoint(role)]
        for other in ROLES[: ROLES.index(role)]:
            arguments += ["--connect", self.endpoint(other)]
        if self.router:
            arguments += ["--connect", self.router_endpoint]
        return arguments
