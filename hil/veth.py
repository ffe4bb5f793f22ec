"""A virtual Ethernet cable: a veth pair whose far end is in its own network namespace.

The EtherCAT segment listens on the near end; a master (pysoem, in :mod:`hil.soem_probe`
or a test's) runs in the namespace on the far end, as behind a real cable, so nothing
of it reaches the machine's own network. Linux and root only; :meth:`VethCable.remove`
undoes everything, also after a half-made cable.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import uuid

from contract.errors import ConfigError


def unavailable_reason() -> str | None:
    """Why a cable cannot be made here (None: it can)."""
    if os.geteuid() != 0:
        return "needs root: network namespaces, veth pairs and raw sockets"
    if shutil.which("ip") is None:
        return "needs iproute2's ip"
    return None


def _ip(*words: str) -> None:
    completed = subprocess.run(["ip", *words], capture_output=True, text=True, timeout=30)
    if completed.returncode != 0:
        raise ConfigError(f"ip {' '.join(words)}: {completed.stderr.strip()}")


class VethCable:
    """The segment's end here (:attr:`segment_end`), the master's in :attr:`namespace`."""

    def __init__(self) -> None:
        token = uuid.uuid4().hex[:6]
        self.namespace = f"hil-ecat-{token}"
        """The master's network namespace."""
        self.segment_end = f"ecs{token}"
        """Interface the segment opens (in this namespace)."""
        self.master_end = f"ecm{token}"
        """Interface the master opens (in :attr:`namespace`)."""
        self._made: list[tuple[str, ...]] = []

    def create(self) -> VethCable:
        """Make the namespace and the pair, both ends up (raises ConfigError)."""
        try:
            _ip("netns", "add", self.namespace)
            self._made.append(("netns", "del", self.namespace))
            _ip("link", "add", self.segment_end, "type", "veth", "peer", "name", self.master_end)
            self._made.append(("link", "del", self.segment_end))
            _ip("link", "set", self.master_end, "netns", self.namespace)
            _ip("link", "set", self.segment_end, "up")
            _ip("-n", self.namespace, "link", "set", self.master_end, "up")
        except ConfigError:
            self.remove()
            raise
        return self

    def launch(self) -> list[str]:
        """The command prefix that runs a program at the master's end."""
        return ["ip", "netns", "exec", self.namespace]

    def remove(self) -> None:
        """Delete what was made (deleting one end of a pair deletes both)."""
        for words in reversed(self._made):
            subprocess.run(["ip", *words], capture_output=True, timeout=30)
        self._made.clear()

    def __enter__(self) -> VethCable:
        return self.create()

    def __exit__(self, *_exc) -> None:
        self.remove()
