"""The slave's mailbox protocol server: CoE SDO transfers over SM0/SM1 (ETG.1000.6).

A mailbox message is a 6-byte header (length of what follows, address, channel and
priority, type and counter) and the protocol's data. The server takes a complete message
written into SM0 and returns the reply to place in SM1 (or None): SDO upload and download,
expedited, normal and segmented, answered from the drive's object dictionary with CiA 301
abort codes; SDO information (the object list, object and entry descriptions, a long
list in fragments that :meth:`MailboxServer.take_fragments` hands over); anything else
gets the mailbox error a real slave sends. Nothing here raises on bad content.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from enum import IntEnum
from typing import Final

from drive_emulator.object_dictionary import DataType, ObjectDictionary, SdoAbort
from drive_emulator.pdo_mapping import RECEIVE_PDO, TRANSMIT_PDO

HEADER = struct.Struct("<HHBB")
"""Mailbox header: length, address, channel/priority, type/counter."""
HEADER_SIZE: Final = HEADER.size
COE_HEADER_SIZE: Final = 2
SDO_HEADER_SIZE: Final = 8
"""Command, index, subindex and 4 bytes of data or size."""


class MailboxType(IntEnum):
    """Mailbox header byte 5, bits 0..3."""

    ERROR = 0
    AOE = 1
    EOE = 2
    COE = 3
    FOE = 4
    SOE = 5
    VOE = 15


class MailboxErrorCode(IntEnum):
    """Detail of a mailbox error reply (ETG.1000.4)."""

    SYNTAX = 0x0001
    UNSUPPORTED_PROTOCOL = 0x0002
    INVALID_CHANNEL = 0x0003
    SERVICE_NOT_SUPPORTED = 0x0004
    INVALID_HEADER = 0x0005
    SIZE_TOO_SHORT = 0x0006
    NO_MORE_MEMORY = 0x0007
    INVALID_SIZE = 0x0008


class SdoInformation(IntEnum):
    """SDO information opcodes (byte 0 of the service's header, bits 0..6)."""

    OD_LIST_REQUEST = 1
    OD_LIST_RESPONSE = 2
    OBJECT_DESCRIPTION_REQUEST = 3
    OBJECT_DESCRIPTION_RESPONSE = 4
    ENTRY_DESCRIPTION_REQUEST = 5
    ENTRY_DESCRIPTION_RESPONSE = 6
    ERROR = 7


INFORMATION_HEADER = struct.Struct("<BBH")
"""SDO information header: opcode (bit 7: incomplete), reserved, fragments left."""
LIST_ALL, LIST_RECEIVE_PDO, LIST_TRANSMIT_PDO = 1, 2, 3
"""OD list types: every object, RxPDO-mappable, TxPDO-mappable (0: the five counts)."""
OBJECT_CODE_VARIABLE, OBJECT_CODE_RECORD = 7, 9
ACCESS_READ, ACCESS_WRITE = 0x0007, 0x0038
"""Object access bits: read in PRE-OP, SAFE-OP and OP; write in the same."""
ACCESS_RECEIVE_PDO, ACCESS_TRANSMIT_PDO = 0x0040, 0x0080
"""Object access bits: mappable into the RxPDO, into the TxPDO."""


class CoeService(IntEnum):
    """CoE header bits 12..15."""

    EMERGENCY = 1
    SDO_REQUEST = 2
    SDO_RESPONSE = 3
    SDO_INFORMATION = 8


# SDO command byte: client command specifier in bits 5..7.
_DOWNLOAD_SEGMENT, _DOWNLOAD_INITIATE, _UPLOAD_INITIATE, _UPLOAD_SEGMENT, _ABORT = 0, 1, 2, 3, 4
_COMPLETE_ACCESS: Final = 0x10
_TOGGLE: Final = 0x10
_LAST_SEGMENT: Final = 0x01
_EXPEDITED: Final = 0x02
_SIZE_INDICATED: Final = 0x01
MAX_DOWNLOAD: Final = 1024
"""Longest segmented download a slave takes [bytes] (no writable object is longer)."""


@dataclass
class _Transfer:
    """A segmented transfer in progress."""

    upload: bool
    index: int
    subindex: int
    data: bytearray
    size: int
    """Upload: bytes already sent; download: total announced."""
    toggle: int = 0


class MailboxServer:
    """CoE over one slave's mailbox of ``mailbox_size`` bytes, on ``od``."""

    def __init__(self, od: ObjectDictionary, mailbox_size: int, sdo_allowed) -> None:
        """``sdo_allowed()`` says whether the slave's state serves SDOs (PRE-OP and up)."""
        self.od = od
        self.mailbox_size = mailbox_size
        self._sdo_allowed = sdo_allowed
        self._counter = 0
        self._transfer: _Transfer | None = None
        self.errors = 0
        """Messages answered with a mailbox error (malformed or unsupported)."""
        self._fragments: list[bytes] = []

    def handle(self, message: bytes) -> bytes | None:
        """The reply to a message written into SM0 (None: no reply)."""
        if len(message) < HEADER_SIZE:
            return self._error(MailboxErrorCode.SIZE_TOO_SHORT)
        length, _address, _channel, type_counter = HEADER.unpack_from(message)
        if length > len(message) - HEADER_SIZE:
            return self._error(MailboxErrorCode.INVALID_SIZE)
        if type_counter & 0x0F != MailboxType.COE:
            return self._error(MailboxErrorCode.UNSUPPORTED_PROTOCOL)
        body = message[HEADER_SIZE : HEADER_SIZE + length]
        if len(body) < COE_HEADER_SIZE:
            return self._error(MailboxErrorCode.SIZE_TOO_SHORT)
        service = struct.unpack_from("<H", body)[0] >> 12
        if service == CoeService.SDO_INFORMATION:
            return self._information(body[COE_HEADER_SIZE:])
        if service != CoeService.SDO_REQUEST:
            return self._error(MailboxErrorCode.SERVICE_NOT_SUPPORTED)
        if len(body) < COE_HEADER_SIZE + SDO_HEADER_SIZE:
            return self._error(MailboxErrorCode.SIZE_TOO_SHORT)
        return self._sdo(body[COE_HEADER_SIZE:])

    # ------------------------------------------------------------------------- SDO

    def _sdo(self, sdo: bytes) -> bytes | None:
        command = sdo[0]
        index, subindex = struct.unpack_from("<HB", sdo, 1)
        specifier = command >> 5
        if specifier == _ABORT:
            self._transfer = None
            return None
        if specifier in (_UPLOAD_SEGMENT, _DOWNLOAD_SEGMENT):
            return self._segment(specifier == _UPLOAD_SEGMENT, command, sdo)
        self._transfer = None
        if specifier not in (_UPLOAD_INITIATE, _DOWNLOAD_INITIATE):
            return self._abort(index, subindex, SdoAbort.COMMAND_SPECIFIER)
        if command & _COMPLETE_ACCESS:
            return self._abort(index, subindex, SdoAbort.UNSUPPORTED_ACCESS)
        if not self._sdo_allowed():
            return self._abort(index, subindex, SdoAbort.DEVICE_STATE)
        if specifier == _UPLOAD_INITIATE:
            return self._upload(index, subindex)
        return self._download(command, index, subindex, sdo)

    def _upload(self, index: int, subindex: int) -> bytes:
        abort, data = self.od.upload(index, subindex)
        if abort is not SdoAbort.OK:
            return self._abort(index, subindex, abort)
        if 0 < len(data) <= 4:
            command = 0x43 | (4 - len(data)) << 2
            return self._response(
                struct.pack("<BHB", command, index, subindex) + data.ljust(4, b"\0")
            )
        room = self.mailbox_size - HEADER_SIZE - COE_HEADER_SIZE - SDO_HEADER_SIZE
        first = data[:room]
        if len(first) < len(data):
            self._transfer = _Transfer(True, index, subindex, bytearray(data), len(first))
        head = struct.pack("<BHBI", 0x41, index, subindex, len(data))
        return self._response(head + first)

    def _download(self, command: int, index: int, subindex: int, sdo: bytes) -> bytes:
        if command & _EXPEDITED:
            unused = (command >> 2) & 3 if command & _SIZE_INDICATED else 0
            return self._store(index, subindex, bytes(sdo[4 : 8 - unused]))
        size = struct.unpack_from("<I", sdo, 4)[0]
        data = bytes(sdo[SDO_HEADER_SIZE:])
        if size > MAX_DOWNLOAD:
            return self._abort(index, subindex, SdoAbort.OUT_OF_MEMORY)
        if len(data) >= size:
            return self._store(index, subindex, data[:size])
        self._transfer = _Transfer(False, index, subindex, bytearray(data), size)
        return self._response(struct.pack("<BHBI", 0x60, index, subindex, 0))

    def _segment(self, upload: bool, command: int, sdo: bytes) -> bytes | None:
        transfer = self._transfer
        if transfer is None or transfer.upload is not upload:
            self._transfer = None
            return self._abort(0, 0, SdoAbort.COMMAND_SPECIFIER)
        if command & _TOGGLE != transfer.toggle:
            self._transfer = None
            return self._abort(transfer.index, transfer.subindex, SdoAbort.TOGGLE_BIT)
        toggle = transfer.toggle
        transfer.toggle ^= _TOGGLE
        if upload:
            room = self.mailbox_size - HEADER_SIZE - COE_HEADER_SIZE - 1
            chunk = bytes(transfer.data[transfer.size : transfer.size + room])
            transfer.size += len(chunk)
            last = transfer.size >= len(transfer.data)
            if last:
                self._transfer = None
            unused = 7 - len(chunk) if len(chunk) < 7 else 0
            segment_command = toggle | unused << 1 | (_LAST_SEGMENT if last else 0)
            return self._response(bytes([segment_command]) + chunk.ljust(7, b"\0"))
        unused = (command >> 1) & 7
        chunk = bytes(sdo[1:]) if len(sdo) > SDO_HEADER_SIZE else bytes(sdo[1 : 8 - unused])
        transfer.data += chunk
        if len(transfer.data) > transfer.size:
            self._transfer = None
            return self._abort(transfer.index, transfer.subindex, SdoAbort.LENGTH_MISMATCH)
        if command & _LAST_SEGMENT:
            self._transfer = None
            abort = self.od.download(transfer.index, transfer.subindex, bytes(transfer.data))
            if abort is not SdoAbort.OK:
                return self._abort(transfer.index, transfer.subindex, abort)
        return self._response(bytes([0x20 | toggle]) + bytes(7))

    def _store(self, index: int, subindex: int, data: bytes) -> bytes:
        abort = self.od.download(index, subindex, data)
        if abort is not SdoAbort.OK:
            return self._abort(index, subindex, abort)
        return self._response(struct.pack("<BHBI", 0x60, index, subindex, 0))

    # ------------------------------------------------------------ SDO information

    def take_fragments(self) -> list[bytes]:
        """The further fragments of the last reply, to place in SM1 after it, in order."""
        fragments, self._fragments = self._fragments, []
        return fragments

    def _information(self, request: bytes) -> bytes:
        if len(request) < INFORMATION_HEADER.size + 2:
            return self._error(MailboxErrorCode.SIZE_TOO_SHORT)
        opcode = request[0] & 0x7F
        data = request[INFORMATION_HEADER.size :]
        if not self._sdo_allowed():
            return self._information_error(SdoAbort.DEVICE_STATE)
        if opcode == SdoInformation.OD_LIST_REQUEST:
            return self._object_list(struct.unpack_from("<H", data)[0])
        index = struct.unpack_from("<H", data)[0]
        objects = {o.index: o for o in self.od.objects()}
        if opcode == SdoInformation.OBJECT_DESCRIPTION_REQUEST:
            if index not in objects:
                return self._information_error(SdoAbort.NO_OBJECT)
            od_object = objects[index]
            first = od_object.entries[0]
            kind = OBJECT_CODE_VARIABLE if od_object.is_variable else OBJECT_CODE_RECORD
            data_type = first.data_type.code if od_object.is_variable else 0
            maximum = od_object.entries[-1].subindex
            body = struct.pack("<HHBB", index, data_type, maximum, kind)
            return self._information_reply(
                SdoInformation.OBJECT_DESCRIPTION_RESPONSE, body + self._text(od_object.name, 6)
            )
        if opcode == SdoInformation.ENTRY_DESCRIPTION_REQUEST and len(data) >= 4:
            subindex, value_info = data[2], data[3]
            entry = (
                next((e for e in objects[index].entries if e.subindex == subindex), None)
                if index in objects
                else None
            )
            if (
                entry is None
                and index in objects
                and subindex <= objects[index].entries[-1].subindex
            ):
                # A gap below the highest subindex (0x1C32 has 1, 2, 0x0B, 0x20): an empty
                # description, as masters that walk 0 … the highest subindex expect.
                body = struct.pack("<HBBHHH", index, subindex, value_info & 0x07, 0, 0, 0)
                return self._information_reply(SdoInformation.ENTRY_DESCRIPTION_RESPONSE, body)
            if entry is None:
                code = SdoAbort.NO_SUBINDEX if index in objects else SdoAbort.NO_OBJECT
                return self._information_error(code)
            size = (
                len(entry.data_type.pack(entry.get()))
                if entry.data_type is DataType.VISIBLE_STRING
                else entry.data_type.size
            )
            body = struct.pack(
                "<HBBHHH",
                index,
                subindex,
                value_info & 0x07,  # no unit, default, minimum or maximum follow
                entry.data_type.code,
                8 * size,
                _access(index, subindex, entry.writable),
            )
            return self._information_reply(
                SdoInformation.ENTRY_DESCRIPTION_RESPONSE, body + self._text(entry.name, 10)
            )
        return self._information_error(SdoAbort.COMMAND_SPECIFIER)

    def _object_list(self, list_type: int) -> bytes:
        """The indexes of a list type, fragmented to fit the mailbox."""
        objects = self.od.objects()
        receive = [
            o.index
            for o in objects
            if any(_mapped(RECEIVE_PDO, o.index, e.subindex) for e in o.entries)
        ]
        transmit = [
            o.index
            for o in objects
            if any(_mapped(TRANSMIT_PDO, o.index, e.subindex) for e in o.entries)
        ]
        lists = {
            LIST_ALL: [o.index for o in objects],
            LIST_RECEIVE_PDO: receive,
            LIST_TRANSMIT_PDO: transmit,
        }
        if list_type == 0:
            counts = (len(objects), len(receive), len(transmit), 0, 0)
            return self._information_reply(
                SdoInformation.OD_LIST_RESPONSE, struct.pack("<6H", 0, *counts)
            )
        words = [list_type, *lists.get(list_type, [])]
        room = (self.mailbox_size - HEADER_SIZE - COE_HEADER_SIZE - INFORMATION_HEADER.size) // 2
        chunks = [words[start : start + room] for start in range(0, len(words), room)]
        replies = [
            self._information_reply(
                SdoInformation.OD_LIST_RESPONSE,
                struct.pack(f"<{len(chunk)}H", *chunk),
                fragments_left=len(chunks) - 1 - number,
            )
            for number, chunk in enumerate(chunks)
        ]
        self._fragments = replies[1:]
        return replies[0]

    def _text(self, text: str, used: int) -> bytes:
        """A name, cut to what the mailbox holds after ``used`` bytes of the reply."""
        room = self.mailbox_size - HEADER_SIZE - COE_HEADER_SIZE - INFORMATION_HEADER.size - used
        return text.replace("·", " ").encode("ascii", "replace")[:room]

    def _information_reply(
        self, opcode: SdoInformation, data: bytes, fragments_left: int = 0
    ) -> bytes:
        incomplete = 0x80 if fragments_left else 0
        header = INFORMATION_HEADER.pack(int(opcode) | incomplete, 0, fragments_left)
        return self._message(
            MailboxType.COE, _coe_header(CoeService.SDO_INFORMATION) + header + data
        )

    def _information_error(self, code: SdoAbort) -> bytes:
        return self._information_reply(SdoInformation.ERROR, struct.pack("<I", int(code)))

    # --------------------------------------------------------------------- replies

    def _response(self, sdo: bytes) -> bytes:
        return self._message(MailboxType.COE, _coe_header(CoeService.SDO_RESPONSE) + sdo)

    def _abort(self, index: int, subindex: int, code: SdoAbort) -> bytes:
        """An abort, tagged SDO request as CiA 301 over EtherCAT has it (a master tells it
        from data by the service)."""
        sdo = struct.pack("<BHBI", 0x80, index, subindex, int(code))
        return self._message(MailboxType.COE, _coe_header(CoeService.SDO_REQUEST) + sdo)

    def _error(self, code: MailboxErrorCode) -> bytes:
        self.errors += 1
        return self._message(MailboxType.ERROR, struct.pack("<HH", 0x0001, int(code)))

    def _message(self, kind: MailboxType, data: bytes) -> bytes:
        self._counter = self._counter % 7 + 1
        header = HEADER.pack(len(data), 0, 0, int(kind) | self._counter << 4)
        return header + data


def _mapped(pdo, index: int, subindex: int) -> bool:
    return any(e.index == index and e.subindex == subindex for e in pdo.entries)


def _access(index: int, subindex: int, writable: bool) -> int:
    """Object access of an entry: readable always, writable if so, PDO-mappable if so."""
    access = ACCESS_READ | (ACCESS_WRITE if writable else 0)
    if _mapped(RECEIVE_PDO, index, subindex):
        access |= ACCESS_RECEIVE_PDO
    if _mapped(TRANSMIT_PDO, index, subindex):
        access |= ACCESS_TRANSMIT_PDO
    return access


def _coe_header(service: CoeService) -> bytes:
    return struct.pack("<H", int(service) << 12)
