"""Shared package of the XB4 hardware-in-the-loop rig.

What every process needs and nothing more: the wire contract (key expressions and
message layouts), the zenoh session, the standards' vocabularies (CiA 402, EtherCAT
application layer), the arm's facts, scenario loading, the launcher and the CLI.
"""

__version__ = "0.1.0"
