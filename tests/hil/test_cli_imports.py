"""What building the ``hil`` command's parser loads (hil/cli.py): every ``hil`` process
pays for it — each of the rig's processes, each campaign worker, each test that starts
one — so the heavy libraries wait until a command needs them."""

from __future__ import annotations

import subprocess
import sys

HEAVY = ("numba", "pybullet", "viser", "matplotlib", "scipy", "dask", "optuna", "pandas")
"""Libraries a command loads only when it runs (numba alone was 0.2 s a process)."""


def test_building_the_parser_loads_none_of_the_heavy_libraries() -> None:
    code = (
        "import sys\n"
        "from hil.cli import build_parser\n"
        "build_parser()\n"
        f"print(' '.join(name for name in {HEAVY!r} if name in sys.modules))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert done.stdout.strip() == ""
