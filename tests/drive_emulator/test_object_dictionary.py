"""The CoE object dictionary (drive_emulator/object_dictionary.py): types, upload, download
and the CiA 301 abort codes, on a dictionary built here."""

from __future__ import annotations

import struct

import pytest
from hypothesis import given
from hypothesis import strategies as st

from drive_emulator.object_dictionary import DataType, Entry, ObjectDictionary, SdoAbort

# CiA 301 abort code values, written out from the standard.
CIA301 = {
    "OK": 0x00000000,
    "UNSUPPORTED_ACCESS": 0x06010000,
    "WRITE_ONLY": 0x06010001,
    "READ_ONLY": 0x06010002,
    "NO_OBJECT": 0x06020000,
    "LENGTH_MISMATCH": 0x06070010,
    "NO_SUBINDEX": 0x06090011,
    "VALUE_RANGE": 0x06090030,
    "VALUE_TOO_HIGH": 0x06090031,
    "VALUE_TOO_LOW": 0x06090032,
    "DEVICE_STATE": 0x08000022,
    "TOGGLE_BIT": 0x05030000,
    "COMMAND_SPECIFIER": 0x05040001,
    "OUT_OF_MEMORY": 0x05040005,
}

# (type, size in bytes, smallest, largest), from CiA 301's basic data types.
TYPES = [
    (DataType.BOOLEAN, 1, 0, 1),
    (DataType.INTEGER8, 1, -128, 127),
    (DataType.INTEGER16, 2, -32768, 32767),
    (DataType.INTEGER32, 4, -(2**31), 2**31 - 1),
    (DataType.UNSIGNED8, 1, 0, 255),
    (DataType.UNSIGNED16, 2, 0, 65535),
    (DataType.UNSIGNED32, 4, 0, 2**32 - 1),
]


def test_abort_code_values() -> None:
    assert {code.name: int(code) for code in SdoAbort} == CIA301


@pytest.mark.parametrize(("data_type", "size", "low", "high"), TYPES, ids=lambda t: str(t))
def test_type_sizes_and_bounds(data_type: DataType, size: int, low: int, high: int) -> None:
    assert data_type.size == size
    assert data_type.bounds() == (low, high)
    assert len(data_type.pack(low)) == size
    assert len(data_type.pack(high)) == size


@pytest.mark.parametrize(("data_type", "size", "low", "high"), TYPES, ids=lambda t: str(t))
@given(data=st.data())
def test_pack_is_little_endian_and_round_trips(data_type, size, low, high, data) -> None:
    value = data.draw(st.integers(low, high))
    packed = data_type.pack(value)
    assert packed == value.to_bytes(size, "little", signed=low < 0)
    assert data_type.unpack(packed) == value
    assert type(data_type.unpack(packed)) is int


@pytest.mark.parametrize(
    ("data_type", "size", "low", "high"),
    [t for t in TYPES if t[0] is not DataType.BOOLEAN],  # struct packs any truthy value
    ids=lambda t: str(t),
)
def test_pack_refuses_values_outside_the_type(data_type, size, low, high) -> None:
    with pytest.raises(struct.error):
        data_type.pack(high + 1)
    with pytest.raises(struct.error):
        data_type.pack(low - 1)


class Store:
    """A value behind a getter and setter, as the drive keeps its live values."""

    def __init__(self, value: int, answer: SdoAbort = SdoAbort.OK) -> None:
        self.value = value
        self.answer = answer
        self.writes: list[int] = []

    def get(self) -> int:
        return self.value

    def set(self, value: int) -> SdoAbort:
        self.writes.append(value)
        if self.answer is SdoAbort.OK:
            self.value = value
        return self.answer


@pytest.fixture
def store() -> Store:
    return Store(1000)


@pytest.fixture
def od(store: Store) -> ObjectDictionary:
    od = ObjectDictionary()
    od.constant(0x1000, 0, "Device type", DataType.UNSIGNED32, 0x00020192)
    od.constant(0x1018, 1, "Vendor ID", DataType.UNSIGNED32, 0xE4B)
    od.constant(0x1018, 2, "Product code", DataType.UNSIGNED32, 0x584234)
    od.add_live(0x6064, 0, "Position actual value", DataType.INTEGER32, lambda: -123456)
    od.add_writable(
        0x6072,
        0,
        "Max torque",
        DataType.UNSIGNED16,
        get=store.get,
        set=store.set,
        maximum=3000,
    )
    od.add_writable(
        0x2000,
        0,
        "Signed with both bounds",
        DataType.INTEGER16,
        get=lambda: 0,
        set=lambda value: SdoAbort.OK,
        minimum=-100,
        maximum=100,
    )
    return od


def test_upload_encodes_the_value_little_endian(od: ObjectDictionary) -> None:
    assert od.upload(0x1000, 0) == (SdoAbort.OK, bytes([0x92, 0x01, 0x02, 0x00]))
    assert od.upload(0x1018, 2) == (SdoAbort.OK, (0x584234).to_bytes(4, "little"))
    assert od.upload(0x6064, 0) == (SdoAbort.OK, (-123456).to_bytes(4, "little", signed=True))


def test_upload_reads_live_values_at_the_time_of_the_request(
    od: ObjectDictionary, store: Store
) -> None:
    assert od.upload(0x6072, 0) == (SdoAbort.OK, (1000).to_bytes(2, "little"))
    store.value = 2500
    assert od.upload(0x6072, 0) == (SdoAbort.OK, (2500).to_bytes(2, "little"))


def test_upload_of_a_missing_object_or_subindex(od: ObjectDictionary) -> None:
    assert od.upload(0x1234, 0) == (SdoAbort.NO_OBJECT, b"")
    assert od.upload(0x1018, 0) == (SdoAbort.NO_SUBINDEX, b"")
    assert od.upload(0x1018, 3) == (SdoAbort.NO_SUBINDEX, b"")
    assert od.upload(0x6064, 1) == (SdoAbort.NO_SUBINDEX, b"")


def test_download_writes_and_reads_back(od: ObjectDictionary, store: Store) -> None:
    assert od.download(0x6072, 0, (1500).to_bytes(2, "little")) is SdoAbort.OK
    assert store.writes == [1500]
    assert od.upload(0x6072, 0) == (SdoAbort.OK, (1500).to_bytes(2, "little"))


@given(st.integers(0, 3000))
def test_download_accepts_every_value_up_to_the_maximum(value: int) -> None:
    store = Store(0)
    od = ObjectDictionary()
    od.add_writable(0x6072, 0, "Max torque", DataType.UNSIGNED16, store.get, store.set, None, 3000)
    assert od.download(0x6072, 0, value.to_bytes(2, "little")) is SdoAbort.OK
    assert store.value == value


@given(st.integers(3001, 0xFFFF))
def test_download_above_the_maximum_is_too_high(value: int) -> None:
    store = Store(7)
    od = ObjectDictionary()
    od.add_writable(0x6072, 0, "Max torque", DataType.UNSIGNED16, store.get, store.set, None, 3000)
    assert od.download(0x6072, 0, value.to_bytes(2, "little")) is SdoAbort.VALUE_TOO_HIGH
    assert store.writes == []
    assert store.value == 7


def test_download_bounds_both_ways(od: ObjectDictionary) -> None:
    def write(value: int) -> SdoAbort:
        return od.download(0x2000, 0, value.to_bytes(2, "little", signed=True))

    assert write(-100) is SdoAbort.OK
    assert write(100) is SdoAbort.OK
    assert write(0) is SdoAbort.OK
    assert write(-101) is SdoAbort.VALUE_TOO_LOW
    assert write(-32768) is SdoAbort.VALUE_TOO_LOW
    assert write(101) is SdoAbort.VALUE_TOO_HIGH
    assert write(32767) is SdoAbort.VALUE_TOO_HIGH


def test_download_to_a_read_only_entry(od: ObjectDictionary) -> None:
    assert od.download(0x1000, 0, bytes(4)) is SdoAbort.READ_ONLY
    assert od.download(0x6064, 0, bytes(4)) is SdoAbort.READ_ONLY
    assert od.upload(0x1000, 0) == (SdoAbort.OK, bytes([0x92, 0x01, 0x02, 0x00]))


def test_read_only_is_reported_before_the_length(od: ObjectDictionary) -> None:
    assert od.download(0x1000, 0, b"\x01") is SdoAbort.READ_ONLY


@pytest.mark.parametrize("length", [0, 1, 3, 4, 8])
def test_download_with_the_wrong_length(od: ObjectDictionary, store: Store, length: int) -> None:
    assert od.download(0x6072, 0, bytes(length)) is SdoAbort.LENGTH_MISMATCH
    assert store.writes == []


def test_download_to_a_missing_object_or_subindex(od: ObjectDictionary) -> None:
    assert od.download(0x4321, 0, bytes(2)) is SdoAbort.NO_OBJECT
    assert od.download(0x6072, 1, bytes(2)) is SdoAbort.NO_SUBINDEX


def test_the_setter_can_refuse(store: Store) -> None:
    od = ObjectDictionary()
    refusing = Store(5, answer=SdoAbort.DEVICE_STATE)
    od.add_writable(0x6060, 0, "Modes", DataType.INTEGER8, refusing.get, refusing.set)
    assert od.download(0x6060, 0, b"\x08") is SdoAbort.DEVICE_STATE
    assert refusing.writes == [8]
    assert od.upload(0x6060, 0) == (SdoAbort.OK, b"\x05")


def test_type_bounds_apply_without_explicit_limits() -> None:
    """Without minimum/maximum every encodable value of the type is accepted."""
    store = Store(0)
    od = ObjectDictionary()
    od.add_writable(0x2001, 0, "Any int8", DataType.INTEGER8, store.get, store.set)
    for value in (-128, -1, 0, 127):
        assert od.download(0x2001, 0, value.to_bytes(1, "little", signed=True)) is SdoAbort.OK
    assert store.writes == [-128, -1, 0, 127]


def test_an_entry_added_twice_is_an_error(od: ObjectDictionary) -> None:
    with pytest.raises(ValueError, match="0x1018:01"):
        od.constant(0x1018, 1, "Vendor ID again", DataType.UNSIGNED32, 1)


def test_entries_are_sorted_and_contained(od: ObjectDictionary) -> None:
    keys = [(entry.index, entry.subindex) for entry in od.entries()]
    assert keys == sorted(keys)
    assert len(keys) == 6
    assert (0x1018, 2) in od
    assert (0x1018, 3) not in od
    assert all(isinstance(entry, Entry) for entry in od.entries())
    writable = {(e.index, e.subindex) for e in od.entries() if e.writable}
    assert writable == {(0x6072, 0), (0x2000, 0)}
