"""Reading the project's JSON files (a run's result and experiment, excitation files)
with one set of errors, as :mod:`contract.toml_file` reads the TOML ones."""

from __future__ import annotations

import json
from pathlib import Path

from contract.errors import ConfigError


def read_json(path: Path | str, missing: str) -> object:
    """The content of the JSON file ``path``; ConfigError ``"{path}: {missing}"`` when it
    is not there, the parser's reason when it is not JSON, the system's when it cannot be
    read."""
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: {missing}") from None
    except ValueError as error:  # a JSONDecodeError or a UnicodeDecodeError
        raise ConfigError(f"{path}: not JSON: {error}") from None
    except OSError as error:
        raise ConfigError(f"{path}: cannot read it ({error.strerror})") from None
