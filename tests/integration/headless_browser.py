"""A real headless Chromium, driven over the Chrome DevTools Protocol (a test helper).

No browser-automation package: Chromium is started with ``--remote-debugging-port=0``,
the port it chose is read from ``DevToolsActivePort`` in its profile directory, and
the page is driven with JSON messages over a websocket (``websockets``, which viser
already depends on). Every wait has a timeout; :meth:`HeadlessBrowser.close` ends the
browser's whole process group, which it started.

Usage: ``python -m tests.integration.headless_browser URL OUT.png [SECONDS]`` takes one
screenshot of a page after SECONDS (default 5).
"""

from __future__ import annotations

import base64
import contextlib
import itertools
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

from websockets.sync.client import connect

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",  # runs as root in CI
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-dev-shm-usage",
    "--mute-audio",
)
"""Flags of a headless Chromium in a container."""

START_TIMEOUT_S = 30.0
"""How long Chromium may take to open its DevTools port [s]."""

CALL_TIMEOUT_S = 30.0
"""How long one DevTools command may take [s]."""

CLOSE_TIMEOUT_S = 10.0
"""How long Chromium may take to exit after SIGTERM before it is killed [s]."""


def chromium_path() -> str | None:
    """The Chromium executable on PATH, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


class BrowserError(RuntimeError):
    """The browser did not start, or a DevTools command failed or timed out."""


class HeadlessBrowser:
    """One Chromium with one page; a context manager that always closes it."""

    def __init__(self, width_px: int = 1400, height_px: int = 900) -> None:
        executable = chromium_path()
        if executable is None:
            raise BrowserError("chromium must be installed (apt-get install chromium), got none")
        self._profile = Path(tempfile.mkdtemp(prefix="hil-chromium-"))
        self._process = subprocess.Popen(
            [
                executable,
                *CHROMIUM_FLAGS,
                "--remote-debugging-port=0",
                f"--user-data-dir={self._profile}",
                f"--window-size={width_px},{height_px}",
                "about:blank",
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,  # its renderers and helpers share its process group
        )
        self._ids = itertools.count(1)
        try:
            self._socket = connect(self._page_websocket(), max_size=64 * 1024 * 1024)
            # The page's own size, whatever the window's decorations take.
            self.call(
                "Emulation.setDeviceMetricsOverride",
                width=width_px,
                height=height_px,
                deviceScaleFactor=1,
                mobile=False,
            )
        except Exception:
            self.close()
            raise

    def _page_websocket(self) -> str:
        port_file = self._profile / "DevToolsActivePort"
        deadline = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < deadline:
            if self._process.poll() is not None:
                raise BrowserError(
                    f"chromium must keep running, got exit {self._process.returncode}"
                )
            lines = port_file.read_text().split() if port_file.exists() else []
            if lines:
                try:
                    with urllib.request.urlopen(
                        f"http://127.0.0.1:{lines[0]}/json/list", timeout=5
                    ) as answer:
                        targets = json.loads(answer.read())
                except OSError:
                    targets = []
                pages = [t for t in targets if t.get("type") == "page"]
                if pages:
                    return pages[0]["webSocketDebuggerUrl"]
            time.sleep(0.05)
        raise BrowserError(f"chromium must open its DevTools port within {START_TIMEOUT_S} s")

    def call(self, method: str, **params) -> dict:
        """One DevTools command; its result (events that come meanwhile are ignored)."""
        number = next(self._ids)
        self._socket.send(json.dumps({"id": number, "method": method, "params": params}))
        deadline = time.monotonic() + CALL_TIMEOUT_S
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise BrowserError(f"{method} must answer within {CALL_TIMEOUT_S} s")
            message = json.loads(self._socket.recv(timeout=remaining))
            if message.get("id") == number:
                if "error" in message:
                    raise BrowserError(f"{method} failed: {message['error']}")
                return message.get("result", {})

    def open(self, url: str) -> None:
        """Load ``url`` in the page."""
        self.call("Page.enable")
        self.call("Page.navigate", url=url)

    def evaluate(self, expression: str):
        """The value of a JavaScript expression in the page (JSON-serialisable)."""
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        if "exceptionDetails" in result:
            raise BrowserError(f"{expression!r} raised {result['exceptionDetails']}")
        return result["result"].get("value")

    def screenshot(self, path: Path) -> Path:
        """Save what the page shows now as a PNG."""
        data = self.call("Page.captureScreenshot", format="png")["data"]
        path.write_bytes(base64.b64decode(data))
        return path

    def close(self) -> None:
        """End Chromium and its helpers, and remove its profile."""
        with contextlib.suppress(Exception):
            self._socket.close()
        if self._process.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self._process.pid, signal.SIGTERM)
            try:
                self._process.wait(timeout=CLOSE_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(self._process.pid, signal.SIGKILL)
                self._process.wait(timeout=CLOSE_TIMEOUT_S)
        # Helpers may outlive the main process for a moment.
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self._process.pid, signal.SIGKILL)
        shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self) -> HeadlessBrowser:
        return self

    def __exit__(self, *_exc) -> None:
        self.close()


def main() -> int:
    url, out = sys.argv[1], Path(sys.argv[2])
    seconds = float(sys.argv[3]) if len(sys.argv) > 3 else 5.0
    with HeadlessBrowser() as browser:
        browser.open(url)
        time.sleep(seconds)
        browser.screenshot(out)
    print(f"headless_browser: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
