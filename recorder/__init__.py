"""The recorder: a complete log of a run, in MCAP.

Joins a running rig as a client, subscribes to every key it publishes (cyclic frames,
inputs, plant commands and states, telemetry, events, fault announcements) and to the
liveliness tokens, and writes one MCAP file laid out as :mod:`contract.log_file` says. It is
not one of the rig's peers: nobody waits for it or depends on it, and killing it never
stops a run. ``hil log`` reads what it wrote.
"""
