"""Reading the project's TOML files (cases, campaigns, gain files, deployments) with one
set of errors: a missing file says what was expected instead, a broken one where."""

from __future__ import annotations

from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from contract.errors import ConfigError


def read_toml(path: Path | str, missing: str) -> dict:
    """The tables of the TOML file ``path``; ConfigError ``"{path}: {missing}"`` when it is
    not there, naming the line when it is not TOML, the reason when it cannot be read."""
    path = Path(path)
    try:
        with path.open("rb") as stream:
            return tomllib.load(stream)
    except FileNotFoundError:
        raise ConfigError(f"{path}: {missing}") from None
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"{path}: not valid TOML: {error}") from None
    except OSError as error:
        raise ConfigError(f"{path}: cannot read it ({error.strerror})") from None
