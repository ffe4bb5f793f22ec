"""``python -m controller``."""

import sys

from contract.stop_signal import hold_stop_signals

hold_stop_signals()  # before the heavy imports: a stop asked for meanwhile is kept

from contract.process import run_process  # noqa: E402
from controller.master import process  # noqa: E402

sys.exit(run_process("python -m controller", process.__doc__, process.add_arguments, process.main))
