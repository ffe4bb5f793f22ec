"""The frames a SOEM master sends, built in-process: for the segment's benchmark and tests.

:func:`bring_to_operational` configures a :class:`~drive_emulator.ethercat.segment.Segment`
the way ``config_init``, ``config_map``, ``config_dc`` and a state change to OP do (station
addresses, sync managers from the SII layout, FMMUs, SYNC0, AL control), so that the cyclic
frame :func:`process_data_frame` — one LRW of every slave's outputs and inputs and an FRMW
of the reference clock's system time — can be timed without a network.
"""

from __future__ import annotations

import struct

from contract.ethercat import AlState
from drive_emulator.ethercat import registers as reg
from drive_emulator.ethercat.frame import Command, build_frame
from drive_emulator.ethercat.segment import Segment
from drive_emulator.ethercat.sync_managers import SYNC_MANAGERS
from drive_emulator.pdo_mapping import RECEIVE_PDO, TRANSMIT_PDO

MASTER_MAC = b"\x01\x01\x01\x01\x01\x01"
"""Source address SOEM sends from."""
FIRST_STATION = 0x1001
"""Station address SOEM gives slave 1 (then 0x1002, …)."""


def send(segment: Segment, *datagrams: tuple[Command, int, int, bytes]) -> list[tuple[bytes, int]]:
    """Pass one frame of ``(command, ADP, ADO, data)`` through the segment; (data, working
    counter) of each datagram as it came back."""
    raw = build_frame(
        [(c, i, adp, ado, d) for i, (c, adp, ado, d) in enumerate(datagrams)], MASTER_MAC
    )
    reply = segment.handle(raw)
    assert reply is not None, "the segment dropped a well-formed frame"
    answers, position = [], 16
    for _command, _adp, _ado, data in datagrams:
        start = position + 10
        end = start + len(data)
        answers.append((reply[start:end], struct.unpack_from("<H", reply, end)[0]))
        position = end + 2
    return answers


def bring_to_operational(segment: Segment, sync0_cycle_ns: int | None) -> None:
    """Configure every slave as SOEM would and bring them to OP (SYNC0 if a cycle is given)."""
    count = len(segment.slaves)
    for number in range(count):
        send(
            segment,
            (
                Command.APWR,
                -number & 0xFFFF,
                reg.STATION_ADDRESS,
                struct.pack("<H", FIRST_STATION + number),
            ),
        )
    for number in range(count):
        station = FIRST_STATION + number
        mailboxes = b"".join(
            struct.pack("<HHBBBB", sm.start, sm.length, sm.control, 0, 1, 0)
            for sm in SYNC_MANAGERS[:2]
        )
        send(segment, (Command.FPWR, station, reg.SYNC_MANAGER_BASE, mailboxes))
    set_state(segment, AlState.PRE_OP)
    outputs, inputs = RECEIVE_PDO.byte_length, TRANSMIT_PDO.byte_length
    for number in range(count):
        station = FIRST_STATION + number
        process_data = b"".join(
            struct.pack("<HHBBBB", sm.start, sm.length, sm.control, 0, 1, 0)
            for sm in SYNC_MANAGERS[2:]
        )
        send(segment, (Command.FPWR, station, reg.SYNC_MANAGER_BASE + 16, process_data))
        fmmus = struct.pack(
            "<IHBBHBBBxxx", number * outputs, outputs, 0, 7, SYNC_MANAGERS[2].start, 0, 2, 1
        )
        fmmus += struct.pack(
            "<IHBBHBBBxxx",
            count * outputs + number * inputs,
            inputs,
            0,
            7,
            SYNC_MANAGERS[3].start,
            0,
            1,
            1,
        )
        send(segment, (Command.FPWR, station, reg.FMMU_BASE, fmmus))
        if sync0_cycle_ns:
            system = struct.unpack(
                "<Q", send(segment, (Command.FPRD, station, reg.DC_SYSTEM_TIME, bytes(8)))[0][0]
            )[0]
            start = (system // sync0_cycle_ns + 10) * sync0_cycle_ns
            send(
                segment, (Command.FPWR, station, reg.DC_SYNC0_START_TIME, struct.pack("<Q", start))
            )
            send(
                segment,
                (Command.FPWR, station, reg.DC_SYNC0_CYCLE_TIME, struct.pack("<I", sync0_cycle_ns)),
            )
            send(segment, (Command.FPWR, station, reg.DC_ACTIVATION, b"\x03"))
    set_state(segment, AlState.SAFE_OP)
    process_data_exchange(segment, [bytes(outputs)] * count)
    set_state(segment, AlState.OP)


def set_state(segment: Segment, state: AlState) -> None:
    """BWR AL control, as ``write_state`` does."""
    send(segment, (Command.BWR, 0, reg.AL_CONTROL, struct.pack("<H", int(state))))


def process_data_frame(segment: Segment, outputs: list[bytes]) -> bytes:
    """The cyclic frame: LRW of all outputs then all inputs, FRMW of the system time."""
    return build_frame(
        [
            (Command.LRW, 0, 0, 0, _process_image(outputs)),
            (Command.FRMW, 1, FIRST_STATION, reg.DC_SYSTEM_TIME, bytes(8)),
        ],
        MASTER_MAC,
    )


def process_data_exchange(segment: Segment, outputs: list[bytes]) -> tuple[bytes, int]:
    """One cyclic exchange: (the inputs of every slave, the LRW's working counter)."""
    (data, working_counter), _time = send(
        segment,
        (Command.LRW, 0, 0, _process_image(outputs)),
        (Command.FRMW, FIRST_STATION, reg.DC_SYSTEM_TIME, bytes(8)),
    )
    return data[len(outputs) * RECEIVE_PDO.byte_length :], working_counter


def _process_image(outputs: list[bytes]) -> bytes:
    """The LRW's data: every slave's outputs, then room for every slave's inputs."""
    return b"".join(outputs) + bytes(len(outputs) * TRANSMIT_PDO.byte_length)
