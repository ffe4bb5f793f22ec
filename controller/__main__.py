"""``python -m controller``: run the EtherCAT master and motion controller."""

import sys

from controller.process import _cli

sys.exit(_cli())
