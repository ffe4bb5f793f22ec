"""Publishes malformed messages on every key of a rig for a while (a test helper).

Usage: python -m tests.integration.fuzzer PREFIX BASE_PORT SECONDS
"""

from __future__ import annotations

import random
import struct
import sys
import time

from hil.keys import Keys
from hil.launcher import RigLayout
from hil.session import SessionConfig, open_session, wait_for_links
from hil.wire import HEADER, MAGIC, WIRE_VERSION, MessageType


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
    targets += [(keys.input_batch(1), MessageType.INPUT_BATCH)]
    targets += [(keys.plant_command_batch(1), MessageType.PLANT_COMMAND_BATCH)]
    # Out of range: a plant command whose torque is not a number.
    nan_command = HEADER.pack(MAGIC, WIRE_VERSION, MessageType.PLANT_COMMAND, 5) + struct.pack(
        "<BBxxid", 1, 0, 0, float("nan")
    )
    publishers = [(session.declare_publisher(key), kind) for key, kind in targets]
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
        list(session.get(keys.plant_control, payload=b'{"op": 5}', timeout=0.2))
        time.sleep(0.01)
    session.close()
    print(f"fuzzer: sent {sent} malformed messages")
    return 0


if __name__ == "__main__":
    sys.exit(main())
