"""Control laws by name: the four of the paper, or yours by module path.

``--law nsc`` picks a built-in law; ``--law mypkg.mymodule:MyLaw`` imports
``mypkg.mymodule`` (from the Python path, so a law can live outside this project) and
builds ``MyLaw()``, which must satisfy :class:`controller.laws.law.ControlLaw`.
"""

from __future__ import annotations

import importlib

from contract.errors import ConfigError
from contract.scenario import GAIN_PRESET_NAMES
from controller.laws.law import ControlLaw

GAIN_PRESETS = GAIN_PRESET_NAMES
"""Gain presets of the built-in laws (see :mod:`controller.laws.gains`); a gain file's
path is taken wherever these are."""


def builtin_laws() -> dict[str, type]:
    """The paper's laws by name."""
    from controller.laws import LAWS

    return dict(LAWS)


def is_module_path(spec: str) -> bool:
    """True for ``package.module:Class``, false for a built-in law's name."""
    return ":" in spec


def load_law(
    spec: str, preset: str = "default", observer_integration: str | None = None
) -> ControlLaw:
    """A fresh law from a built-in name or ``module:Class``; ``preset`` is a gain
    preset's name or a gain file's path (:mod:`controller.laws.gain_file`), built-in
    laws only; ``observer_integration`` replaces the scheme NSC's gains name (the one
    law with an observer whose integration matters: RIDC's and DSTC's first-order
    disturbance observer is exact enough in one Euler step for Ld·T ≪ 1)."""
    from controller.laws.gain_file import is_gain_file, read_gain_file

    gain_file = is_gain_file(preset)
    if observer_integration is not None and spec != "nsc":
        raise ConfigError(
            f"law {spec!r}: an observer integration is NSC's choice (its non-smooth "
            f"observer); got {observer_integration!r}"
        )
    if not is_module_path(spec):
        laws = builtin_laws()
        if spec not in laws:
            raise ConfigError(
                f"law must be one of {sorted(laws)} or 'package.module:Class', got {spec!r}"
            )
        extra = (
            {} if observer_integration is None else {"observer_integration": observer_integration}
        )
        if not gain_file:
            return laws[spec](preset=preset, **extra)
        law_name, gains = read_gain_file(preset)
        if law_name != spec:
            raise ConfigError(f"gain file {preset} holds {law_name}'s gains; the law is {spec}")
        return laws[spec](gains=gains, **extra)
    if gain_file:
        raise ConfigError(
            f"law {spec!r}: a gain file ({preset}) is for the built-in laws; yours takes "
            "its gains from its own module"
        )
    module_name, _, class_name = spec.partition(":")
    if not module_name or not class_name.isidentifier():
        raise ConfigError(f"law path must look like 'package.module:Class', got {spec!r}")
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise ConfigError(f"law {spec!r}: cannot import {module_name!r}: {error}") from error
    factory = getattr(module, class_name, None)
    if factory is None:
        raise ConfigError(f"law {spec!r}: module {module_name!r} has no {class_name!r}")
    try:
        law = factory()
    except TypeError as error:
        raise ConfigError(
            f"law {spec!r}: the class must be constructible with no arguments: {error}"
        ) from error
    missing = [name for name in ("name", "reset", "compute") if not hasattr(law, name)] + [
        name for name in ("reset", "compute") if not callable(getattr(law, name, None))
    ]
    if missing or not isinstance(getattr(law, "name", None), str):
        raise ConfigError(
            f"law {spec!r} must have a str 'name' and methods 'reset' and 'compute' "
            "(controller.laws.law.ControlLaw); missing or wrong: "
            f"{sorted(set(missing)) or ['name']}"
        )
    return law
