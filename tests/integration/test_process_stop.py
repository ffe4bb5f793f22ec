"""A stop signal at any point of a process's life asks it to stop and never kills it:
while it is still importing what it needs, and while it is on its way out. A launcher
that stops a rig still starting, or one whose processes are ending by themselves, sends
exactly these."""

from __future__ import annotations

import signal
import time
import uuid

import pytest

from contract.rig_layout import ROLES, RigLayout
from hil.launcher import Launcher, free_base_port

pytestmark = pytest.mark.integration

EXIT_TIMEOUT_S = 30.0
"""A process asked to stop must have exited within this [s]."""

PROCESSES = {
    "master": ("controller", ["--wait-s", "60"]),
    "plant": ("plant", []),
    "drive": ("drive_emulator", ["--slave", "1"]),
    "drive host": ("drive_emulator", ["--slave", "1", "--slave", "2", "--batch"]),
    "dashboard": ("dashboard", []),
    "recorder": ("recorder", ["--wait-for-rig-s", "60"]),
}
"""Each launched process, with options that keep it waiting for a rig that never comes."""

CLEAN_EXITS = {"master": 1}
"""Exit status of a process stopped before its rig was up, where not 0 (the master's run
did not happen: 1)."""


@pytest.mark.parametrize(
    ("number", "after_s"),
    # As it starts, still importing, while it waits for its peers.
    [(signal.SIGINT, 0.0), (signal.SIGTERM, 0.02), (signal.SIGINT, 0.6), (signal.SIGTERM, 2.5)],
)
@pytest.mark.parametrize("role", list(PROCESSES))
def test_a_process_stopped_while_it_starts_exits_cleanly(tmp_path, role, number, after_s):
    module, options = PROCESSES[role]
    layout = RigLayout(base_port=free_base_port(), prefix=f"stop{uuid.uuid4().hex[:8]}")
    zenoh = ["--prefix", layout.prefix, "--connect", layout.endpoint("plant")]
    if module == "dashboard":
        options = [*options, "--port", str(layout.base_port + len(ROLES))]
    elif module == "recorder":
        options = [*options, "--out", str(tmp_path / "run.mcap")]
    else:
        zenoh += ["--listen", layout.endpoint("master")]
    launcher = Launcher(layout, tmp_path / "logs")
    child = launcher.start(role, module, options, zenoh)
    try:
        time.sleep(after_s)
        child.process.send_signal(number)
        child.process.wait(timeout=EXIT_TIMEOUT_S)
    finally:
        launcher.stop(grace_s=1.0)
    output = child.log_path.read_text()
    assert child.process.returncode == CLEAN_EXITS.get(role, 0), output
    assert "Traceback" not in output, output
