"""Bringing slaves up over the mailbox: application-layer states and SDO scaling.

The cyclic part of bring-up (SAFE-OP → OP once frames flow, the CiA 402 enabling
sequence from the statuswords) runs inside the master's bus cycle; this module is the
acyclic part, used between cycles when no frame is in flight.
"""

from __future__ import annotations

from contract.errors import BringUpError
from contract.ethercat import AL_STATE_MASK, AlState
from contract.wire import MailboxRequest, MailboxService
from controller.master.bus import Bus
from controller.master.scaling import SlaveScaling

CIA402_PROFILE = 0x0192
"""Low word of object 0x1000 for a CiA 402 drive."""

CST_SUPPORTED_BIT = 1 << 9
"""Bit of object 0x6502 saying the drive supports cyclic synchronous torque."""


def request_state(bus: Bus, slave: int, state: AlState, timeout_s: float) -> None:
    """Write AL control and check that AL status followed (acknowledging old errors)."""
    response = bus.mailbox(
        slave, MailboxRequest(MailboxService.AL_CONTROL, int(state), 1), timeout_s
    )
    reached = response.index & AL_STATE_MASK
    if reached != state:
        raise BringUpError(
            f"slave {slave}: requested AL state {state.name}, it is in "
            f"{_state_name(reached)} with AL status code 0x{response.abort_code:04X}"
        )


def read_object(
    bus: Bus, slave: int, index: int, subindex: int, timeout_s: float, signed=False
) -> int:
    """SDO upload of an integer object."""
    response = bus.mailbox(
        slave, MailboxRequest(MailboxService.SDO_UPLOAD, index, subindex), timeout_s
    )
    if response.abort_code:
        raise BringUpError(
            f"slave {slave}: reading object 0x{index:04X}:{subindex:02X} aborted with "
            f"SDO abort code 0x{response.abort_code:08X}"
        )
    return int.from_bytes(response.data, "little", signed=signed)


def write_object(
    bus: Bus, slave: int, index: int, subindex: int, data: bytes, timeout_s: float
) -> None:
    """SDO download."""
    response = bus.mailbox(
        slave, MailboxRequest(MailboxService.SDO_DOWNLOAD, index, subindex, data), timeout_s
    )
    if response.abort_code:
        raise BringUpError(
            f"slave {slave}: writing object 0x{index:04X}:{subindex:02X} aborted with "
            f"SDO abort code 0x{response.abort_code:08X}"
        )


def configure_slave(bus: Bus, slave: int, timeout_s: float) -> SlaveScaling:
    """INIT → PRE-OP, check the profile, read the scaling, select CST, → SAFE-OP."""
    request_state(bus, slave, AlState.INIT, timeout_s)
    request_state(bus, slave, AlState.PRE_OP, timeout_s)
    device_type = read_object(bus, slave, 0x1000, 0, timeout_s)
    if device_type & 0xFFFF != CIA402_PROFILE:
        raise BringUpError(f"slave {slave}: device type 0x{device_type:08X} is not a CiA 402 drive")
    if not read_object(bus, slave, 0x6502, 0, timeout_s) & CST_SUPPORTED_BIT:
        raise BringUpError(f"slave {slave}: does not support cyclic synchronous torque")
    scaling = SlaveScaling.from_objects(
        slave,
        motor_rated_torque_mnm=read_object(bus, slave, 0x6076, 0, timeout_s),
        max_torque_per_mille=read_object(bus, slave, 0x6072, 0, timeout_s),
        encoder_increments=read_object(bus, slave, 0x608F, 1, timeout_s),
        encoder_motor_revolutions=read_object(bus, slave, 0x608F, 2, timeout_s),
        gear_motor_revolutions=read_object(bus, slave, 0x6091, 1, timeout_s),
        gear_shaft_revolutions=read_object(bus, slave, 0x6091, 2, timeout_s),
    )
    request_state(bus, slave, AlState.SAFE_OP, timeout_s)
    return scaling


def _state_name(value: int) -> str:
    try:
        return AlState(value).name
    except ValueError:
        return f"0x{value:02X}"


def read_slave_state(bus: Bus, slave: int, timeout_s: float) -> dict[str, int]:
    """What a slave's TxPDO would say of its state, read over the mailbox instead.

    For when no frame flows (a master idle between runs): AL status (state and error
    flag) and AL status code, statusword (0x6041), error code (0x603F).
    """
    al = bus.mailbox(slave, MailboxRequest(MailboxService.AL_STATUS, 0, 0), timeout_s)
    return {
        "al_state": al.index,
        "al_status_code": al.abort_code,
        "statusword": read_object(bus, slave, 0x6041, 0, timeout_s),
        "error_code": read_object(bus, slave, 0x603F, 0, timeout_s),
    }
