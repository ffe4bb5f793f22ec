"""The secure rig's certificates: who they name, what they allow, how they are kept."""

from __future__ import annotations

import datetime
import ipaddress
import stat

import pytest
from cryptography import x509
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import NameOID

from contract.errors import ConfigError
from contract.session import TlsIdentity
from hil.certificates import IDENTITIES, CertificateAuthority, make_certificates, write_identity


def _load(path) -> x509.Certificate:
    return x509.load_pem_x509_certificate(path.read_bytes())


def test_every_identity_is_signed_by_the_ca_and_named_by_its_common_name(tmp_path):
    make_certificates(tmp_path, {"plant": ["10.1.0.2"]})
    ca = _load(tmp_path / "ca.pem")
    assert ca.extensions.get_extension_for_class(x509.BasicConstraints).value.ca
    for identity in IDENTITIES:
        certificate = _load(tmp_path / f"{identity}.pem")
        assert certificate.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value == identity
        assert certificate.issuer == ca.subject
        certificate.verify_directly_issued_by(ca)  # raises if the CA did not sign it
        assert not certificate.extensions.get_extension_for_class(x509.BasicConstraints).value.ca
    names = (
        _load(tmp_path / "plant.pem")
        .extensions.get_extension_for_class(x509.SubjectAlternativeName)
        .value
    )
    assert ipaddress.ip_address("10.1.0.2") in names.get_values_for_type(x509.IPAddress)
    assert ipaddress.ip_address("127.0.0.1") in names.get_values_for_type(x509.IPAddress)


def test_keys_are_readable_by_their_owner_only_and_the_directory_too(tmp_path):
    directory = tmp_path / "tls"
    written = make_certificates(directory)
    assert stat.S_IMODE(directory.stat().st_mode) == 0o700
    for path in written:
        mode = stat.S_IMODE(path.stat().st_mode)
        assert mode == (0o600 if path.suffix == ".key" else 0o644), (path, oct(mode))
    # Each identity is what a process loads with --tls.
    files = TlsIdentity.from_directory(str(directory), "drive3")
    assert files.certificate.endswith("drive3.pem") and files.private_key.endswith("drive3.key")


def test_an_existing_ca_is_not_overwritten_unless_asked(tmp_path):
    make_certificates(tmp_path)
    before = (tmp_path / "ca.pem").read_bytes()
    with pytest.raises(ConfigError, match="already holds a CA"):
        make_certificates(tmp_path)
    assert (tmp_path / "ca.pem").read_bytes() == before
    make_certificates(tmp_path, replace=True)
    assert (tmp_path / "ca.pem").read_bytes() != before


@pytest.mark.parametrize("days", [0, -1, 3651])
def test_a_validity_out_of_range_is_refused(tmp_path, days):
    with pytest.raises(ConfigError, match="validity must be 1 to 3650 days"):
        make_certificates(tmp_path, days=days)


def test_an_identity_can_be_issued_later_with_its_own_validity(tmp_path):
    make_certificates(tmp_path)
    authority = CertificateAuthority.load(tmp_path)
    assert isinstance(authority.key, ec.EllipticCurvePrivateKey)
    end = datetime.datetime(2020, 1, 2, tzinfo=datetime.timezone.utc)
    write_identity(tmp_path, authority, "observer", valid_until=end, valid_from=end.replace(day=1))
    assert _load(tmp_path / "observer.pem").not_valid_after_utc == end
    with pytest.raises(ConfigError, match="no readable CA"):
        CertificateAuthority.load(tmp_path / "nowhere")


def test_an_older_directory_gets_the_identities_it_lacks_from_its_own_ca(tmp_path):
    from hil.certificates import add_missing_identities

    make_certificates(tmp_path)
    for identity in ("drives1-6", "segment"):  # as a directory made before they existed
        (tmp_path / f"{identity}.pem").unlink()
        (tmp_path / f"{identity}.key").unlink()
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    written = add_missing_identities(tmp_path)
    assert sorted(p.name for p in written) == sorted(
        ["drives1-6.pem", "drives1-6.key", "segment.pem", "segment.key"]
    )
    assert all((tmp_path / name).read_bytes() == data for name, data in before.items())
    # Signed by the directory's CA: the checks a process runs at start pass.
    TlsIdentity.from_directory(str(tmp_path), "segment")
    assert add_missing_identities(tmp_path) == []
