"""The ESI file (EtherCAT Slave Information, ETG.2000) of the emulated drive.

Generated from what the slave itself is — its object dictionary, PDO mapping, sync
managers, identity and clocks — so that a master's configuration tool (TwinCAT, the IgH
master's tools, a ros2_control EtherCAT driver's configuration) can import it and expect
exactly what the segment answers. ``hil esi FILE`` writes it.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree

from drive_emulator.drive import DEVICE_NAME, Drive, DriveConfig
from drive_emulator.ethercat.segment import drive_identity
from drive_emulator.ethercat.sii import COE_DETAILS, PDI_CONTROL, Identity
from drive_emulator.ethercat.sync_managers import SYNC_MANAGERS, SyncManagerType
from drive_emulator.object_dictionary import DataType, DictionaryObject, Entry
from drive_emulator.pdo_mapping import RECEIVE_PDO, TRANSMIT_PDO, Pdo

VENDOR_NAME = "xb4-hil (emulated)"
"""Vendor name in the ESI file."""
GROUP_TYPE = "ServoDrives"

TYPE_NAMES = {
    DataType.BOOLEAN: "BOOL",
    DataType.INTEGER8: "SINT",
    DataType.INTEGER16: "INT",
    DataType.INTEGER32: "DINT",
    DataType.UNSIGNED8: "USINT",
    DataType.UNSIGNED16: "UINT",
    DataType.UNSIGNED32: "UDINT",
}
"""ESI names of the CoE basic types."""

_SM_NAMES = {
    SyncManagerType.MAILBOX_OUT: "MBoxOut",
    SyncManagerType.MAILBOX_IN: "MBoxIn",
    SyncManagerType.OUTPUTS: "Outputs",
    SyncManagerType.INPUTS: "Inputs",
}


def hexadecimal(value: int, digits: int = 4) -> str:
    """ESI's hexadecimal notation: ``#x1A00``."""
    return f"#x{value:0{digits}X}"


def build_esi(cycle_s: float = 1e-3) -> ElementTree.ElementTree:
    """The ESI document of the drive running at ``cycle_s`` (its 0x1C32:02)."""
    drive = Drive(DriveConfig(slave=1, cycle_s=cycle_s))
    identity = drive_identity(1)
    root = ElementTree.Element("EtherCATInfo", Version="1.6")
    root.set("xmlns:xsi", "http://www.w3.org/2001/XMLSchema-instance")
    vendor = _sub(root, "Vendor")
    _sub(vendor, "Id", hexadecimal(identity.vendor_id, 8))
    _sub(vendor, "Name", VENDOR_NAME)
    descriptions = _sub(root, "Descriptions")
    group = _sub(_sub(descriptions, "Groups"), "Group")
    _sub(group, "Type", GROUP_TYPE)
    _sub(group, "Name", identity.group)
    device = _sub(_sub(descriptions, "Devices"), "Device", Physics="YY")
    _device(device, identity, drive)
    ElementTree.indent(root)
    return ElementTree.ElementTree(root)


def esi_text(cycle_s: float = 1e-3) -> str:
    """The ESI file as text."""
    return ElementTree.tostring(
        build_esi(cycle_s).getroot(), encoding="unicode", xml_declaration=True
    )


def _sub(
    parent: ElementTree.Element, tag: str, text: str | None = None, **attributes
) -> ElementTree.Element:
    element = ElementTree.SubElement(parent, tag, attributes)
    if text is not None:
        element.text = text
    return element


def _device(device: ElementTree.Element, identity: Identity, drive: Drive) -> None:
    _sub(
        device,
        "Type",
        identity.order,
        ProductCode=hexadecimal(identity.product_code, 8),
        RevisionNo=hexadecimal(identity.revision, 8),
    )
    _sub(device, "Name", DEVICE_NAME)
    _sub(device, "GroupType", GROUP_TYPE)
    profile = _sub(device, "Profile")
    _sub(profile, "ProfileNo", "402")
    _sub(profile, "AddInfo", "2")
    _dictionary(_sub(profile, "Dictionary"), drive.od.objects())
    for use in ("Outputs", "Inputs", "MBoxState"):
        _sub(device, "Fmmu", use)
    for setting in SYNC_MANAGERS:
        attributes = {
            "StartAddress": hexadecimal(setting.start),
            "ControlByte": hexadecimal(setting.control, 2),
            "Enable": "1",
        }
        if setting.kind in (SyncManagerType.MAILBOX_OUT, SyncManagerType.MAILBOX_IN):
            size = str(setting.length)
            attributes |= {"MinSize": "34", "MaxSize": size, "DefaultSize": size}
        else:
            attributes["DefaultSize"] = str(setting.length)
        _sub(device, "Sm", _SM_NAMES[setting.kind], **attributes)
    for pdo, tag in ((RECEIVE_PDO, "RxPdo"), (TRANSMIT_PDO, "TxPdo")):
        _pdo(_sub(device, tag, Fixed="1", Mandatory="1", Sm=str(pdo.sync_manager)), pdo)
    mailbox = _sub(device, "Mailbox", DataLinkLayer="1")
    _sub(
        mailbox,
        "CoE",
        SdoInfo="1" if COE_DETAILS & 0x02 else "0",
        PdoAssign="1" if COE_DETAILS & 0x04 else "0",
        PdoConfig="0",
        CompleteAccess="0",
    )
    clocks = _sub(device, "Dc")
    synchronous = _sub(clocks, "OpMode")
    _sub(synchronous, "Name", "DC")
    _sub(synchronous, "Desc", "DC-Synchronous (SYNC0 at the drive's cycle)")
    _sub(synchronous, "AssignActivate", hexadecimal(0x0300))
    _sub(synchronous, "CycleTimeSync0", "0", Factor="1")
    _sub(synchronous, "ShiftTimeSync0", "0")
    free_run = _sub(clocks, "OpMode")
    _sub(free_run, "Name", "FreeRun")
    _sub(free_run, "Desc", "Free run (the drive's own cycle)")
    _sub(free_run, "AssignActivate", hexadecimal(0))
    eeprom = _sub(device, "Eeprom")
    _sub(eeprom, "ByteSize", "4096")
    _sub(eeprom, "ConfigData", PDI_CONTROL.to_bytes(2, "little").hex().upper() + "00000000")


def _type_name(entry: Entry) -> str:
    if entry.data_type is DataType.VISIBLE_STRING:
        return f"STRING({len(str(entry.default or ''))})"
    return TYPE_NAMES[entry.data_type]


def _bit_size(entry: Entry) -> int:
    if entry.data_type is DataType.VISIBLE_STRING:
        return 8 * len(str(entry.default or ""))
    return 8 * entry.data_type.size


def _default_data(entry: Entry) -> str | None:
    """DefaultData: the constant's encoding, hexadecimal as the ESI has it."""
    if entry.default is None:
        return None
    return entry.data_type.pack(entry.default).hex().upper()


def _dictionary(dictionary: ElementTree.Element, od_objects: list[DictionaryObject]) -> None:
    data_types = _sub(dictionary, "DataTypes")
    objects = _sub(dictionary, "Objects")
    used: set[str] = set()
    for od_object in od_objects:
        index, items = od_object.index, list(od_object.entries)
        element = _sub(objects, "Object")
        _sub(element, "Index", hexadecimal(index))
        if od_object.is_variable:
            entry = items[0]
            _sub(element, "Name", od_object.name)
            _sub(element, "Type", _type_name(entry))
            _sub(element, "BitSize", str(_bit_size(entry)))
            used.add(_type_name(entry))
            _info(element, entry)
            _flags(element, entry)
            continue
        record = f"DT{index:04X}"
        _sub(element, "Name", od_object.name)
        _sub(element, "Type", record)
        offset = 0
        record_type = ElementTree.Element("DataType")
        _sub(record_type, "Name", record)
        sub_items = []
        for entry in items:
            item = ElementTree.Element("SubItem")
            _sub(item, "SubIdx", str(entry.subindex))
            _sub(item, "Name", entry.name)
            _sub(item, "Type", _type_name(entry))
            _sub(item, "BitSize", str(_bit_size(entry)))
            _sub(item, "BitOffs", str(offset))
            _flags(item, entry)
            used.add(_type_name(entry))
            offset += _bit_size(entry) if entry.subindex else 16  # subindex 0 is padded
            sub_items.append(item)
        _sub(record_type, "BitSize", str(offset))
        record_type.extend(sub_items)
        data_types.append(record_type)
        _sub(element, "BitSize", str(offset))
        info = _sub(element, "Info")
        for entry in items:
            sub_info = _sub(info, "SubItem")
            _sub(sub_info, "Name", entry.name)
            default = _default_data(entry)
            if default is not None:
                _sub(_sub(sub_info, "Info"), "DefaultData", default)
        _flags(element, items[0])
    for name in sorted(used):
        basic = ElementTree.Element("DataType")
        _sub(basic, "Name", name)
        size = next(
            (8 * t.size for t, n in TYPE_NAMES.items() if n == name),
            8 * int(name[7:-1]) if name.startswith("STRING(") else 0,
        )
        _sub(basic, "BitSize", str(size))
        data_types.insert(0, basic)


def _info(element: ElementTree.Element, entry: Entry) -> None:
    default = _default_data(entry)
    if default is not None:
        _sub(_sub(element, "Info"), "DefaultData", default)


def _flags(element: ElementTree.Element, entry: Entry) -> None:
    flags = _sub(element, "Flags")
    _sub(flags, "Access", "rw" if entry.writable else "ro")
    mapped = {
        (e.index, e.subindex): pdo for pdo in (RECEIVE_PDO, TRANSMIT_PDO) for e in pdo.entries
    }
    pdo = mapped.get((entry.index, entry.subindex))
    if pdo is not None:
        _sub(flags, "PdoMapping", "R" if pdo is RECEIVE_PDO else "T")


def _pdo(element: ElementTree.Element, pdo: Pdo) -> None:
    _sub(element, "Index", hexadecimal(pdo.index))
    _sub(element, "Name", pdo.name)
    for entry in pdo.entries:
        item = _sub(element, "Entry")
        _sub(item, "Index", hexadecimal(entry.index))
        _sub(item, "SubIndex", str(entry.subindex))
        _sub(item, "BitLen", str(entry.bit_length))
        _sub(item, "Name", entry.name)
        _sub(item, "DataType", TYPE_NAMES[entry.data_type])
