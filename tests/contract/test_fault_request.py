"""The fault-injection wire contract (contract/fault_request.py): every fault parses and
round-trips through JSON; every kind of bad input is refused with a message that names
the fault, the key, what was expected and what came."""

from __future__ import annotations

import json
import math

import pytest

from contract.errors import ConfigError, FaultRequestError
from contract.fault_request import (
    DEFAULT_DRIVE_FAULT_CODE,
    PLANT,
    PUSH_MAX_TORQUE_NM,
    REQUEST_CLASSES,
    ClearRequest,
    DriveFaultRequest,
    EncoderGlitchRequest,
    EncoderNoiseRequest,
    EncoderResolutionRequest,
    FrameLossRequest,
    JitterRequest,
    LatencyRequest,
    PayloadRequest,
    PushRequest,
    TorqueLimitRequest,
    accepted_reply,
    check_target,
    parse_fault_request,
    refused_reply,
    target_key,
)
from contract.keys import Keys

VALID = [
    ({"fault": "jitter", "model": "gaussian:std=100us"}, JitterRequest("gaussian:std=100us")),
    (
        {"fault": "jitter", "model": "spike:period=100,spike=300us", "duration_s": 2},
        JitterRequest("spike:period=100,spike=300us", 2.0),
    ),
    (
        {"fault": "frame_loss", "probability": 0.2, "duration_s": 0.5},
        FrameLossRequest(probability=0.2, duration_s=0.5),
    ),
    ({"fault": "frame_loss", "burst_cycles": 120}, FrameLossRequest(burst_cycles=120)),
    (
        {"fault": "frame_loss", "probability": 1, "burst_cycles": 3, "duration_s": None},
        FrameLossRequest(1.0, 3),
    ),
    ({"fault": "encoder_noise", "std_counts": 3}, EncoderNoiseRequest(3.0)),
    ({"fault": "encoder_noise", "std_counts": 0.0}, EncoderNoiseRequest(0.0)),
    ({"fault": "encoder_glitch", "counts": -5000}, EncoderGlitchRequest(-5000)),
    (
        {"fault": "encoder_resolution", "counts_per_step": 64, "duration_s": 1},
        EncoderResolutionRequest(64, 1.0),
    ),
    ({"fault": "latency", "latency_us": 600}, LatencyRequest(600.0)),
    ({"fault": "torque_limit", "per_mille": 500, "duration_s": 1.5}, TorqueLimitRequest(500, 1.5)),
    ({"fault": "drive_fault"}, DriveFaultRequest(DEFAULT_DRIVE_FAULT_CODE)),
    ({"fault": "drive_fault", "error_code": 0x5530}, DriveFaultRequest(0x5530)),
    ({"fault": "clear"}, ClearRequest()),
    (
        {"fault": "push", "torques_nm": [0, 5, 0, 0, 0, 0], "duration_s": 0.2},
        PushRequest((0.0, 5.0, 0.0, 0.0, 0.0, 0.0), 0.2),
    ),
    ({"fault": "payload", "mass_kg": 1.2}, PayloadRequest(1.2)),
    (
        {"fault": "payload", "mass_kg": 0, "offset_m": [0, 0.01, 0.05], "duration_s": 3},
        PayloadRequest(0.0, (0.0, 0.01, 0.05), 3.0),
    ),
]


@pytest.mark.parametrize(("obj", "expected"), VALID, ids=lambda v: getattr(v, "fault", None))
def test_every_fault_parses_and_round_trips_through_json(obj: dict, expected) -> None:
    request = parse_fault_request(obj)
    assert request == expected
    again = parse_fault_request(json.loads(json.dumps(request.to_json())))
    assert again == request
    assert request.to_json()["fault"] == obj["fault"]


def test_every_fault_name_is_covered() -> None:
    assert {obj["fault"] for obj, _ in VALID} == set(REQUEST_CLASSES)


def test_to_json_holds_every_field_with_defaults() -> None:
    assert FrameLossRequest(burst_cycles=5).to_json() == {
        "fault": "frame_loss",
        "probability": 0.0,
        "burst_cycles": 5,
        "duration_s": None,
    }
    assert PushRequest([1, 0, 0, 0, 0, 0], 1).to_json()["torques_nm"] == [1.0, 0, 0, 0, 0, 0]


def test_describe_is_one_line_for_a_log() -> None:
    assert (
        FrameLossRequest(0.2, duration_s=0.5).describe() == "frame_loss probability=0.2 for 0.5 s"
    )
    assert FrameLossRequest(burst_cycles=3).describe() == "frame_loss burst_cycles=3"
    assert FrameLossRequest(0.1).describe() == "frame_loss probability=0.1 until cleared"
    assert TorqueLimitRequest(500, 1.5).describe() == "torque_limit per_mille=500 for 1.5 s"
    assert DriveFaultRequest(0x5530).describe() == "drive_fault error_code=0x5530"
    assert "until cleared" in EncoderNoiseRequest(2).describe()


BAD = [
    # (input, words the message must contain)
    ([], ["JSON object", "list"]),
    ("clear", ["JSON object", "str"]),
    ({}, ["needs 'fault'", "frame_loss"]),
    ({"fault": "explode"}, ["unknown fault 'explode'", "drive_fault"]),
    ({"fault": 3}, ["unknown fault 3"]),
    ({"fault": "clear", "foo": 1}, ["clear", "unknown key", "foo"]),
    ({"fault": "frame_loss", "probability": 0.1, "burst": 3}, ["burst", "burst_cycles"]),
    ({"fault": "torque_limit"}, ["torque_limit", "missing", "per_mille"]),
    ({"fault": "push", "torques_nm": [0] * 6}, ["push", "missing", "duration_s"]),
    ({"fault": "jitter", "model": 5}, ["jitter", "model", "5 (int)"]),
    ({"fault": "jitter", "model": "gauss:std=1us"}, ["jitter", "model", "'gauss'"]),
    ({"fault": "jitter", "model": "gaussian:std=2s"}, ["jitter", "model", "[0, 1] s"]),
    ({"fault": "frame_loss", "probability": 2}, ["frame_loss", "probability", "[0, 1]", "2"]),
    ({"fault": "frame_loss", "probability": -0.1}, ["probability", "-0.1"]),
    ({"fault": "encoder_glitch", "counts": 0}, ["encoder_glitch", "nonzero", "0"]),
    ({"fault": "encoder_glitch", "counts": 3, "duration_s": 1}, ["encoder_glitch", "one cycle"]),
    ({"fault": "encoder_resolution", "counts_per_step": 0}, ["counts_per_step", "0"]),
    ({"fault": "latency", "latency_us": 20000}, ["latency_us", "20000"]),
    ({"fault": "latency", "latency_us": True}, ["latency_us", "True"]),
    ({"fault": "frame_loss", "probability": "0.2"}, ["probability", "number", "'0.2' (str)"]),
    ({"fault": "frame_loss", "probability": True}, ["probability", "number", "True (bool)"]),
    ({"fault": "frame_loss", "probability": math.nan}, ["probability", "finite"]),
    ({"fault": "frame_loss", "burst_cycles": 2.5}, ["burst_cycles", "whole number", "2.5"]),
    ({"fault": "frame_loss", "burst_cycles": -1}, ["burst_cycles", "-1"]),
    ({"fault": "frame_loss"}, ["frame_loss", "probability > 0 or burst_cycles > 0"]),
    ({"fault": "frame_loss", "probability": 0.1, "duration_s": 0}, ["duration_s", "> 0", "0"]),
    ({"fault": "frame_loss", "probability": 0.1, "duration_s": -1}, ["duration_s", "-1"]),
    ({"fault": "frame_loss", "probability": 0.1, "duration_s": "1s"}, ["duration_s", "str"]),
    ({"fault": "frame_loss", "probability": 0.1, "duration_s": 1e9}, ["duration_s", "86400"]),
    ({"fault": "encoder_noise", "std_counts": -1}, ["encoder_noise", "std_counts", "-1"]),
    ({"fault": "encoder_noise", "std_counts": 1e7}, ["std_counts", "131072"]),
    ({"fault": "torque_limit", "per_mille": 0}, ["torque_limit", "per_mille", "[1, 3000]"]),
    ({"fault": "torque_limit", "per_mille": 4000}, ["per_mille", "4000"]),
    ({"fault": "torque_limit", "per_mille": 500.0}, ["per_mille", "whole number"]),
    ({"fault": "drive_fault", "error_code": 0}, ["drive_fault", "0x0001..0xFFFF", "0x0"]),
    ({"fault": "drive_fault", "error_code": 0x10000}, ["error_code", "0x10000"]),
    ({"fault": "drive_fault", "error_code": "0x5530"}, ["error_code", "whole number", "str"]),
    ({"fault": "drive_fault", "duration_s": 1}, ["drive_fault", "no duration_s", "fault reset"]),
    ({"fault": "clear", "duration_s": 1}, ["clear", "no duration_s"]),
    ({"fault": "push", "torques_nm": [0] * 5, "duration_s": 1}, ["torques_nm", "6 numbers", "5"]),
    ({"fault": "push", "torques_nm": "0,5,0,0,0,0", "duration_s": 1}, ["torques_nm", "list"]),
    (
        {"fault": "push", "torques_nm": [0, 0, 0, 0, 0, "a"], "duration_s": 1},
        ["torques_nm[5]", "number"],
    ),
    (
        {"fault": "push", "torques_nm": [0, 0, 0, 0, 0, 25], "duration_s": 1},
        ["joint 6", "±24 N·m", "25"],
    ),
    ({"fault": "push", "torques_nm": [0] * 6, "duration_s": 11}, ["duration_s", "10 s", "11"]),
    ({"fault": "push", "torques_nm": [0] * 6, "duration_s": None}, ["push", "needs duration_s"]),
    ({"fault": "payload", "mass_kg": -1}, ["payload", "mass_kg", "[0, 10] kg", "-1"]),
    ({"fault": "payload", "mass_kg": 11}, ["mass_kg", "11"]),
    ({"fault": "payload", "mass_kg": 1, "offset_m": [0, 0]}, ["offset_m", "3 numbers"]),
    ({"fault": "payload", "mass_kg": 1, "offset_m": [0, 0, 0.5]}, ["offset_m z", "±0.3 m"]),
]


@pytest.mark.parametrize(("obj", "words"), BAD, ids=[str(i) for i in range(len(BAD))])
def test_bad_input_is_refused_with_a_useful_message(obj, words: list[str]) -> None:
    with pytest.raises(FaultRequestError) as error:
        parse_fault_request(obj)
    assert isinstance(error.value, ConfigError)
    for word in words:
        assert word in str(error.value), str(error.value)


def test_constructing_a_request_checks_it_too() -> None:
    with pytest.raises(FaultRequestError, match="probability"):
        FrameLossRequest(probability=1.5)
    with pytest.raises(FaultRequestError, match="mass_kg"):
        PayloadRequest(mass_kg=math.inf)


def test_push_bounds_are_each_joints_peak_torque() -> None:
    PushRequest(PUSH_MAX_TORQUE_NM, 1.0)
    PushRequest(tuple(-t for t in PUSH_MAX_TORQUE_NM), 1.0)


@pytest.mark.parametrize("slave", range(1, 7))
def test_drive_faults_go_to_slaves_and_plant_faults_to_the_plant(slave: int) -> None:
    for request in (FrameLossRequest(0.1), DriveFaultRequest(), ClearRequest()):
        check_target(request, slave)
    for request in (PushRequest([0] * 6, 1), PayloadRequest(1.0)):
        with pytest.raises(FaultRequestError, match=rf"not a fault of slave {slave}.*the plant"):
            check_target(request, slave)
    check_target(PushRequest([0] * 6, 1), PLANT)
    check_target(ClearRequest(), PLANT)
    with pytest.raises(FaultRequestError, match=r"not a fault of plant.*a slave"):
        check_target(FrameLossRequest(0.1), PLANT)


@pytest.mark.parametrize("target", [0, 7, -1, "slave", True, 2.0])
def test_a_bad_target_is_refused(target) -> None:
    with pytest.raises(FaultRequestError, match="target"):
        check_target(ClearRequest(), target)


def test_keys_and_replies() -> None:
    keys = Keys("lab/rig2")
    assert target_key(keys, 3) == "lab/rig2/inject/slave/3" == keys.inject_slave(3)
    assert target_key(keys, PLANT) == "lab/rig2/inject/plant" == keys.inject_plant
    assert accepted_reply(ClearRequest(), 1234) == {"ok": True, "fault": "clear", "cycle": 1234}
    assert refused_reply("why") == {"ok": False, "error": "why"}
