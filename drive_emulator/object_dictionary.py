"""The drive's CoE object dictionary, served as SDO upload and download.

Entries are typed; live values (statusword, position actual, counters) are read
through a getter so the dictionary never holds a stale copy. Errors are CiA 301 SDO
abort codes, returned rather than raised: a bad request is answered, never fatal.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum, IntEnum
from itertools import groupby


class DataType(Enum):
    """CoE basic data types: (struct code, size in bytes)."""

    BOOLEAN = ("?", 1)
    INTEGER8 = ("b", 1)
    INTEGER16 = ("h", 2)
    INTEGER32 = ("i", 4)
    UNSIGNED8 = ("B", 1)
    UNSIGNED16 = ("H", 2)
    UNSIGNED32 = ("I", 4)
    VISIBLE_STRING = ("s", 0)
    """Text of any length (size 0: variable); read-only here."""

    @property
    def size(self) -> int:
        """Encoded size [bytes]; 0 for a string, whose length is its value's."""
        return self.value[1]

    @property
    def code(self) -> int:
        """CoE data type index (CiA 301 / ETG.1000.6), as an ESI file names it."""
        return _TYPE_CODES[self]

    def pack(self, value: int | str) -> bytes:
        """Little-endian encoding of ``value`` (ASCII for a string)."""
        if isinstance(value, str):
            return value.encode("ascii")
        return struct.pack("<" + self.value[0], value)

    def unpack(self, data: bytes) -> int:
        """Value of a little-endian encoding."""
        return int(struct.unpack("<" + self.value[0], data)[0])

    def bounds(self) -> tuple[int, int]:
        """Range the type can hold."""
        code, size = self.value
        if code == "?":
            return 0, 1
        if code.isupper():
            return 0, (1 << (8 * size)) - 1
        return -(1 << (8 * size - 1)), (1 << (8 * size - 1)) - 1


_TYPE_CODES = {
    DataType.BOOLEAN: 0x0001,
    DataType.INTEGER8: 0x0002,
    DataType.INTEGER16: 0x0003,
    DataType.INTEGER32: 0x0004,
    DataType.UNSIGNED8: 0x0005,
    DataType.UNSIGNED16: 0x0006,
    DataType.UNSIGNED32: 0x0007,
    DataType.VISIBLE_STRING: 0x0009,
}


class SdoAbort(IntEnum):
    """CiA 301 SDO abort codes the drive answers with."""

    OK = 0x00000000
    """Success."""
    UNSUPPORTED_ACCESS = 0x06010000
    """Unsupported access to an object."""
    WRITE_ONLY = 0x06010001
    """Attempt to read a write-only object."""
    READ_ONLY = 0x06010002
    """Attempt to write a read-only object."""
    NO_OBJECT = 0x06020000
    """Object does not exist in the object dictionary."""
    LENGTH_MISMATCH = 0x06070010
    """Data type does not match, length of service parameter does not match."""
    NO_SUBINDEX = 0x06090011
    """Subindex does not exist."""
    TOGGLE_BIT = 0x05030000
    """Toggle bit not alternated (segmented transfer)."""
    COMMAND_SPECIFIER = 0x05040001
    """Client/server command specifier not valid or unknown."""
    OUT_OF_MEMORY = 0x05040005
    """Out of memory (a download longer than the slave takes)."""
    VALUE_RANGE = 0x06090030
    """Value range of parameter exceeded."""
    VALUE_TOO_HIGH = 0x06090031
    """Value of parameter written too high."""
    VALUE_TOO_LOW = 0x06090032
    """Value of parameter written too low."""
    DEVICE_STATE = 0x08000022
    """Data cannot be transferred or stored because of the present device state."""


@dataclass
class Entry:
    """One object dictionary entry."""

    index: int
    """Object index."""
    subindex: int
    """Subindex (0 for simple variables)."""
    name: str
    """Name in the CiA 402 / CiA 301 profile."""
    data_type: DataType
    """Encoded type."""
    writable: bool
    """True for read-write entries."""
    get: Callable[[], int | str]
    """Current value."""
    set: Callable[[int], SdoAbort] | None = None
    """Applies a new value; returns OK or the reason it was refused."""
    minimum: int | None = None
    """Smallest value a download may write (default: the type's)."""
    maximum: int | None = None
    """Largest value a download may write (default: the type's)."""
    default: int | str | None = None
    """The value of a constant entry (None: the value lives elsewhere), for an ESI file."""


@dataclass(frozen=True)
class DictionaryObject:
    """One object: its index and its entries (one for a variable, several for a record)."""

    index: int
    """Object index."""
    entries: tuple[Entry, ...]
    """Entries by ascending subindex."""

    @property
    def is_variable(self) -> bool:
        """A single entry at subindex 0 (CiA 301 object code VAR); otherwise a RECORD."""
        return len(self.entries) == 1 and self.entries[0].subindex == 0

    @property
    def name(self) -> str:
        """The object's name: a variable's own, a record's from its entries ("Identity: …")."""
        return self.entries[0].name if self.is_variable else self.entries[0].name.split(":")[0]


class ObjectDictionary:
    """Typed entries by (index, subindex), with SDO upload and download."""

    def __init__(self) -> None:
        self._entries: dict[tuple[int, int], Entry] = {}

    def add(self, entry: Entry) -> None:
        """Register an entry; a duplicate (index, subindex) is a programming error."""
        key = (entry.index, entry.subindex)
        if key in self._entries:
            raise ValueError(f"object 0x{entry.index:04X}:{entry.subindex:02X} defined twice")
        self._entries[key] = entry

    def constant(
        self, index: int, subindex: int, name: str, data_type: DataType, value: int | str
    ) -> None:
        """Register a read-only entry with a fixed value."""
        self.add(Entry(index, subindex, name, data_type, False, lambda: value, default=value))

    def add_live(
        self, index: int, subindex: int, name: str, data_type: DataType, get: Callable[[], int]
    ) -> None:
        """Register a read-only entry whose value the drive keeps elsewhere."""
        self.add(Entry(index, subindex, name, data_type, False, get))

    def add_writable(
        self,
        index: int,
        subindex: int,
        name: str,
        data_type: DataType,
        get: Callable[[], int],
        set: Callable[[int], SdoAbort],
        minimum: int | None = None,
        maximum: int | None = None,
    ) -> None:
        """Register a read-write entry; ``set`` applies a value already range-checked."""
        self.add(Entry(index, subindex, name, data_type, True, get, set, minimum, maximum))

    def __contains__(self, key: tuple[int, int]) -> bool:
        return key in self._entries

    def entries(self) -> list[Entry]:
        """All entries, sorted by index and subindex."""
        return [self._entries[key] for key in sorted(self._entries)]

    def objects(self) -> list[DictionaryObject]:
        """The entries grouped by index, in index order."""
        return [
            DictionaryObject(index, tuple(group))
            for index, group in groupby(self.entries(), key=lambda e: e.index)
        ]

    def _find(self, index: int, subindex: int) -> Entry | SdoAbort:
        entry = self._entries.get((index, subindex))
        if entry is not None:
            return entry
        if any(key[0] == index for key in self._entries):
            return SdoAbort.NO_SUBINDEX
        return SdoAbort.NO_OBJECT

    def upload(self, index: int, subindex: int) -> tuple[SdoAbort, bytes]:
        """SDO upload (read): the abort code and the encoded value."""
        entry = self._find(index, subindex)
        if isinstance(entry, SdoAbort):
            return entry, b""
        return SdoAbort.OK, entry.data_type.pack(entry.get())

    def download(self, index: int, subindex: int, data: bytes) -> SdoAbort:
        """SDO download (write): the abort code (OK when the value was taken)."""
        entry = self._find(index, subindex)
        if isinstance(entry, SdoAbort):
            return entry
        if not entry.writable or entry.set is None:
            return SdoAbort.READ_ONLY
        if len(data) != entry.data_type.size:
            return SdoAbort.LENGTH_MISMATCH
        value = entry.data_type.unpack(data)
        low, high = entry.data_type.bounds()
        low = low if entry.minimum is None else entry.minimum
        high = high if entry.maximum is None else entry.maximum
        if value < low:
            return SdoAbort.VALUE_TOO_LOW
        if value > high:
            return SdoAbort.VALUE_TOO_HIGH
        return entry.set(value)
