"""``python -m drive_emulator``."""

import sys

from drive_emulator import process
from hil.process import run_process

sys.exit(
    run_process("python -m drive_emulator", process.__doc__, process.add_arguments, process.main)
)
