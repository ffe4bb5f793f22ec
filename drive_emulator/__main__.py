"""``python -m drive_emulator``: run CiA 402 drive slaves."""

import sys

from drive_emulator.process import _cli

sys.exit(_cli())
