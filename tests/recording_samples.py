"""Wire messages and small recordings for the tests of the recorder and of ``hil log``."""

from __future__ import annotations

import io
import json
from pathlib import Path

from contract.wire import (
    InputBatch,
    InputFrame,
    MasterPhase,
    OutputFrame,
    PlantCommand,
    PlantState,
    RxPdo,
    Telemetry,
)
from recorder.log_writer import LogWriter
from recorder.message_queue import TokenChange

PREFIX = "rig"
"""Key prefix of the sample recordings."""

CYCLE_S = 1e-3
"""Their bus cycle [s]."""

SLAVES = 6


def output_frame(cycle: int) -> bytes:
    outputs = tuple(RxPdo(0x0F, 10, 10 * slave + cycle % 7) for slave in range(1, SLAVES + 1))
    return OutputFrame(cycle, cycle * 1_000_000, outputs).encode()


def input_frame(cycle: int, slave: int) -> InputFrame:
    return InputFrame(cycle, slave, 8, 0, 0x1237, 10, 1000 * slave + cycle, 0, -5, 0, 1, 0, 120)


def plant_state(cycle: int) -> bytes:
    values = tuple(0.01 * joint for joint in range(1, SLAVES + 1))
    return PlantState(cycle, cycle * 1_000_000, values, values, values).encode()


def plant_command(cycle: int, joint: int) -> bytes:
    return PlantCommand(cycle, joint, False, 120, 1.5).encode()


def telemetry(cycle: int) -> bytes:
    vector = (0.5,) * SLAVES
    return Telemetry(
        cycle, cycle * 1_000_000, MasterPhase.RUNNING, 6, 6, 0, 0, 0, 900, vector, vector, vector
    ).encode()


def key(topic: str) -> str:
    return f"{PREFIX}/{topic}"


def write_run(
    writer: LogWriter,
    cycles: range,
    skip: dict[str, set[int]] | None = None,
    batched: bool = False,
) -> None:
    """A run's traffic, cycle by cycle: frames, inputs (batched or not), states, telemetry.

    ``skip`` leaves out the cycles it names on a topic (to make gaps).
    """
    skip = skip or {}
    time_ns = 1_700_000_000_000_000_000
    writer.write(TokenChange(key("master/alive"), True, time_ns))
    for cycle in cycles:
        time_ns += 1_000_000
        messages = [("ecat/out", output_frame(cycle))]
        if batched:
            frames = tuple(input_frame(cycle, s) for s in range(1, SLAVES + 1))
            messages.append(("ecat/inputs/1", InputBatch(cycle, frames).encode()))
        else:
            messages += [(f"ecat/in/{s}", input_frame(cycle, s).encode()) for s in range(1, 7)]
        messages += [(f"plant/cmd/{j}", plant_command(cycle, j)) for j in range(1, SLAVES + 1)]
        messages.append(("plant/state", plant_state(cycle)))
        if cycle % 10 == 0:
            messages.append(("telemetry/master", telemetry(cycle)))
        for topic, payload in messages:
            if cycle not in skip.get(topic, set()):
                writer.write_message(key(topic), payload, time_ns)


def master_event(cycle: int, kind: str, text: str) -> bytes:
    content = {"cycle": cycle, "time_s": cycle * CYCLE_S, "source": "master", "kind": kind}
    return json.dumps({**content, "text": text}).encode()


def new_writer(path: Path | None = None) -> tuple[LogWriter, io.BufferedWriter | io.BytesIO]:
    stream = path.open("wb") if path is not None else io.BytesIO()
    writer = LogWriter(stream, PREFIX, CYCLE_S)
    writer.write_rig_metadata(
        {
            "prefix": PREFIX,
            "mode": "lockstep",
            "seed": "7",
            "cycle_s": repr(CYCLE_S),
            "command_line": "test",
            "hil_version": "0.1.0",
            "wire_version": "1",
            "started_utc": "2026-01-01T00:00:00.000+00:00",
            "config": json.dumps({"law": "idc", "seed": 7}),
        }
    )
    return writer, stream


def sample_recording(path: Path, cycles: int = 50, **options) -> None:
    """A complete, cleanly finished recording of ``cycles`` cycles at ``path``."""
    writer, _ = new_writer(path)
    write_run(writer, range(cycles), **options)
    writer.write_message(key("events"), master_event(cycles - 1, "phase", "STOPPED"), 1)
    writer.finish("test over")
