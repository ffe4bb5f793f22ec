"""The rig across hosts: each process in a network namespace of its own, with its own
address, joined by veth pairs to a bridge, started from a deployment file
(``hil.deployment``). A lockstep run there must give the bits of the same run on
loopback: the network between the processes changes nothing but the timing.

Every process listens at its host's address, which exists only inside that host's
namespace: a process that did not run there could not have bound it, and the run would
have failed.
"""

from __future__ import annotations

import json
import signal
import subprocess
import time
import urllib.request

import pytest

from controller.master.bus_cycle import MasterConfig
from hil.local_rig import local_experiment
from tests.integration.conftest import (
    all_enabled,
    assert_nothing_left,
    rig_processes,
    without_timing,
)
from tests.integration.network_namespaces import make_hosts

pytestmark = pytest.mark.integration

HOSTS = ["controller", "arm", "drives", "observer", "display"]
"""The master; the plant; the drives (six processes, or the drive host); the recorder;
the dashboard."""


@pytest.fixture
def hosts():
    network = make_hosts(HOSTS)
    try:
        yield network
    finally:
        network.remove()
        assert network.leftovers() == [], "the test's namespaces or bridge were left behind"


def write_deployment(path, hosts, rig, launch: bool = True, rig_table: str = "") -> str:
    """A deployment file placing each process in its namespace (``launch``: with the
    command that starts it there from this one), with ``rig_table``'s lines as its
    ``[rig]`` table."""
    lines = [f'prefix = "{rig.prefix}"', f"base_port = {rig.base_port}", ""]
    for name in HOSTS:
        lines += [f"[hosts.{name}]", f'address = "{hosts.addresses[name]}"']
        if launch:
            lines.append(f"launch = {json.dumps(hosts.launch(name))}")
        lines.append("")
    lines += [
        "[processes]",
        'master = "controller"',
        'plant = "arm"',
        'drives = "drives"',
        'recorder = "observer"',
        'dashboard = "display"',
    ]
    if rig_table:
        lines += ["", "[rig]", rig_table]
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def test_a_lockstep_run_across_hosts_gives_the_bits_of_the_same_run_on_loopback(
    rig, hosts, tmp_path
):
    arguments = ("--duration", "2", "--seed", "7")
    assert rig.run(*arguments) == 0, rig.output()
    on_loopback = without_timing(rig.result())
    assert on_loopback["error"] is None and on_loopback["cycles"] == 2001
    assert_nothing_left(rig)

    deployment = write_deployment(tmp_path / "rig.toml", hosts, rig)
    recording = tmp_path / "hosts.mcap"
    code = rig.run(*arguments, "--deployment", deployment, "--record", str(recording))
    assert code == 0, rig.output()
    assert without_timing(rig.result()) == on_loopback
    assert recording.stat().st_size > 0
    assert_nothing_left(rig)

    # The batching drive host across hosts: the same bits again.
    assert rig.run(*arguments, "--drive-host", "--deployment", deployment) == 0, rig.output()
    assert without_timing(rig.result()) == on_loopback
    assert_nothing_left(rig)


def test_up_across_hosts_serves_the_dashboard_at_its_host_and_status_sees_every_process(
    rig, hosts, tmp_path
):
    deployment = write_deployment(tmp_path / "rig.toml", hosts, rig)
    rig.start("up", "--deployment", deployment)

    def enabled():
        # Asked from another host than any of the rig's: the observer's namespace.
        observer = tuple(hosts.launch("observer"))
        return all_enabled(rig.status("--deployment", deployment, launch=observer))

    try:
        report = rig.wait_for(enabled, 90, "eight processes on three hosts, six slaves enabled")
        assert report["plant"]["live_joints"] == [1, 2, 3, 4, 5, 6]
        # The page is served at the dashboard's host's address, on its own network.
        page = f"http://{hosts.addresses['display']}:{rig.dashboard_port}/"
        html = rig.wait_for(lambda: _fetch(page), 60, f"the dashboard's page at {page}")
        assert "<html" in html.lower() or "<!doctype" in html.lower(), html[:200]
    finally:
        rig.process.send_signal(signal.SIGINT)
    assert rig.wait(60) == 0, rig.output()
    assert "run ended in error" not in rig.output()
    deadline = time.monotonic() + 10
    while rig_processes(rig.prefix) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert rig_processes(rig.prefix) == []


def test_each_host_starts_its_own_processes_and_the_run_gives_the_same_bits(rig, hosts, tmp_path):
    """As a user deploys it: ``hil up --host NAME`` on each host, the run on the master's."""
    # What describes the rig is the file's, for every host: no option repeats it.
    deployment = write_deployment(tmp_path / "rig.toml", hosts, rig, False, "seed = 7")
    servers = {}
    for name in ("arm", "drives", "observer"):
        log = (tmp_path / f"{name}.log").open("w")
        command = rig.command("up", "--deployment", deployment, "--host", name)
        command[command.index("--log-dir") + 1] = str(tmp_path / f"{name}-logs")
        servers[name] = (
            subprocess.Popen([*hosts.launch(name), *command], stdout=log, stderr=subprocess.STDOUT),
            log,
        )
    try:
        code = rig.run(
            "--duration",
            "2",
            "--deployment",
            deployment,
            "--host",
            "controller",
            launch=tuple(hosts.launch("controller")),
        )
        assert code == 0, rig.output()
        local = local_experiment(MasterConfig(duration_s=2.0, seed=7))
        assert without_timing(rig.result()) == without_timing(local)
        for name, (server, _) in servers.items():
            assert server.poll() is None, f"hil up --host {name} exited with {server.returncode}"
    finally:
        for server, _ in servers.values():
            server.send_signal(signal.SIGINT)
        codes = {name: server.wait(60) for name, (server, _) in servers.items()}
        for _, log in servers.values():
            log.close()
    logs = "\n".join((tmp_path / f"{n}.log").read_text() for n in servers)
    assert codes == {"arm": 0, "drives": 0, "observer": 0}, logs
    # Each launcher said which of the file's processes are its host's.
    assert "host 'arm' of" in logs and "(plant)" in logs, logs
    assert "host 'observer' of" in logs and "(recorder)" in logs, logs
    assert_nothing_left(rig)


def _fetch(url: str) -> str | None:
    try:
        with urllib.request.urlopen(url, timeout=2) as response:
            return response.read().decode(errors="replace")
    except OSError:
        return None
