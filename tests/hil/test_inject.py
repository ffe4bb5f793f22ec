"""``hil inject``'s command line (hil/inject.py): words to a target and a checked request,
bad input refused with status 2 before anything is sent, 3 when nobody answers."""

from __future__ import annotations

import argparse

import pytest

from contract.errors import FaultRequestError
from contract.fault_request import (
    PLANT,
    ClearRequest,
    DriveFaultRequest,
    FrameLossRequest,
    JitterRequest,
    PayloadRequest,
    PushRequest,
)
from contract.fault_text import parse_value, parse_words
from contract.keys import Keys
from hil.inject import add_arguments, main, send_fault_request
from hil.launcher import free_base_port


def parse(line: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return parser.parse_args(line.split())


@pytest.mark.parametrize(
    ("line", "target", "request_"),
    [
        (
            "slave 3 frame_loss probability=0.2 duration_s=0.5",
            3,
            FrameLossRequest(0.2, duration_s=0.5),
        ),
        (
            "plant push torques_nm=0,5,0,0,0,0 duration_s=0.2",
            PLANT,
            PushRequest((0, 5, 0, 0, 0, 0), 0.2),
        ),
        ("slave 2 drive_fault error_code=0x5530", 2, DriveFaultRequest(0x5530)),
        ("slave 1 clear", 1, ClearRequest()),
        ("plant clear", PLANT, ClearRequest()),
        (
            "slave 6 jitter model=spike:period=100,spike=300us",
            6,
            JitterRequest("spike:period=100,spike=300us"),
        ),
        (
            "--timeout 1 plant payload mass_kg=1 offset_m=0,0,0.05",
            PLANT,
            PayloadRequest(1.0, (0, 0, 0.05)),
        ),
    ],
)
def test_words_give_a_target_and_a_request(line: str, target, request_) -> None:
    args = parse(line)
    assert parse_words(args.target, args.words) == (target, request_)


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("100", 100),
        ("0x5530", 0x5530),
        ("0.2", 0.2),
        ("-1e-3", -1e-3),
        ("0,5,0", [0.0, 5.0, 0.0]),
        ("gaussian:std=100us", "gaussian:std=100us"),
        ("a,b", "a,b"),
        ("none", "none"),
    ],
)
def test_values_are_read_as_json_would_hold_them(text: str, value) -> None:
    assert parse_value(text) == value


@pytest.mark.parametrize(
    ("target", "words", "reason"),
    [
        ("slave", [], "slave number"),
        ("slave", ["9", "clear"], "1..6, got '9'"),
        ("slave", ["x", "clear"], "got 'x'"),
        ("slave", ["3"], "which fault"),
        ("plant", [], "which fault"),
        ("slave", ["3", "frame_loss", "probability"], "key=value"),
        ("slave", ["3", "frame_loss", "=1"], "key=value"),
        ("slave", ["3", "frame_loss", "probability=0.1", "probability=0.2"], "twice"),
        ("slave", ["3", "frame_loss", "probability=2"], "probability must be in [0, 1]"),
        ("slave", ["3", "explode"], "unknown fault 'explode'"),
        ("slave", ["3", "push", "torques_nm=0,0,0,0,0,0", "duration_s=1"], "plant"),
        ("plant", ["drive_fault"], "slave"),
    ],
)
def test_bad_words_are_refused_with_the_reason(target: str, words, reason: str) -> None:
    with pytest.raises(FaultRequestError) as error:
        parse_words(target, words)
    assert reason in str(error.value)


def test_send_checks_the_target_before_sending() -> None:
    # No session is needed: a request its target cannot take never leaves.
    with pytest.raises(FaultRequestError, match="send it to the plant"):
        send_fault_request(None, Keys(), 2, PushRequest([0] * 6, 1.0), 1.0)  # type: ignore[arg-type]


def test_bad_input_exits_2_without_a_session(capsys) -> None:
    assert main(parse("slave 3 frame_loss probability=2")) == 2
    assert "probability must be in [0, 1]" in capsys.readouterr().err
    assert main(parse("--base-port 80 slave 3 clear")) == 2
    assert main(parse("--timeout 0 slave 3 clear")) == 2


def test_nobody_answering_exits_3(capsys) -> None:
    base = free_base_port()
    assert main(parse(f"--base-port {base} --prefix nobody --timeout 0.3 slave 1 clear")) == 3
    assert "no slave 1 under 'nobody'" in capsys.readouterr().err
