"""``python -m dashboard``."""

import sys

from dashboard import process
from hil.process import run_process

sys.exit(run_process("python -m dashboard", process.__doc__, process.add_arguments, process.main))
