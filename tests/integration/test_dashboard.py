"""The web dashboard end to end, as a user sees it: ``hil up``, then the page in a real
headless Chromium. What is checked is read from the page's DOM (the values it shows)
and its plot canvases; screenshots are kept in the test's directory (and copied to
``$HIL_SCREENSHOT_DIR`` when set) for a person to look at."""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from contract.rig_layout import ROLES
from hil.launcher import free_base_port
from tests.integration.conftest import assert_nothing_left, bound_ports
from tests.integration.headless_browser import HeadlessBrowser, chromium_path

pytestmark = pytest.mark.integration

PAGE_TIMEOUT_S = 60.0
"""Bring-up and dashboard start-up together, on a busy 2-core machine [s]."""

MOTION_WAIT_S = 2.0
"""Time between two readings of the page [s]: the joint test trajectory moves every
joint by degrees in that time, even in a slow lockstep rig."""


def _require_chromium() -> None:
    if chromium_path() is None:
        # CI installs it (.ci/run); a developer without it is told, not failed.
        if os.environ.get("CI"):
            pytest.fail("chromium must be installed in CI (.ci/run installs it)")
        pytest.skip("chromium is not installed (apt-get install chromium)")


def _wait_for_page(url: str, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(url, timeout=2) as answer:
                if answer.status == 200:
                    return
        except OSError:
            pass
        time.sleep(0.3)
    raise AssertionError(f"no page at {url} within {timeout_s} s")


def _fields(browser: HeadlessBrowser) -> dict[str, str]:
    """Every value the page shows, by its data-field name."""
    return browser.evaluate(
        "Object.fromEntries(Array.from(document.querySelectorAll('[data-field]'))"
        ".map(e => [e.dataset.field, e.textContent]))"
    )


def _plot_images(browser: HeadlessBrowser) -> list[str]:
    """A digest of what each uPlot canvas shows."""
    images = browser.evaluate(
        "Array.from(document.querySelectorAll('.uplot canvas')).map(c => c.toDataURL())"
    )
    return [hashlib.sha256(image.encode()).hexdigest() for image in images]


def _wait_for_fields(browser: HeadlessBrowser, predicate, timeout_s: float, what: str):
    deadline = time.monotonic() + timeout_s
    fields: dict[str, str] = {}
    while time.monotonic() < deadline:
        fields = _fields(browser)
        if predicate(fields):
            return fields
        time.sleep(0.3)
    raise AssertionError(f"the page did not show {what} within {timeout_s} s: {fields}")


def _keep(screenshot: Path) -> None:
    target = os.environ.get("HIL_SCREENSHOT_DIR")
    if target:
        Path(target).mkdir(parents=True, exist_ok=True)
        shutil.copy(screenshot, Path(target) / screenshot.name)


@contextlib.contextmanager
def _page_of_a_running_rig(rig):
    """``hil up`` with its dashboard, and the page open in a headless browser."""
    _require_chromium()
    url = f"http://127.0.0.1:{rig.dashboard_port}/"
    rig.start("up", "--drive-host")
    _wait_for_page(url, PAGE_TIMEOUT_S)
    with HeadlessBrowser() as browser:
        browser.open(url)
        yield browser, url


def test_the_dashboard_shows_the_rig_moving_and_stops_with_it(rig):
    with _page_of_a_running_rig(rig) as (browser, url):
        first = _wait_for_fields(
            browser,
            lambda f: (
                f.get("phase") == "RUNNING"
                and f.get("law") == "idc"
                and f.get("drive-6-cia402-state") == "OPERATION_ENABLED"
            ),
            PAGE_TIMEOUT_S,
            "a running master, its status and six enabled drives",
        )
        # The browser's notice that it renders WebGL in software (no GPU here) would
        # hide part of the screenshots.
        browser.evaluate(
            "document.querySelectorAll('.mantine-Notification-closeButton').forEach(b => b.click())"
        )
        plots_before = _plot_images(browser)
        browser.screenshot(rig.out / "dashboard_first.png")
        time.sleep(MOTION_WAIT_S)
        second = _wait_for_fields(
            browser,
            lambda f: int(f.get("cycle", "0")) > int(first["cycle"]),
            10.0,
            "a later cycle",
        )
        plots_after = _plot_images(browser)
        _keep(browser.screenshot(rig.out / "dashboard.png"))
        _keep(rig.out / "dashboard_first.png")

    # The master panel: telemetry and the status query.
    assert second["link"] == "live"
    # hil up paces lockstep to the wall clock, and the panel says so.
    assert second["mode"] == "lockstep, paced to the clock" and second["model"] == "nominal"
    assert second["cycle-time-ms"] == "1.000 ms"
    assert second["trajectory"] == "joint_test"
    assert second["working-counter"] == "18/18"
    assert second["decode-errors"] == "0"
    # The arm moves: the displayed measured positions change.
    moved = [
        abs(float(second[f"measured-deg-{j}"]) - float(first[f"measured-deg-{j}"]))
        for j in range(1, 7)
    ]
    assert max(moved) > 0.1, (first, second)
    # Both plots were redrawn.
    assert len(plots_before) == len(plots_after) == 2
    assert all(b != a for b, a in zip(plots_before, plots_after, strict=True))
    # Each drive, from the master's slave telemetry.
    for slave in range(1, 7):
        assert second[f"drive-{slave}-al-state"] == "OP"
        assert second[f"drive-{slave}-cia402-state"] == "OPERATION_ENABLED"
        assert second[f"drive-{slave}-statusword"].startswith("0x")
        assert second[f"drive-{slave}-torque-per-mille"].endswith("‰")

    rig.process.send_signal(signal.SIGINT)
    assert rig.wait(60) == 0, rig.output()
    assert_nothing_left(rig)  # the rig's ports and the dashboard's HTTP port
    output = rig.output()
    assert f"dashboard {url}" in output  # hil up's start line
    assert "dashboard: stopped (SIGINT)" in output


_CLICK = """(text) => {
  const button = Array.from(document.querySelectorAll('button'))
    .find(b => b.textContent.trim() === text);
  if (!button) return false;
  button.click();
  return true;
}"""

_CHOOSE = """([label, option]) => {
  const name = Array.from(document.querySelectorAll('label'))
    .find(l => l.textContent.trim() === label);
  const input = name && document.getElementById(name.htmlFor);
  if (!input) return 'no dropdown ' + label;
  input.click();  // opens it; its options are in the page from then on
  const choice = Array.from(document.querySelectorAll('[role=option]'))
    .find(o => o.textContent.trim() === option);
  if (!choice) return 'no option ' + option;
  choice.click();
  return input.id;
}"""


def _click(browser: HeadlessBrowser, button: str) -> None:
    assert browser.evaluate(f"({_CLICK})({json.dumps(button)})"), f"no button {button!r}"


def _choose(browser: HeadlessBrowser, label: str, option: str) -> None:
    input_id = browser.evaluate(f"({_CHOOSE})({json.dumps([label, option])})")
    assert not input_id.startswith("no "), input_id
    value = f"document.getElementById({json.dumps(input_id)}).value"
    deadline = time.monotonic() + 5.0
    while browser.evaluate(value) != option:  # the page re-renders on its own time
        assert time.monotonic() < deadline, f"{label} shows {browser.evaluate(value)!r}"
        time.sleep(0.1)
    browser.evaluate("document.activeElement && document.activeElement.blur()")  # close it


def _page_says(browser: HeadlessBrowser, text: str, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if browser.evaluate(f"document.body.innerText.includes({json.dumps(text)})"):
            return
        time.sleep(0.2)
    raise AssertionError(f"the page never said {text!r}")


def test_the_page_starts_stops_injects_a_drive_fault_and_recovers(rig):
    """A user at the page: refused start, stop, a law switch, a drive fault, recovery."""
    with _page_of_a_running_rig(rig) as (browser, _url):
        _wait_for_fields(
            browser,
            lambda f: f.get("phase") == "RUNNING" and f.get("law") == "idc",
            PAGE_TIMEOUT_S,
            "the default run",
        )
        # A start while a run is in progress is refused, and the page says why.
        _click(browser, "Start")
        _page_says(browser, "refused: a run is in progress", 15.0)

        _click(browser, "Stop")
        _page_says(browser, "run stopped", 15.0)
        stopped = _wait_for_fields(
            browser,
            lambda f: f.get("phase") == "IDLE" and "result-law-1" in f,
            PAGE_TIMEOUT_S,
            "the idle master and the first run's result",
        )
        assert stopped["result-law-1"] == "idc"
        assert float(stopped["result-mrmse-joint-deg-1"]) > 0.0

        # Another law: the master's state shows it.
        _choose(browser, "law", "nsc")
        _choose(browser, "reference", "Joint test (until stopped)")
        _click(browser, "Start")
        _wait_for_fields(
            browser,
            lambda f: f.get("phase") == "RUNNING" and f.get("law") == "nsc",
            PAGE_TIMEOUT_S,
            "NSC running",
        )

        # A drive fault on slave 3: the drive panel shows it, the master stops safely.
        _choose(browser, "target", "slave 3")
        _choose(browser, "fault", "drive_fault")
        _click(browser, "Inject")
        _page_says(browser, "injected drive_fault into slave 3", 15.0)
        faulted = _wait_for_fields(
            browser,
            lambda f: (
                f.get("drive-3-cia402-state") == "FAULT"
                and f.get("phase") == "IDLE"
                and "result-law-2" in f
            ),
            PAGE_TIMEOUT_S,
            "drive 3 in Fault and the master idle after its safety stop",
        )
        assert faulted["drive-3-error-code"] == "0x2310"
        assert faulted["result-reference-2"].endswith("(error)")
        assert faulted["error"].startswith("a drive left Operation enabled: slave 3 ")
        assert "0x2310" in faulted["error"]
        _keep(browser.screenshot(rig.out / "dashboard_fault.png"))

        # Fault reset and re-enable from the page: every drive enabled again, holding.
        _click(browser, "Fault reset & enable")
        recovered = _wait_for_fields(
            browser,
            lambda f: (
                f.get("phase") == "RUNNING"
                and f.get("trajectory") == "hold"
                and all(
                    f.get(f"drive-{s}-cia402-state") == "OPERATION_ENABLED" for s in range(1, 7)
                )
            ),
            PAGE_TIMEOUT_S,
            "every drive enabled again, holding the pose",
        )
        assert recovered["drive-3-error-code"] == "0x0000"

        # Jitter on slave 2 from the page: its card says what acts, and its Sync0
        # offsets move; a clear ends it.
        _choose(browser, "target", "slave 2")
        _choose(browser, "fault", "jitter")
        _click(browser, "Inject")
        jittered = _wait_for_fields(
            browser,
            lambda f: (
                f.get("drive-2-injected", "").startswith("jitter model=gaussian:std=100us")
                and f.get("drive-2-sync0-offset-us") not in (None, "0.0 µs")
            ),
            PAGE_TIMEOUT_S,
            "slave 2's injected jitter and its Sync0 offsets",
        )
        assert jittered["drive-1-injected"] == "none"
        _keep(browser.screenshot(rig.out / "dashboard_recovered.png"))
        _choose(browser, "fault", "clear")
        _click(browser, "Inject")
        _wait_for_fields(
            browser,
            lambda f: f.get("drive-2-injected") == "none",
            PAGE_TIMEOUT_S,
            "slave 2 without injected faults",
        )

    rig.process.send_signal(signal.SIGINT)
    assert rig.wait(60) == 0, rig.output()
    assert_nothing_left(rig)


def test_up_refuses_a_taken_dashboard_port_before_starting_anything(rig):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", rig.dashboard_port))
        taken.listen()
        rig.start("up")
        assert rig.wait(60) == 2
    output = rig.output()
    assert f"dashboard port 127.0.0.1:{rig.dashboard_port} must be free" in output, output
    assert not (rig.out / "logs").exists()  # nothing was started


def test_the_dashboard_alone_serves_its_page_without_a_rig_and_stops_on_sigterm(tmp_path):
    """``hil dashboard`` before any rig is up: the page is there, and SIGTERM frees it."""
    base_port = free_base_port(count=len(ROLES) + 3)
    port = base_port + len(ROLES) + 2
    log_path = tmp_path / "dashboard.log"
    with log_path.open("w") as log:
        process = subprocess.Popen(
            [
                *(sys.executable, "-m", "hil.cli", "dashboard", "--prefix", "tnorig"),
                *("--base-port", str(base_port), "--port", str(port)),
            ],
            stdout=log,
            stderr=subprocess.STDOUT,
        )
        try:
            _wait_for_page(f"http://127.0.0.1:{port}/", PAGE_TIMEOUT_S)
            process.send_signal(signal.SIGTERM)
            assert process.wait(timeout=30) == 0
        finally:
            if process.poll() is None:
                process.kill()
                process.wait(timeout=30)
    text = log_path.read_text()
    assert "dashboard: stopped (SIGTERM)" in text, text
    assert bound_ports(base_port, (port,)) == []  # its page port freed, no rig port taken
