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
* ``realtime_lateness_us_p50/p99/max``: the master's wake-up lateness in that run.

The realtime run never safety-stops on short working counters (so every cycle is
measured); if it still ended in an error (a drive faulted), ``realtime_error`` says so.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

from controller.master import MasterConfig
from hil.launcher import Launcher, RigLayout, free_base_port
from hil.local_rig import local_master
from hil.pacing import Pacing


def _rig_run(mode: Pacing, duration_s: float, directory: Path, drive_host: bool = False) -> dict:
    """One run of the full rig; realtime runs never safety-stop, to measure every cycle."""
    layout = RigLayout(base_port=free_base_port(), prefix="bench")
    with Launcher(layout, directory / "logs") as launcher:
        launcher.start_peers(mode.value, 0, 1.0, drive_host=drive_host)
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
        launcher.stop("master")
    result = json.loads((directory / "result.json").read_text())
    if result["error"] and mode is Pacing.LOCKSTEP:
        raise RuntimeError(f"{mode.value} benchmark run failed: {result['error']}")
    return result


def run_bench(lockstep_s: float = 10.0, realtime_s: float = 30.0) -> dict:
    """Run the three measurements and return the figures."""
    with tempfile.TemporaryDirectory(prefix="hil-bench-") as scratch:
        root = Path(scratch)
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
    }
