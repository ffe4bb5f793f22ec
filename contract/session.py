"""Opening a zenoh session from one place.

The rig runs zenoh peer to peer with explicit endpoints: every process listens on
its own endpoint and connects to the others', so no router, no multicast and no
gossip are needed, and the same options span hosts. A late joiner (``hil status``,
the dashboard) connects to every process's endpoint.
"""

from __future__ import annotations

import datetime
import functools
import json
import os
import re
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

from cryptography import x509
from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import serialization
from cryptography.x509.oid import NameOID

from contract.access_control import SECURE_LOG_FILTER, AccessControl
from contract.errors import ConfigError

# Two cores host eight processes: zenoh's default thread pools, sized per core, make
# them fight for the CPU. One worker per pool cut the worst round trip by an order of
# magnitude in measurements on such a machine. A user's own setting wins.
_RUNTIME = (
    "(rx:(worker_threads:1),tx:(worker_threads:1),app:(worker_threads:1),"
    "acc:(handover:app),net:(handover:app))"
)
os.environ.setdefault("ZENOH_RUNTIME", _RUNTIME)

import zenoh  # noqa: E402  (must come after ZENOH_RUNTIME is set)

_ENDPOINT = re.compile(r"^(tcp|udp|tls|quic|unixsock-stream|ws)/.+$")


TLS_CA_FILE = "ca.pem"
"""In a TLS directory (``hil certs``): the certificate of the rig's CA."""


@dataclass(frozen=True)
class TlsIdentity:
    """What a process needs to run over TLS with mutual authentication: the CA that
    signs every identity of the rig, and its own certificate and private key (PEM)."""

    ca_certificate: str
    """The CA's certificate: peers whose certificates it did not sign are refused."""
    certificate: str
    """This process's certificate (its common name is its identity)."""
    private_key: str
    """Its private key (readable by its owner only)."""

    @classmethod
    def from_directory(cls, directory: str, identity: str) -> TlsIdentity:
        """``directory/ca.pem``, ``directory/{identity}.pem`` and ``.key`` (made by
        ``hil certs``), checked as :meth:`check` does."""
        files = cls(
            os.path.join(directory, TLS_CA_FILE),
            os.path.join(directory, f"{identity}.pem"),
            os.path.join(directory, f"{identity}.key"),
        )
        files.check(identity)
        return files

    def check(self, identity: str) -> None:
        """ConfigError, at once, for what would otherwise leave a process dialling peers
        that refuse it until some timeout: a file missing, unreadable or not PEM, a
        certificate that the CA did not sign, one expired or not yet valid, one of
        another identity, a key that is not the certificate's."""
        contents = {}
        for path in (self.ca_certificate, self.certificate, self.private_key):
            try:
                with open(path, "rb") as file:
                    contents[path] = file.read()
            except OSError as error:
                raise ConfigError(
                    f"TLS identity {identity!r}: cannot read {path} ({error.strerror}); "
                    "make the rig's certificates with hil certs --out DIR"
                ) from None
            if b"-----BEGIN" not in contents[path][:64]:
                raise ConfigError(f"TLS identity {identity!r}: {path} is not a PEM file")
        authority = _certificate(contents[self.ca_certificate], self.ca_certificate, identity)
        certificate = _certificate(contents[self.certificate], self.certificate, identity)
        try:
            certificate.verify_directly_issued_by(authority)
        except (ValueError, TypeError, InvalidSignature):
            raise ConfigError(
                f"TLS identity {identity!r}: {self.certificate} was not signed by the CA "
                f"of {self.ca_certificate}; its peers would refuse it (certificates of "
                "another hil certs run?)"
            ) from None
        now = datetime.datetime.now(datetime.timezone.utc)
        if not certificate.not_valid_before_utc <= now <= certificate.not_valid_after_utc:
            raise ConfigError(
                f"TLS identity {identity!r}: {self.certificate} is valid from "
                f"{certificate.not_valid_before_utc:%Y-%m-%d %H:%M} to "
                f"{certificate.not_valid_after_utc:%Y-%m-%d %H:%M} UTC, not now; "
                "make new ones with hil certs"
            )
        names = certificate.subject.get_attributes_for_oid(NameOID.COMMON_NAME)
        if [n.value for n in names] != [identity]:
            raise ConfigError(
                f"TLS identity {identity!r}: {self.certificate} is the certificate of "
                f"{', '.join(str(n.value) for n in names) or 'no common name'}"
            )
        try:
            key = serialization.load_pem_private_key(contents[self.private_key], password=None)
        except (ValueError, TypeError) as error:
            raise ConfigError(
                f"TLS identity {identity!r}: {self.private_key} is not a readable private "
                f"key without a password ({error})"
            ) from None
        public = serialization.PublicFormat.SubjectPublicKeyInfo
        encoding = serialization.Encoding.DER
        if key.public_key().public_bytes(encoding, public) != (
            certificate.public_key().public_bytes(encoding, public)
        ):
            raise ConfigError(
                f"TLS identity {identity!r}: {self.private_key} is not the key of "
                f"{self.certificate}"
            )

    def to_zenoh(self) -> dict:
        """zenoh's ``transport/link/tls`` settings: mutual TLS, names verified."""
        return {
            "root_ca_certificate": self.ca_certificate,
            "listen_certificate": self.certificate,
            "listen_private_key": self.private_key,
            "connect_certificate": self.certificate,
            "connect_private_key": self.private_key,
            "enable_mtls": True,
            "verify_name_on_connect": True,
        }


CLIENT_CONNECT_TIMEOUT_S = 10.0
"""How long a client of a router (mode ``client``) tries to reach it before it gives up
with the reason [s]: a client session that cannot connect (no router, or one that
refuses its certificate) would otherwise never return from opening."""


@dataclass(frozen=True)
class SessionConfig:
    """Where a process listens and whom it connects to."""

    listen: Sequence[str] = ()
    """Endpoints to listen on, e.g. ``tcp/127.0.0.1:7447``."""
    connect: Sequence[str] = ()
    """Endpoints of peers to connect to; retried until they come up."""
    low_latency: bool = True
    """Zenoh's low-latency transport (every peer must agree): measured 177 µs against
    219 µs p50 round trip between two Python peers on loopback."""
    tls: TlsIdentity | None = None
    """Run over TLS with mutual authentication as this identity (``tls/`` endpoints)."""
    access: AccessControl | None = None
    """With ``tls``: the rig's access control by role (:mod:`contract.access_control`),
    enforced on what every peer sends to this process."""
    mode: str = "peer"
    """zenoh's mode: ``peer`` (the rig's processes), ``client`` (a client that dials a
    router) or ``router``."""
    extra: dict = field(default_factory=dict)
    """Further zenoh configuration, as ``{"path/to/key": value}``."""

    def __post_init__(self) -> None:
        for endpoint in (*self.listen, *self.connect):
            if not _ENDPOINT.match(endpoint):
                raise ConfigError(
                    f"zenoh endpoint must look like 'tcp/127.0.0.1:7447', got {endpoint!r}"
                )
            if endpoint.startswith("tls/") and self.tls is None:
                raise ConfigError(f"endpoint {endpoint} is TLS: give the process --tls DIR")
        if self.access is not None and self.tls is None:
            raise ConfigError("access control by role needs TLS identities: give --tls DIR")
        if self.mode not in ("peer", "client", "router"):
            raise ConfigError(f"mode must be peer, client or router, got {self.mode!r}")

    def to_zenoh(self) -> zenoh.Config:
        """The zenoh configuration these settings describe."""
        config = zenoh.Config()
        settings: dict[str, object] = {
            "mode": self.mode,
            "listen/endpoints": list(self.listen),
            "connect/endpoints": list(self.connect),
            # Keep retrying peers that are not up yet, quickly, in the background (with
            # timeout 0 zenoh tries once, so a process started before its peers never
            # connected to them); bound each dial so closing a session never hangs on one.
            "connect/timeout_ms": -1,
            "transport/unicast/open_timeout": 1000,
            "connect/exit_on_failure": False,
            "connect/retry": {
                "period_init_ms": 20,
                "period_max_ms": 500,
                "period_increase_factor": 2,
            },
            # open() returns at once: the rig waits for its peers' liveliness tokens
            # instead, with a timeout (waiting inside open() for a peer that dies
            # mid-handshake was seen to hang it for good).
            "open/return_conditions/connect_scouted": False,
            "open/return_conditions/declares": False,
            "scouting/multicast/enabled": False,
            "scouting/gossip/enabled": False,
            "transport/unicast/lowlatency": self.low_latency,
            "transport/unicast/qos/enabled": not self.low_latency,
            **({"transport/link/tls": self.tls.to_zenoh()} if self.tls else {}),
            **({"access_control": self.access.to_zenoh()} if self.access else {}),
            **(
                {"connect/timeout_ms": round(CLIENT_CONNECT_TIMEOUT_S * 1e3)}
                if self.mode == "client"
                else {}
            ),
            **self.extra,
        }
        for key, value in settings.items():
            config.insert_json5(key, json.dumps(value))
        return config


def open_session(config: SessionConfig) -> zenoh.Session:
    """Open a zenoh session; raise ConfigError with zenoh's reason if it cannot."""
    try:
        return zenoh.open(config.to_zenoh())
    except zenoh.ZError as error:
        if config.mode == "client":
            raise ConfigError(
                f"could not reach the rig's router at {list(config.connect)} within "
                f"{CLIENT_CONNECT_TIMEOUT_S:g} s: is the rig served with hil up --router, "
                "and (with --tls) are the certificates of its CA?"
            ) from error
        raise ConfigError(
            f"could not open a zenoh session listening on {list(config.listen)} "
            f"and connecting to {list(config.connect)}: {error}"
        ) from error


def _certificate(pem: bytes, path: str, identity: str) -> x509.Certificate:
    try:
        return x509.load_pem_x509_certificate(pem)
    except ValueError as error:
        raise ConfigError(
            f"TLS identity {identity!r}: {path} is not a readable certificate ({error})"
        ) from None


@functools.cache
def log_refusals() -> None:
    """Have zenoh log, on standard output, what it refuses a secure process
    (:data:`~contract.access_control.SECURE_LOG_FILTER`); once per process. Not for a
    command whose standard output is its answer (``hil status --json``)."""
    zenoh.init_log_from_env_or(SECURE_LOG_FILTER)


LOOPBACK_ADDRESS = "127.0.0.1"
"""Where every process of a one-machine rig listens."""


def tcp_endpoint(address: str, port: int, transport: str = "tcp") -> str:
    """The endpoint at IP ``address`` (v4 or v6) and ``port``, over TCP (or ``"tls"``)."""
    if not 1 <= port <= 65535:
        raise ConfigError(f"port must be in [1, 65535], got {port}")
    if transport not in ("tcp", "tls"):
        raise ConfigError(f"transport must be 'tcp' or 'tls', got {transport!r}")
    host = f"[{address}]" if ":" in address else address
    return f"{transport}/{host}:{port}"


def loopback_endpoint(port: int) -> str:
    """The TCP endpoint on loopback for ``port``."""
    return tcp_endpoint(LOOPBACK_ADDRESS, port)


def wait_for_links(session: zenoh.Session, count: int, timeout_s: float) -> int:
    """Wait until ``session`` has links to ``count`` peers (or routers) or ``timeout_s`` passes.

    ``open_session`` returns before its connections are up; a short-lived client
    (``hil status``) calls this before asking anything. Returns the peers linked.
    """
    deadline = time.monotonic() + timeout_s
    while True:
        info = session.info
        linked = len(list(info.peers_zid())) + len(list(info.routers_zid()))
        if linked >= count or time.monotonic() >= deadline:
            return linked
        time.sleep(0.02)


def close_session(session: zenoh.Session, who: str) -> None:
    """Close ``session``; a close that zenoh gives up on (it has a timeout of its own,
    reached after a heavily loaded realtime run) is said in one line, not a traceback:
    the process is on its way out, and the operating system closes its sockets."""
    try:
        session.close()
    except zenoh.ZError as error:
        print(f"{who}: the zenoh session did not close cleanly ({error})", file=sys.stderr)
