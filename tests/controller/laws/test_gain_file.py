"""Gain files: what hil tune writes and --gains FILE takes."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from contract.errors import ConfigError
from controller.experiments.spec import ExperimentSpec, prepare
from controller.laws.gain_file import gain_file_text, read_gain_file, write_gain_file
from controller.laws.gains import NSC_STABLE, RIDC_PAPER
from controller.laws.registry import load_law


def test_a_gain_file_reads_back_what_was_written(tmp_path: Path) -> None:
    gains = replace(NSC_STABLE, ell=12.5, k1=(6.0, 6.0, 6.0, 30.0, 30.0, 24.0))
    path = tmp_path / "nsc.toml"
    write_gain_file(path, "nsc", gains, ["found by a test", ""])
    assert path.read_text().startswith('# found by a test\n#\nlaw = "nsc"\n')
    assert read_gain_file(path) == ("nsc", gains)


def test_a_law_takes_its_gains_from_a_file(tmp_path: Path) -> None:
    path = tmp_path / "ridc.toml"
    gains = replace(RIDC_PAPER, ld=(50.0,) * 6)
    write_gain_file(path, "ridc", gains)
    law = load_law("ridc", str(path))
    assert law.gains == gains and law.describe()["preset"] == "custom"
    prepared = prepare(ExperimentSpec(law="ridc", gains=str(path), duration_s=0.1), 1e-3)
    assert prepared.law.gains == gains
    with pytest.raises(ConfigError, match="holds ridc's gains; the law is idc"):
        load_law("idc", str(path))
    with pytest.raises(ConfigError, match=r"a gain file .* is for the built-in laws"):
        load_law("my_law:GravityPd", str(path))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('law = "nsc"\n[gains]\nkp = [1, 1, 1, 1, 1, 1]\n', "expected exactly"),
        (
            'law = "ridc"\n[gains]\nkp = [1, 1, 1]\nkd = [1, 1, 1, 1, 1, 1]\n'
            "ld = [1, 1, 1, 1, 1, 1]\n",
            "expected 6 finite values",
        ),
        ('law = "pid"\n[gains]\n', "law: expected one of"),
        ('law = "idc"\ncolour = 1\n', "unknown key 'colour'"),
        ("law = \n", "not valid TOML"),
    ],
)
def test_a_bad_gain_file_is_refused_with_the_reason(tmp_path: Path, text, message) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        read_gain_file(path)


def test_a_gains_name_that_is_neither_a_preset_nor_a_file_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"gains must be one of .* or a gain file"):
        ExperimentSpec(gains=str(tmp_path / "missing.toml"))
    with pytest.raises(ConfigError, match="no such file"):
        read_gain_file(tmp_path / "missing.toml")


def test_the_text_names_every_field() -> None:
    text = gain_file_text("ridc", RIDC_PAPER)
    assert "kp = [1000.0, 1000.0, 1000.0, 10000.0, 10000.0, 10000.0]" in text
    assert "ld = [35.0, 35.0, 35.0, 35.0, 35.0, 35.0]" in text


def test_a_gain_file_may_name_the_observer_s_integration(tmp_path) -> None:
    from dataclasses import replace

    from controller.laws.gain_file import read_gain_file, write_gain_file
    from controller.laws.gains import NSC_STABLE

    path = tmp_path / "nsc.toml"
    write_gain_file(path, "nsc", replace(NSC_STABLE, observer_integration="rk4"))
    assert 'observer_integration = "rk4"' in path.read_text()
    law, gains = read_gain_file(path)
    assert (law, gains.observer_integration) == ("nsc", "rk4")
    # Left out, it is Euler; the written file then does not name it.
    write_gain_file(path, "nsc", NSC_STABLE)
    assert "observer_integration" not in path.read_text()
    assert read_gain_file(path)[1] == NSC_STABLE
    path.write_text(path.read_text() + 'observer_integration = "rk5"\n')
    with pytest.raises(ConfigError, match=r"nsc.toml: observer integration: expected one of"):
        read_gain_file(path)
