"""What the master needs of a bus: the cyclic exchange and the mailbox.

Two implementations share the master's code: :class:`~controller.master.zenoh_bus.ZenohBus`
(real processes over zenoh) and :class:`~hil.local_rig.LocalBus` (the same drive and
plant code called in-process, the benchmark's reference). The master never knows
which one it drives.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from contract.fault_request import FaultRequest, Target
from contract.wire import InputFrame, MailboxRequest, MailboxResponse, OutputFrame


@dataclass(frozen=True)
class ReplyStatistics:
    """How the slaves' replies came back, as the master took them (realtime)."""

    taken: int
    """Slave replies taken since the bus opened, in time or late (one per slave and cycle)."""
    late: int
    """Of those, replies that came after the cycle they were due in (dropped)."""
    delay_cycles: np.ndarray
    """For each of the latest reply messages (a slave's frame, or a drive host's batch):
    within how many cycles of its frame it was taken (1: in time, before the next cycle's
    start; 3: after two more cycle starts)."""

    def delay_percentile_cycles(self, percent: float) -> int:
        """The ``percent``-th percentile of :attr:`delay_cycles` (0 with none)."""
        if not len(self.delay_cycles):
            return 0
        return int(np.percentile(self.delay_cycles, percent, method="higher"))


class Bus(Protocol):
    """The master's view of the EtherCAT segment."""

    slave_count: int
    """Slaves on the bus, numbered 1..slave_count."""
    telemetry_wanted: bool
    """Whether anyone may read the cycle's telemetry (the in-process bus has no reader:
    the master then does not build it)."""

    def send(self, frame: OutputFrame) -> None:
        """Send cycle ``frame.cycle``'s output frame to every slave."""
        ...

    def receive(self, cycle: int, deadline: float | None) -> dict[int, InputFrame]:
        """The slaves' replies to cycle ``cycle``'s frame, by slave number.

        ``deadline`` (``time.monotonic()`` seconds) is when a realtime master gives up
        on late replies; None (lockstep) waits until every live slave has answered.
        A slave missing from the result did not answer in time.
        """
        ...

    def mailbox(self, slave: int, request: MailboxRequest, timeout_s: float) -> MailboxResponse:
        """An acyclic mailbox exchange with one slave (raises RigTimeoutError)."""
        ...

    def reply_statistics(self) -> ReplyStatistics | None:
        """How the replies came back so far (None: this bus answers every frame at once)."""
        ...

    def lost_peers(self) -> list[str]:
        """Processes of the rig that vanished since the bus was opened (empty if none)."""
        ...

    def sync_plant(self, cycle: int, timeout_s: float, profile: str | None = None) -> None:
        """Tell the plant that the first frame will be for ``cycle`` (and, if ``profile``
        is given, to take that profile's layers first)."""
        ...

    def publish_telemetry(self, payload: bytes) -> None:
        """Publish a telemetry message (decimated by the caller)."""
        ...

    def publish_slave_telemetry(self, payload: bytes) -> None:
        """Publish the slaves' states (:class:`~contract.wire.SlaveTelemetry`), decimated alike."""
        ...

    def inject(self, target: Target, request: FaultRequest, timeout_s: float) -> dict:
        """Have ``target`` (a slave or the plant) apply ``request`` from its next cycle.

        Returns the target's reply (``{"ok": …}``, :mod:`contract.fault_request`); raises
        RigTimeoutError if it does not answer. Called between cycles, like the mailbox.
        """
        ...

    def publish_event(self, payload: bytes) -> None:
        """Publish one event of the run (JSON, for the recorder and displays)."""
        ...
