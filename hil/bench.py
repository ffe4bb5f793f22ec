"""``hil bench``: what the distributed rig costs, and what it holds in real time, measured
in one run, each figure beside its in-process or machine reference from the same run.

Figures (JSON keys):

* ``inprocess_cycles_per_s``: the master, drive and plant code in one process with no
  zenoh between them (:mod:`hil.local_rig`), the work alone: every other figure is to be
  read beside it, because this machine's speed drifts from day to day;
* ``lockstep_cycles_per_s`` (8 processes) and ``lockstep_drive_host_cycles_per_s`` (one
  batching drive host, 3 processes), and ``ratio``, the first over the in-process rate;
  ``lockstep_tls_cycles_per_s``: the 8 processes as a secure rig (``--tls``, certificates
  of a throw-away CA), the price of TLS with mutual authentication;
* ``floors``: per profile, the in-process cycle [µs] beside its *work floor*, its C calls
  in a bare loop (:mod:`hil.cycle_floor`), and ``times_the_floor``; with the messaging
  benchmark, ``messaging_us``: the *messaging floor* of a lockstep cycle per layout (its
  message ends times a quarter of the rig's round trip's CPU);
* ``messages``: the messaging micro-benchmark (:mod:`hil.message_bench`);
* ``realtime``: per layout (``drive_host``, ``processes``) and cycle time [ms], a realtime
  run that never safety-stops on short working counters, so that every cycle is measured:
  ``short_wkc_fraction`` (cycles whose working counter was short), the master's wake-up
  ``lateness_us`` (p50, p99, p99.9, max), its ``cpu_share`` (all its threads over its
  loop, as a share of one CPU), ``cpu_shares`` (the plant's and each drive process's,
  from the master's start to its end), ``plant_state_age`` (the plant state's age at the
  drives' Sync0s, the worst drive process's: :func:`hil.soak.state_ages`), ``error`` (a
  drive fault ends the run all the same), and from the same run, the machine's own limit
  (:mod:`hil.machine_limit`): ``cyclictest`` (wake-up lateness and ``late_fraction``, the
  share of wake-ups later than half a cycle) and ``steal_share``;
  ``shortest_holding_cycle_ms`` per layout is the shortest cycle whose run had at most
  :data:`HOLDING_SHORT_WKC` short working counters;
* ``realtime_tracking``: NSC on case I, drive host, realtime at 1 ms against the same run
  in lockstep (``mrmse_joint_deg`` of each and their ratio);
* ``realtime_dashboard``: short working counters of a realtime drive-host run without and
  with the dashboard and a page reader;
* ``ethercat``: the EtherCAT segment's processing per frame in-process, and the round trip
  and working counters a pysoem master sees at 1 kHz over a veth pair (:mod:`hil.ethercat_bench`);
* ``profile``: what the realistic profile (:mod:`contract.profile`) costs: medians of
  interleaved lockstep runs of the 8 processes with the ideal and the realistic profile
  (``lockstep_ideal_cycles_per_s``, ``lockstep_realistic_cycles_per_s``), the median of
  the pairs' relative costs (``realistic_lockstep_cost``), and the same in-process;
* ``lockstep_without_dashboard_cycles_per_s``, ``lockstep_with_dashboard_cycles_per_s``:
  medians of interleaved lockstep runs without and with the dashboard running and a
  client reading its page (:class:`PageReader`), and ``dashboard_slowdown``, the
  relative difference.
"""

from __future__ import annotations

import contextlib
import json
import os
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

from contract.pacing import Pacing
from contract.process import REALTIME_PRIORITIES
from contract.rig_layout import DASHBOARD_ROLE, ROLES, RigLayout
from controller.experiments.run_record import MASTER_RESULT_FILE
from controller.master.bus_cycle import MasterConfig
from hil.cycle_floor import messaging_floor_us, work_floor_us
from hil.launcher import Launcher, free_base_port
from hil.local_rig import local_master
from hil.machine_limit import (
    cpu_times,
    cyclictest_available,
    read_cyclictest,
    start_cyclictest,
    steal_share,
)
from hil.message_bench import run_message_bench
from hil.soak import ProcessSampler, state_ages


class PageReader:
    """A client of the dashboard's page that reads everything it is sent, and drops it.

    What a browser costs the dashboard (the same websocket messages, sent to one more
    client) without what it costs the machine to render them: on a user's set-up the
    browser runs elsewhere, while here a headless browser's software WebGL would take
    the CPU the rig measures. ``received_bytes`` shows that it was being fed.
    """

    def __init__(self, port: int, timeout_s: float = 30.0) -> None:
        import viser
        from websockets.sync.client import connect

        deadline = time.monotonic() + timeout_s
        while True:
            try:
                self._connection = connect(
                    f"ws://127.0.0.1:{port}",
                    subprotocols=[f"viser-v{viser.__version__}"],
                    max_size=None,
                    open_timeout=2.0,
                )
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        # viser counts a client as connected (and the dashboard sends it updates) once
        # its first camera pose arrives, as a browser sends on opening the page.
        self._connection.send(_camera_message())
        self.received_bytes = 0
        self._thread = threading.Thread(target=self._read, name="page-reader", daemon=True)
        self._thread.start()

    def _read(self) -> None:
        from websockets.exceptions import ConnectionClosed

        # Lowest priority for this thread alone (Linux schedules threads): the reader
        # stands for a browser, which on a user's set-up runs on another machine.
        with contextlib.suppress(OSError, AttributeError):
            os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
        try:
            for message in self._connection:
                self.received_bytes += len(message)
        except ConnectionClosed:
            pass

    def close(self) -> None:
        self._connection.close()
        self._thread.join(timeout=5.0)


def _camera_message() -> bytes:
    """A browser's first message: its camera pose (viser's own message class)."""
    import msgspec.msgpack
    from viser._messages import ViewerCameraMessage

    camera = ViewerCameraMessage(
        wxyz=(1.0, 0.0, 0.0, 0.0),
        position=(1.0, -0.9, 0.7),
        fov=1.0,
        near=0.01,
        far=100.0,
        image_height=900,
        image_width=1400,
        look_at=(0.25, 0.0, 0.3),
        up_direction=(0.0, 0.0, 1.0),
    )
    return msgspec.msgpack.encode(camera.as_serializable_dict())


HOLDING_SHORT_WKC = 0.001
"""A layout holds a cycle time when at most this share of its cycles had a short working
counter."""


def _rig_run(
    mode: Pacing,
    duration_s: float,
    directory: Path,
    drive_host: bool = False,
    dashboard: bool = False,
    cycle_ms: float = 1.0,
    experiment: tuple[str, ...] = (),
    safety_stop: bool = False,
    tls: str | None = None,
    profile: str = "ideal",
) -> dict:
    """One run of the full rig; realtime runs never safety-stop on short working counters
    (unless ``safety_stop``), so that every cycle is measured.

    With ``dashboard``, the dashboard runs beside it with a :class:`PageReader` connected
    from before the first cycle to after the last; the result gains ``page_bytes``.
    ``experiment`` are further options of the master (law, case); ``tls``, a ``hil certs``
    directory for a secure rig.
    """
    layout = RigLayout(
        base_port=free_base_port(count=len(ROLES) + 3),
        prefix="bench",
        transport="tls" if tls else "tcp",
    )
    reader = None
    failures = "10" if mode is Pacing.LOCKSTEP or safety_stop else "0"
    statistics = directory / "statistics"
    with Launcher(layout, directory / "logs", tls=tls) as launcher:
        launcher.start_peers(
            mode.value,
            0,
            cycle_ms,
            plant_args=["--profile", profile],
            drive_args=["--profile", profile, "--statistics-dir", str(statistics)],
            drive_host=drive_host,
        )
        if dashboard:
            port = layout.base_port + len(ROLES) + 2
            launcher.start(DASHBOARD_ROLE, "dashboard", ["--mode", mode.value, "--port", str(port)])
            reader = PageReader(port)
        arguments = ["--mode", mode.value, "--cycle-ms", repr(cycle_ms), "--out", str(directory)]
        arguments += ["--max-consecutive-failures", failures, *experiment]
        if "--case" not in experiment:
            arguments += ["--duration", repr(duration_s)]
        master = launcher.start("master", "controller", arguments)
        processes = ProcessSampler(period_s=0.0)
        processes.observe(launcher)
        master.process.wait(timeout=duration_s * 20 + 120)
        processes.observe(launcher)
        if reader is not None:
            reader.close()
        launcher.stop("master")
    # The master's own record is all a benchmark needs: no referee, no truth.
    result = json.loads((directory / MASTER_RESULT_FILE).read_text())
    if reader is not None:
        result["page_bytes"] = reader.received_bytes
    # From the master's start to its end, every thread of each process (the master's
    # own figure in its result covers its loop alone).
    result["cpu_shares"] = processes.cpu_shares()
    result["plant_state_age"] = state_ages(statistics)
    if result["error"] and mode is Pacing.LOCKSTEP:
        raise RuntimeError(f"{mode.value} benchmark run failed: {result['error']}")
    return result


def _realtime_point(drive_host: bool, cycle_ms: float, duration_s: float, root: Path) -> dict:
    """A realtime run of one layout at one cycle time, with cyclictest beside it."""
    interval_us = round(cycle_ms * 1e3)
    name = f"{'drive_host' if drive_host else 'processes'}-{cycle_ms:g}ms"
    directory = root / name
    directory.mkdir(parents=True)
    tester = None
    histogram = directory / "cyclictest.json"
    if cyclictest_available():
        # From before the rig starts to after it stops: the whole run under the same load.
        tester = start_cyclictest(
            interval_us, duration_s + 15, REALTIME_PRIORITIES["master"] + 1, histogram
        )
    before = cpu_times()
    result = _rig_run(Pacing.REALTIME, duration_s, directory, drive_host, cycle_ms=cycle_ms)
    steal = steal_share(before, cpu_times())
    machine: dict = {"cyclictest": None}
    if tester is not None:
        tester.terminate()
        tester.wait(timeout=30)
        with contextlib.suppress(OSError, ValueError, KeyError):
            machine["cyclictest"] = read_cyclictest(histogram, interval_us).to_dict()
    timing = result["timing"]
    return {
        "cycle_ms": cycle_ms,
        "bus_cycles": result["bus_cycles"],
        "short_wkc_fraction": round(result["wkc_errors"] / max(1, result["bus_cycles"]), 6),
        "lateness_us": {k: round(v, 1) for k, v in timing["lateness_us"].items()},
        "cpu_share": round(timing["cpu_share"], 3),
        "cpu_shares": result["cpu_shares"],
        "plant_state_age": result["plant_state_age"],
        "error": result["error"],
        "steal_share": round(steal, 4),
        **machine,
    }


def _realtime(cycles_ms: list[float], duration_s: float, root: Path) -> dict:
    """Every layout at every cycle time, and the shortest cycle each holds."""
    figures: dict = {}
    for drive_host in (True, False):
        layout = "drive_host" if drive_host else "processes"
        points = []
        for cycle_ms in cycles_ms:
            print(f"bench: realtime, {layout}, {cycle_ms:g} ms, {duration_s} s…", file=sys.stderr)
            points.append(_realtime_point(drive_host, cycle_ms, duration_s, root))
        holding = [
            p["cycle_ms"]
            for p in points
            if p["short_wkc_fraction"] <= HOLDING_SHORT_WKC and not p["error"]
        ]
        figures[layout] = {
            "runs": points,
            "shortest_holding_cycle_ms": min(holding) if holding else None,
        }
    return figures


def _realtime_tracking(root: Path) -> dict:
    """NSC on case I, drive host, realtime at 1 ms (with the default safety stop) against
    the same run in lockstep."""
    experiment = ("--law", "nsc", "--case", "1")
    print("bench: NSC on case I, realtime and lockstep…", file=sys.stderr)
    realtime = _rig_run(
        Pacing.REALTIME, 12.0, root / "nsc-realtime", True, experiment=experiment, safety_stop=True
    )
    lockstep = _rig_run(Pacing.LOCKSTEP, 12.0, root / "nsc-lockstep", True, experiment=experiment)
    ratio = None
    if realtime["mrmse_joint_deg"] is not None and lockstep["mrmse_joint_deg"]:
        ratio = round(realtime["mrmse_joint_deg"] / lockstep["mrmse_joint_deg"], 3)
    return {
        "realtime_mrmse_joint_deg": realtime["mrmse_joint_deg"],
        "lockstep_mrmse_joint_deg": lockstep["mrmse_joint_deg"],
        "ratio": ratio,
        "realtime_short_wkc_fraction": round(
            realtime["wkc_errors"] / max(1, realtime["bus_cycles"]), 6
        ),
        "realtime_error": realtime["error"],
    }


def _realtime_dashboard(cycle_ms: float, duration_s: float, root: Path) -> dict:
    """Short working counters of a realtime drive-host run without and with the dashboard."""
    figures = {}
    for dashboard in (False, True):
        print(
            f"bench: realtime, drive host, {cycle_ms:g} ms, dashboard {dashboard}…",
            file=sys.stderr,
        )
        name = f"realtime-dashboard-{dashboard}"
        result = _rig_run(
            Pacing.REALTIME, duration_s, root / name, True, dashboard=dashboard, cycle_ms=cycle_ms
        )
        key = "with_dashboard" if dashboard else "without_dashboard"
        figures[f"{key}_short_wkc_fraction"] = round(
            result["wkc_errors"] / max(1, result["bus_cycles"]), 6
        )
    figures["cycle_ms"] = cycle_ms
    return figures


def _interleaved_pairs(pairs: int, what: str, duration_s: float, run) -> tuple[list, list]:
    """``pairs`` pairs of lockstep runs, ``run(variant, name)`` → the result, without and
    with the variant.

    The two runs of a pair follow each other, in alternating order from pair to pair, so
    that a machine busy for a while, or a drift, weighs on both alike. Returns the
    baseline's and the variant's results, pair by pair.
    """
    baseline, variant = [], []
    for pair in range(pairs):
        print(f"bench: {what}, pair {pair + 1}/{pairs}, {duration_s} s each…", file=sys.stderr)
        results = {}
        for chosen in (False, True) if pair % 2 == 0 else (True, False):
            results[chosen] = run(chosen, f"{'variant' if chosen else 'baseline'}-{pair}")
        baseline.append(results[False])
        variant.append(results[True])
    return baseline, variant


def _rates(results: list[dict]) -> list[float]:
    return [result["timing"]["cycles_per_s"] for result in results]


def _slowdowns(baseline: list[dict], variant: list[dict]) -> list[float]:
    return [1.0 - b / a for a, b in zip(_rates(baseline), _rates(variant), strict=True)]


def _dashboard_cost(duration_s: float, root: Path, pairs: int) -> dict:
    """Lockstep cycles/s without and with the dashboard and a page reader, in pairs:
    the medians of each, and the median of the pairs' relative slowdowns."""
    plain, watched = _interleaved_pairs(
        pairs,
        "dashboard cost",
        duration_s,
        lambda dashboard, name: _rig_run(
            Pacing.LOCKSTEP, duration_s, root / f"dashboard-{name}", dashboard=dashboard
        ),
    )
    slowdowns = _slowdowns(plain, watched)
    return {
        "lockstep_without_dashboard_cycles_per_s": round(statistics.median(_rates(plain)), 1),
        "lockstep_with_dashboard_cycles_per_s": round(statistics.median(_rates(watched)), 1),
        "dashboard_slowdown": round(statistics.median(slowdowns), 4),
        "dashboard_slowdowns": [round(value, 4) for value in slowdowns],
        "dashboard_page_bytes_per_run": round(
            statistics.median(result["page_bytes"] for result in watched)
        ),
    }


def _profile_cost(duration_s: float, root: Path, pairs: int) -> dict:
    """What the realistic profile costs: lockstep cycles/s of the 8 processes with the
    ideal and the realistic profile in pairs, and in-process beside them (its medians,
    and the median of the pairs' relative costs)."""
    ideal, realistic = _interleaved_pairs(
        pairs,
        "realistic profile cost",
        duration_s,
        lambda real, name: _rig_run(
            Pacing.LOCKSTEP,
            duration_s,
            root / f"profile-{name}",
            profile="realistic" if real else "ideal",
        ),
    )
    costs = _slowdowns(ideal, realistic)
    inprocess = {name: _inprocess_rate(duration_s, name) for name in ("ideal", "realistic")}
    return {
        "lockstep_ideal_cycles_per_s": round(statistics.median(_rates(ideal)), 1),
        "lockstep_realistic_cycles_per_s": round(statistics.median(_rates(realistic)), 1),
        "realistic_lockstep_cost": round(statistics.median(costs), 4),
        "realistic_lockstep_costs": [round(value, 4) for value in costs],
        "inprocess_ideal_cycles_per_s": round(inprocess["ideal"], 1),
        "inprocess_realistic_cycles_per_s": round(inprocess["realistic"], 1),
        "realistic_inprocess_cost": round(1.0 - inprocess["realistic"] / inprocess["ideal"], 4),
    }


def run_bench(
    lockstep_s: float = 10.0,
    realtime_s: float = 30.0,
    dashboard_pairs: int = 5,
    realtime_cycles_ms: tuple[float, ...] = (1.0, 2.0, 5.0),
    messaging_s: float = 3.0,
    dashboard_cycle_ms: float = 2.0,
    ethercat_s: float = 60.0,
    ethercat_cycle_ms: float = 1.0,
    profile_pairs: int = 3,
) -> dict:
    """Run the measurements and return the figures (module docstring)."""
    figures: dict = {}
    with tempfile.TemporaryDirectory(prefix="hil-bench-") as scratch:
        root = Path(scratch)
        print(f"bench: in-process reference, {lockstep_s} s…", file=sys.stderr)
        master, bus = local_master(MasterConfig(duration_s=lockstep_s))
        try:
            inprocess = master.run()
        finally:
            bus.arm.close()
        figures["inprocess_cycles_per_s"] = round(inprocess["timing"]["cycles_per_s"], 1)
        print("bench: the floors of a cycle (its C calls in a bare loop)…", file=sys.stderr)
        figures["floors"] = _floors(lockstep_s)
        print(f"bench: lockstep, 8 processes, {lockstep_s} s of trajectory…", file=sys.stderr)
        lockstep = _rig_run(Pacing.LOCKSTEP, lockstep_s, root / "lockstep")
        print(f"bench: lockstep, one batching drive host, {lockstep_s} s…", file=sys.stderr)
        hosted = _rig_run(Pacing.LOCKSTEP, lockstep_s, root / "hosted", drive_host=True)
        print(f"bench: lockstep, 8 processes over TLS, {lockstep_s} s…", file=sys.stderr)
        from hil.certificates import make_certificates

        make_certificates(root / "tls", days=1)
        secure = _rig_run(Pacing.LOCKSTEP, lockstep_s, root / "secure", tls=str(root / "tls"))
        lockstep_rate = lockstep["timing"]["cycles_per_s"]
        figures.update(
            {
                "lockstep_cycles_per_s": round(lockstep_rate, 1),
                "lockstep_drive_host_cycles_per_s": round(hosted["timing"]["cycles_per_s"], 1),
                "lockstep_tls_cycles_per_s": round(secure["timing"]["cycles_per_s"], 1),
                "ratio": round(lockstep_rate / figures["inprocess_cycles_per_s"], 4),
                "lockstep_mrmse_joint_deg": lockstep["mrmse_joint_deg"],
            }
        )
        if messaging_s > 0:
            print("bench: messaging micro-benchmark…", file=sys.stderr)
            figures["messages"] = run_message_bench(messaging_s, repeats=3)
            rig_way = figures["messages"]["messages"]["channel/tcp"]
            figures["floors"]["messaging_us"] = messaging_floor_us(
                rig_way["sender_cpu_us_per_round_trip"] + rig_way["echo_cpu_us_per_round_trip"]
            )
        if realtime_s > 0 and realtime_cycles_ms:
            figures["realtime"] = _realtime(list(realtime_cycles_ms), realtime_s, root)
            figures["realtime_tracking"] = _realtime_tracking(root)
            figures["realtime_dashboard"] = _realtime_dashboard(
                dashboard_cycle_ms, realtime_s, root
            )
        if dashboard_pairs:
            figures.update(_dashboard_cost(lockstep_s, root, dashboard_pairs))
        if profile_pairs:
            figures["profile"] = _profile_cost(lockstep_s, root, profile_pairs)
        if ethercat_s > 0:
            from hil.ethercat_bench import ethercat_figures

            figures["ethercat"] = ethercat_figures(ethercat_cycle_ms, ethercat_s, root)
        figures["inprocess_cycles_per_s_after"] = round(_inprocess_rate(lockstep_s), 1)
    return figures


def _floors(duration_s: float) -> dict:
    """Per profile, the in-process cycle [µs] beside its work floor
    (:func:`hil.cycle_floor.work_floor_us`), measured one after the other, and how many
    times the floor the cycle costs."""
    floors: dict = {}
    for profile in ("ideal", "realistic"):
        cycle_us = 1e6 / _inprocess_rate(duration_s, profile)
        floor = work_floor_us(profile)
        floors[profile] = {
            "inprocess_cycle_us": round(cycle_us, 1),
            "work_floor_us": floor,
            "times_the_floor": round(cycle_us / floor["total_us"], 2),
        }
    return floors


def _inprocess_rate(duration_s: float, profile: str = "ideal") -> float:
    """The in-process rate (again, at the end: how far the machine drifted meanwhile)."""
    master, bus = local_master(MasterConfig(duration_s=duration_s), profile=profile)
    try:
        return master.run()["timing"]["cycles_per_s"]
    finally:
        bus.arm.close()
