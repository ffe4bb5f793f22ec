"""The profiles end to end in-process (hil/local_rig.py, the same code as the processes):
the ideal profile's bits as they were before the layers existed, the realistic profile
deterministic, and a rig the master switches to a profile the same as one started in it."""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np
import pytest

from contract.fault_timeline import parse_timed_fault
from contract.profile import PROFILE_NAMES, PROFILE_OBJECT
from controller.experiments.spec import ExperimentSpec, prepare
from controller.master.bus_cycle import MasterConfig
from controller.master.run_trace import BUS_FIELDS
from hil.local_rig import local_master

IDEAL_FINGERPRINTS = {
    "nsc on case II": "db8cd0a9d9702d7fb3b026798af5aeff165d518da59083a24e3e0cde04fa10b9",
    "dstc, a push and a drive fault": (
        "a58b0ee1d12d40ca2c48811e7c4750c6dba44f7234e5a86ddf2b246d6bbb4577"
    ),
}
"""SHA-256 of the trace and the plant's true history of each run below, recorded on the
commit before the first non-ideal layer (x86-64 Linux, the pinned PyBullet and pinocchio):
the ideal profile must give these bits for ever."""

REALISTIC_FINGERPRINTS = {
    "nsc on case II": "9f529f56a1ab0046d968901e854343b21927db2fa901521eeff04429c267d995",
    "dstc, a push and a drive fault": (
        "9a546e21b1173a42f088e2df8461f3ba446dc8afd9a583b4b17156577ad91e77"
    ),
}
"""The same of the realistic profile, recorded at the commit whose strain-wave gears it
has (a7e86d6), before its sub-step was compiled: a change of the realistic arm's physics
records these anew, with the reason; a change of its code's shape keeps them."""

RUNS = {
    "nsc on case II": (
        MasterConfig(duration_s=2.0, seed=11),
        ExperimentSpec(law="nsc", case="2", duration_s=2.0, model="nominal"),
    ),
    "dstc, a push and a drive fault": (
        MasterConfig(duration_s=2.0, seed=4),
        ExperimentSpec(
            law="dstc",
            case="1",
            duration_s=2.0,
            model="nominal",
            faults=(
                parse_timed_fault("0.5 plant push torques_nm=0,20,0,0,0,5 duration_s=0.2"),
                parse_timed_fault("1.2 slave 2 drive_fault"),
            ),
        ),
    ),
}


def fingerprint(name: str, profile: str = "ideal", switch_to: str | None = None) -> str:
    """The run's trace and true history, hashed; ``switch_to``: a rig started in
    ``profile`` that the master switches at bring-up."""
    config, spec = RUNS[name]
    prepared = prepare(spec, config.cycle_s)
    master, bus = local_master(
        dataclasses.replace(config, trajectory=prepared.name),
        law=prepared.law,
        trajectory=prepared.trajectory,
        model=prepared.model,
        faults=prepared.faults,
        profile=profile,
    )
    master.profile = switch_to
    try:
        master.run()
        digest = hashlib.sha256()
        arrays = master.trace.arrays()
        for field in dataclasses.fields(arrays):
            value = getattr(arrays, field.name)
            # The bus's own record (reply flags, Sync0 offsets, missed set-points), added
            # after these digests were taken and not the physics, is left out: its
            # determinism is tested with the master (tests/controller/master).
            if value is not None and field.name not in BUS_FIELDS:
                digest.update(np.ascontiguousarray(value).tobytes())
        digest.update(bus.history.window(0, bus.history.newest_cycle).tobytes())
        if switch_to is not None:
            assert bus.profile == switch_to
            for drive in bus.drives:
                assert drive.od.upload(PROFILE_OBJECT, 0)[1] == bytes(
                    [PROFILE_NAMES.index(switch_to)]
                )
        return digest.hexdigest()
    finally:
        bus.arm.close()


@pytest.mark.parametrize("name", list(RUNS))
def test_the_ideal_profile_gives_the_bits_it_always_gave(name) -> None:
    assert fingerprint(name) == IDEAL_FINGERPRINTS[name]


@pytest.mark.parametrize("name", list(RUNS))
def test_the_realistic_profile_gives_its_recorded_bits(name) -> None:
    assert fingerprint(name, "realistic") == REALISTIC_FINGERPRINTS[name]


def test_the_realistic_profile_is_deterministic_and_not_the_ideal() -> None:
    name = "nsc on case II"
    first = fingerprint(name, "realistic")
    assert fingerprint(name, "realistic") == first
    assert first != IDEAL_FINGERPRINTS[name]


def test_a_rig_switched_at_bring_up_is_the_rig_started_in_that_profile() -> None:
    """The master writes 0x2000 to every drive and names the profile in the plant's sync:
    the same bits as plant and drives built realistic."""
    name = "nsc on case II"
    assert fingerprint(name, "ideal", switch_to="realistic") == fingerprint(name, "realistic")
    assert fingerprint(name, "realistic", switch_to="ideal") == IDEAL_FINGERPRINTS[name]
