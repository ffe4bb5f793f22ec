"""hil replay on in-process runs with disturbance records written as the processes
write them: each kind of disturbance acts at its cycle, the replay is bit-exact against
itself, and what is not a realtime run with a complete record is refused."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from contract import cycle_record
from contract.errors import ConfigError
from hil.replay import load_disturbances, lockstep_run, replay, write_experiment

DURATION_S = 0.6


def experiment(**changes) -> argparse.Namespace:
    values = {
        "law": "nsc",
        "gains": None,
        "case": None,
        "trajectory": "joint_test",
        "repeatability": None,
        "duration": DURATION_S,
        "model": "nominal",
        "excitation": None,
        "faults": [],
        "following_error": None,
        "following_error_time_ms": None,
        "observer_integration": None,
        "mode": "realtime",
        "seed": 3,
        "cycle_ms": 1.0,
        "jitter": "none",
        "payload_kg": 0.0,
        "payload_offset_m": (0.0, 0.0, 0.03),
        "profile": "ideal",
        "layers": None,
        "layer_values": {},
        "warm_k": None,
        "max_consecutive_failures": 10,
        "drive_host": True,
        **changes,
    }
    return argparse.Namespace(**values)


def realtime_run(
    directory,
    disturb=None,
    drive_hosts=((1, 2, 3, 4, 5, 6),),
    injections=(),
    faults=(),
    cycles=None,
):
    """An undisturbed in-process run in ``directory``, passed off as a realtime run with
    records of each process; ``disturb(kind, cycle)`` gives a row's values, ``injections``
    what the processes applied (``{"cycle", "target", "request"}``), ``faults`` the run's
    timeline, ``cycles`` the records' length (default: the run's)."""
    args = experiment(faults=list(faults))
    result = lockstep_run(args, out=directory)
    result["mode"] = "realtime"
    (directory / "result.json").write_text(json.dumps(result))
    write_experiment(directory, args)
    records = directory / cycle_record.DIRECTORY
    cycles = cycles or result["bus_cycles"]
    disturb = disturb or (lambda kind, cycle, key: 0)
    master = cycle_record.CycleRecord([f"reply_absent_{s}" for s in range(1, 7)])
    plant = cycle_record.CycleRecord([*(f"late_{j}" for j in range(1, 7)), "behind_us"])
    for cycle in range(cycles):
        master.append(cycle, [disturb("absent", cycle, s) for s in range(1, 7)])
        plant.append(cycle, [*(disturb("late", cycle, j) for j in range(1, 7)), 0])
    master.write(records / cycle_record.MASTER_FILE)
    plant.write(records / cycle_record.PLANT_FILE)
    on_plant = [entry for entry in injections if entry["target"] == "plant"]
    cycle_record.write_injections(
        records / cycle_record.injections_file(cycle_record.PLANT_FILE), on_plant
    )
    for slaves in drive_hosts:
        drives = cycle_record.CycleRecord(("state_age", "frame_absent", "watchdog"))
        for cycle in range(cycles):
            drives.append(cycle, [disturb(k, cycle, slaves[0]) for k in ("age", "frame", "dog")])
        drives.write(records / cycle_record.drives_file(slaves), slaves=slaves)
        on_drives = [entry for entry in injections if entry["target"] in slaves]
        cycle_record.write_injections(
            records / cycle_record.injections_file(cycle_record.drives_file(slaves)), on_drives
        )
    return result


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    directory = tmp_path_factory.mktemp("clean")
    realtime_run(directory)
    return directory


def test_an_undisturbed_record_replays_the_run_bit_for_bit(clean, tmp_path) -> None:
    report = replay(clean, tmp_path / "replay")
    assert report["explained"] and report["rms_difference_share"] == 0.0
    assert report["disturbances"]["replies_absent"] == 0
    with np.load(clean / "trace.npz") as a, np.load(tmp_path / "replay" / "trace.npz") as b:
        assert np.array_equal(a["measured_rad"], b["measured_rad"])
    result = json.loads((tmp_path / "replay" / "result.json").read_text())
    assert result["mode"] == "lockstep" and result["replay"]["mrmse_ratio"] == 1.0
    assert (tmp_path / "replay" / "compare.png").is_file()


def disturbed(kind: str, slave: int, every: int = 50):
    """One kind of disturbance on one slave (or joint), every ``every`` cycles from 300."""

    def disturb(what, cycle, key):
        hit = what == kind and key == slave and cycle >= 300 and cycle % every == 0
        return (2 if kind == "age" else 1) if hit else 0

    return disturb


@pytest.mark.parametrize(
    ("kind", "hosts"),
    [
        ("absent", ((1, 2, 3, 4, 5, 6),)),
        ("late", ((1, 2, 3, 4, 5, 6),)),
        ("age", tuple((s,) for s in range(1, 7))),
        ("frame", tuple((s,) for s in range(1, 7))),
    ],
)
def test_each_disturbance_acts_at_its_cycles_and_replays_alike(kind, hosts, clean, tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    realtime_run(run, disturbed(kind, 2), hosts)
    first = replay(run, tmp_path / "one")
    second = replay(run, tmp_path / "two")
    with (
        np.load(tmp_path / "one" / "trace.npz") as one,
        np.load(tmp_path / "two" / "trace.npz") as two,
        np.load(clean / "trace.npz") as undisturbed,
    ):
        assert np.array_equal(one["measured_rad"], two["measured_rad"])  # bit-exact
        assert np.array_equal(one["torque_nm"], two["torque_nm"])
        # The run itself had none of them: the replay parts from it on joint 2's side.
        changed = np.flatnonzero((one["torque_nm"] != undisturbed["torque_nm"]).any(axis=1))
        assert len(changed) and one["plant_cycles"][changed[0]] >= 300
        if kind == "absent":
            rows = np.flatnonzero(one["reply_missing"][:, 1])
            assert len(rows) and np.all(one["plant_cycles"][rows] % 50 == 0)
            assert not one["reply_missing"][:, [0, 2, 3, 4, 5]].any()
    counts = first["disturbances"]
    expected = {"absent": "replies_absent", "late": "late_commands"}.get(kind)
    if expected:
        assert counts[expected] == len(range(300, counts["cycles"], 50)) > 0
    assert first["mrmse_ratio"] == second["mrmse_ratio"] != 1.0


PUSH = {"fault": "push", "torques_nm": [0, 20, 0, 0, 0, 0], "duration_s": 0.1}
LOSS = {"fault": "frame_loss", "probability": 0.5, "duration_s": 0.2}


def test_an_injection_from_outside_the_timeline_acts_at_its_cycle(clean, tmp_path) -> None:
    run = tmp_path / "run"
    run.mkdir()
    injections = [
        {"cycle": 350, "target": "plant", "request": PUSH},
        {"cycle": 420, "target": 3, "request": LOSS},
    ]
    realtime_run(run, injections=injections)
    first, second = replay(run, tmp_path / "one"), replay(run, tmp_path / "two")
    assert first["disturbances"]["injections"] == 2
    with (
        np.load(tmp_path / "one" / "trace.npz") as one,
        np.load(tmp_path / "two" / "trace.npz") as two,
        np.load(clean / "trace.npz") as undisturbed,
    ):
        assert np.array_equal(one["truth"], two["truth"])  # bit-exact against itself
        changed = np.flatnonzero((one["torque_nm"] != undisturbed["torque_nm"]).any(axis=1))
        assert one["plant_cycles"][changed[0]] >= 350
        lost = np.flatnonzero(one["reply_missing"][:, 2])
        assert len(lost) and one["plant_cycles"][lost[0]] >= 420
    assert first["mrmse_ratio"] == second["mrmse_ratio"] != 1.0


def test_the_timeline_is_applied_from_the_record_once(tmp_path) -> None:
    """A timeline push that the plant recorded at the cycle the master sent it: the
    replay is the lockstep run of that timeline, bit for bit (not pushed twice)."""
    run = tmp_path / "run"
    run.mkdir()
    result = realtime_run(run, faults=["0.3 plant push torques_nm=0,20,0,0,0,0 duration_s=0.1"])
    [event] = [e for e in result["events"] if e["kind"] == "injection"]
    injection = {"cycle": event["cycle"], "target": "plant", "request": PUSH}
    cycle_record.write_injections(
        run / cycle_record.DIRECTORY / cycle_record.injections_file(cycle_record.PLANT_FILE),
        [injection],
    )
    report = replay(run, tmp_path / "replay")
    assert report["rms_difference_share"] == 0.0 and report["mrmse_ratio"] == 1.0
    replayed = json.loads((tmp_path / "replay" / "result.json").read_text())
    assert [e["kind"] for e in replayed["events"]].count("injection") == 1


def test_what_is_not_a_realtime_run_with_a_full_record_is_refused(clean, tmp_path) -> None:
    lockstep = tmp_path / "lockstep"
    lockstep_run(experiment(mode="lockstep"), out=lockstep)
    with pytest.raises(ConfigError, match="a lockstep run; only a realtime run"):
        replay(lockstep, tmp_path / "x")
    with pytest.raises(ConfigError, match="not a run directory"):
        replay(tmp_path / "nothing", tmp_path / "x")
    with pytest.raises(ConfigError, match="must not be the run's own directory"):
        replay(clean, clean)
    partial = tmp_path / "partial"
    realtime_run(partial, drive_hosts=((1, 2, 3),))
    with pytest.raises(ConfigError, match=r"cover slaves \[1, 2, 3\], expected 1 to 6"):
        load_disturbances(partial)
    (partial / cycle_record.DIRECTORY / cycle_record.PLANT_FILE).unlink()
    with pytest.raises(ConfigError, match=r"lacks plant\.npz"):
        load_disturbances(partial)
    full = cycle_record.CycleRecord([f"reply_absent_{s}" for s in range(1, 7)], capacity_cycles=2)
    for cycle in range(3):
        full.append(cycle, [0] * 6)
    full.write(partial / cycle_record.DIRECTORY / cycle_record.MASTER_FILE)
    with pytest.raises(ConfigError, match="stopped after 2 cycles"):
        load_disturbances(partial)
    (partial / "experiment.json").write_text("[1, 2]")
    with pytest.raises(ConfigError, match="expected the run's options"):
        replay(partial, tmp_path / "x")
    (partial / "experiment.json").write_text('{"law": "nsc"}')
    with pytest.raises(ConfigError, match=r"lacks \['gains'"):
        replay(partial, tmp_path / "x")
    (partial / "experiment.json").unlink()
    with pytest.raises(ConfigError, match=r"no experiment\.json"):
        replay(partial, tmp_path / "x")


def test_a_run_stopped_before_it_tracked_replays_to_the_same_stop(tmp_path) -> None:
    """Every reply absent from cycle 5 on, in the bring-up: the bring-up never ends, and
    the replay stops as the record says the run met it, before any tracked cycle."""
    run = tmp_path / "run"
    run.mkdir()
    absent = lambda kind, cycle, key: int(kind == "absent" and cycle >= 5)  # noqa: E731
    result = realtime_run(run, absent, cycles=20_000)
    # The record says what the realtime run met; its own result is the replay's to match.
    report = replay(run, tmp_path / "replay")
    replayed = json.loads((tmp_path / "replay" / "result.json").read_text())
    assert replayed["error"] and replayed["cycles"] == 0, replayed
    assert report["mrmse_ratio"] is None and result["error"] is None
    assert not report["same_end"] and not report["explained"]
    assert "no tracked cycles to compare" in report["comparison"][0]
