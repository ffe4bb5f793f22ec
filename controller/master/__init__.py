"""The EtherCAT master runtime, in the bus cycle.

:mod:`.bus_cycle` (the :class:`~controller.master.bus_cycle.Master`: bring-up, the cycle,
the working counter, the CiA 402 sequence, the safety stop), :mod:`.bringup` (SDO
configuration of each slave), :mod:`.scaling` (units from the slaves' objects),
:mod:`.pacer` (lockstep or wall clock), :mod:`.bus` (what the master needs of a bus) and
:mod:`.zenoh_bus` (that bus over zenoh), :mod:`.run_trace` (what each cycle leaves),
:mod:`.recent_values` (bounded timing figures), :mod:`.run_control` (the command
queryable: start, stop, enable, status) and :mod:`.process` (the process itself).
"""
