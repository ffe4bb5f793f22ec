"""One run of a campaign, as data: everything that decides its numbers, and its identity.

A :class:`RunConfig` says what ``hil run`` would be told (law, gains, reference, seed,
profile, jitter, faults, …) and on which rig. :meth:`RunConfig.run_id` hashes all of it
with the project's version: two runs with the same identity give the same bits in
lockstep, so a campaign never runs one twice (:mod:`hil.campaigns.run_store`).
"""

from __future__ import annotations

import functools
import hashlib
import json
from dataclasses import asdict, dataclass
from pathlib import Path

from contract import __version__
from contract.arm import JOINT_COUNT
from contract.errors import ConfigError
from contract.profile import PROFILE_NAMES

RIGS = ("inprocess", "processes", "drive-host")
"""How a run is executed: master, drives and plant in one process with no zenoh (the
fastest, bit-identical in lockstep), eight processes over zenoh, or three (the drive
host)."""


@dataclass(frozen=True)
class RunConfig:
    """What one run is; every field is part of its identity."""

    law: str = "idc"
    """A built-in law's name or ``package.module:Class``."""
    gains: str | tuple[tuple[str, object], ...] = "default"
    """Gain preset of a built-in law, or its gains themselves as sorted (field, value)
    pairs (a tuning trial's, or a gain file's read when the campaign is)."""
    case: str | None = None
    """Tracking case (1–4, I–IV or a scenario file); None: ``trajectory``."""
    trajectory: str = "joint_test"
    """Named joint-space trajectory when there is no case."""
    duration_s: float | None = None
    """Cut the run after this long [s]; None: the reference's end."""
    model: str = "nominal"
    """The controller's model: nominal, or a model file's absolute path (resolved when
    the campaign is read, so that a worker does not depend on what its working directory
    holds; the file's content is part of the identity)."""
    seed: int | None = None
    """Seed of every draw of the run; None: the case's (0 without a case)."""
    profile: str | None = None
    """The arm's and drives' non-idealities (:mod:`contract.profile`); None: the
    case's, or ideal."""
    layers: tuple[tuple[str, object], ...] = ()
    """Profile values replaced, as sorted (key, value) pairs."""
    payload_kg: float | None = None
    """Payload on the flange [kg]; None: the case's, or none."""
    jitter: str = "none"
    """The drives' Sync0 jitter model (``--jitter``)."""
    faults: tuple[str, ...] = ()
    """Timed faults (``--fault`` texts)."""
    rig: str = "inprocess"
    """One of :data:`RIGS`."""
    extra: tuple[tuple[str, object], ...] = ()
    """Labels of the grid that are not settings (e.g. ``loss_percent``), kept for tables."""

    def __post_init__(self) -> None:
        if self.rig not in RIGS:
            raise ConfigError(f"rig: expected one of {list(RIGS)}, got {self.rig!r}")
        if self.profile is not None and not (
            self.profile in PROFILE_NAMES or Path(self.profile).is_file()
        ):
            raise ConfigError(
                f"profile: expected one of {list(PROFILE_NAMES)} or a profile file, "
                f"got {self.profile!r}"
            )
        if self.seed is not None and (
            isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0
        ):
            raise ConfigError(f"seed: expected an integer ≥ 0, got {self.seed!r}")
        if self.payload_kg is not None and not 0.0 <= self.payload_kg <= 10.0:
            raise ConfigError(f"payload_kg: expected [0, 10] kg, got {self.payload_kg!r}")
        if self.duration_s is not None and not 0 < self.duration_s <= 86400:
            raise ConfigError(f"duration_s: expected (0, 86400] s, got {self.duration_s!r}")

    def as_json(self) -> dict:
        """Plain JSON: what is hashed, stored beside the result and tabulated."""
        values = asdict(self)
        values["layers"] = plain_table(self.layers)
        if not isinstance(self.gains, str):
            values["gains"] = plain_table(self.gains)
        values["extra"] = dict(self.extra)
        values["faults"] = list(self.faults)
        return values

    def run_id(self) -> str:
        """SHA-256 of the configuration and the project's version, 16 hex digits; the
        grid's labels (:attr:`extra`) are not part of it: the jitter sweep's zero and the
        loss sweep's zero are one run."""
        settings = {key: value for key, value in self.as_json().items() if key != "extra"}
        if self.model != "nominal":
            settings["model_sha256"] = _file_digest(self.model)
        if self.profile is not None and self.profile not in PROFILE_NAMES:
            settings["profile_sha256"] = _file_digest(self.profile)  # the file, not its name
        text = json.dumps({"version": __version__, **settings}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def describe(self) -> str:
        """One line for progress messages."""
        reference = f"case {self.case}" if self.case is not None else self.trajectory
        words = [self.law.upper(), reference]
        if not isinstance(self.gains, str) or self.gains != "default":
            words.append(f"gains {self.gains}" if isinstance(self.gains, str) else "own gains")
        words += [f"seed {self.seed}"] if self.seed is not None else []
        words += [self.profile] if self.profile is not None else []
        if self.payload_kg is not None:
            words.append(f"payload {self.payload_kg:g} kg")
        if self.jitter != "none":
            words.append(f"jitter {self.jitter}")
        words += [f"{key} {value}" for key, value in self.extra]
        return ", ".join(words)


@functools.lru_cache(maxsize=64)
def _file_digest(path: str) -> str:
    """SHA-256 of a file's bytes ("missing" for none: the run will say so when it runs)."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return "missing"


def frozen_pairs(table: dict) -> tuple[tuple[str, object], ...]:
    """A table (a law's gains, profile values) as a configuration holds it, hashable:
    sorted (key, value) pairs, lists as tuples."""
    return tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in table.items()))


def plain_table(pairs: tuple[tuple[str, object], ...]) -> dict:
    """The inverse of :func:`frozen_pairs`: a table, tuples as lists."""
    return {key: list(v) if isinstance(v, tuple) else v for key, v in pairs}


def frame_loss_faults(loss_percent: float) -> tuple[str, ...]:
    """Frame loss on every slave from t = 0 with this probability per cycle [%]."""
    if not 0.0 <= loss_percent <= 100.0:
        raise ConfigError(f"loss_percent: expected [0, 100], got {loss_percent!r}")
    if loss_percent == 0:
        return ()
    probability = loss_percent / 100.0
    return tuple(
        f"0 slave {slave} frame_loss probability={probability:g}"
        for slave in range(1, JOINT_COUNT + 1)
    )


DEFAULT_BURST_AT_S = 1.0
"""When a campaign's burst of lost frames starts, unless it says [s]."""


def frame_loss_burst_faults(burst_cycles: int, at_s: float) -> tuple[str, ...]:
    """A burst of ``burst_cycles`` lost frames on every slave from ``at_s`` [s] (one
    Ethernet frame carries every slave's data: a lost frame is lost to all)."""
    if isinstance(burst_cycles, bool) or not isinstance(burst_cycles, int) or burst_cycles < 0:
        raise ConfigError(f"burst_cycles: expected a whole number ≥ 0, got {burst_cycles!r}")
    if not 0.0 <= at_s <= 86400.0:
        raise ConfigError(f"burst_at_s: expected [0, 86400] s, got {at_s!r}")
    if burst_cycles == 0:
        return ()
    return tuple(
        f"{at_s:g} slave {slave} frame_loss burst_cycles={burst_cycles}"
        for slave in range(1, JOINT_COUNT + 1)
    )


def gaussian_jitter(std_us: float) -> str:
    """The ``--jitter`` model of a Gaussian Sync0 jitter of this standard deviation [µs]."""
    if not 0.0 <= std_us <= 5000.0:
        raise ConfigError(f"jitter_std_us: expected [0, 5000] µs, got {std_us!r}")
    return "none" if std_us == 0 else f"gaussian:std={std_us:g}us"
