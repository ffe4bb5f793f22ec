"""Scenario files: the shipped cases load, bad files say what is wrong and where."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from contract.errors import ConfigError
from contract.scenario import (
    DEFAULT_PAYLOAD_OFFSET_M,
    ROMAN_NUMERALS,
    SCENARIO_DIRECTORY,
    Case,
    RunSettings,
    load_case,
    run_settings,
)

GOOD = """\
name = "mine"
curve = "space_curve"
payload_kg = 2
speed = 1.5
loops = 2
seed = 7
"""


@pytest.mark.parametrize(
    ("spec", "name", "curve", "payload_kg", "speed", "loops"),
    [
        (1, "I", "figure_eight", 0.25, 1.0, 1),
        ("II", "II", "space_curve", 0.25, 1.0, 1),
        ("iii", "III", "figure_eight", 1.2, 3.0, 3),
        ("4", "IV", "space_curve", 1.2, 3.0, 3),
    ],
)
def test_shipped_cases(spec, name, curve, payload_kg, speed, loops) -> None:
    case = load_case(spec)
    assert (case.name, case.curve, case.payload_kg, case.speed, case.loops) == (
        name,
        curve,
        payload_kg,
        speed,
        loops,
    )
    assert case.loop_s == 10.0 and case.ramp_s == 2.0
    assert case.duration_s == pytest.approx(12.0)
    assert case.payload_offset_m == (0.0, 0.0, 0.03)
    assert load_case(SCENARIO_DIRECTORY / f"case{ROMAN_NUMERALS.index(name) + 1}.toml") == case


def test_every_case_has_the_same_seed() -> None:
    assert len({load_case(n).seed for n in (1, 2, 3, 4)}) == 1


def test_a_file_of_ones_own(tmp_path: Path) -> None:
    path = tmp_path / "heavy.toml"
    path.write_text(GOOD)
    case = load_case(path)
    assert case == Case("mine", "space_curve", 2.0, 1.5, 2, 7)
    assert isinstance(case.payload_kg, float)
    path.write_text(GOOD.replace('name = "mine"\n', ""))
    assert load_case(str(path)).name == "heavy"  # the file name by default


def _rejected(tmp_path: Path, text: str) -> str:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as caught:
        load_case(path)
    message = str(caught.value)
    assert message.startswith(str(path))
    return message


def test_unknown_key(tmp_path: Path) -> None:
    message = _rejected(tmp_path, GOOD + "payload = 3\n")
    assert "unknown key 'payload'" in message
    assert "payload_kg" in message  # the keys it knows


def test_missing_key(tmp_path: Path) -> None:
    message = _rejected(tmp_path, GOOD.replace("seed = 7\n", ""))
    assert "missing key 'seed'" in message


@pytest.mark.parametrize(
    ("line", "replacement", "expected"),
    [
        ('curve = "space_curve"', 'curve = "circle"', "curve: expected one of"),
        (
            "payload_kg = 2",
            "payload_kg = 12.5",
            "payload_kg: expected a number in [0, 10] kg, got 12.5",
        ),
        ("payload_kg = 2", 'payload_kg = "heavy"', "payload_kg: expected a number in [0, 10] kg"),
        ("speed = 1.5", "speed = 0", "speed: expected a number > 0, got 0"),
        ("loops = 2", "loops = 1.5", "loops: expected an integer ≥ 1, got 1.5"),
        ("loops = 2", "loops = 0", "loops: expected an integer ≥ 1, got 0"),
        ("loops = 2", "loops = true", "loops: expected an integer ≥ 1, got True"),
        ("seed = 7", "seed = -1", "seed: expected an integer ≥ 0, got -1"),
        ("seed = 7", "seed = 7\nramp_s = 30.0", "ramp_s: expected at most"),
        ("seed = 7", "seed = 7\npayload_offset_m = [0, 0]", "payload_offset_m: expected 3 numbers"),
        ("seed = 7", "seed = 7\npayload_offset_m = 0.03", "payload_offset_m: expected an array"),
    ],
)
def test_bad_values(tmp_path: Path, line: str, replacement: str, expected: str) -> None:
    assert line in GOOD
    message = _rejected(tmp_path, GOOD.replace(line, replacement))
    assert expected in message


def test_not_toml(tmp_path: Path) -> None:
    assert "not valid TOML" in _rejected(tmp_path, "curve = \n")


def test_unknown_case() -> None:
    with pytest.raises(ConfigError, match="expected 1–4"):
        load_case(5)
    with pytest.raises(ConfigError, match="no such scenario file"):
        load_case("case9.toml")


def test_scenario_stays_light() -> None:
    import subprocess

    code = (
        "import sys, contract.scenario; "
        "print('pinocchio' in sys.modules, 'pybullet' in sys.modules)"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.split() == ["False", "False"]


def test_a_case_may_name_its_law_and_gains(tmp_path: Path) -> None:
    path = tmp_path / "mine.toml"
    path.write_text(GOOD + 'law = "my_law:GravityPd"\ngains = "paper"\n')
    case = load_case(path)
    assert (case.law, case.gains) == ("my_law:GravityPd", "paper")
    assert "gains: expected one of" in _rejected(tmp_path, GOOD + 'gains = "fast"\n')
    assert "law: expected" in _rejected(tmp_path, GOOD + 'law = ""\n')


def test_a_case_may_name_its_profile(tmp_path: Path) -> None:
    path = tmp_path / "mine.toml"
    path.write_text(GOOD + 'profile = "realistic"\n')
    assert load_case(path).profile == "realistic"
    assert load_case(1).profile is None  # the shipped cases leave it to the command
    assert "profile: expected one of" in _rejected(tmp_path, GOOD + 'profile = "rough"\n')


def test_a_case_may_replace_some_of_the_profiles_values(tmp_path: Path) -> None:
    path = tmp_path / "mine.toml"
    path.write_text(GOOD + 'profile = "realistic"\n[layers]\nbrake_engage_s = 0.02\n')
    assert load_case(path).layers == {"brake_engage_s": 0.02}
    assert "layers: unknown key 'brakes'" in _rejected(tmp_path, GOOD + "[layers]\nbrakes = 1\n")


def test_what_a_case_decides_unless_told_otherwise(tmp_path: Path) -> None:
    case = load_case(1)
    settings = run_settings(case)
    assert (settings.seed, settings.payload_kg, settings.profile) == (0, 0.25, "ideal")
    assert settings.payload_offset_m == case.payload_offset_m and settings.layers == {}
    # A seed or a payload given replaces the case's (a payload sweep over a case).
    told = run_settings(case, seed=7, payload_kg=2.5, profile="realistic")
    assert (told.seed, told.payload_kg, told.profile) == (7, 2.5, "realistic")
    with pytest.raises(ConfigError, match=r"payload_kg: expected .*10"):
        run_settings(case, payload_kg=11.0)
    # A case that names its profile is about that arm: another one contradicts it.
    path = tmp_path / "mine.toml"
    path.write_text(GOOD + 'profile = "realistic"\n[layers]\nbrake_engage_s = 0.02\n')
    own = load_case(path)
    with pytest.raises(ConfigError, match="--profile ideal contradicts it"):
        run_settings(own, profile="ideal")
    layered = run_settings(own, layers={"brake_engage_s": 0.05, "brake_release_s": 0.04})
    assert layered.profile == "realistic"
    assert layered.layers == {"brake_engage_s": 0.05, "brake_release_s": 0.04}
    # Without a case: seed 0, no payload, the default profile.
    assert run_settings(None) == RunSettings(0, 0.0, DEFAULT_PAYLOAD_OFFSET_M, "ideal", {})
