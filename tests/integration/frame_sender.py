"""Sends raw frames on an interface and prints what came back (a test helper).

Usage: python -m tests.integration.frame_sender INTERFACE < frames.json

stdin holds a JSON list of frames in hex; stdout gets a JSON list with, for each, the
first EtherCAT frame received within 50 ms from another sender (hex), or null.
"""

from __future__ import annotations

import json
import select
import socket
import sys
import time

ETHERTYPE = 0x88A4
PACKET_OUTGOING = 4


def main() -> int:
    frames = [bytes.fromhex(text) for text in json.load(sys.stdin)]
    with socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETHERTYPE)) as link:
        link.bind((sys.argv[1], 0))
        replies = []
        for frame in frames:
            link.send(frame)
            reply = None
            deadline = time.monotonic() + 0.05
            while reply is None and (left := deadline - time.monotonic()) > 0:
                if select.select([link], [], [], left)[0]:
                    data, address = link.recvfrom(2048)
                    if address[2] != PACKET_OUTGOING:
                        reply = data.hex()
            replies.append(reply)
    print(json.dumps(replies))
    return 0


if __name__ == "__main__":
    sys.exit(main())
