"""The six drives as a real EtherCAT master sees them on an Ethernet interface.

The segment (:mod:`drive_emulator.ethercat.segment`) is a chain of six emulated EtherCAT
slave controllers (:mod:`drive_emulator.ethercat.slave_controller`), each in front of the
project's CiA 402 drive (:class:`drive_emulator.drive.Drive`). The process
(:mod:`drive_emulator.ethercat.process`) answers raw frames on an interface and moves the
arm through the plant over zenoh.
"""
