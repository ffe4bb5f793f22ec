"""Profile files: an arm of the user's own, described as a TOML file.

.. code-block:: toml

    # Where the numbers came from, as comments.
    name = "my-arm"              # what results call it (default: the file's name)
    base = "realistic"           # the profile it starts from (default: ideal)
    description = "…"            # one line for humans (optional)

    [values]                     # any value of contract/profile.py's Profile
    joint_damping_nm_s_rad = [4.1, 8.1, 2.3, 0.42, 0.29, 0.0]
    gear_hysteresis_loss_rad = [2.9e-4, 2.9e-4, 2.9e-4, 2.9e-4, 2.9e-4, 0.0]

    [uncertain]                  # what hil calibrate may change, within what it may
    # A per-joint value moves by one factor (the joints keep their ratios and zeros) ...
    joint_damping_nm_s_rad = { factor_low = 0.5, factor_high = 2.0, source = "2–4 % modal damping" }
    # ... a single value within its own bounds.
    torque_ripple_fraction = { low = 0.0, high = 0.04, source = "a few % of rated torque" }

Wherever a profile's name is taken (``--profile``, a scenario's ``profile``, a
campaign's), a path to such a file is taken too: anything that is not one of
:data:`~contract.profile.PROFILE_NAMES` is read as one. The values are checked for their
kind here and for their ranges by the layers that take them, which ``hil`` builds
before any process starts, so a bad file is refused with its key and the reason first.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, fields, replace
from pathlib import Path

from contract.errors import ConfigError
from contract.profile import PROFILE_NAMES, Profile, profile_named, with_overrides
from contract.toml_file import read_toml

KEYS = ("name", "base", "description", "values", "uncertain")
"""The keys a profile file may have."""


@dataclass(frozen=True)
class UncertainValue:
    """A profile value that calibration may change, and within what."""

    key: str
    """The :class:`~contract.profile.Profile` field."""
    low: float
    """Its lowest value, or the lowest factor on a per-joint value."""
    high: float
    """Its highest value, or factor."""
    per_joint: bool
    """True: ``low`` and ``high`` are factors on the profile's six values."""
    source: str
    """Where the bounds come from (the report prints it)."""
    log: bool = False
    """Searched on a log scale."""

    def value(self, profile: Profile, number: float):
        """What the field becomes for ``number`` (a factor or the value itself)."""
        if self.per_joint:
            return [float(v) * number for v in getattr(profile, self.key)]
        return number


@dataclass(frozen=True)
class ProfileFile:
    """A profile file, read."""

    profile: Profile
    """The profile it describes."""
    uncertain: tuple[UncertainValue, ...]
    """Its values that calibration may change."""
    path: Path
    """Where it was read from."""
    base: str = "ideal"
    """The profile it starts from."""
    values: dict | None = None
    """Its ``[values]`` table as written."""
    description: str = ""
    """Its one line for humans."""
    uncertain_table: dict | None = None
    """Its ``[uncertain]`` table as written."""


def read_profile_file(path: Path | str) -> Profile:
    """The profile a file describes (ConfigError naming the file, the key and why)."""
    return read_profile_file_with_uncertain(path).profile


def read_profile_file_with_uncertain(path: Path | str) -> ProfileFile:
    """The profile a file describes and its uncertain values (ConfigError naming the
    file, the key and why)."""
    path = Path(path)
    table = read_toml(
        path, f"no such file (profile: expected one of {list(PROFILE_NAMES)} or a profile file)"
    )
    unknown = sorted(set(table) - set(KEYS))
    if unknown:
        raise ConfigError(f"{path}: unknown key {unknown[0]!r} (expected keys: {', '.join(KEYS)})")
    name = table.get("name", path.stem)
    if not isinstance(name, str) or not name.strip():
        raise ConfigError(f"{path}: name: expected a non-empty string, got {name!r}")
    shipped = path.resolve().parent == (Path(__file__).parent / "profiles").resolve()
    if name in PROFILE_NAMES and not shipped:
        raise ConfigError(
            f"{path}: name: {name!r} is a profile of the rig's own ({list(PROFILE_NAMES)}); "
            "call yours otherwise"
        )
    base = table.get("base", "ideal")
    if base not in PROFILE_NAMES or base == name:
        raise ConfigError(
            f"{path}: base: expected one of {[n for n in PROFILE_NAMES if n != name]}, got {base!r}"
        )
    description = table.get("description", "")
    if not isinstance(description, str):
        raise ConfigError(f"{path}: description: expected a string, got {description!r}")
    values = table.get("values", {})
    try:
        profile = with_overrides(profile_named(base), values)
    except ConfigError as error:
        raise ConfigError(f"{path}: {str(error).replace('layers: ', 'values: ', 1)}") from None
    profile = replace(profile, name=name)
    uncertain_table = table.get("uncertain", {})
    return ProfileFile(
        profile,
        _uncertain(path, uncertain_table, profile),
        path,
        base,
        dict(values),
        description,
        dict(uncertain_table) if isinstance(uncertain_table, dict) else {},
    )


def profile_file_text(file: ProfileFile, values: dict, comments=()) -> str:
    """A profile file like ``file`` with ``values`` in its ``[values]`` (on top of its
    own) and its ``[uncertain]`` table, ``comments`` as ``#`` lines first."""
    lines = [f"# {line}" if line else "#" for line in comments]
    lines += [f"name = {_toml(file.profile.name)}", f"base = {_toml(file.base)}"]
    if file.description:
        lines.append(f"description = {_toml(file.description)}")
    lines += ["", "[values]"]
    for key, value in {**(file.values or {}), **values}.items():
        lines.append(f"{key} = {_toml(value)}")
    if file.uncertain_table:
        lines += ["", "[uncertain]"]
        for key, bounds in file.uncertain_table.items():
            inner = ", ".join(f"{name} = {_toml(value)}" for name, value in bounds.items())
            lines.append(f"{key} = {{ {inner} }}")
    return "\n".join(lines) + "\n"


def _toml(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    raise ConfigError(f"profile file: cannot write {value!r} in TOML")


def _uncertain(path: Path, table: object, profile: Profile) -> tuple[UncertainValue, ...]:
    if not isinstance(table, dict):
        raise ConfigError(f"{path}: uncertain: expected a table of profile values, got {table!r}")
    known = {f.name for f in fields(Profile)} - {"name"}
    found = []
    for key, bounds in table.items():
        where = f"{path}: uncertain.{key}"
        if key not in known:
            raise ConfigError(f"{where}: not a profile value; expected one of {sorted(known)}")
        per_joint = isinstance(getattr(profile, key), tuple)
        names = ("factor_low", "factor_high") if per_joint else ("low", "high")
        if not isinstance(bounds, dict):
            raise ConfigError(f"{where}: expected {{ {names[0]} = …, {names[1]} = …, source = … }}")
        extra = sorted(set(bounds) - {*names, "source", "log"})
        if extra:
            raise ConfigError(
                f"{where}: unknown key {extra[0]!r} (expected {', '.join(names)}, source, log)"
            )
        low, high = bounds.get(names[0]), bounds.get(names[1])
        if not all(_is_number(v) for v in (low, high)) or not low < high:
            raise ConfigError(
                f"{where}: expected numbers {names[0]} < {names[1]}, got {low!r}, {high!r}"
            )
        if per_joint and low < 0:
            raise ConfigError(f"{where}: factor_low must be ≥ 0, got {low}")
        source = bounds.get("source")
        if not isinstance(source, str) or not source.strip():
            raise ConfigError(f"{where}: source: say where the bounds come from")
        log = bounds.get("log", False)
        if not isinstance(log, bool) or (log and low <= 0):
            raise ConfigError(f"{where}: log: expected true or false, and bounds > 0 with true")
        uncertain = UncertainValue(key, float(low), float(high), per_joint, source, log)
        for number in (low, high):  # both ends must make a profile the layers accept
            with_overrides(profile, {key: uncertain.value(profile, float(number))})
        found.append(uncertain)
    return tuple(found)


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def load_profile(spec: str) -> Profile:
    """The profile ``spec`` names: one of :data:`~contract.profile.PROFILE_NAMES`, else a
    profile file's path."""
    if not isinstance(spec, str) or not spec:
        raise ConfigError(f"profile: expected a name or a profile file, got {spec!r}")
    if spec in PROFILE_NAMES:
        return profile_named(spec)
    return read_profile_file(spec)


def is_profile_file(spec: str) -> bool:
    """Whether ``spec`` is a path rather than one of the rig's own profile names."""
    return spec not in PROFILE_NAMES
