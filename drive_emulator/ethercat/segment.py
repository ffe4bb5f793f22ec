"""A line of six emulated EtherCAT slaves: frames in, frames out, SYNC0 ticks.

Pure logic with an injected clock (no socket, no zenoh): :meth:`Segment.handle` passes every
datagram of a frame through slave 1, 2, … 6 in order, as the frame travels the line, and
returns the frame the last slave sends back. :meth:`Segment.tick` runs one SYNC0 of every
drive, when it is due: on the reference clock's SYNC0
(the first slave with SYNC0 active) once a master configured the distributed clocks, or
every drive cycle (free run) before; :attr:`Segment.due_ns` says when the next is due.
"""

from __future__ import annotations

from collections.abc import Callable

from contract.process import DropCounter
from contract.wire import InputFrame, PlantCommand
from drive_emulator.drive import DEVICE_NAME, PRODUCT_CODE, REVISION, VENDOR_ID, Drive, SyncInput
from drive_emulator.ethercat.firmware import DriveFirmware
from drive_emulator.ethercat.frame import Frame, FrameError
from drive_emulator.ethercat.sii import Identity, build_image
from drive_emulator.ethercat.slave_controller import SlaveController
from drive_emulator.fault_injection import NO_FAULTS

POWER_ON_SPREAD_NS = 1_234_567
"""How much later each slave's local clock started than the one before it [ns]: real
slaves power on at different instants, which the master's offsets must absorb."""


def drive_identity(slave: int) -> Identity:
    """The SII identity of drive ``slave``."""
    return Identity(VENDOR_ID, PRODUCT_CODE, REVISION, slave, DEVICE_NAME)


class Segment:
    """Six ESCs in a line, each with a drive behind it."""

    def __init__(self, drives: list[Drive], clock: Callable[[], int]) -> None:
        """``clock()`` is the segment's monotonic time [ns]."""
        self.clock = clock
        self.drives = drives
        self.slaves = [
            SlaveController(
                number,
                number == len(drives),
                build_image(drive_identity(drive.config.slave)),
                clock,
                power_on_ns=(len(drives) - number) * POWER_ON_SPREAD_NS,
            )
            for number, drive in enumerate(drives, start=1)
        ]
        self.firmwares = [
            DriveFirmware(esc, drive) for esc, drive in zip(self.slaves, drives, strict=True)
        ]
        self.cycle_ns = round(drives[0].config.cycle_s * 1e9)
        self.dropped = DropCounter("segment")
        self.frames = 0
        """Frames answered."""
        self.due_ns = clock()
        """When the next SYNC0 is due [ns of the segment's clock]."""
        self.late_ticks = 0
        """SYNC0s skipped because the process came too late for them."""
        self.frames_lost = 0
        """Frames cut on the wire by an injected frame loss."""
        self.reply_delay_ns = 0
        """How long the line holds back each reply in this cycle: the largest injected
        latency of its slaves [ns] (the process sends the reply that much later)."""
        self._cut_at: int | None = None
        self._clock_writes = 0
        self._clock_configuration: tuple | None = None

    def handle(self, raw: bytes) -> bytes | None:
        """The frame that comes back to the master, or None for a frame no slave takes
        (malformed: counted in :attr:`dropped`)."""
        try:
            frame = Frame(raw)
        except FrameError as error:
            self.dropped.drop("frame", error)
            return None
        # An injected frame loss: the frame is cut on the wire before the first slave
        # that loses it; the slaves before it saw it, and it never comes back.
        cut, self._cut_at = self._cut_at, None
        slaves = self.slaves if cut is None else self.slaves[:cut]
        for datagram in frame.datagrams:
            for esc in slaves:
                esc.process(datagram)
            frame.store(datagram)
        self._follow_clock_configuration()
        if cut is not None:
            self.frames_lost += 1
            return None
        self.frames += 1
        return frame.reply()

    @property
    def reference(self) -> SlaveController | None:
        """The slave whose SYNC0 paces the drives: the first with SYNC0 active."""
        for esc in self.slaves:
            if esc.sync0 is not None:
                return esc
        return None

    def _schedule(self, after_ns: int) -> None:
        """Set :attr:`due_ns` to the first SYNC0 (or free-run cycle) after ``after_ns``."""
        reference = self.reference
        if reference is None:
            self.due_ns = after_ns + self.cycle_ns
            return
        start, cycle = reference.sync0
        system = reference.system_time_ns(reference.local_time_at(after_ns))
        passed = (system - start) // cycle + 1 if system >= start else 0
        target = start + passed * cycle
        self.due_ns = after_ns + (target - system)

    def _follow_clock_configuration(self) -> None:
        """After a frame: if the master wrote a clock's offset, delay or SYNC0, the next
        tick follows it (a counter per ESC: the registers are decoded only then)."""
        writes = sum(esc.clock_writes for esc in self.slaves)
        if writes == self._clock_writes:
            return
        self._clock_writes = writes
        reference = self.reference
        configuration = (
            None
            if reference is None
            else (reference.position, reference.sync0, reference.system_time_ns(0))
        )
        if configuration != self._clock_configuration:
            self._clock_configuration = configuration
            self._schedule(self.clock())

    def tick(self, cycle: int, syncs: list[SyncInput]) -> list[tuple[InputFrame, PlantCommand]]:
        """SYNC0 of every drive for ``cycle`` (one plant state each); schedules the next.
        SYNC0s that passed while the process was late are skipped and counted."""
        answers = [
            firmware.tick(cycle, sync) for firmware, sync in zip(self.firmwares, syncs, strict=True)
        ]
        faults = [
            drive.cycle_faults if drive.config.faults_on_the_wire else NO_FAULTS
            for drive in self.drives
        ]
        self._cut_at = next((n for n, f in enumerate(faults) if f.frame_lost), None)
        self.reply_delay_ns = round(max(f.added_latency_s for f in faults) * 1e9)
        now = self.clock()
        self._schedule(self.due_ns)
        if self.due_ns <= now:
            self.late_ticks += (now - self.due_ns) // self.cycle_ns + 1
            self._schedule(now)
        return answers

    def check_watchdogs(self) -> list[Drive]:
        """The drives whose SM watchdog expired in OP (they are taken out of it)."""
        now = self.clock()
        expired = []
        for esc, firmware in zip(self.slaves, self.firmwares, strict=True):
            if firmware.drive.application_layer.processes_outputs and esc.watchdog_expired(now):
                firmware.watchdog_expired()
                expired.append(firmware.drive)
        return expired
