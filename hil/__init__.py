"""The application: the ``hil`` command, the one place that knows every role.

It launches the rig's processes (:mod:`hil.launcher`), runs experiments and series of
them (:mod:`hil.cli`), referees each run against the plant's ground truth
(:mod:`hil.referee`), runs the whole rig in one process for tests and benchmarks
(:mod:`hil.local_rig`), and reads what the rig leaves behind (:mod:`hil.log`,
:mod:`hil.status`). The processes themselves live in the role packages, which share
only :mod:`contract`.
"""

from contract import __version__

__all__ = ["__version__"]
