"""A realtime run of real processes, replayed in lockstep from what they recorded: the
replay reproduces the run's trace bit for bit, in both layouts, however many
disturbances the wall clock made (the records say how many; none is needed) and however
the run ended: a loaded machine may stop it (a safety stop, the following-error window),
and the replay stops alike."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hil.replay import replay
from tests.integration.conftest import assert_nothing_left

pytestmark = pytest.mark.integration


def assert_same_trace(run_dir, replay_dir, report) -> None:
    """Every array of the run's trace.npz, bit for bit in the replay's."""
    with np.load(run_dir / "trace.npz") as run, np.load(replay_dir / "trace.npz") as again:
        assert sorted(run.files) == sorted(again.files)
        for name in run.files:
            assert np.array_equal(run[name], again[name]), (name, report["disturbances"])


@pytest.mark.parametrize(
    ("layout", "cycle_ms"), [(("--drive-host",), "1"), ((), "2")], ids=["drive-host", "eight"]
)
def test_a_realtime_run_replays_bit_for_bit(rig, tmp_path, layout, cycle_ms) -> None:
    code = rig.run(
        "--mode",
        "realtime",
        *layout,
        "--cycle-ms",
        cycle_ms,
        "--law",
        "nsc",
        "--case",
        "1",
        "--duration",
        "3",
    )
    assert code in (0, 1) and (rig.out / "result.json").is_file(), rig.output()
    assert_nothing_left(rig)
    report = replay(rig.out, tmp_path / "replay")
    assert_same_trace(rig.out, tmp_path / "replay", report)
    assert report["explained"] and report["same_end"], report
    figures = json.loads((tmp_path / "replay" / "replay.json").read_text())
    assert figures["disturbances"]["cycles"] >= rig.result()["bus_cycles"]


def test_faults_injected_from_outside_during_a_realtime_run_replay_too(rig, tmp_path) -> None:
    from tests.integration.test_injection import inject

    rig.start(
        "run",
        "--mode",
        "realtime",
        "--drive-host",
        "--cycle-ms",
        "2",
        "--law",
        "nsc",
        "--trajectory",
        "joint_test",
        "--duration",
        "6",
    )
    rig.wait_for(
        lambda: (rig.status().get("master") or {}).get("phase") == "RUNNING", 60, "running"
    )
    pushed = inject(rig, "plant", "push", "torques_nm=0,15,0,0,0,0", "duration_s=0.2")
    lossy = inject(rig, "slave", "3", "frame_loss", "probability=0.5", "duration_s=0.3")
    assert pushed.returncode == 0 and lossy.returncode == 0, (pushed, lossy)
    assert rig.wait() in (0, 1) and (rig.out / "result.json").is_file(), rig.output()
    assert_nothing_left(rig)
    report = replay(rig.out, tmp_path / "replay")
    assert report["disturbances"]["injections"] == 2, report
    assert_same_trace(rig.out, tmp_path / "replay", report)
    assert report["same_end"], report
    # Neither was the master's: the run and its replay have no injection among their events.
    assert not [e for e in rig.result()["events"] if e["kind"] == "injection"]
