"""``python -m plant``: run the PyBullet arm."""

import sys

from plant.process import _cli

sys.exit(_cli())
