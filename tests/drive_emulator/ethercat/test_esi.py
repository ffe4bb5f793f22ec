"""The ESI file (drive_emulator/ethercat/esi.py) against what the slave itself answers: its
identity, its object dictionary uploaded object by object, its PDO mapping, sync managers
and SII; and the shipped docs/esi/XB4-CST.xml, which must be the generated text.
"""

from __future__ import annotations

import struct
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

from drive_emulator.drive import DEVICE_NAME, PRODUCT_CODE, REVISION, VENDOR_ID, Drive, DriveConfig
from drive_emulator.ethercat.esi import esi_text
from drive_emulator.ethercat.segment import drive_identity
from drive_emulator.ethercat.sii import build_image
from drive_emulator.ethercat.sync_managers import SYNC_MANAGERS
from drive_emulator.object_dictionary import SdoAbort
from drive_emulator.pdo_mapping import RECEIVE_PDO, TRANSMIT_PDO

SHIPPED = Path(__file__).resolve().parents[3] / "docs" / "esi" / "XB4-CST.xml"
ESI_TYPE_NAMES = {1: "BOOL", 2: "SINT", 3: "INT", 4: "DINT", 5: "USINT", 6: "UINT", 7: "UDINT"}
"""ETG.2000 names of the CoE basic types, by CoE data type index."""
SM_NAMES = {1: "MBoxOut", 2: "MBoxIn", 3: "Outputs", 4: "Inputs"}


@pytest.fixture(scope="module")
def root() -> ElementTree.Element:
    return ElementTree.fromstring(esi_text())


@pytest.fixture(scope="module")
def device(root) -> ElementTree.Element:
    devices = root.findall("./Descriptions/Devices/Device")
    assert len(devices) == 1
    return devices[0]


@pytest.fixture
def drive() -> Drive:
    return Drive(DriveConfig(slave=1))


def number(text: str | None) -> int:
    assert text is not None
    assert text.startswith("#x"), text
    return int(text[2:], 16)


def default_data(root: ElementTree.Element) -> dict[tuple[int, int], str]:
    """(index, subindex) → DefaultData of every object that has one."""
    record_types = {
        data_type.findtext("Name"): {
            item.findtext("Name"): int(item.findtext("SubIdx"))
            for item in data_type.findall("SubItem")
        }
        for data_type in root.iter("DataType")
    }
    found = {}
    for element in root.iter("Object"):
        index = number(element.findtext("Index"))
        simple = element.findtext("./Info/DefaultData")
        if simple is not None:
            found[(index, 0)] = simple
        subindices = record_types.get(element.findtext("Type"), {})
        for item in element.findall("./Info/SubItem"):
            data = item.findtext("./Info/DefaultData")
            if data is not None:
                found[(index, subindices[item.findtext("Name")])] = data
    return found


def object_keys(root: ElementTree.Element) -> set[tuple[int, int]]:
    record_types = {
        data_type.findtext("Name"): [
            int(item.findtext("SubIdx")) for item in data_type.findall("SubItem")
        ]
        for data_type in root.iter("DataType")
        if data_type.find("SubItem") is not None
    }
    keys = set()
    for element in root.iter("Object"):
        index = number(element.findtext("Index"))
        subindices = record_types.get(element.findtext("Type"))
        keys |= {(index, 0)} if subindices is None else {(index, s) for s in subindices}
    return keys


def test_the_text_parses_as_ethercat_info(root) -> None:
    assert root.tag == "EtherCATInfo"
    assert esi_text().startswith("<?xml")


def test_vendor_id_is_the_drives(root) -> None:
    assert number(root.findtext("./Vendor/Id")) == VENDOR_ID


def test_product_code_revision_and_name_are_the_drives(device) -> None:
    kind = device.find("Type")
    assert number(kind.get("ProductCode")) == PRODUCT_CODE
    assert number(kind.get("RevisionNo")) == REVISION
    assert device.findtext("Name") == DEVICE_NAME
    assert kind.text == drive_identity(1).order


def test_every_default_equals_what_the_drive_uploads(root, drive) -> None:
    defaults = default_data(root)
    assert len(defaults) >= 20
    for (index, subindex), data in defaults.items():
        abort, value = drive.od.upload(index, subindex)
        assert abort is SdoAbort.OK, f"0x{index:04X}:{subindex:02X}"
        assert bytes.fromhex(data) == value, f"0x{index:04X}:{subindex:02X}"


def test_the_identity_object_defaults(root) -> None:
    defaults = default_data(root)
    assert bytes.fromhex(defaults[(0x1018, 1)]) == struct.pack("<I", VENDOR_ID)
    assert bytes.fromhex(defaults[(0x1018, 2)]) == struct.pack("<I", PRODUCT_CODE)
    assert bytes.fromhex(defaults[(0x1008, 0)]) == DEVICE_NAME.encode("ascii")


def test_every_constant_of_the_dictionary_has_its_default(root, drive) -> None:
    defaults = default_data(root)
    constants = {(e.index, e.subindex) for e in drive.od.entries() if e.default is not None}
    assert set(defaults) == constants


def test_every_object_of_the_dictionary_is_described(root, drive) -> None:
    assert object_keys(root) == {(entry.index, entry.subindex) for entry in drive.od.entries()}


def test_access_flags_follow_the_dictionary(root, drive) -> None:
    writable = {(e.index, e.subindex): e.writable for e in drive.od.entries()}
    for element in root.iter("Object"):
        index = number(element.findtext("Index"))
        if element.find("./Info/SubItem") is None and (index, 0) in writable:
            access = element.findtext("./Flags/Access")
            assert access == ("rw" if writable[(index, 0)] else "ro"), f"0x{index:04X}"


def test_cycle_time_default_follows_the_cycle() -> None:
    defaults = default_data(ElementTree.fromstring(esi_text(2e-3)))
    assert bytes.fromhex(defaults[(0x1C32, 2)]) == struct.pack("<I", 2_000_000)


@pytest.mark.parametrize(("tag", "pdo"), [("RxPdo", RECEIVE_PDO), ("TxPdo", TRANSMIT_PDO)])
def test_pdo_entries_equal_the_pdo_mapping(device, tag, pdo) -> None:
    elements = device.findall(tag)
    assert len(elements) == 1
    element = elements[0]
    assert int(element.get("Sm")) == pdo.sync_manager
    assert number(element.findtext("Index")) == pdo.index
    assert element.findtext("Name") == pdo.name
    entries = [
        (
            number(entry.findtext("Index")),
            int(entry.findtext("SubIndex")),
            int(entry.findtext("BitLen")),
            entry.findtext("Name"),
            entry.findtext("DataType"),
        )
        for entry in element.findall("Entry")
    ]
    assert entries == [
        (e.index, e.subindex, e.bit_length, e.name, ESI_TYPE_NAMES[e.data_type.code])
        for e in pdo.entries
    ]


def test_pdo_mapped_objects_are_flagged(root) -> None:
    flags = {}
    for element in root.iter("Object"):
        mapping = element.findtext("./Flags/PdoMapping")
        if mapping is not None:
            flags[number(element.findtext("Index"))] = mapping
    assert flags == {e.index: "R" for e in RECEIVE_PDO.entries} | {
        e.index: "T" for e in TRANSMIT_PDO.entries
    }


def test_sync_managers_equal_the_slaves(device) -> None:
    elements = device.findall("Sm")
    assert len(elements) == len(SYNC_MANAGERS)
    for element, setting in zip(elements, SYNC_MANAGERS, strict=True):
        assert element.text == SM_NAMES[int(setting.kind)]
        assert number(element.get("StartAddress")) == setting.start
        assert number(element.get("ControlByte")) == setting.control
        assert int(element.get("DefaultSize")) == setting.length
        assert element.get("Enable") == "1"


def test_mailbox_sizes_fit_the_sync_managers(device) -> None:
    for element in device.findall("Sm")[:2]:
        assert int(element.get("MinSize")) <= int(element.get("DefaultSize"))
        assert int(element.get("DefaultSize")) <= int(element.get("MaxSize"))


def test_coe_details_agree_with_the_sii(device) -> None:
    coe = device.find("./Mailbox/CoE")
    general = _sii_category(build_image(drive_identity(1)), 30)
    assert coe.get("CompleteAccess") == ("1" if general[5] & 0x20 else "0")
    assert coe.get("PdoAssign") == ("1" if general[5] & 0x04 else "0")
    assert coe.get("SdoInfo") == ("1" if general[5] & 0x02 else "0")


def test_eeprom_agrees_with_the_sii(device) -> None:
    image = build_image(drive_identity(1))
    assert (
        int(device.findtext("./Eeprom/ByteSize"))
        == (struct.unpack_from("<H", image, 2 * 0x3E)[0] + 1) * 128
    )
    config = bytes.fromhex(device.findtext("./Eeprom/ConfigData"))
    assert config == image[: len(config)]


def test_dc_mode_activates_cyclic_operation_and_sync0(device) -> None:
    modes = {m.findtext("Name"): m for m in device.findall("./Dc/OpMode")}
    assert number(modes["DC"].findtext("AssignActivate")) >> 8 == 0x03
    assert number(modes["FreeRun"].findtext("AssignActivate")) == 0


def test_shipped_file_is_the_generated_one() -> None:
    assert SHIPPED.read_text(encoding="utf-8") == esi_text() + "\n"


def _sii_category(image: bytes, wanted: int) -> bytes:
    address = 0x40
    while True:
        kind, length = struct.unpack_from("<HH", image, 2 * address)
        assert kind != 0xFFFF
        if kind == wanted:
            return image[2 * address + 4 : 2 * address + 4 + 2 * length]
        address += 2 + length
