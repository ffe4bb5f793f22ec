"""Reading a JSON file: its content, or an error that says what was expected."""

from __future__ import annotations

import pytest

from contract.errors import ConfigError
from contract.json_file import read_json


def test_a_file_reads_as_its_content_and_bad_ones_say_why(tmp_path) -> None:
    (tmp_path / "good.json").write_text('{"a": [1, 2]}')
    assert read_json(tmp_path / "good.json", "expected") == {"a": [1, 2]}
    with pytest.raises(ConfigError, match=r"none\.json: the run's options, expected here"):
        read_json(tmp_path / "none.json", "the run's options, expected here")
    (tmp_path / "bad.json").write_text("{oops")
    with pytest.raises(ConfigError, match=r"bad\.json: not JSON"):
        read_json(tmp_path / "bad.json", "expected")
    (tmp_path / "binary.json").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ConfigError, match="not JSON"):
        read_json(tmp_path / "binary.json", "expected")
    with pytest.raises(ConfigError, match="cannot read it"):
        read_json(tmp_path, "expected")  # a directory
