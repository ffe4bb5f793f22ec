"""Publishes malformed messages on every key of a rig for a while (a test helper).

Usage: python -m tests.integration.fuzzer PREFIX BASE_PORT SECONDS
"""

from __future__ import annotations

import json
import random
import struct
import sys
import time

from contract.keys import Keys
from contract.rig_layout import RigLayout
from contract.session import SessionConfig, open_session, wait_for_links
from contract.wire import HEADER, MAGIC, WIRE_VERSION, MessageType


def malformed(rng: random.Random, kind: MessageType) -> bytes:
    """Random bytes, a truncated header, a wrong version or a wrong size."""
    choice = rng.randrange(4)
    if choice == 0:
        return rng.randbytes(rng.randrange(0, 64))
    if choice == 1:
        return MAGIC + bytes([WIRE_VERSION])
    if choice == 2:
        return HEADER.pack(MAGIC, WIRE_VERSION + 1, kind, 5) + bytes(40)
    return HEADER.pack(MAGIC, WIRE_VERSION, kind, 5) + bytes(rng.randrange(0, 200))


BAD_INJECTIONS = (
    b"\xff\xfe\x00",
    b"{not json",
    b"[]",
    json.dumps({"fault": "explode"}).encode(),
    json.dumps({"fault": "frame_loss", "probability": 2}).encode(),
    json.dumps({"fault": "frame_loss", "probability": "0.1"}).encode(),
    json.dumps({"fault": "push", "torques_nm": [1e9] * 6, "duration_s": 1}).encode(),
    json.dumps({"fault": "push", "torques_nm": [1, 2], "duration_s": 1}).encode(),
    json.dumps({"fault": "jitter", "model": "gaussian:std=-1us"}).encode(),
    json.dumps({"fault": "torque_limit", "per_mille": True}).encode(),
    json.dumps({"fault": "payload", "mass_kg": float("nan")}).encode(),
    json.dumps({"fault": "drive_fault", "error_code": 0x10000}).encode(),
    json.dumps({"fault": "clear", "duration_s": 1.0}).encode(),
)
"""Injection requests every target must refuse (bad JSON, unknown, wrong types,
out of range): none may change the run."""

BAD_COMMANDS = (
    json.dumps({"op": "start", "law": "bogus"}).encode(),
    json.dumps({"op": "start", "speed": 3}).encode(),
    json.dumps({"op": 7}).encode(),
    json.dumps({"op": "enable", "law": "nsc"}).encode(),
    b"\x00" * 20,
)
"""Master commands that must be refused (a one-experiment master refuses any start)."""


def main() -> int:
    prefix, base_port, seconds = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    layout = RigLayout(base_port=base_port, prefix=prefix)
    keys = Keys(prefix)
    session = open_session(SessionConfig(connect=tuple(layout.all_endpoints())))
    wait_for_links(session, len(layout.all_endpoints()), 30.0)
    targets = [
        (keys.output_frame, MessageType.OUTPUT_FRAME),
        (keys.plant_state, MessageType.PLANT_STATE),
    ]
    targets += [(keys.input_frame(s), MessageType.INPUT_FRAME) for s in range(1, 7)]
    targets += [(keys.plant_command(j), MessageType.PLANT_COMMAND) for j in range(1, 7)]
    targets += [(keys.telemetry, MessageType.TELEMETRY)]
    targets += [(keys.input_batch(1, 6), MessageType.INPUT_BATCH)]
    targets += [(keys.plant_command_batch(1, 6), MessageType.PLANT_COMMAND_BATCH)]
    # Out of range: a plant command whose torque is not a number.
    nan_command = HEADER.pack(MAGIC, WIRE_VERSION, MessageType.PLANT_COMMAND, 5) + struct.pack(
        "<BBxxid", 1, 0, 0, float("nan")
    )
    publishers = [(session.declare_publisher(key), kind) for key, kind in targets]
    injection_keys = [keys.inject_slave(s) for s in range(1, 7)] + [keys.inject_plant]
    # What displays and the recorder read: JSON announcements and events.
    json_publishers = [
        session.declare_publisher(key)
        for key in (keys.events, keys.active_faults_plant, keys.active_faults_slave(2))
    ]
    rng = random.Random(1)
    sent = 0
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        for publisher, kind in publishers:
            publisher.put(malformed(rng, kind))
            sent += 1
        publishers[8][0].put(nan_command)
        for slave in range(1, 7):
            list(session.get(keys.mailbox(slave), payload=rng.randbytes(9), timeout=0.2))
        list(session.get(keys.master_command, payload=b"{not json", timeout=0.2))
        list(session.get(keys.master_command, payload=rng.choice(BAD_COMMANDS), timeout=0.2))
        list(session.get(keys.plant_control, payload=b'{"op": 5}', timeout=0.2))
        for key in injection_keys:
            list(session.get(key, payload=rng.choice(BAD_INJECTIONS), timeout=0.2))
        for publisher in json_publishers:
            publisher.put(rng.choice((rng.randbytes(rng.randrange(0, 40)), b"{}", b"[1, 2]")))
        time.sleep(0.01)
    session.close()
    print(f"fuzzer: sent {sent} malformed messages")
    return 0


if __name__ == "__main__":
    sys.exit(main())
