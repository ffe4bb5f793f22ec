"""``python -m plant``."""

import sys

from hil.process import run_process
from plant import process

sys.exit(run_process("python -m plant", process.__doc__, process.add_arguments, process.main))
