"""A cycle record keeps one row per cycle, fills gaps, starts anew for a new master,
stops at its capacity and saying so, and reads back what it wrote."""

from __future__ import annotations

import numpy as np
import pytest

from contract.cycle_record import UNKNOWN, CycleRecord, drives_file, read_cycle_record
from contract.errors import ConfigError


def test_rows_come_back_as_written_with_their_first_cycle(tmp_path) -> None:
    record = CycleRecord(("age", "absent"))
    for cycle in range(5, 40_005):  # more than one chunk
        record.append(cycle, (cycle % 3, cycle % 2))
    path = record.write(tmp_path / "r.npz", slaves=[1, 2])
    read = read_cycle_record(path)
    assert read.first_cycle == 5 and read.last_cycle == 40_004 and not read.truncated
    assert np.array_equal(read.column("age"), np.arange(5, 40_005) % 3)
    assert list(read.metadata["slaves"]) == [1, 2]


def test_a_long_record_of_mostly_zeros_keeps_little_memory() -> None:
    record = CycleRecord([f"x{n}" for n in range(7)])
    for cycle in range(600_000):  # ten minutes at 1 kHz
        record.append(cycle, (0, 0, int(cycle % 500 == 0), 0, 0, 0, 0))
    raw = 600_000 * 7 * 4
    assert record.kept_bytes() < raw / 50, record.kept_bytes()
    values = record.values()
    assert values.shape == (600_000, 7) and values[:, 2].sum() == 1200


def test_a_skipped_cycle_is_unknown_and_an_earlier_one_starts_anew() -> None:
    record = CycleRecord(("x",))
    record.append(10, (1,))
    record.append(13, (4,))
    assert record.values()[:, 0].tolist() == [1, UNKNOWN, UNKNOWN, 4]
    record.append(0, (7,))
    assert record.first_cycle == 0 and record.values()[:, 0].tolist() == [7]


def test_a_full_record_keeps_its_first_rows_and_says_it_stopped(tmp_path) -> None:
    record = CycleRecord(("x",), capacity_cycles=3)
    for cycle in range(5):
        record.append(cycle, (cycle,))
    assert record.truncated and record.values()[:, 0].tolist() == [0, 1, 2]
    assert read_cycle_record(record.write(tmp_path / "r.npz")).truncated


def test_bad_columns_files_and_names_are_refused(tmp_path) -> None:
    with pytest.raises(ConfigError, match="distinct column names"):
        CycleRecord(("x", "x"))
    with pytest.raises(ConfigError, match="no such record"):
        read_cycle_record(tmp_path / "none.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ConfigError, match="not a cycle record"):
        read_cycle_record(tmp_path / "junk.npz")
    record = CycleRecord(("x",))
    record.append(0, (1,))
    with pytest.raises(ConfigError, match="no column 'y'"):
        read_cycle_record(record.write(tmp_path / "r.npz")).column("y")
    assert drives_file([1, 2, 3]) == "drives-1-2-3.npz"
