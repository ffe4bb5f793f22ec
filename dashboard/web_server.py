"""The dashboard's HTTP and websocket server (viser), on exactly the port asked for.

viser moves on to the next port when the one asked for is taken; a dashboard whose
URL was printed before it started must not, so a taken port is an error here.
"""

from __future__ import annotations

import socket
from typing import TYPE_CHECKING

from contract.errors import ConfigError

if TYPE_CHECKING:
    import viser

DEFAULT_HTTP_PORT = 8080
"""Port of the dashboard's web page (viser's own default)."""

DEFAULT_HOST = "127.0.0.1"
"""Address the page is served on: loopback only, since the page will grow commands
(start, stop, fault injection) that nobody else on the network should reach."""


def dashboard_url(host: str, port: int) -> str:
    """The address to open in a browser."""
    shown = "127.0.0.1" if host in ("0.0.0.0", "") else host
    return f"http://{shown}:{port}/"


def check_port_free(host: str, port: int) -> None:
    """Raise ConfigError if ``host:port`` cannot be listened on now."""
    if not 1 <= port <= 65535:
        raise ConfigError(f"dashboard port must be in [1, 65535], got {port}")
    with socket.socket() as probe:
        # As a server socket would be bound: a port left in TIME_WAIT by a dashboard
        # that just stopped is free for the next one.
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind((host, port))
        except OSError as error:
            raise ConfigError(
                f"dashboard port {host}:{port} must be free, got: {error.strerror}; "
                "choose another with --dashboard-port (hil up) or --port (hil dashboard)"
            ) from error


def start_web_server(host: str, port: int) -> viser.ViserServer:
    """A running viser server on ``host:port``, or ConfigError if that port is taken."""
    import viser  # here, not at the top: ``hil``'s option parsing needs this module's constants

    check_port_free(host, port)
    server = viser.ViserServer(host=host, port=port, verbose=False)
    if server.get_port() != port:
        # Taken between the check and the bind: viser fell back to another port.
        taken = server.get_port()
        server.stop()
        raise ConfigError(f"dashboard port {port} must be free, got taken (viser chose {taken})")
    return server
