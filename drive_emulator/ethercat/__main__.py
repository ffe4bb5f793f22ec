"""``python -m drive_emulator.ethercat``."""

import sys

from contract.stop_signal import hold_stop_signals

hold_stop_signals()  # before the heavy imports: a stop asked for meanwhile is kept

from contract.process import run_process  # noqa: E402
from drive_emulator.ethercat import process  # noqa: E402

sys.exit(
    run_process(
        "python -m drive_emulator.ethercat", process.__doc__, process.add_arguments, process.main
    )
)
