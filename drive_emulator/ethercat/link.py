"""The segment's Ethernet port: a raw AF_PACKET socket bound to one interface.

It receives every EtherCAT frame (EtherType 0x88A4) that arrives on the interface, skips
the frames this host sends itself (Linux shows a packet socket its own outgoing frames
too), and sends replies. Linux only; needs CAP_NET_RAW (root).
"""

from __future__ import annotations

import contextlib
import select
import socket
import struct
import sys
import time
from typing import Final

from contract.errors import ConfigError
from drive_emulator.ethercat.frame import ETHERTYPE

PACKET_OUTGOING: Final = 4
"""sll_pkttype of a frame this host sent."""
_SOL_PACKET: Final = 263
_PACKET_ADD_MEMBERSHIP: Final = 1
_PACKET_MR_PROMISC: Final = 1
RECEIVE_BUFFER: Final = 4 << 20
"""Socket receive buffer [bytes]: frames waiting while the process is busy."""


class EthernetLink:
    """A raw socket on ``interface`` for EtherCAT frames."""

    def __init__(self, interface: str) -> None:
        """Open it; raises ConfigError with the reason (no such interface, not root…)."""
        self.interface = interface
        try:
            self._socket = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETHERTYPE))
        except PermissionError as error:
            raise ConfigError(
                f"a raw socket on {interface} needs root or CAP_NET_RAW ({error})"
            ) from None
        except (AttributeError, OSError) as error:
            raise ConfigError(f"no raw Ethernet sockets here ({error}): Linux only") from None
        try:
            self._socket.bind((interface, 0))
            index = socket.if_nametoindex(interface)
            membership = struct.pack("iHH8s", index, _PACKET_MR_PROMISC, 0, b"")
            self._socket.setsockopt(_SOL_PACKET, _PACKET_ADD_MEMBERSHIP, membership)
            self._socket.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER)
        except OSError as error:
            self._socket.close()
            raise ConfigError(f"cannot open interface {interface!r}: {error}") from None
        self._socket.setblocking(False)
        self.failure: OSError | None = None
        """Why the socket stopped receiving (the interface went away), or None."""

    def fileno(self) -> int:
        return self._socket.fileno()

    def wait(self, timeout_s: float) -> bool:
        """Wait at most ``timeout_s`` for a frame; True if one may be there."""
        if self.failure is not None:
            time.sleep(max(0.0, timeout_s))  # a dead socket would be "readable" forever
            return False
        readable, _, _ = select.select([self._socket], [], [], max(0.0, timeout_s))
        return bool(readable)

    def receive(self) -> bytes | None:
        """The next frame from another host, or None when none is waiting."""
        while True:
            try:
                data, address = self._socket.recvfrom(2048)
            except BlockingIOError:
                return None
            except OSError as error:
                # The interface went away: no frame any more, as with a pulled cable.
                self.failure = error
                print(
                    f"segment: interface {self.interface} failed ({error}); no frame will "
                    "come until the segment is started again",
                    file=sys.stderr,
                    flush=True,
                )
                return None
            if address[2] != PACKET_OUTGOING:
                return data

    def send(self, frame: bytes) -> None:
        """Send a frame (dropped silently if the interface went down, as a cable pulled)."""
        with contextlib.suppress(OSError):
            self._socket.send(frame)

    def close(self) -> None:
        self._socket.close()
