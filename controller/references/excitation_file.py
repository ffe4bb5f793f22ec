"""An excitation trajectory as a file, so the master runs exactly what was designed.

``hil identify`` designs the excitation (an optimisation of a minute) once and hands it
to the master process as JSON: ``{"format": "xb4-hil excitation", "version": 1,
"rest_position_rad": [6], "base_frequency_hz": f, "sine_coefficients_rad_s": [6][L],
"cosine_coefficients_rad_s": [6][L], "periods": P, "name": "…"}`` (the fields of
:class:`controller.references.fourier_excitation.FourierExcitation`). Floats are written
with Python's shortest round-trip representation, so the master's trajectory is
bit-identical.
"""

from __future__ import annotations

import json
from pathlib import Path

from contract.errors import ConfigError
from contract.json_file import read_json
from controller.references.fourier_excitation import FourierExcitation

FORMAT = "xb4-hil excitation"
"""Value of the file's ``format`` key."""

VERSION = 1
"""Version of this layout."""

_FIELDS = (
    "rest_position_rad",
    "base_frequency_hz",
    "sine_coefficients_rad_s",
    "cosine_coefficients_rad_s",
    "periods",
    "name",
)


def save_excitation(path: Path, excitation: FourierExcitation) -> None:
    """Write ``excitation`` to ``path``."""
    document = {"format": FORMAT, "version": VERSION}
    for name in _FIELDS:
        document[name] = getattr(excitation, name)
    Path(path).write_text(json.dumps(document, indent=1) + "\n")


def load_excitation(path: Path) -> FourierExcitation:
    """Read an excitation file; a wrong format, version or field is a ConfigError."""
    path = Path(path)
    document = read_json(path, "no such excitation file")
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise ConfigError(f"{path}: expected format {FORMAT!r}, got {document.get('format')!r}")
    if document.get("version") != VERSION:
        raise ConfigError(f"{path}: expected version {VERSION}, got {document.get('version')!r}")
    unknown = sorted(set(document) - {"format", "version", *_FIELDS})
    missing = [name for name in _FIELDS if name not in document]
    if unknown or missing:
        raise ConfigError(f"{path}: unknown keys {unknown}, missing keys {missing}")
    try:
        return FourierExcitation(
            rest_position_rad=tuple(document["rest_position_rad"]),
            base_frequency_hz=document["base_frequency_hz"],
            sine_coefficients_rad_s=tuple(map(tuple, document["sine_coefficients_rad_s"])),
            cosine_coefficients_rad_s=tuple(map(tuple, document["cosine_coefficients_rad_s"])),
            periods=document["periods"],
            name=document["name"],
        )
    except (TypeError, ValueError) as error:
        raise ConfigError(f"{path}: bad excitation: {error}") from None
