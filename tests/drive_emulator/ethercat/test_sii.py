"""The SII EEPROM image (drive_emulator/ethercat/sii.py), read word by word as SOEM reads it.

Word addresses and category layouts are ETG.2010's, as the wire reference lists what SOEM
uses (§3): identity 0x08..0x0F, mailboxes 0x18..0x1C, categories from word 0x40 ending with
0xFFFF; strings (10), general (30), FMMU (40), sync managers (41), TxPDO (50), RxPDO (51).
The configuration area's checksum is the ET1100's CRC-8: x⁸+x²+x+1 (0x07), start 0xFF,
no reflection, over words 0..6, in the low byte of word 7.
"""

from __future__ import annotations

import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from drive_emulator.drive import DEVICE_NAME, PRODUCT_CODE, REVISION, VENDOR_ID
from drive_emulator.ethercat.segment import drive_identity
from drive_emulator.ethercat.sii import Identity, build_image, crc8
from drive_emulator.ethercat.sync_managers import SYNC_MANAGERS
from drive_emulator.pdo_mapping import RECEIVE_PDO, TRANSMIT_PDO

IDENTITY = Identity(VENDOR_ID, PRODUCT_CODE, REVISION, 3, DEVICE_NAME)
IMAGE = build_image(IDENTITY)

STRINGS, GENERAL, FMMU, SYNC_MANAGER, TRANSMIT, RECEIVE, END = 10, 30, 40, 41, 50, 51, 0xFFFF
COE = 0x0004  # word 0x1C bit 2
CRC_CHECK_123456789 = 0xFB
"""CRC-8, poly 0x07, init 0xFF, no reflection, no final XOR, of ASCII "123456789": the
same as CRC-8/SMBUS (init 0, check 0xF4) of that text with its first byte inverted."""


def word(image: bytes, address: int) -> int:
    return struct.unpack_from("<H", image, 2 * address)[0]


def double_word(image: bytes, address: int) -> int:
    return struct.unpack_from("<I", image, 2 * address)[0]


def categories(image: bytes) -> list[tuple[int, bytes]]:
    """Walk the categories from word 0x40 as ecx_siifind does: type, length in words."""
    found, address = [], 0x40
    while True:
        kind = word(image, address)
        if kind == END:
            assert 2 * (address + 1) == len(image), "the end category is the image's last word"
            return found
        length = word(image, address + 1)
        data = image[2 * (address + 2) : 2 * (address + 2 + length)]
        assert len(data) == 2 * length, f"category {kind} runs past the image"
        found.append((kind, data))
        address += 2 + length


def category(image: bytes, kind: int) -> bytes:
    matches = [data for found, data in categories(image) if found == kind]
    assert len(matches) == 1, f"category {kind} appears {len(matches)} times"
    return matches[0]


def strings(image: bytes) -> list[str]:
    data = category(image, STRINGS)
    texts, position = [], 1
    for _ in range(data[0]):
        length = data[position]
        texts.append(data[position + 1 : position + 1 + length].decode("ascii"))
        position += 1 + length
    return texts


def polynomial_crc(data: bytes, initial: int) -> int:
    """CRC as the remainder of (message·x⁸ + initial·x^(8n)) modulo x⁸+x²+x+1: the
    textbook definition, independent of the shift-register loop under test."""
    value = int.from_bytes(data, "big") << 8 ^ initial << 8 * len(data)
    while value.bit_length() > 8:
        value ^= 0x107 << value.bit_length() - 9
    return value


# ---------------------------------------------------------------------------- CRC


def test_crc8_check_value() -> None:
    assert crc8(b"123456789") == CRC_CHECK_123456789


def test_polynomial_reference_gives_the_smbus_check_value() -> None:
    assert polynomial_crc(b"123456789", 0x00) == 0xF4
    assert polynomial_crc(b"123456789", 0xFF) == CRC_CHECK_123456789


@settings(max_examples=200)
@given(st.binary(min_size=1, max_size=32))
def test_crc8_is_the_polynomial_remainder(data) -> None:
    assert crc8(data) == polynomial_crc(data, 0xFF)


@given(st.binary(max_size=32))
def test_crc8_of_data_followed_by_its_crc_is_zero(data) -> None:
    assert crc8(data + bytes([crc8(data)])) == 0


def test_crc8_of_nothing_is_the_initial_value() -> None:
    assert crc8(b"") == 0xFF


def test_configuration_area_checksum_is_in_word_7() -> None:
    assert word(IMAGE, 7) & 0xFF == crc8(IMAGE[:14])
    assert word(IMAGE, 7) & 0xFF == polynomial_crc(IMAGE[:14], 0xFF)
    assert word(IMAGE, 7) >> 8 == 0


def test_configuration_area_words() -> None:
    assert word(IMAGE, 0) == 0x0008  # PDI control: 8/16-bit asynchronous µC
    assert word(IMAGE, 4) == 0  # station alias


# ----------------------------------------------------------------------- identity


def test_identity_words() -> None:
    assert double_word(IMAGE, 0x08) == VENDOR_ID
    assert double_word(IMAGE, 0x0A) == PRODUCT_CODE
    assert double_word(IMAGE, 0x0C) == REVISION
    assert double_word(IMAGE, 0x0E) == 3


@pytest.mark.parametrize("slave", range(1, 7))
def test_each_drive_has_its_serial_and_the_same_identity(slave) -> None:
    image = build_image(drive_identity(slave))
    assert [double_word(image, address) for address in (0x08, 0x0A, 0x0C, 0x0E)] == [
        VENDOR_ID,
        PRODUCT_CODE,
        REVISION,
        slave,
    ]
    assert strings(image)[0] == DEVICE_NAME


def test_mailbox_words() -> None:
    out, into = SYNC_MANAGERS[0], SYNC_MANAGERS[1]
    assert [word(IMAGE, address) for address in range(0x18, 0x1D)] == [
        out.start,
        out.length,
        into.start,
        into.length,
        COE,
    ]


def test_mailbox_words_are_not_zero() -> None:
    assert all(word(IMAGE, address) for address in range(0x18, 0x1D))
    assert word(IMAGE, 0x1C) & COE


def test_mailbox_words_are_the_emulators_layout() -> None:
    assert [word(IMAGE, address) for address in range(0x18, 0x1C)] == [0x1000, 128, 0x1080, 128]


def test_eeprom_size_and_version_words() -> None:
    assert (word(IMAGE, 0x3E) + 1) * 1024 // 8 == 4096  # KiBit − 1
    assert word(IMAGE, 0x3F) == 1


def test_image_is_smaller_than_soems_cache() -> None:
    assert len(IMAGE) < 4096
    assert len(IMAGE) % 2 == 0


# --------------------------------------------------------------------- categories


def test_categories_walk_from_word_0x40_to_the_end() -> None:
    assert [kind for kind, _data in categories(IMAGE)] == [
        STRINGS,
        GENERAL,
        FMMU,
        SYNC_MANAGER,
        TRANSMIT,
        RECEIVE,
    ]


def test_strings_name_first() -> None:
    assert strings(IMAGE) == [DEVICE_NAME, IDENTITY.group, IDENTITY.order]


def test_name_fits_soem() -> None:
    assert len(strings(IMAGE)[0]) <= 40


def test_general_category_points_at_the_strings() -> None:
    general = category(IMAGE, GENERAL)
    texts = strings(IMAGE)
    group, _image, order, name = general[0:4]
    assert texts[name - 1] == DEVICE_NAME
    assert texts[group - 1] == IDENTITY.group
    assert texts[order - 1] == IDENTITY.order


def test_general_category_coe_details() -> None:
    general = category(IMAGE, GENERAL)
    assert len(general) == 32
    assert general[5] & 0x01  # SDO
    assert not general[5] & 0x20  # no complete access: the mailbox refuses it
    assert general[6:9] == b"\0\0\0"  # FoE, EoE, SoE
    assert not general[11] & 0x02  # no blockLRW: SOEM sends one LRW


def test_fmmu_category() -> None:
    assert category(IMAGE, FMMU)[:3] == bytes([1, 2, 3])  # outputs, inputs, mailbox state


def test_sync_manager_category_matches_the_sync_managers() -> None:
    data = category(IMAGE, SYNC_MANAGER)
    assert len(data) == 8 * len(SYNC_MANAGERS)
    for number, setting in enumerate(SYNC_MANAGERS):
        start, length, control, status, enable, kind = struct.unpack_from(
            "<HHBBBB", data, 8 * number
        )
        assert (start, length, control, enable, kind) == (
            setting.start,
            setting.length,
            setting.control,
            1,
            int(setting.kind),
        )
        assert status == 0


def test_sync_manager_category_gives_the_process_data_addresses() -> None:
    data = category(IMAGE, SYNC_MANAGER)
    starts = [struct.unpack_from("<H", data, 8 * number)[0] for number in range(4)]
    assert starts == [0x1000, 0x1080, 0x1100, 0x1180]
    assert [data[8 * number + 7] for number in range(4)] == [1, 2, 3, 4]


@pytest.mark.parametrize(("kind", "pdo"), [(TRANSMIT, TRANSMIT_PDO), (RECEIVE, RECEIVE_PDO)])
def test_pdo_category_matches_the_pdo_mapping(kind, pdo) -> None:
    data = category(IMAGE, kind)
    index, count, sync_manager = struct.unpack_from("<HBB", data)
    assert (index, count, sync_manager) == (pdo.index, len(pdo.entries), pdo.sync_manager)
    assert len(data) == 8 + 8 * count
    bits = 0
    for number, entry in enumerate(pdo.entries):
        entry_index, subindex, _name, data_type, bit_length, _flags = struct.unpack_from(
            "<HBBBBH", data, 8 + 8 * number
        )
        assert (entry_index, subindex, data_type, bit_length) == (
            entry.index,
            entry.subindex,
            entry.data_type.code,
            entry.bit_length,
        )
        bits += data[8 + 8 * number + 5]  # where ecx_siiPDO reads the bit length
    assert (bits + 7) // 8 == pdo.byte_length


def test_pdo_categories_give_five_and_fifteen_bytes() -> None:
    assert RECEIVE_PDO.byte_length == 5
    assert TRANSMIT_PDO.byte_length == 15
    assert category(IMAGE, RECEIVE)[3] == 2
    assert category(IMAGE, TRANSMIT)[3] == 3


def test_long_name_still_walks() -> None:
    image = build_image(Identity(1, 2, 3, 4, "N" * 40))
    assert strings(image)[0] == "N" * 40
    assert len(categories(image)) == 6
