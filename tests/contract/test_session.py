"""The session's settings: endpoints, and the files of a TLS identity."""

from __future__ import annotations

import pytest

from contract.errors import ConfigError
from contract.session import SessionConfig, TlsIdentity, tcp_endpoint


def test_endpoints_name_their_transport_and_an_ipv6_address_is_bracketed():
    assert tcp_endpoint("10.0.0.1", 7460) == "tcp/10.0.0.1:7460"
    assert tcp_endpoint("fd00::1", 7460, "tls") == "tls/[fd00::1]:7460"
    with pytest.raises(ConfigError, match="transport must be"):
        tcp_endpoint("10.0.0.1", 7460, "udp")
    with pytest.raises(ConfigError, match="port must be"):
        tcp_endpoint("10.0.0.1", 70000)


def test_a_tls_endpoint_needs_a_tls_identity():
    with pytest.raises(ConfigError, match="is TLS: give the process --tls DIR"):
        SessionConfig(connect=("tls/127.0.0.1:7460",))


def test_a_tls_identity_names_the_file_it_cannot_use(tmp_path):
    with pytest.raises(ConfigError, match=r"TLS identity 'plant': cannot read .*ca\.pem"):
        TlsIdentity.from_directory(str(tmp_path), "plant")
    for name in ("ca.pem", "plant.pem", "plant.key"):
        (tmp_path / name).write_text("-----BEGIN CERTIFICATE-----\n")
    (tmp_path / "plant.key").write_text("not a key")
    with pytest.raises(ConfigError, match=r"plant\.key is not a PEM file"):
        TlsIdentity.from_directory(str(tmp_path), "plant")


def test_the_tls_settings_are_mutual_and_verify_names(tmp_path):
    identity = TlsIdentity("ca.pem", "me.pem", "me.key")
    settings = identity.to_zenoh()
    assert settings["enable_mtls"] is True and settings["verify_name_on_connect"] is True
    config = SessionConfig(listen=("tls/127.0.0.1:7460",), tls=identity)
    assert config.tls is identity


def test_access_control_comes_with_tls_only():
    from contract.access_control import AccessControl

    with pytest.raises(ConfigError, match="access control by role needs TLS"):
        SessionConfig(access=AccessControl("hil"))
    identity = TlsIdentity("ca.pem", "me.pem", "me.key")
    SessionConfig(tls=identity, access=AccessControl("lab")).to_zenoh()  # zenoh takes it
