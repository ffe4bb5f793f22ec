"""A deployment file: which host each process of the rig runs on, and at what address.

A small TOML file (``hil run --deployment FILE``, ``hil up --deployment FILE``)::

    prefix = "hil"         # optional (default: the command's --prefix)
    base_port = 7460       # optional: role i listens on base_port + i at its host's address

    [hosts.controller]
    address = "10.77.0.1"

    [hosts.arm]
    address = "10.77.0.2"
    launch = ["ip", "netns", "exec", "arm"]   # optional, see below

    [processes]
    master = "controller"
    plant = "arm"
    drives = "arm"         # the six drive processes, or the drive host (--drive-host)
    recorder = "controller"   # optional (with --record)
    dashboard = "controller"  # optional (hil up): the page is served at that address

    [rig]                  # optional: the rig's options, the same on every host
    mode = "realtime"      # --mode
    seed = 7               # --seed
    cycle_ms = 2.0         # --cycle-ms
    jitter = "gaussian:std=20us"   # --jitter
    payload_kg = 1.5       # --payload-kg
    profile = "realistic"  # --profile
    drive_host = true      # --drive-host

A value of ``[rig]`` is the rig's: a command given the deployment takes it, and an
option given on its command line with another value is refused with both (so that
``hil up --deployment FILE --host NAME`` on each host starts one rig, not several).

Every process listens at its host's address and dials those before it
(:class:`contract.rig_layout.RigLayout`), so the rig forms the same full mesh of zenoh
peers as on one machine, over the hosts' network. ``drive3 = "other"`` puts one drive
elsewhere. ``launch`` is the command that starts a process on that host from this one,
run in place of the process (it must exec it, as ``ip netns exec`` or ``nsenter`` do,
so that the launcher's stop signal reaches the process itself); without it, the host's
processes start here, as for a host that is this machine.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from contract.access_control import OPERATOR_IDENTITY, AccessControl
from contract.arm import JOINT_COUNT
from contract.errors import ConfigError
from contract.rig_layout import (
    DASHBOARD_ROLE,
    DEFAULT_BASE_PORT,
    LISTENING_ROLES,
    RECORDER_ROLE,
    ROLES,
    ROUTER_ROLE,
    RigLayout,
    check_address,
)
from contract.session import SessionConfig, TlsIdentity
from contract.toml_file import read_toml

DRIVES = "drives"
"""The key that places all six drives (or the drive host) at once."""

PLACEABLE = (*ROLES, RECORDER_ROLE, DASHBOARD_ROLE, ROUTER_ROLE)
"""Every process a deployment may place."""

_TOP_KEYS = {"prefix", "base_port", "hosts", "processes", "rig"}

RIG_OPTIONS: dict[str, object] = {
    "mode": "lockstep",
    "seed": None,
    "cycle_ms": 1.0,
    "jitter": "none",
    "payload_kg": None,
    "profile": None,
    "drive_host": False,
}
"""The options a ``[rig]`` table may set, with the commands' defaults (which the
commands' parsers take from here)."""
_HOST_KEYS = {"address", "launch"}


@dataclass(frozen=True)
class Host:
    """One machine (or network namespace) of a deployment."""

    name: str
    """The name the ``[processes]`` table uses."""
    address: str
    """Its IP address, where its processes listen and the others dial them."""
    launch: tuple[str, ...] = ()
    """The command that runs a process there from the launcher's machine, in place of the
    process (empty: it is this machine)."""


@dataclass(frozen=True)
class Deployment:
    """Where each process of the rig runs (see the module docstring)."""

    hosts: dict[str, Host]
    """By name."""
    placement: dict[str, str]
    """Host name of each placed process (a role of :data:`PLACEABLE`); the master, the
    plant and every drive are always placed."""
    prefix: str | None = None
    """Key-expression prefix, if the file sets one."""
    base_port: int = DEFAULT_BASE_PORT
    """Port of the master; role i listens on base_port + i."""
    source: str = field(default="", compare=False)
    """Where it was read from, for messages."""
    rig: dict[str, object] = field(default_factory=dict)
    """The rig's options the file sets (its ``[rig]`` table, keys of :data:`RIG_OPTIONS`)."""

    def host_of(self, role: str) -> Host | None:
        """The host ``role`` runs on (None: not placed, it runs on this machine)."""
        name = self.placement.get(role)
        return None if name is None else self.hosts[name]

    def layout(self, prefix: str, transport: str = "tcp", router: bool = False) -> RigLayout:
        """The rig's endpoints: every listening process at its host's address."""
        addresses = {}
        for role in LISTENING_ROLES:
            host = self.host_of(role)
            if host is not None:
                addresses[role] = host.address
        return RigLayout(
            base_port=self.base_port,
            prefix=self.prefix or prefix,
            addresses=addresses,
            transport=transport,
            router=router,
        )

    def roles_on(self, name: str) -> frozenset[str]:
        """The processes that run on host ``name`` (``--host``); a recorder or dashboard
        the file does not place goes with the master."""
        if name not in self.hosts:
            raise ConfigError(
                f"deployment {self.source}: no host {name!r} (hosts: {sorted(self.hosts)})"
            )
        master = self.placement["master"]
        return frozenset(r for r in PLACEABLE if self.placement.get(r, master) == name)

    def launch_commands(self) -> dict[str, tuple[str, ...]]:
        """For each placed process with one, the command that starts it on its host."""
        commands = {}
        for role in self.placement:
            host = self.host_of(role)
            if host is not None and host.launch:
                commands[role] = host.launch
        return commands


def load_deployment(path: Path | str) -> Deployment:
    """Read and check a deployment file; raise ConfigError naming what is wrong."""
    path = Path(path)
    data = read_toml(path, "no such deployment file")
    return parse_deployment(data, str(path))


def parse_deployment(data: dict, source: str = "deployment") -> Deployment:
    """A deployment from the tables of a TOML file (see :func:`load_deployment`)."""
    where = f"deployment {source}"
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise ConfigError(f"{where}: unknown keys {sorted(unknown)}; expected {sorted(_TOP_KEYS)}")
    prefix = data.get("prefix")
    if prefix is not None and (not isinstance(prefix, str) or not prefix):
        raise ConfigError(f"{where}: prefix must be a non-empty string, got {prefix!r}")
    base_port = data.get("base_port", DEFAULT_BASE_PORT)
    if not isinstance(base_port, int) or isinstance(base_port, bool):
        raise ConfigError(f"{where}: base_port must be an integer, got {base_port!r}")
    hosts = _hosts(data.get("hosts"), where)
    placement = _placement(data.get("processes"), hosts, where)
    rig = _rig(data.get("rig", {}), where)
    deployment = Deployment(hosts, placement, prefix, base_port, source, rig)
    deployment.layout(prefix or "hil")  # checks the port range and the addresses
    return deployment


def _rig(table, where: str) -> dict[str, object]:
    """The ``[rig]`` table, each value checked as its option would be."""
    from contract.jitter import parse_jitter
    from contract.pacing import Pacing

    if not isinstance(table, dict):
        raise ConfigError(f"{where}: rig must be a table, got {table!r}")
    unknown = set(table) - set(RIG_OPTIONS)
    if unknown:
        raise ConfigError(
            f"{where}: rig: unknown keys {sorted(unknown)}; expected {sorted(RIG_OPTIONS)}"
        )

    def number(value) -> bool:
        return isinstance(value, int | float) and not isinstance(value, bool)

    checks = {
        "mode": (lambda v: v in [p.value for p in Pacing], "lockstep or realtime"),
        "seed": (
            lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 0,
            "an integer ≥ 0",
        ),
        "cycle_ms": (lambda v: number(v) and 0.1 <= v <= 100, "a cycle in [0.1, 100] ms"),
        "jitter": (lambda v: isinstance(v, str), "a jitter model, e.g. gaussian:std=20us"),
        "payload_kg": (lambda v: number(v) and v >= 0, "a mass ≥ 0 kg"),
        "profile": (lambda v: isinstance(v, str) and bool(v), "a profile's name or file"),
        "drive_host": (lambda v: isinstance(v, bool), "true or false"),
    }
    for key, value in table.items():
        good, expected = checks[key]
        if not good(value):
            raise ConfigError(f"{where}: rig.{key} must be {expected}, got {value!r}")
    if "jitter" in table:
        parse_jitter(table["jitter"])  # a ConfigError naming what is wrong
    return {key: float(v) if key in ("cycle_ms", "payload_kg") else v for key, v in table.items()}


def _hosts(table, where: str) -> dict[str, Host]:
    if not isinstance(table, dict) or not table:
        raise ConfigError(f"{where}: needs a [hosts.NAME] table for each host, with its address")
    hosts = {}
    for name, entry in table.items():
        if not isinstance(entry, dict):
            raise ConfigError(f"{where}: hosts.{name} must be a table, got {entry!r}")
        unknown = set(entry) - _HOST_KEYS
        if unknown:
            raise ConfigError(
                f"{where}: hosts.{name}: unknown keys {sorted(unknown)}; "
                f"expected {sorted(_HOST_KEYS)}"
            )
        address = entry.get("address")
        check_address(f"{where}: hosts.{name}.address", address)
        launch = entry.get("launch", [])
        if not isinstance(launch, list) or not all(isinstance(w, str) and w for w in launch):
            raise ConfigError(
                f"{where}: hosts.{name}.launch must be a list of words, got {launch!r}"
            )
        hosts[name] = Host(name, address, tuple(launch))
    addresses = [h.address for h in hosts.values()]
    if len(set(addresses)) != len(addresses):
        raise ConfigError(f"{where}: two hosts have the same address ({addresses})")
    return hosts


def _placement(table, hosts: dict[str, Host], where: str) -> dict[str, str]:
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: needs a [processes] table (master, plant, drives, …)")
    placement: dict[str, str] = {}
    for key, host in table.items():
        if key != DRIVES and key not in PLACEABLE:
            raise ConfigError(
                f"{where}: processes: unknown process {key!r}; expected one of "
                f"{[DRIVES, *PLACEABLE]}"
            )
        if host not in hosts:
            raise ConfigError(
                f"{where}: processes.{key} names host {host!r}, which has no [hosts.{host}] "
                f"table (hosts: {sorted(hosts)})"
            )
    drives = table.get(DRIVES)
    for role in PLACEABLE:
        host = table.get(role, drives if role.startswith("drive") else None)
        if host is not None:
            placement[role] = host
    missing = [r for r in ("master", "plant") if r not in placement]
    missing += [f"drive{s}" for s in range(1, JOINT_COUNT + 1) if f"drive{s}" not in placement]
    if missing:
        raise ConfigError(
            f"{where}: processes: no host for {missing} (set master, plant and drives)"
        )
    return placement


def from_arguments(args) -> Deployment | None:
    """``--deployment FILE`` of a command, read and checked (None without one)."""
    path = getattr(args, "deployment", None)
    if path is None:
        return None
    deployment = load_deployment(path)
    if args.base_port is not None and args.base_port != deployment.base_port:
        raise ConfigError(
            f"--base-port {args.base_port} contradicts the deployment's base_port "
            f"{deployment.base_port} ({path})"
        )
    for key, value in deployment.rig.items():
        if not hasattr(args, key):
            continue  # a command without that option (hil status, …)
        given = getattr(args, key)
        if given != RIG_OPTIONS[key] and given != value:
            option = "--" + key.replace("_", "-")
            raise ConfigError(
                f"{option} {given} contradicts the deployment's rig.{key} = {value!r} ({path}): "
                "the file's values are the rig's; leave the option out or change the file"
            )
        setattr(args, key, value)
    return deployment


def client_session_config(
    layout: RigLayout,
    tls: str | None,
    listen: str | None = None,
    connect: tuple[str, ...] | None = None,
) -> SessionConfig:
    """A client's session: dialling every process of ``layout`` (or ``connect``), as the
    operator over TLS when ``tls`` (a ``hil certs`` directory) is given."""
    secure: dict = {}
    if tls:
        secure = {
            "tls": TlsIdentity.from_directory(tls, OPERATOR_IDENTITY),
            "access": AccessControl(layout.prefix),
        }
    if connect is not None:
        return SessionConfig(connect=connect, **secure)
    if layout.router and listen is None:
        # A client that comes and goes: one link, to the router.
        return SessionConfig(connect=layout.client_endpoints(), mode="client", **secure)
    return SessionConfig(
        listen=(listen,) if listen else (), connect=tuple(layout.all_endpoints()), **secure
    )


def add_tls_option(parser) -> None:
    """``--tls DIR`` of a command that starts or dials the rig."""
    parser.add_argument(
        "--tls",
        default=None,
        metavar="DIR",
        help="a secure rig: TLS with mutual authentication, certificates from DIR (hil certs)",
    )


def add_client_options(parser) -> None:
    """Where a one-shot client (``hil status``, ``hil stop``, ``hil inject``…) finds the rig."""
    parser.add_argument(
        "--base-port",
        type=int,
        default=None,
        help=f"the rig's first port (default {DEFAULT_BASE_PORT}, or the deployment's)",
    )
    parser.add_argument("--prefix", default="hil", help="key-expression prefix (default: hil)")
    parser.add_argument(
        "--deployment",
        type=Path,
        default=None,
        help="the rig's deployment file (TOML): dial each process at its host's address",
    )
    add_tls_option(parser)
    parser.add_argument(
        "--router",
        action="store_true",
        help="dial the rig's router (hil up --router) instead of every process",
    )


def client_layout(args) -> RigLayout:
    """The endpoints a one-shot client dials (:func:`add_client_options`)."""
    deployment = from_arguments(args)
    transport = "tls" if getattr(args, "tls", None) else "tcp"
    router = bool(getattr(args, "router", False))
    if deployment is not None:
        return deployment.layout(args.prefix, transport, router)
    base_port = DEFAULT_BASE_PORT if args.base_port is None else args.base_port
    return RigLayout(base_port=base_port, prefix=args.prefix, transport=transport, router=router)
