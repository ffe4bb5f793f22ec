"""``python -m recorder``: record a running rig to an MCAP file."""

import sys

from hil.process import run_process
from recorder.process import add_arguments, main

if __name__ == "__main__":
    sys.exit(run_process("python -m recorder", __doc__, add_arguments, main))
