"""hil tune through the real thing: a study on a LocalCluster, the best gains as a gain
file, the report against the paper's gains (one run of it through the drive host's
processes, the same bits), then hil run --gains FILE on the eight-process rig."""

from __future__ import annotations

from pathlib import Path

import pytest

from controller.laws.gain_file import read_gain_file
from tests.integration.conftest import assert_nothing_left

pytestmark = pytest.mark.integration

SHORT_CASE = Path(__file__).resolve().parents[1] / "fixtures" / "short_case.toml"


def test_tune_writes_gains_that_hil_run_takes(rig):
    out = rig.out / "tune"
    rig.start(
        "tune",
        "--law", "ridc",
        "--case", str(SHORT_CASE),
        "--duration", "0.5",
        "--trials", "3",
        "--report-cases", str(SHORT_CASE),
        "--out", str(out),
    )  # fmt: skip
    assert rig.wait() == 0, rig.output()
    law, gains = read_gain_file(out / "gains.toml")
    assert law == "ridc"
    report = (out / "report.md").read_text()
    assert "over 3 trials" in report and "| short | " in report
    assert "1 identical beyond timing, 0 different" in report
    assert (out / "study.journal").stat().st_size > 0
    assert len((out / "trials.csv").read_text().splitlines()) == 1 + 3
    assert_nothing_left(rig)

    assert rig.run("--law", "ridc", "--gains", str(out / "gains.toml"), "--duration", "1") == 0
    result = rig.result()
    assert result["error"] is None and result["law_config"]["preset"] == "custom"
    assert result["law_config"]["gains"] == gains.as_dict()
    assert_nothing_left(rig)
