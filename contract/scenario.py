"""Scenario cases of experiment 1 (method.md §7), read from TOML files.

A case says which curve the flange follows, how fast and how many times, and what
payload the true robot carries. Cases I–IV ship in ``contract/scenarios/case1.toml`` …
``case4.toml``; :func:`load_case` reads those by number or Roman numeral, or any
other file by path. Every key of a file is a field of :class:`Case`, and a file with
an unknown key, a missing key or a bad value is rejected with a message naming the
file, the key, what was expected and what came.

Kept light on purpose (no pinocchio, no PyBullet): the trajectory of a case is built
by :func:`controller.references.cartesian_trajectory.case_trajectory`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any

from contract.errors import ConfigError
from contract.following_error import window_from_values
from contract.profile import DEFAULT_PROFILE, IDEAL, PROFILE_NAMES, with_overrides
from contract.toml_file import read_toml

SCENARIO_DIRECTORY = Path(str(resources.files("contract") / "scenarios"))
"""Where the shipped case files live."""

CURVE_NAMES = ("figure_eight", "space_curve")
"""Curves a case may name (defined in :mod:`controller.references.cartesian_curve`)."""

ROMAN_NUMERALS = ("I", "II", "III", "IV")
"""Names of the shipped cases, in order: case ``n`` is ``ROMAN_NUMERALS[n - 1]``."""

GAIN_PRESET_NAMES = ("default", "paper", "stable")
"""Gain presets a case may name (:mod:`controller.laws.gains`)."""

MAX_PAYLOAD_KG = 10.0
"""Largest payload a case may put on the flange [kg] (the plant's bound)."""

MAX_PAYLOAD_OFFSET_M = 0.3
"""Largest payload offset from the flange per axis [m] (the plant's bound)."""

DEFAULT_PAYLOAD_OFFSET_M = (0.0, 0.0, 0.03)
"""The payload's centre of mass in the flange frame when none is given [m] (the plant's
and the cases' default)."""


@dataclass(frozen=True)
class Case:
    """One tracking case: curve, speed, loops and payload."""

    name: str
    """Short name in results, e.g. "I"."""
    curve: str
    """The Cartesian curve, one of :data:`CURVE_NAMES`."""
    payload_kg: float
    """Payload on the flange, carried by the true robot only [kg], in [0, 10]."""
    speed: float
    """Speed factor: the phase rate relative to one loop per ``loop_s`` (> 0); 3 gives
    three times the joint velocities of 1 at every point of the curve."""
    loops: int
    """Number of loops of the curve (integer ≥ 1)."""
    seed: int
    """Seed of every random draw of the run (the true robot's perturbation, jitter), ≥ 0."""
    loop_s: float = 10.0
    """Time of one loop at speed 1 [s] (> 0)."""
    ramp_s: float = 2.0
    """Rise and fall time of the phase rate [s] (> 0, at most loops · loop_s / speed)."""
    payload_offset_m: tuple[float, float, float] = DEFAULT_PAYLOAD_OFFSET_M
    """Payload centre of mass in the flange frame [m], each within ±0.3."""
    description: str = ""
    """One line for humans."""
    law: str | None = None
    """Control law to run when the command line names none: a built-in law's name
    (idc, ridc, dstc, nsc) or ``package.module:Class``; None: the command's default."""
    gains: str | None = None
    """Gain preset of a built-in law (default, paper, stable); None: the default."""
    observer_integration: str | None = None
    """How NSC's observer is integrated over a cycle (``euler``, ``euler:N``, ``rk4``,
    ``rk4:N``; :mod:`controller.laws.observer_integration` checks it); None: the gains'."""
    profile: str | None = None
    """The arm's and drives' non-idealities (:mod:`contract.profile`): ``ideal`` or
    ``realistic``; None: the command's (``--profile``, else ideal)."""
    layers: dict = field(default_factory=dict)
    """Some of the profile's values replaced (the file's ``[layers]`` table, keys of
    :class:`contract.profile.Profile`, e.g. ``brake_engage_s = 0.02``)."""
    faults: tuple = ()
    """Faults on the run's timeline (:class:`contract.fault_timeline.TimedFault`), from the
    file's ``[[faults]]`` tables."""
    following_error_window_deg: float | tuple[float, ...] | str | None = None
    """The master's following-error window (:mod:`contract.following_error`): one width
    [deg], one per joint, or ``"off"``; None: the default."""
    following_error_time_ms: float | None = None
    """Its time-out [ms]; None: the default."""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError(f"name: expected a non-empty string, got {self.name!r}")
        if self.curve not in CURVE_NAMES:
            raise ConfigError(f"curve: expected one of {list(CURVE_NAMES)}, got {self.curve!r}")
        _check_number("payload_kg", self.payload_kg, 0.0, MAX_PAYLOAD_KG, "kg")
        _check_positive("speed", self.speed, "")
        if isinstance(self.loops, bool) or not isinstance(self.loops, int) or self.loops < 1:
            raise ConfigError(f"loops: expected an integer ≥ 1, got {self.loops!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"seed: expected an integer ≥ 0, got {self.seed!r}")
        _check_positive("loop_s", self.loop_s, "s")
        _check_positive("ramp_s", self.ramp_s, "s")
        if self.loops_time_s < self.ramp_s:
            raise ConfigError(
                f"ramp_s: expected at most loops · loop_s / speed = {self.loops_time_s:g} s "
                f"(the phase rate must reach its cruise value), got {self.ramp_s!r} s"
            )
        offset = self.payload_offset_m
        if (
            not isinstance(offset, tuple)
            or len(offset) != 3
            or not all(_is_number(v) and abs(v) <= MAX_PAYLOAD_OFFSET_M for v in offset)
        ):
            raise ConfigError(
                f"payload_offset_m: expected 3 numbers within ±{MAX_PAYLOAD_OFFSET_M} m, "
                f"got {offset!r}"
            )
        if not isinstance(self.description, str):
            raise ConfigError(f"description: expected a string, got {self.description!r}")
        if self.law is not None and (not isinstance(self.law, str) or not self.law.strip()):
            raise ConfigError(
                f"law: expected a law's name or 'package.module:Class', got {self.law!r}"
            )
        if self.profile is not None and not (
            self.profile in PROFILE_NAMES or Path(self.profile).is_file()
        ):
            raise ConfigError(
                f"profile: expected one of {list(PROFILE_NAMES)} or a profile file, "
                f"got {self.profile!r}"
            )
        with_overrides(IDEAL, self.layers)  # names and types; ranges when built
        window_from_values(
            self.following_error_window_deg,
            self.following_error_time_ms,
            "following_error_window_deg / following_error_time_ms",
        )
        if self.gains is not None and self.gains not in GAIN_PRESET_NAMES:
            raise ConfigError(
                f"gains: expected one of {list(GAIN_PRESET_NAMES)}, got {self.gains!r}"
            )
        if self.observer_integration is not None and not (
            isinstance(self.observer_integration, str) and self.observer_integration.strip()
        ):
            raise ConfigError(
                "observer_integration: expected a scheme such as 'rk4', got "
                f"{self.observer_integration!r}"
            )

    @property
    def loops_time_s(self) -> float:
        """loops · loop_s / speed [s]: the loops at full speed throughout; the ramp-in and
        ramp-out together add ``ramp_s``."""
        return self.loops * self.loop_s / self.speed

    @property
    def duration_s(self) -> float:
        """Total length of the reference, ramps included [s]."""
        return self.loops_time_s + self.ramp_s


@dataclass(frozen=True)
class RunSettings:
    """What a run's rig is given: a case's values where nothing else is said."""

    seed: int
    """Seed of every draw of the run."""
    payload_kg: float
    """Payload on the flange [kg]."""
    payload_offset_m: tuple[float, float, float]
    """Its centre of mass in the flange frame [m]."""
    profile: str
    """The arm's and drives' profile (:mod:`contract.profile`)."""
    layers: dict
    """Profile values replaced: the case's ``[layers]``, then the given ones."""


def run_settings(
    case: Case | None,
    seed: int | None = None,
    payload_kg: float | None = None,
    profile: str | None = None,
    layers: dict | None = None,
) -> RunSettings:
    """The one rule for what a case decides: a given seed or payload replaces the case's
    (a payload sweep over a case is a question campaigns ask); a given profile must agree
    with a case that names one (the case is about that arm); given layers go on top of
    the case's. Without a case: seed 0, no payload, the default profile."""
    offset = DEFAULT_PAYLOAD_OFFSET_M
    case_layers: dict = {}
    if case is not None:
        seed = case.seed if seed is None else seed
        if payload_kg is None:
            payload_kg = case.payload_kg
        offset = case.payload_offset_m
        if case.profile is not None:
            if profile is not None and profile != case.profile:
                raise ConfigError(
                    f"case {case.name} sets the profile to {case.profile}; "
                    f"--profile {profile} contradicts it"
                )
            profile = case.profile
        case_layers = case.layers
    payload_kg = 0.0 if payload_kg is None else float(payload_kg)
    _check_number("payload_kg", payload_kg, 0.0, MAX_PAYLOAD_KG, "kg")
    return RunSettings(
        seed=0 if seed is None else seed,
        payload_kg=payload_kg,
        payload_offset_m=offset,
        profile=DEFAULT_PROFILE if profile is None else profile,
        layers={**case_layers, **(layers or {})},
    )


def _is_number(value: object) -> bool:
    return (
        isinstance(value, (int, float))
        and not isinstance(value, bool)
        and math.isfinite(float(value))
    )


def _check_number(key: str, value: object, low: float, high: float, unit: str) -> None:
    if not _is_number(value) or not low <= float(value) <= high:
        raise ConfigError(f"{key}: expected a number in [{low:g}, {high:g}] {unit}, got {value!r}")


def _check_positive(key: str, value: object, unit: str) -> None:
    if not _is_number(value) or float(value) <= 0:
        suffix = f" {unit}" if unit else ""
        raise ConfigError(f"{key}: expected a number > 0{suffix}, got {value!r}")


_FIELDS = {field.name: field for field in fields(Case)}
_REQUIRED = ("curve", "payload_kg", "speed", "loops", "seed")


def case_path(spec: str | int | Path) -> Path:
    """The file of a case: 1–4 or "I".."IV" name a shipped case, anything else is a path."""
    if isinstance(spec, bool):
        raise ConfigError(f"case: expected 1–4, 'I'–'IV' or a TOML file, got {spec!r}")
    if isinstance(spec, int):
        if not 1 <= spec <= len(ROMAN_NUMERALS):
            raise ConfigError(
                f"case: expected 1–{len(ROMAN_NUMERALS)}, 'I'–'IV' or a TOML file, got {spec}"
            )
        return SCENARIO_DIRECTORY / f"case{spec}.toml"
    if isinstance(spec, str):
        text = spec.strip()
        if text.upper() in ROMAN_NUMERALS:
            return case_path(ROMAN_NUMERALS.index(text.upper()) + 1)
        if text.isdigit():
            return case_path(int(text))
        return Path(text)
    return Path(spec)


def load_case(spec: str | int | Path) -> Case:
    """Read a case: 1–4 or "I".."IV" (the shipped Cases I–IV) or the path of a TOML file.

    Raises :class:`~contract.errors.ConfigError` naming the file and the key when the file
    is missing, is not TOML, has an unknown or missing key or a bad value.
    """
    path = case_path(spec)
    table = read_toml(
        path, "no such scenario file (expected 1–4, 'I'–'IV' or an existing TOML file)"
    )
    return case_from_table(table, source=str(path), default_name=path.stem)


def case_from_table(table: dict[str, Any], source: str, default_name: str) -> Case:
    """A case from a parsed TOML table; ``source`` names the file in messages."""
    unknown = sorted(set(table) - set(_FIELDS))
    if unknown:
        raise ConfigError(
            f"{source}: unknown key {unknown[0]!r} (expected keys: {', '.join(_FIELDS)})"
        )
    missing = [key for key in _REQUIRED if key not in table]
    if missing:
        raise ConfigError(
            f"{source}: missing key {missing[0]!r} (required: {', '.join(_REQUIRED)})"
        )
    values = dict(table)
    values.setdefault("name", default_name)
    profile = values.get("profile")
    if isinstance(profile, str) and profile not in PROFILE_NAMES and source.endswith(".toml"):
        # A profile file next to the case: named relative to the case's file.
        values["profile"] = str((Path(source).parent / profile).resolve())
    if "payload_offset_m" in values:
        offset = values["payload_offset_m"]
        if not isinstance(offset, list):
            raise ConfigError(
                f"{source}: payload_offset_m: expected an array of 3 numbers [m], got {offset!r}"
            )
        values["payload_offset_m"] = tuple(
            float(value) if _is_number(value) else value for value in offset
        )
    if "faults" in values:
        from contract.fault_timeline import timed_fault_from_table

        entries = values["faults"]
        if not isinstance(entries, list):
            raise ConfigError(f"{source}: faults: expected [[faults]] tables, got {entries!r}")
        values["faults"] = tuple(timed_fault_from_table(entry, source) for entry in entries)
    if isinstance(values.get("following_error_window_deg"), list):
        values["following_error_window_deg"] = tuple(values["following_error_window_deg"])
    # TOML writes 10 for 10.0: accept integers where a number is meant.
    for key in ("payload_kg", "speed", "loop_s", "ramp_s"):
        if key in values and _is_number(values[key]):
            values[key] = float(values[key])
    try:
        return Case(**values)
    except ConfigError as error:
        raise ConfigError(f"{source}: {error}") from None
