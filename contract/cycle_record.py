"""Small integers per bus cycle, kept by a process for the whole of a run.

What a realtime run's wall clock did to each process is known only there, cycle by
cycle: which replies the master did not have at its deadline, which plant state each
drive latched, which joints' commands the plant did not have when it integrated. Each
process keeps it in a :class:`CycleRecord` (a few columns of ``int32``, one row per
cycle, from the first cycle it ran) and writes it beside the run at exit
(:meth:`CycleRecord.write`, one ``.npz``); ``hil replay`` reads the records back
(:func:`read_cycle_record`) and imposes them on the same experiment in lockstep.

A record grows in chunks, so that a cycle costs one row's assignment, and each full
chunk is kept compressed (the rows are mostly zeros: a hundredth of their size, and a
tenth for a column of timings), so that a long run's record does not pass for a memory
leak (``hil soak`` judges every process's growth): at 1 kHz, tens of kB a minute where
the raw rows would be 1.7 MB. It holds at most ``capacity_cycles`` rows and says so when
it stopped (``truncated``). Cycles come in order: a skipped cycle is a row of
:data:`UNKNOWN`, and a cycle before the last one (a new master counting from the start)
begins the record anew.
"""

from __future__ import annotations

import json
import os
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from contract.errors import ConfigError

DEFAULT_CAPACITY_CYCLES = 4_000_000
"""Rows a record keeps: 66 minutes at 1 kHz, 16 MB per column at most."""

CHUNK_CYCLES = 4_096
"""Rows allocated at a time, and compressed when full (zlib's fastest level: 0.1–0.3 ms a
chunk, once every 4 s at 1 kHz)."""

UNKNOWN = -(2**31)
"""The value of a cycle the process did not run (a gap in its cycles)."""

DIRECTORY = "disturbances"
"""Where in a run directory the processes' records go."""

MASTER_FILE = "master.npz"
"""The master's record: per slave, ``reply_absent_N`` (1: its reply was not there at the
deadline)."""

PLANT_FILE = "plant.npz"
"""The plant's record: per joint, ``late_N`` (1: integrated without its command, the
previous torque going on), and ``behind_us``, how far the integration of the cycle
ended behind the bus's wall clock [µs]."""


def injections_file(record_file: str) -> str:
    """Where a process's applied fault injections go beside its record
    (``plant.npz`` → ``plant-injections.json``): each with the cycle it acted from."""
    return record_file.removesuffix(".npz") + "-injections.json"


def write_injections(path: Path, injections: Sequence[dict]) -> Path:
    """``injections`` (``{"cycle", "target", "request"}`` each: the first cycle it acted
    in, ``"plant"`` or a slave number, the request as JSON) as ``path``, at once."""
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    partial.write_text(json.dumps(list(injections), indent=1) + "\n")
    os.replace(partial, path)
    return path


def read_injections(path: Path) -> list[dict]:
    """What :func:`write_injections` left (raises ConfigError saying what is wrong)."""
    try:
        injections = json.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such record of injections") from None
    except (OSError, ValueError) as error:
        raise ConfigError(f"{path}: unreadable ({error})") from None
    if not isinstance(injections, list) or not all(
        isinstance(entry, dict)
        and isinstance(entry.get("cycle"), int)
        and (entry.get("target") == "plant" or isinstance(entry.get("target"), int))
        and isinstance(entry.get("request"), dict)
        for entry in injections
    ):
        raise ConfigError(f"{path}: expected a list of {{cycle, target, request}} objects")
    return injections


def write_process_records(
    directory: Path,
    name: str,
    record: CycleRecord,
    injections: Sequence[dict],
    **metadata: int | Sequence[int],
) -> None:
    """A process's record ``name`` in ``directory`` and its injections beside it
    (:func:`injections_file`); an injection applied before the first cycle (its cycle
    None) acted from the record's first. The record last: its file says both are there."""
    first = record.first_cycle or 0
    write_injections(
        directory / injections_file(name),
        [
            {**entry, "cycle": first if entry["cycle"] is None else entry["cycle"]}
            for entry in injections
        ],
    )
    record.write(directory / name, **metadata)


def add_disturbance_argument(parser, whose: str, what: str) -> None:
    """``--disturbance-dir`` of a realtime process (``whose``: "the drives'", "the
    plant's")."""
    parser.add_argument(
        "--disturbance-dir",
        type=Path,
        default=None,
        help=f"realtime: at exit, write {whose} record of each cycle ({what}) here, for hil replay",
    )


def drives_file(slaves: Sequence[int]) -> str:
    """A drive host's record: ``state_age`` (the plant state's age at Sync0 [cycles]) and
    ``frame_absent`` (1: Sync0 without the master's frame), the same for every slave it
    runs, which the file's metadata ``slaves`` lists."""
    return "drives-" + "-".join(str(slave) for slave in slaves) + ".npz"


class CycleRecord:
    """One row of ``columns`` per cycle, from the first cycle appended."""

    def __init__(
        self, columns: Sequence[str], capacity_cycles: int = DEFAULT_CAPACITY_CYCLES
    ) -> None:
        if not columns or len(set(columns)) != len(columns):
            raise ConfigError(f"a record needs distinct column names, got {list(columns)}")
        if capacity_cycles < 1:
            raise ConfigError(f"capacity must be ≥ 1 cycle, got {capacity_cycles}")
        self.columns = tuple(columns)
        self.capacity_cycles = capacity_cycles
        self.first_cycle: int | None = None
        """The cycle of the first row (None: nothing appended yet)."""
        self.truncated = False
        """Whether cycles came after the record was full (they are not kept)."""
        self._packed: list[bytes] = []
        """The full chunks, compressed."""
        self._chunk: np.ndarray | None = None
        """The chunk being filled."""
        self._rows = 0

    def __len__(self) -> int:
        return self._rows

    def append(self, cycle: int, values: Sequence[int]) -> None:
        """The row of ``cycle`` (one value per column)."""
        if self.first_cycle is None or cycle < self.first_cycle + self._rows:
            self.first_cycle, self._rows, self._packed, self._chunk = cycle, 0, [], None
            self.truncated = False
        while self.first_cycle + self._rows < cycle and not self.truncated:
            self._put((UNKNOWN,) * len(self.columns))
        if not self.truncated:
            self._put(values)

    def _put(self, values: Sequence[int]) -> None:
        if self._rows >= self.capacity_cycles:
            self.truncated = True
            return
        row = self._rows % CHUNK_CYCLES
        if row == 0:
            if self._chunk is not None:
                self._packed.append(zlib.compress(self._chunk.tobytes(), 1))
            self._chunk = np.empty((CHUNK_CYCLES, len(self.columns)), dtype=np.int32)
        self._chunk[row] = values
        self._rows += 1

    def values(self) -> np.ndarray:
        """Every row, oldest first, shape (rows, columns)."""
        width = len(self.columns)
        chunks = [
            np.frombuffer(zlib.decompress(packed), dtype=np.int32).reshape(-1, width)
            for packed in self._packed
        ]
        if self._chunk is not None:
            chunks.append(self._chunk)
        if not chunks:
            return np.zeros((0, width), dtype=np.int32)
        return np.concatenate(chunks)[: self._rows]

    def kept_bytes(self) -> int:
        """What the rows take in memory now [bytes]."""
        current = self._chunk.nbytes if self._chunk is not None else 0
        return current + sum(len(packed) for packed in self._packed)

    def write(self, path: Path, **metadata: int | Sequence[int]) -> Path:
        """The record as ``path`` (``.npz``, replaced at once: a reader never sees half),
        with ``metadata`` (integers, e.g. the slaves a drive host ran) beside it."""
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_name(path.name + ".partial.npz")
        np.savez_compressed(
            partial,
            first_cycle=np.int64(self.first_cycle if self.first_cycle is not None else 0),
            values=self.values(),
            columns=np.array(self.columns),
            truncated=np.bool_(self.truncated),
            **{
                f"meta_{name}": np.asarray(value, dtype=np.int64)
                for name, value in metadata.items()
            },
        )
        os.replace(partial, path)
        return path


@dataclass(frozen=True)
class RecordedCycles:
    """A record as read back from its file."""

    path: Path
    """Where it was read from."""
    first_cycle: int
    """The cycle of the first row."""
    columns: tuple[str, ...]
    """The columns' names."""
    values: np.ndarray
    """The rows, shape (rows, columns), int32; :data:`UNKNOWN` where a cycle was not run."""
    truncated: bool
    """Whether the process ran cycles the record could not keep."""
    metadata: dict[str, np.ndarray]
    """What the process wrote beside it."""

    @property
    def last_cycle(self) -> int:
        """The cycle of the last row (first − 1 when there are none)."""
        return self.first_cycle + len(self.values) - 1

    def column(self, name: str) -> np.ndarray:
        """One column, shape (rows,) (raises ConfigError for a name it does not have)."""
        if name not in self.columns:
            raise ConfigError(f"{self.path}: no column {name!r} (it has {list(self.columns)})")
        return self.values[:, self.columns.index(name)]


def read_cycle_record(path: Path) -> RecordedCycles:
    """The record :meth:`CycleRecord.write` left at ``path`` (raises ConfigError saying
    what is missing or unreadable)."""
    try:
        with np.load(path) as stored:
            columns = tuple(str(name) for name in stored["columns"])
            values = np.asarray(stored["values"], dtype=np.int32)
            record = RecordedCycles(
                path=path,
                first_cycle=int(stored["first_cycle"]),
                columns=columns,
                values=values,
                truncated=bool(stored["truncated"]),
                metadata={
                    name[len("meta_") :]: stored[name]
                    for name in stored.files
                    if name.startswith("meta_")
                },
            )
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such record") from None
    except (OSError, ValueError, KeyError) as error:
        raise ConfigError(f"{path}: not a cycle record ({error})") from None
    if values.ndim != 2 or values.shape[1] != len(columns):
        raise ConfigError(
            f"{path}: {values.shape} values for {len(columns)} columns ({list(columns)})"
        )
    return record
