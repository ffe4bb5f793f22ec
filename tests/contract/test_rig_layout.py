"""Where each process listens: loopback by default, its host's address when given."""

from __future__ import annotations

import pytest

from contract.errors import ConfigError
from contract.rig_layout import ROLES, RigLayout


def test_every_process_listens_on_loopback_by_default_at_base_port_plus_its_index():
    layout = RigLayout(base_port=20000)
    assert [layout.endpoint(role) for role in ROLES] == [
        f"tcp/127.0.0.1:{20000 + i}" for i in range(len(ROLES))
    ]
    assert layout.dashboard_endpoint == f"tcp/127.0.0.1:{20000 + len(ROLES)}"


def test_a_process_placed_on_a_host_listens_at_its_address_and_the_others_dial_it_there():
    layout = RigLayout(
        base_port=20000,
        addresses={"plant": "10.1.0.2", "drive3": "fd00::3", "recorder": "10.1.0.9"},
    )
    assert layout.endpoint("plant") == "tcp/10.1.0.2:20001"
    assert layout.endpoint("drive3") == "tcp/[fd00::3]:20004"
    assert layout.endpoint("master") == "tcp/127.0.0.1:20000"
    assert layout.recorder_endpoint == f"tcp/10.1.0.9:{20000 + len(ROLES) + 1}"
    # Whoever comes after the plant in the order dials it at its host.
    assert "tcp/10.1.0.2:20001" in layout.zenoh_arguments("drive1")
    # The launcher's own client listens on its own machine, wherever the rig runs.
    assert layout.dashboard_endpoint.startswith("tcp/127.0.0.1:")


@pytest.mark.parametrize(
    ("addresses", "why"),
    [
        ({"plant": "arm.local"}, "must be an IPv4 or IPv6 address"),
        ({"plant": "10.0.0.300"}, "must be an IPv4 or IPv6 address"),
        ({"dashboard": "10.0.0.1"}, "role must be one of"),
        ({"drive7": "10.0.0.1"}, "role must be one of"),
    ],
)
def test_a_bad_address_or_role_is_refused_with_the_reason(addresses, why):
    with pytest.raises(ConfigError, match=why):
        RigLayout(addresses=addresses)
