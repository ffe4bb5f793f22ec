"""The slave's firmware: what runs behind one ESC to make it a CiA 402 drive.

It is what a slave stack (Beckhoff's SSC, SOES) does on a real drive: serve AL control
with the drive's application-layer state machine and the checks a slave makes of the
master's configuration (mailbox and process data sync managers, the SYNC0 cycle), switch
the process data sync managers on in SAFE-OP, answer the mailbox with CoE, and, at
each SYNC0 (or free-run cycle), hand the latest outputs to the drive and pack its
inputs into SM3. The drive is the project's :class:`~drive_emulator.drive.Drive`: the same
power state machine, object dictionary, encoder and Sync0 logic as on zenoh.
"""

from __future__ import annotations

from contract.ethercat import (
    AL_CONTROL_ERROR_ACKNOWLEDGE,
    AL_STATE_MASK,
    AL_STATUS_BOOTSTRAP_NOT_SUPPORTED,
    AL_STATUS_INVALID_DC_SYNC_CONFIGURATION,
    AL_STATUS_INVALID_INPUT_CONFIGURATION,
    AL_STATUS_INVALID_MAILBOX_CONFIGURATION,
    AL_STATUS_INVALID_OUTPUT_CONFIGURATION,
    AL_STATUS_NO_ERROR,
    AlState,
)
from contract.wire import InputFrame, PlantCommand, RxPdo
from drive_emulator.drive import (
    SYNCHRONIZATION_DC_SYNC0,
    SYNCHRONIZATION_FREE_RUN,
    Drive,
    SyncInput,
)
from drive_emulator.ethercat.mailbox import MailboxServer
from drive_emulator.ethercat.slave_controller import SlaveController
from drive_emulator.ethercat.sync_managers import ACTIVATE_ENABLE, MAILBOX_SIZE, SYNC_MANAGERS
from drive_emulator.pdo_mapping import RECEIVE_PDO, TRANSMIT_PDO

_PROCESS_DATA_SYNC_MANAGERS = (2, 3)


class DriveFirmware:
    """Binds ``drive`` to ``esc``: the ESC calls it, the segment ticks it at SYNC0."""

    def __init__(self, esc: SlaveController, drive: Drive) -> None:
        self.esc = esc
        self.drive = drive
        self.mailbox_server = MailboxServer(
            drive.od, MAILBOX_SIZE, lambda: drive.application_layer.sdo_available
        )
        self._outputs = bytes(RECEIVE_PDO.byte_length)
        self._fresh = False
        self._operational_requested = False
        esc.firmware = self
        # A segment's drive runs free until a master activates SYNC0 in its ESC.
        drive.synchronizations_supported = (SYNCHRONIZATION_FREE_RUN, SYNCHRONIZATION_DC_SYNC0)
        drive.synchronization_source = self._synchronization
        self._gate_process_data()

    def _synchronization(self) -> int:
        """0x1C32:01's value in force: DC SYNC0 while the ESC's SYNC0 is active."""
        return SYNCHRONIZATION_FREE_RUN if self.esc.sync0 is None else SYNCHRONIZATION_DC_SYNC0

    # ----------------------------------------------------------- ESC callbacks

    def al_control(self, value: int) -> None:
        """AL control written: request the state through the drive's state machine."""
        al = self.drive.application_layer
        requested = value & AL_STATE_MASK
        acknowledge = bool(value & AL_CONTROL_ERROR_ACKNOWLEDGE)
        before = al.state
        if acknowledge and al.error:
            al.request(before, acknowledge_error=True)
        # SAFE-OP -> OP waits for the first outputs (a slave stack delays the answer
        # until valid outputs came, rather than refusing a master that asks first).
        self._operational_requested = requested == AlState.OP and not al.outputs_valid
        if self._operational_requested and before is AlState.SAFE_OP and not al.error:
            return
        al.request(requested, condition=self._condition)
        self._entered(before)

    def al_status(self) -> tuple[int, int]:
        """AL status and status code, from the drive's state machine."""
        al = self.drive.application_layer
        return al.al_status_register, al.status_code

    def mailbox(self, message: bytes) -> list[bytes]:
        """A mailbox message from the master, answered by CoE (a long answer's further
        fragments behind its first)."""
        reply = self.mailbox_server.handle(message)
        return [] if reply is None else [reply, *self.mailbox_server.take_fragments()]

    def outputs(self, data: bytes) -> None:
        """The master wrote the RxPDO: keep it for the next SYNC0."""
        al = self.drive.application_layer
        if len(data) != RECEIVE_PDO.byte_length or not al.sends_inputs:
            return
        self._outputs = data
        self._fresh = True
        al.outputs_valid = True
        if self._operational_requested and al.state is AlState.SAFE_OP:
            self._operational_requested = False
            before = al.state
            al.request(AlState.OP, condition=self._condition)
            self._entered(before)

    # ---------------------------------------------------------------- SYNC0

    def tick(self, cycle: int, sync: SyncInput) -> tuple[InputFrame, PlantCommand]:
        """SYNC0 of ``cycle``: run the drive on the outputs written since the last one
        (None if none came), and place its inputs in SM3."""
        output = RxPdo(*RECEIVE_PDO.layout.unpack(self._outputs)) if self._fresh else None
        self._fresh = False
        inputs, command = self.drive.cycle(cycle, output, sync)
        if not (self.drive.application_layer.sends_inputs and self.drive.pdo_assigned[3]):
            return inputs, command
        # SAFE-OP and OP: SM3 was checked to be where the SII says.
        start = SYNC_MANAGERS[3].start
        self.esc.memory[start : start + TRANSMIT_PDO.byte_length] = TRANSMIT_PDO.layout.pack(
            inputs.statusword,
            inputs.mode_display,
            inputs.position_counts,
            inputs.velocity_counts_s,
            inputs.torque_per_mille,
            inputs.error_code,
        )
        return inputs, command

    def watchdog_expired(self) -> None:
        """The SM watchdog ran out in OP: the drive leaves OP, torque off, brake on."""
        before = self.drive.application_layer.state
        self.drive.communication_lost()
        self._entered(before)

    # ------------------------------------------------------------ transitions

    def _condition(self, current: AlState, target: AlState) -> int:
        """The slave's checks of the master's configuration for a change of state."""
        if target is AlState.BOOT:
            return AL_STATUS_BOOTSTRAP_NOT_SUPPORTED
        if current is AlState.INIT and target is not AlState.INIT:
            for setting in SYNC_MANAGERS[:2]:
                if not self._programmed_as(setting.number, setting.length):
                    return AL_STATUS_INVALID_MAILBOX_CONFIGURATION
        if target in (AlState.SAFE_OP, AlState.OP) and current in (AlState.PRE_OP, AlState.SAFE_OP):
            assigned = self.drive.pdo_assigned
            if not self._programmed_as(2, RECEIVE_PDO.byte_length if assigned[2] else 0):
                return AL_STATUS_INVALID_OUTPUT_CONFIGURATION
            if not self._programmed_as(3, TRANSMIT_PDO.byte_length if assigned[3] else 0):
                return AL_STATUS_INVALID_INPUT_CONFIGURATION
            sync0 = self.esc.sync0
            cycle_ns = round(self.drive.config.cycle_s * 1e9)
            if sync0 is not None and sync0[1] != cycle_ns:
                return AL_STATUS_INVALID_DC_SYNC_CONFIGURATION
            # A master's written choice of synchronisation must be the one it configured.
            chosen = self.drive.synchronization_chosen
            if chosen is not None and chosen != self._synchronization():
                return AL_STATUS_INVALID_DC_SYNC_CONFIGURATION
        return AL_STATUS_NO_ERROR

    def _programmed_as(self, number: int, length: int) -> bool:
        """Whether the master programmed SM ``number`` as the SII says, with ``length``
        bytes (a sync manager of length 0 must be off)."""
        start, size, control, _status, activate = self.esc.sync_manager(number)
        setting = SYNC_MANAGERS[number]
        if length == 0:
            return size == 0 or not activate & ACTIVATE_ENABLE
        return (
            start == setting.start
            and size == length
            and control == setting.control
            and bool(activate & ACTIVATE_ENABLE)
        )

    def _entered(self, before: AlState) -> None:
        """After a change of state: gate the process data, watch the watchdog in OP,
        forget the mailboxes in INIT."""
        state = self.drive.application_layer.state
        if state is before:
            return
        self._gate_process_data()
        if state is AlState.OP:
            self.esc.retrigger_watchdog()
        if state is AlState.INIT:
            self.esc.clear_mailboxes()
            self._fresh = False

    def _gate_process_data(self) -> None:
        off = not self.drive.application_layer.sends_inputs
        for number in _PROCESS_DATA_SYNC_MANAGERS:
            self.esc.set_disabled_by_firmware(number, off)
