"""The rig's shared contract: what every process agrees on, and nothing above it.

Message layouts (:mod:`contract.wire`), key expressions (:mod:`contract.keys`), the
zenoh session (:mod:`contract.session`), the standards' vocabularies (CiA 402,
:mod:`contract.cia402`; EtherCAT's application layer, :mod:`contract.ethercat`), the
arm's facts (:mod:`contract.arm`), fault requests and timelines, jitter models,
scenario files, the recording's file layout, and what every process does the same way
(:mod:`contract.process`). The roles (``controller``, ``drive_emulator``, ``plant``,
``dashboard``, ``recorder``) import only this package; it imports none of them.
"""

__version__ = "0.1.0"
"""The project's version, written into results and recordings."""
