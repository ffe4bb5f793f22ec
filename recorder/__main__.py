"""``python -m recorder``: record a running rig to an MCAP file."""

import sys

from contract.stop_signal import hold_stop_signals

hold_stop_signals()  # before the heavy imports: a stop asked for meanwhile is kept

from contract.process import run_process  # noqa: E402
from recorder.process import add_arguments, main  # noqa: E402

if __name__ == "__main__":
    sys.exit(run_process("python -m recorder", __doc__, add_arguments, main))
