"""Profile files: an arm of the user's own, described as a TOML file.

.. code-block:: toml

    # Where the numbers came from, as comments.
    name = "my-arm"              # what results call it (default: the file's name)
    base = "realistic"           # the profile it starts from (default: ideal)
    description = "…"            # one line for humans (optional)

    [values]                     # any value of contract/profile.py's Profile
    joint_damping_nm_s_rad = [4.1, 8.1, 2.3, 0.42, 0.29, 0.0]
    gear_hysteresis_loss_rad = [2.9e-4, 2.9e-4, 2.9e-4, 2.9e-4, 2.9e-4, 0.0]

Wherever a profile's name is taken (``--profile``, a scenario's ``profile``, a
campaign's), a path to such a file is taken too: anything that is not one of
:data:`~contract.profile.PROFILE_NAMES` is read as one. The values are checked for their
kind here and for their ranges by the layers that take them, which ``hil`` builds
before any process starts, so a bad file is refused with its key and the reason first.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from contract.errors import ConfigError
from contract.profile import PROFILE_NAMES, Profile, profile_named, with_overrides
from contract.toml_file import read_toml

KEYS = ("name", "base", "description", "values")
"""The keys a profile file may have."""


def read_profile_file(path: Path | str) -> Profile:
    """The profile a file describes (ConfigError naming the file, the key and why)."""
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
    return replace(profile, name=name)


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
