"""``python -m controller``."""

import sys

from controller import process
from hil.process import run_process

sys.exit(run_process("python -m controller", process.__doc__, process.add_arguments, process.main))
