"""Profile files (contract/profile_file.py): an arm of the user's own as TOML."""

from __future__ import annotations

import pytest

from contract.errors import ConfigError
from contract.profile import (
    LAUNCH_PROFILE_NUMBER,
    PROFILE_NAMES,
    REALISTIC,
    profile_number,
)
from contract.profile_file import is_profile_file, load_profile, read_profile_file


def write(tmp_path, text: str, name: str = "arm.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_file_starts_from_its_base_and_replaces_its_values(tmp_path) -> None:
    path = write(
        tmp_path,
        'base = "realistic"\ndescription = "ours"\n[values]\n'
        "stribeck_ratio = 1.1\njoint_damping_nm_s_rad = [1, 2, 3, 4, 5, 0]\n",
    )
    profile = load_profile(str(path))
    assert profile.name == "arm"  # the file's name unless it gives one
    assert profile.stribeck_ratio == 1.1
    assert profile.joint_damping_nm_s_rad == (1, 2, 3, 4, 5, 0)
    assert profile.joint_stiffness_nm_rad == REALISTIC.joint_stiffness_nm_rad
    assert profile_number(profile) == LAUNCH_PROFILE_NUMBER
    assert is_profile_file(str(path)) and not is_profile_file("realistic")
    assert load_profile("realistic") is REALISTIC
    assert profile_number(REALISTIC) == PROFILE_NAMES.index("realistic")


def test_without_a_base_a_file_starts_from_the_ideal_arm(tmp_path) -> None:
    profile = read_profile_file(write(tmp_path, 'name = "mine"\n[values]\nstribeck_ratio = 1.2\n'))
    assert (profile.name, profile.stribeck_ratio, profile.current_loop_hz) == ("mine", 1.2, None)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('basis = "realistic"\n', "unknown key 'basis'"),
        ('base = "x"\n', "base: expected one of"),
        ('name = "realistic"\n', "is a profile of the rig's own"),
        ('name = ""\n', "name: expected a non-empty string"),
        ("[values]\nstiffness = 1\n", "values: unknown key 'stiffness'"),
        ('[values]\nstribeck_ratio = "high"\n', "values: stribeck_ratio expected numbers"),
        ("[values]\nlost_motion_rad = [0.0]\n", "expected 6 values"),
        ("description = 3\n", "description: expected a string"),
        ("[values\n", "not valid TOML"),
    ],
)
def test_a_bad_file_is_refused_with_the_file_the_key_and_why(tmp_path, text, message) -> None:
    path = write(tmp_path, text)
    with pytest.raises(ConfigError, match=message) as error:
        load_profile(str(path))
    assert str(path) in str(error.value)


def test_a_name_that_is_neither_a_profile_nor_a_file_lists_the_names() -> None:
    with pytest.raises(ConfigError, match=r"no such file \(profile: expected one of \['ideal'"):
        load_profile("realistc")
