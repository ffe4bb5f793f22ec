"""A gain preset file (TOML): one law's gains, as ``hil tune`` writes them and
``hil run --gains FILE`` takes them.

.. code-block:: toml

    # Comments say where the gains came from (hil tune writes its study and score).
    law = "nsc"

    [gains]                     # every field of the law's gains (controller.laws.gains)
    l1 = [10.0, 10.0, 8.0, 8.0, 8.0, 8.0]
    l2 = [50.0, 50.0, 40.0, 40.0, 40.0, 40.0]
    l3 = [300.0, 300.0, 200.0, 200.0, 200.0, 200.0]
    ell = 10.0
    sigma = -0.1
    k1 = [5.0, 5.0, 5.0, 25.0, 25.0, 20.0]
    k2 = [1.0, 1.0, 1.0, 15.0, 15.0, 15.0]
    observer_integration = "rk4"   # optional: euler (default), euler:N, rk4, rk4:N

Wherever a gain preset's name is taken (``--gains``, a campaign's ``gains``), a path to
such a file is taken too: anything that is not a preset's name is read as one.
"""

from __future__ import annotations

import json
from dataclasses import MISSING, fields
from pathlib import Path

from contract.errors import ConfigError
from contract.toml_file import read_toml
from controller.laws.gains import PRESETS, DstcGains, Gains, IdcGains, NscGains, RidcGains

GAINS_TYPES: dict[str, type] = {
    "idc": IdcGains,
    "ridc": RidcGains,
    "dstc": DstcGains,
    "nsc": NscGains,
}
"""The gains dataclass of each built-in law."""


def is_gain_file(gains: str) -> bool:
    """True when ``gains`` names a file rather than a preset (default, paper, stable)."""
    return gains not in PRESETS


def gains_from_table(law: str, table: object, source: str) -> Gains:
    """``law``'s gains from a table of its fields (ConfigError naming ``source``)."""
    if law not in GAINS_TYPES:
        raise ConfigError(f"{source}: law: expected one of {sorted(GAINS_TYPES)}, got {law!r}")
    gains_type = GAINS_TYPES[law]
    expected = [field.name for field in fields(gains_type)]
    # A field with a default (NSC's observer_integration) may be left out.
    required = [field.name for field in fields(gains_type) if field.default is MISSING]
    if not isinstance(table, dict):
        raise ConfigError(f"{source}: gains: expected a table of {expected}, got {table!r}")
    unknown = sorted(set(table) - set(expected))
    missing = [name for name in required if name not in table]
    optional = [name for name in expected if name not in required]
    if unknown or missing:
        raise ConfigError(
            f"{source}: gains of {law}: expected exactly {required}"
            + (f", and optionally {optional}" if optional else "")
            + (f"; unknown {unknown}" if unknown else "")
            + (f"; missing {missing}" if missing else "")
        )
    try:
        return gains_type(**table)
    except ConfigError as error:
        raise ConfigError(f"{source}: {error}") from None


def read_gain_file(path: str | Path) -> tuple[str, Gains]:
    """The law a gain file is for and its gains (ConfigError saying what is wrong)."""
    table = read_toml(
        path, f"no such file (gains: expected a preset among {list(PRESETS)} or a gain file)"
    )
    unknown = sorted(set(table) - {"law", "gains"})
    if unknown:
        raise ConfigError(f"{path}: unknown key {unknown[0]!r} (expected law and [gains])")
    law = table.get("law")
    return law, gains_from_table(law, table.get("gains"), str(path))


def gain_file_text(law: str, gains: Gains, comments: list[str] = ()) -> str:
    """The file's text: ``comments`` as ``#`` lines, the law, then every field."""
    lines = [f"# {line}" if line else "#" for line in comments]
    lines += [f'law = "{law}"', "", "[gains]"]
    for name, value in gains.as_dict().items():
        if isinstance(value, list):
            text = f"[{', '.join(repr(float(v)) for v in value)}]"
        elif isinstance(value, str):
            text = json.dumps(value)  # a TOML basic string
        else:
            text = repr(value)
        lines.append(f"{name} = {text}")
    return "\n".join(lines) + "\n"


def write_gain_file(path: Path, law: str, gains: Gains, comments: list[str] = ()) -> None:
    """Write ``gains`` of ``law`` to ``path`` (:func:`gain_file_text`)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(gain_file_text(law, gains, comments))
