"""Hosts for tests: Linux network namespaces joined by veth pairs to one bridge.

Each namespace is a host with its own address on a private /24; the bridge, in the
test's own namespace, has the subnet's last address, so the launcher and the test reach
every host and traffic never leaves the machine. Everything made is removed again by
:meth:`Hosts.remove`, which also runs on a half-made network.
"""

from __future__ import annotations

import os
import random
import shutil
import subprocess
import uuid

import pytest


def _ip(*words: str) -> None:
    completed = subprocess.run(["ip", *words], capture_output=True, text=True, timeout=30)
    if completed.returncode != 0:
        raise RuntimeError(f"ip {' '.join(words)}: {completed.stderr.strip()}")


class Hosts:
    """Namespaces named by host, each at 10.213.N.i, and a bridge at 10.213.N.254."""

    def __init__(self, names: list[str]) -> None:
        self.token = uuid.uuid4().hex[:6]
        self.subnet = random.randint(1, 250)
        self.bridge = f"hb{self.token}"
        self.namespaces = {name: f"hil-{self.token}-{name}" for name in names}
        self.addresses = {name: f"10.213.{self.subnet}.{i + 1}" for i, name in enumerate(names)}
        self.bridge_address = f"10.213.{self.subnet}.254"
        self._made: list[tuple[str, ...]] = []

    def create(self) -> Hosts:
        """Make the bridge and the namespaces (raises RuntimeError if the system refuses)."""
        _ip("link", "add", self.bridge, "type", "bridge")
        self._made.append(("link", "del", self.bridge))
        _ip("addr", "add", f"{self.bridge_address}/24", "dev", self.bridge)
        _ip("link", "set", self.bridge, "up")
        for i, (name, namespace) in enumerate(self.namespaces.items()):
            _ip("netns", "add", namespace)
            self._made.append(("netns", "del", namespace))
            outside, inside = f"hv{self.token}{i}", f"hn{self.token}{i}"
            _ip("link", "add", outside, "type", "veth", "peer", "name", inside)
            self._made.append(("link", "del", outside))
            _ip("link", "set", inside, "netns", namespace)
            _ip("link", "set", outside, "master", self.bridge, "up")
            _ip("-n", namespace, "addr", "add", f"{self.addresses[name]}/24", "dev", inside)
            _ip("-n", namespace, "link", "set", inside, "up")
            _ip("-n", namespace, "link", "set", "lo", "up")
        return self

    def launch(self, name: str) -> list[str]:
        """The command that runs a process in host ``name``'s namespace, in its place."""
        return ["ip", "netns", "exec", self.namespaces[name]]

    def remove(self) -> None:
        """Remove everything made, newest first; what is already gone is skipped."""
        while self._made:
            words = self._made.pop()
            subprocess.run(["ip", *words], capture_output=True, timeout=30)

    def leftovers(self) -> list[str]:
        """Namespaces and links of this network that still exist (for the cleanup test)."""
        namespaces = subprocess.run(
            ["ip", "netns", "list"], capture_output=True, text=True, timeout=30
        ).stdout
        links = subprocess.run(["ip", "-o", "link"], capture_output=True, text=True, timeout=30)
        return [
            word
            for word in (*self.namespaces.values(), self.bridge)
            if word in namespaces or word in links.stdout
        ]


def make_hosts(names: list[str]) -> Hosts:
    """Hosts for a test, or a skip that says why this machine cannot make them."""
    if os.geteuid() != 0:
        pytest.skip("network namespaces need root (ip netns, veth, bridge)")
    if shutil.which("ip") is None:
        pytest.skip("network namespaces need iproute2's ip command")
    hosts = Hosts(names)
    try:
        return hosts.create()
    except (RuntimeError, subprocess.TimeoutExpired) as error:
        hosts.remove()
        pytest.skip(f"this machine refuses network namespaces: {error}")
