"""``hil bench``: what the distributed rig costs, measured in one run.

Figures (JSON keys):

* ``lockstep_cycles_per_s``: bus cycles per second of the full 8-process rig in
  lockstep (master, six drive processes, plant), over the cycle loop;
* ``inprocess_cycles_per_s``: the same master, drive and plant code in one process
  with no zenoh between them (:mod:`hil.local_rig`);
* ``ratio``: the first over the second;
* ``lockstep_drive_host_cycles_per_s``: the rig with the six drives in one process that
  batches its messages (3 processes: ``hil run --drive-host``);
* ``realtime_full_wkc_fraction``: in a realtime run at 1 kHz, the fraction of cycles
  whose working counter was complete;
* ``realtime_lateness_us_p50/p99/max``: the master's wake-up lateness in that run;
* ``lockstep_without_dashboard_cycles_per_s``, ``lockstep_with_dashboard_cycles_per_s``:
  medians of interleaved lockstep runs without and with the dashboard running and a
  client reading its page (:class:`PageReader`), and ``dashboard_slowdown``, the
  relative difference (the target: within 5 %).

The realtime run never safety-stops on short working counters (so every cycle is
measured); if it still ended in an error (a drive faulted), ``realtime_error`` says so.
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
from contract.rig_layout import DASHBOARD_ROLE, ROLES, RigLayout
from controller.experiments.run_record import MASTER_RESULT_FILE
from controller.master.bus_cycle import MasterConfig
from hil.launcher import Launcher, free_base_port
from hil.local_rig import local_master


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


def _rig_run(
    mode: Pacing,
    duration_s: float,
    directory: Path,
    drive_host: bool = False,
    dashboard: bool = False,
) -> dict:
    """One run of the full rig; realtime runs never safety-stop, to measure every cycle.

    With ``dashboard``, the dashboard runs beside it with a :class:`PageReader` connected
    from before the first cycle to after the last; the result gains ``page_bytes``.
    """
    layout = RigLayout(base_port=free_base_port(count=len(ROLES) + 3), prefix="bench")
    reader = None
    with Launcher(layout, directory / "logs") as launcher:
        launcher.start_peers(mode.value, 0, 1.0, drive_host=drive_host)
        if dashboard:
            port = layout.base_port + len(ROLES) + 2
            launcher.start(DASHBOARD_ROLE, "dashboard", ["--mode", mode.value, "--port", str(port)])
            reader = PageReader(port)
        master = launcher.start(
            "master",
            "controller",
            [
                "--mode",
                mode.value,
                "--duration",
                repr(duration_s),
                "--out",
                str(directory),
                "--max-consecutive-failures",
                "0" if mode is Pacing.REALTIME else "10",
            ],
        )
        master.process.wait(timeout=duration_s * 20 + 120)
        if reader is not None:
            reader.close()
        launcher.stop("master")
    # The master's own record is all a benchmark needs: no referee, no truth.
    result = json.loads((directory / MASTER_RESULT_FILE).read_text())
    if reader is not None:
        result["page_bytes"] = reader.received_bytes
    if result["error"] and mode is Pacing.LOCKSTEP:
        raise RuntimeError(f"{mode.value} benchmark run failed: {result['error']}")
    return result


def _dashboard_cost(duration_s: float, root: Path, pairs: int) -> dict:
    """Lockstep cycles/s without and with the dashboard and a page reader, in pairs.

    The two runs of a pair follow each other, in alternating order from pair to pair, so
    that a machine busy for a while, or a drift, weighs on both alike. Figures: the
    medians of each, and the median of the pairs' relative slowdowns.
    """
    plain, watched, slowdowns, page_bytes = [], [], [], []
    for pair in range(pairs):
        print(
            f"bench: dashboard cost, pair {pair + 1}/{pairs}, {duration_s} s each…",
            file=sys.stderr,
        )
        rates = {}
        for dashboard in (False, True) if pair % 2 == 0 else (True, False):
            name = f"{'watched' if dashboard else 'plain'}-{pair}"
            result = _rig_run(Pacing.LOCKSTEP, duration_s, root / name, dashboard=dashboard)
            rates[dashboard] = result["timing"]["cycles_per_s"]
            if dashboard:
                page_bytes.append(result["page_bytes"])
        plain.append(rates[False])
        watched.append(rates[True])
        slowdowns.append(1.0 - rates[True] / rates[False])
    return {
        "lockstep_without_dashboard_cycles_per_s": round(statistics.median(plain), 1),
        "lockstep_with_dashboard_cycles_per_s": round(statistics.median(watched), 1),
        "dashboard_slowdown": round(statistics.median(slowdowns), 4),
        "dashboard_slowdowns": [round(value, 4) for value in slowdowns],
        "dashboard_page_bytes_per_run": round(statistics.median(page_bytes)),
    }


def run_bench(lockstep_s: float = 10.0, realtime_s: float = 30.0, dashboard_pairs: int = 5) -> dict:
    """Run the measurements and return the figures."""
    with tempfile.TemporaryDirectory(prefix="hil-bench-") as scratch:
        root = Path(scratch)
        dashboard = _dashboard_cost(lockstep_s, root, dashboard_pairs) if dashboard_pairs else {}
        print(f"bench: lockstep, 8 processes, {lockstep_s} s of trajectory…", file=sys.stderr)
        lockstep = _rig_run(Pacing.LOCKSTEP, lockstep_s, root / "lockstep")
        print(f"bench: lockstep, one batching drive host, {lockstep_s} s…", file=sys.stderr)
        hosted = _rig_run(Pacing.LOCKSTEP, lockstep_s, root / "hosted", drive_host=True)
        print(f"bench: in-process reference, {lockstep_s} s…", file=sys.stderr)
        master, bus = local_master(MasterConfig(duration_s=lockstep_s))
        try:
            inprocess = master.run()
        finally:
            bus.arm.close()
        print(f"bench: realtime at 1 kHz, {realtime_s} s…", file=sys.stderr)
        realtime = _rig_run(Pacing.REALTIME, realtime_s, root / "realtime")
    lockstep_rate = lockstep["timing"]["cycles_per_s"]
    inprocess_rate = inprocess["timing"]["cycles_per_s"]
    lateness = realtime["timing"]["lateness_us"]
    return {
        "lockstep_cycles_per_s": round(lockstep_rate, 1),
        "inprocess_cycles_per_s": round(inprocess_rate, 1),
        "ratio": round(lockstep_rate / inprocess_rate, 4),
        "realtime_full_wkc_fraction": round(
            1.0 - realtime["wkc_errors"] / max(1, realtime["bus_cycles"]), 6
        ),
        "realtime_lateness_us_p50": round(lateness["p50"], 1),
        "realtime_lateness_us_p99": round(lateness["p99"], 1),
        "realtime_lateness_us_max": round(lateness["max"], 1),
        "lockstep_drive_host_cycles_per_s": round(hosted["timing"]["cycles_per_s"], 1),
        "realtime_missed_cycles": realtime["missed_cycles"],
        "realtime_bus_cycles": realtime["bus_cycles"],
        "realtime_error": realtime["error"],
        "realtime_mrmse_joint_deg": realtime["mrmse_joint_deg"],
        "lockstep_mrmse_joint_deg": lockstep["mrmse_joint_deg"],
        **dashboard,
    }
