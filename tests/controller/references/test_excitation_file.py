"""Excitation files: what the master runs is bit for bit what was designed."""

import json

import numpy as np
import pytest

from contract.errors import ConfigError
from controller.identification.excitation_design import validation_excitation
from controller.references.excitation_file import load_excitation, save_excitation


@pytest.fixture(scope="module")
def excitation():
    return validation_excitation(seed=5)


def test_a_saved_excitation_loads_identical(tmp_path, excitation):
    path = tmp_path / "excitation.json"
    save_excitation(path, excitation)
    loaded = load_excitation(path)
    assert loaded == excitation
    times = np.linspace(0.0, excitation.duration_s, 777)
    for a, b in zip(loaded.sample_arrays(times), excitation.sample_arrays(times), strict=True):
        assert np.array_equal(a, b)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"format": "something else"}, "expected format"),
        ({"version": 2}, "expected version 1"),
        ({"surprise": 1}, "unknown keys"),
        ({"periods": 0}, "periods"),
        ({"sine_coefficients_rad_s": [[1.0]]}, "coefficients"),
    ],
)
def test_a_bad_file_is_refused_with_the_reason(tmp_path, excitation, change, message):
    path = tmp_path / "excitation.json"
    save_excitation(path, excitation)
    document = json.loads(path.read_text())
    document.update(change)
    path.write_text(json.dumps(document))
    with pytest.raises(ConfigError, match=message):
        load_excitation(path)


def test_a_missing_or_broken_file_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="no such"):
        load_excitation(tmp_path / "none.json")
    (tmp_path / "broken.json").write_text("{")
    with pytest.raises(ConfigError, match="not JSON"):
        load_excitation(tmp_path / "broken.json")
