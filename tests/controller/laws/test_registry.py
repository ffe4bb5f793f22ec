"""Loading laws by name and by module path, with clear errors."""

import sys
from pathlib import Path

import pytest

from contract.errors import ConfigError
from controller.laws.registry import load_law

EXAMPLES = Path(__file__).resolve().parents[3] / "examples"
FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"


@pytest.fixture
def outside_path(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES))
    monkeypatch.syspath_prepend(str(FIXTURES))
    yield
    for name in ("my_law", "broken_laws"):
        sys.modules.pop(name, None)


@pytest.mark.parametrize("name", ["idc", "ridc", "dstc", "nsc"])
def test_every_builtin_law_loads_by_name_with_its_preset(name):
    law = load_law(name, "paper")
    assert law.name == name


def test_a_law_from_outside_the_project_loads_by_module_path(outside_path):
    law = load_law("my_law:GravityPd")
    assert law.name == "gravity_pd"


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("lqr", "must be one of"),
        ("no_such_module_here:Law", "cannot import"),
        ("my_law:Missing", "has no 'Missing'"),
        ("my_law:", "must look like"),
        ("broken_laws:NeedsArguments", "no arguments"),
        ("broken_laws:NoCompute", "compute"),
    ],
)
def test_a_bad_law_spec_says_what_is_wrong(outside_path, spec, message):
    with pytest.raises(ConfigError, match=message):
        load_law(spec)


def test_an_unknown_preset_is_refused():
    with pytest.raises(ConfigError, match="preset"):
        load_law("idc", "fast")


def test_only_nsc_takes_an_observer_integration() -> None:
    from controller.laws.registry import load_law

    assert load_law("nsc", "paper", "rk4").gains.observer_integration == "rk4"
    assert load_law("nsc", "paper", "rk4").preset == "paper"
    assert load_law("nsc").gains.observer_integration == "euler"
    with pytest.raises(ConfigError, match="an observer integration is NSC's choice"):
        load_law("ridc", "default", "rk4")
    with pytest.raises(ConfigError, match="expected one of"):
        load_law("nsc", "default", "trapezoid")
