"""From options to an experiment: the law, its gains, the reference."""

import argparse
from pathlib import Path

import pytest

from contract.errors import ConfigError
from controller.experiments.spec import ExperimentSpec, prepare
from controller.master.process import add_experiment_arguments, experiment_spec


def _spec(tmp_path: Path, *words: str) -> ExperimentSpec:
    parser = argparse.ArgumentParser()
    add_experiment_arguments(parser)
    parser.add_argument("--duration", type=float, default=None)
    return experiment_spec(parser.parse_args(list(words)))


def test_the_law_comes_from_the_command_line_then_the_case_then_the_default(tmp_path):
    case = tmp_path / "nsc_case.toml"
    case.write_text(
        'curve = "figure_eight"\npayload_kg = 0.0\nspeed = 1.0\nloops = 1\nseed = 0\n'
        'law = "nsc"\ngains = "paper"\n'
    )
    assert (_spec(tmp_path).law, _spec(tmp_path).gains) == ("idc", "default")
    from_case = _spec(tmp_path, "--case", str(case))
    assert (from_case.law, from_case.gains) == ("nsc", "paper")
    overridden = _spec(tmp_path, "--case", str(case), "--law", "dstc", "--gains", "stable")
    assert (overridden.law, overridden.gains) == ("dstc", "stable")


def test_a_case_gives_its_name_payload_and_a_reference_that_starts_at_rest():
    prepared = prepare(ExperimentSpec(law="ridc", case="III"), cycle_s=1e-3)
    assert prepared.law.name == "ridc"
    assert prepared.extras == {
        "case": "III",
        "payload_kg": 1.2,
        "payload_offset_m": [0.0, 0.0, 0.03],
        "faults": [],
    }
    assert prepared.trajectory.duration_s == pytest.approx(12.0)
    start = prepared.trajectory.sample(0.0)
    assert not start.velocity_rad_s.any() and not start.acceleration_rad_s2.any()


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"gains": "fast"}, "gains must be one of"),
        ({"repeatability": 0}, "repeatability stops"),
        ({"repeatability": 3, "case": "I"}, "choose one of"),
        ({"trajectory": "zigzag"}, "trajectory must be one of"),
        ({"duration_s": -1.0}, "duration"),
    ],
)
def test_a_bad_experiment_is_refused_with_the_reason(changes, message):
    with pytest.raises(ConfigError, match=message):
        ExperimentSpec(**changes)
