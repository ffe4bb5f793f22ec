"""The certificates of a secure rig (``hil certs``): a CA and one identity per process.

Every process of a rig started with ``--tls DIR`` runs zenoh over TLS with mutual
authentication: it presents ``DIR/{identity}.pem`` (signed by ``DIR/ca.pem``) and
accepts only peers whose certificates the same CA signed. So a machine on the network
without a certificate of this CA cannot connect to any process, let alone publish a
set-point, answer as a drive or send the master a command. The identity is the
certificate's common name: ``master``, ``plant``, ``drive1`` … ``drive6`` (each speaks
for its own slave only), ``drives1-6`` (the drive host), ``segment`` (the EtherCAT
segment), ``recorder``, ``router``, ``operator`` (the ``hil`` command's own sessions and a
dashboard with controls) and ``observer`` (a read-only dashboard); what each may do is
:mod:`contract.access_control`'s table. A drive host for another run of slaves (say
``drives1-3``) is in the table too; ``write_identity`` makes its certificate.

Keys are ECDSA P-256, made with the ``cryptography`` package. The directory is made
readable by its owner only and each private key file mode 0600; the CA's private key
(``ca.key``) is what signs new identities: keep it where the rig's hosts cannot read it
once the certificates are handed out. A listening process's certificate names its
host's address (from ``--deployment``) and this machine's loopback, which its peers
check when they dial it.
"""

from __future__ import annotations

import datetime
import ipaddress
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

from contract.access_control import (
    DRIVE_HOST_IDENTITY,
    OBSERVER_IDENTITY,
    OPERATOR_IDENTITY,
    SEGMENT_IDENTITY,
    drive_identity,
)
from contract.arm import JOINT_COUNT
from contract.errors import ConfigError
from contract.session import TLS_CA_FILE

IDENTITIES = (
    "master",
    "plant",
    *(drive_identity([slave]) for slave in range(1, JOINT_COUNT + 1)),
    DRIVE_HOST_IDENTITY,
    SEGMENT_IDENTITY,
    "recorder",
    "router",
    OPERATOR_IDENTITY,
    OBSERVER_IDENTITY,
)
"""Every identity ``hil certs`` makes, one certificate each: the processes the rig's
layouts start."""

PLACE_OF_IDENTITY = {DRIVE_HOST_IDENTITY: "drive1", SEGMENT_IDENTITY: "drive1"}
"""Where a deployment places an identity that is not a place's own name: the drive host
and the segment run in drive 1's place (its host, its port)."""

CA_KEY_FILE = "ca.key"
"""The CA's private key, in the directory with the certificates."""

DEFAULT_DAYS = 365
"""How long the certificates are valid [days]."""

_LOOPBACK = ("127.0.0.1", "::1")


@dataclass(frozen=True)
class CertificateAuthority:
    """The rig's CA: what signs every identity."""

    certificate: x509.Certificate
    key: ec.EllipticCurvePrivateKey

    @classmethod
    def make(cls, name: str, days: int) -> CertificateAuthority:
        key = ec.generate_private_key(ec.SECP256R1())
        subject = _name(name)
        now = _now()
        certificate = (
            _builder(subject, subject, key, now - _SKEW, now + datetime.timedelta(days=days))
            .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
            .add_extension(
                x509.KeyUsage(
                    digital_signature=True,
                    key_cert_sign=True,
                    crl_sign=True,
                    content_commitment=False,
                    key_encipherment=False,
                    data_encipherment=False,
                    key_agreement=False,
                    encipher_only=False,
                    decipher_only=False,
                ),
                critical=True,
            )
            .sign(key, hashes.SHA256())
        )
        return cls(certificate, key)

    @classmethod
    def load(cls, directory: Path) -> CertificateAuthority:
        """The CA of a directory ``hil certs`` made."""
        try:
            certificate = x509.load_pem_x509_certificate((directory / TLS_CA_FILE).read_bytes())
            key = serialization.load_pem_private_key(
                (directory / CA_KEY_FILE).read_bytes(), password=None
            )
        except (OSError, ValueError) as error:
            raise ConfigError(f"{directory}: no readable CA ({error})") from None
        if not isinstance(key, ec.EllipticCurvePrivateKey):
            raise ConfigError(f"{directory / CA_KEY_FILE}: not an EC private key")
        return cls(certificate, key)

    def issue(
        self,
        identity: str,
        addresses: Iterable[str] = (),
        valid_from: datetime.datetime | None = None,
        valid_until: datetime.datetime | None = None,
    ) -> tuple[x509.Certificate, ec.EllipticCurvePrivateKey]:
        """A certificate for ``identity`` (its common name), for these IP ``addresses``
        and ``localhost``, for client and server use."""
        key = ec.generate_private_key(ec.SECP256R1())
        now = _now()
        names: list[x509.GeneralName] = [x509.DNSName("localhost")]
        for address in dict.fromkeys((*_LOOPBACK, *addresses)):
            names.append(x509.IPAddress(ipaddress.ip_address(address)))
        certificate = (
            _builder(
                _name(identity),
                self.certificate.subject,
                key,
                valid_from or now - _SKEW,
                valid_until or self.certificate.not_valid_after_utc,
            )
            .add_extension(x509.SubjectAlternativeName(names), critical=False)
            .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
            .add_extension(
                x509.ExtendedKeyUsage(
                    [ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]
                ),
                critical=False,
            )
            .sign(self.key, hashes.SHA256())
        )
        return certificate, key


def make_certificates(
    directory: Path,
    addresses: Mapping[str, Iterable[str]] | None = None,
    days: int = DEFAULT_DAYS,
    replace: bool = False,
    name: str = "xb4-hil rig CA",
) -> list[Path]:
    """Make the CA and every identity's certificate and key in ``directory``.

    ``addresses``: by identity, the IP addresses its host listens at (besides loopback).
    Refuses to overwrite an existing CA unless ``replace``: certificates handed out
    would stop working. Returns the files written.
    """
    if not 1 <= days <= 3650:
        raise ConfigError(f"validity must be 1 to 3650 days, got {days}")
    directory = Path(directory)
    if (directory / TLS_CA_FILE).exists() and not replace:
        raise ConfigError(
            f"{directory} already holds a CA ({TLS_CA_FILE}); certificates made from it "
            "would stop working: give another directory, --add to issue only the identities "
            "it lacks from that CA, or --replace to make a new CA"
        )
    directory.mkdir(parents=True, exist_ok=True)
    os.chmod(directory, 0o700)
    authority = CertificateAuthority.make(name, days)
    written = [
        _write(directory / TLS_CA_FILE, _certificate_pem(authority.certificate), 0o644),
        _write(directory / CA_KEY_FILE, _key_pem(authority.key), 0o600),
    ]
    for identity in IDENTITIES:
        written += write_identity(
            directory, authority, identity, (addresses or {}).get(identity, ())
        )
    return written


def add_missing_identities(
    directory: Path, addresses: Mapping[str, Iterable[str]] | None = None
) -> list[Path]:
    """Issue, from ``directory``'s own CA, the identities of :data:`IDENTITIES` it has no
    certificate for (a directory made by an older ``hil certs``), valid as long as the CA;
    the others and the CA stay as they are. Returns the files written."""
    directory = Path(directory)
    authority = CertificateAuthority.load(directory)
    written: list[Path] = []
    for identity in IDENTITIES:
        if not (directory / f"{identity}.pem").exists():
            written += write_identity(
                directory, authority, identity, (addresses or {}).get(identity, ())
            )
    return written


def write_identity(
    directory: Path,
    authority: CertificateAuthority,
    identity: str,
    addresses: Iterable[str] = (),
    valid_from: datetime.datetime | None = None,
    valid_until: datetime.datetime | None = None,
) -> list[Path]:
    """Issue ``identity``'s certificate and write it and its key into ``directory``."""
    certificate, key = authority.issue(identity, addresses, valid_from, valid_until)
    return [
        _write(directory / f"{identity}.pem", _certificate_pem(certificate), 0o644),
        _write(directory / f"{identity}.key", _key_pem(key), 0o600),
    ]


def _write(path: Path, data: bytes, mode: int) -> Path:
    # Made with its mode from the start: a key is never readable by others, not even briefly.
    path.unlink(missing_ok=True)
    descriptor = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, mode)
    with os.fdopen(descriptor, "wb") as file:
        file.write(data)
    return path


def _certificate_pem(certificate: x509.Certificate) -> bytes:
    return certificate.public_bytes(serialization.Encoding.PEM)


def _key_pem(key: ec.EllipticCurvePrivateKey) -> bytes:
    return key.private_bytes(
        serialization.Encoding.PEM,
        serialization.PrivateFormat.PKCS8,
        serialization.NoEncryption(),
    )


_SKEW = datetime.timedelta(minutes=5)
"""Certificates are valid from this long before they are made: hosts' clocks differ."""


def _builder(
    subject: x509.Name,
    issuer: x509.Name,
    key: ec.EllipticCurvePrivateKey,
    valid_from: datetime.datetime,
    valid_until: datetime.datetime,
) -> x509.CertificateBuilder:
    """A certificate of ``subject``'s ``key``, by ``issuer``, valid over that interval."""
    return (
        x509.CertificateBuilder()
        .subject_name(subject)
        .issuer_name(issuer)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(valid_from)
        .not_valid_after(valid_until)
    )


def _name(common_name: str) -> x509.Name:
    return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, common_name)])


def _now() -> datetime.datetime:
    return datetime.datetime.now(datetime.timezone.utc)
