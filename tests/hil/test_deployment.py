"""Deployment files: what they place where, and the clear refusal of a bad one."""

from __future__ import annotations

import argparse

import pytest

from contract.errors import ConfigError
from contract.rig_layout import ROLES
from hil.deployment import add_client_options, client_layout, load_deployment, parse_deployment

GOOD = """
prefix = "lab"
base_port = 21000

[hosts.controller]
address = "10.9.0.1"

[hosts.arm]
address = "10.9.0.2"
launch = ["ip", "netns", "exec", "arm"]

[processes]
master = "controller"
plant = "arm"
drives = "arm"
drive6 = "controller"
recorder = "controller"
dashboard = "arm"
"""


def test_a_deployment_places_every_process_and_gives_the_rig_its_addresses(tmp_path):
    path = tmp_path / "rig.toml"
    path.write_text(GOOD)
    deployment = load_deployment(path)
    layout = deployment.layout("hil")
    assert layout.prefix == "lab" and layout.base_port == 21000
    assert layout.endpoint("master") == "tcp/10.9.0.1:21000"
    assert layout.endpoint("plant") == "tcp/10.9.0.2:21001"
    assert [layout.address(f"drive{s}") for s in range(1, 7)] == ["10.9.0.2"] * 5 + ["10.9.0.1"]
    assert layout.recorder_endpoint.startswith("tcp/10.9.0.1:")
    launch = deployment.launch_commands()
    assert launch["plant"] == ("ip", "netns", "exec", "arm")
    assert "master" not in launch and "drive6" not in launch
    assert deployment.host_of("dashboard").address == "10.9.0.2"


def _with(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new)


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("[hosts.a]\naddress = 1\n", "hosts.a.address must be an IPv4 or IPv6 address"),
        (_with(GOOD, 'address = "10.9.0.2"', 'address = "arm"'), "must be an IPv4 or IPv6"),
        (_with(GOOD, 'address = "10.9.0.2"', 'address = "10.9.0.1"'), "same address"),
        (_with(GOOD, 'plant = "arm"', 'plant = "nowhere"'), "names host 'nowhere'"),
        (_with(GOOD, 'plant = "arm"\n', ""), r"no host for \['plant'\]"),
        (_with(GOOD, 'drives = "arm"\n', ""), "no host for .*drive1"),
        (_with(GOOD, "recorder =", "printer ="), "unknown process 'printer'"),
        (_with(GOOD, "prefix =", "prefixes ="), "unknown keys"),
        (_with(GOOD, "launch = [", "launched = ["), "hosts.arm: unknown keys"),
        (
            _with(GOOD, 'launch = ["ip", "netns", "exec", "arm"]', 'launch = "ssh arm"'),
            "launch must be a list of words",
        ),
        (_with(GOOD, "base_port = 21000", "base_port = 80"), "base port must be in"),
        (_with(GOOD, "base_port = 21000", 'base_port = "21000"'), "base_port must be an integer"),
        ('prefix = "x"\n', r"needs a \[hosts.NAME\] table"),
        ('[hosts.a]\naddress = "10.0.0.1"\n', r"needs a \[processes\] table"),
    ],
)
def test_a_bad_deployment_is_refused_with_what_is_wrong(tmp_path, text, why):
    path = tmp_path / "rig.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=why):
        load_deployment(path)


def test_a_missing_or_broken_file_is_named(tmp_path):
    with pytest.raises(ConfigError, match=r"none\.toml: no such deployment file"):
        load_deployment(tmp_path / "none.toml")
    (tmp_path / "bad.toml").write_text("[hosts\n")
    with pytest.raises(ConfigError, match=r"bad\.toml: not valid TOML"):
        load_deployment(tmp_path / "bad.toml")
    with pytest.raises(ConfigError, match="cannot read it"):
        load_deployment(tmp_path)  # a directory


def test_a_client_dials_the_deployment_and_refuses_a_contradicting_base_port(tmp_path):
    path = tmp_path / "rig.toml"
    path.write_text(GOOD)
    parser = argparse.ArgumentParser()
    add_client_options(parser)
    layout = client_layout(parser.parse_args(["--deployment", str(path)]))
    assert layout.all_endpoints()[ROLES.index("plant")] == "tcp/10.9.0.2:21001"
    with pytest.raises(ConfigError, match="contradicts the deployment's base_port 21000"):
        client_layout(parser.parse_args(["--deployment", str(path), "--base-port", "7460"]))
    assert client_layout(parser.parse_args([])).base_port == 7460


def test_parse_takes_the_tables_of_a_file():
    assert (
        parse_deployment(
            {
                "hosts": {"a": {"address": "127.0.0.1"}},
                "processes": {"master": "a", "plant": "a", "drives": "a"},
            }
        )
        .layout("hil")
        .endpoint("plant")
        .startswith("tcp/127.0.0.1:")
    )


RIG = """
[rig]
mode = "realtime"
seed = 7
cycle_ms = 2
jitter = "gaussian:std=20us"
payload_kg = 1.5
profile = "realistic"
drive_host = true
"""


def hil_arguments(*words: str) -> argparse.Namespace:
    from hil.cli import build_parser

    return build_parser().parse_args(["run", "--out", "x", *words])


def test_the_rig_table_gives_every_host_the_same_options(tmp_path):
    from hil.deployment import from_arguments

    path = tmp_path / "rig.toml"
    path.write_text(GOOD + RIG)
    args = hil_arguments("--deployment", str(path))
    from_arguments(args)
    assert (args.mode, args.seed, args.cycle_ms, args.jitter) == (
        "realtime",
        7,
        2.0,
        "gaussian:std=20us",
    )
    assert (args.payload_kg, args.profile, args.drive_host) == (1.5, "realistic", True)
    # The same value given again is no contradiction.
    from_arguments(hil_arguments("--deployment", str(path), "--seed", "7", "--mode", "realtime"))


@pytest.mark.parametrize(
    ("words", "why"),
    [
        (("--seed", "3"), r"--seed 3 contradicts the deployment's rig.seed = 7"),
        (("--cycle-ms", "1.5"), r"--cycle-ms 1.5 contradicts the deployment's rig.cycle_ms = 2.0"),
        (("--profile", "ideal"), r"--profile ideal contradicts .*rig.profile = 'realistic'"),
    ],
)
def test_an_option_against_the_rig_table_is_refused_with_both_values(tmp_path, words, why):
    from hil.deployment import from_arguments

    path = tmp_path / "rig.toml"
    path.write_text(GOOD + RIG)
    with pytest.raises(ConfigError, match=why):
        from_arguments(hil_arguments("--deployment", str(path), *words))


@pytest.mark.parametrize(
    ("line", "why"),
    [
        ('mode = "fast"', "rig.mode must be lockstep or realtime, got 'fast'"),
        ("seed = -1", "rig.seed must be an integer ≥ 0"),
        ("cycle_ms = 0", r"rig.cycle_ms must be a cycle in \[0.1, 100\] ms"),
        ('jitter = "wobbly"', "jitter"),
        ("drive_host = 1", "rig.drive_host must be true or false"),
        ("speed = 2", r"rig: unknown keys \['speed'\]"),
    ],
)
def test_a_bad_rig_table_is_refused(tmp_path, line, why):
    path = tmp_path / "rig.toml"
    path.write_text(GOOD + "\n[rig]\n" + line + "\n")
    with pytest.raises(ConfigError, match=why):
        load_deployment(path)
