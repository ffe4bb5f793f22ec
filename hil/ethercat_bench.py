"""``hil bench``'s EtherCAT figures: the segment's own cost, and what a real master sees.

* ``segment_processing_us``: :meth:`Segment.handle` of the cyclic frame SOEM sends (an LRW of
  every drive's outputs and inputs and an FRMW of the reference clock), in this process,
  six drives in OP: the work alone, beside ``inprocess_cycles_per_s`` of the same run;
  ``sync0_us``: one SYNC0 of the six drives (:meth:`Segment.tick`), likewise;
* ``pysoem``: ``hil up --ethercat``'s plant and segment on a veth pair, and pysoem in a
  network namespace on the other end (:mod:`hil.soem_probe`) exchanging the process data
  at the cycle for the run's length: the round trip each exchange took as pysoem sees it
  (p50, p99, max [µs]), the share of exchanges with the full working counter, the master
  loop's own late wake-ups; ``segment`` is the segment process's own summary of the same
  run (processing from receipt to reply, SYNC0s skipped, the plant state's age at SYNC0);
  ``cyclictest``, the machine's wake-up lateness measured beside it. Needs root and
  pysoem; otherwise ``pysoem`` holds the reason it was not measured.
"""

from __future__ import annotations

import contextlib
import json
import subprocess
import sys
import time
from pathlib import Path

from contract.arm import JOINT_COUNT
from contract.process import REALTIME_PRIORITIES
from contract.rig_layout import ROLES, RigLayout
from drive_emulator.drive import Drive, DriveConfig, SyncInput
from drive_emulator.ethercat.process import SUMMARY_PREFIX
from drive_emulator.ethercat.segment import Segment
from hil.ethercat_frames import bring_to_operational, process_data_frame
from hil.launcher import Launcher, free_base_port
from hil.machine_limit import cyclictest_available, read_cyclictest, start_cyclictest
from hil.veth import VethCable, unavailable_reason

FRAMES = 20_000
"""Frames timed in-process."""
SEGMENT_READY_S = 60.0
"""How long the segment may take to come up (the plant's start included) [s]."""


def _percentiles(times_ns: list[int]) -> dict:
    times = sorted(times_ns)
    return {
        "p50": round(times[len(times) // 2] / 1e3, 1),
        "p99": round(times[len(times) * 99 // 100] / 1e3, 1),
        "max": round(times[-1] / 1e3, 1),
    }


def segment_cost(cycle_ms: float, frames: int = FRAMES) -> dict:
    """In-process: the cyclic frame's processing and a SYNC0, six drives in OP."""
    now = [0]
    drives = [
        Drive(DriveConfig(slave=s, cycle_s=cycle_ms * 1e-3, output_lead_s=0, bus_latency_s=0))
        for s in range(1, JOINT_COUNT + 1)
    ]
    segment = Segment(drives, lambda: now[0])
    bring_to_operational(segment, round(cycle_ms * 1e6))
    frame = process_data_frame(segment, [bytes(5)] * JOINT_COUNT)
    syncs = [SyncInput(0.1, 0.0, 0.0)] * JOINT_COUNT
    handling, ticking = [], []
    for cycle in range(frames):
        now[0] += round(cycle_ms * 1e6)
        started = time.perf_counter_ns()
        segment.handle(frame)
        handled = time.perf_counter_ns()
        segment.tick(cycle, syncs)
        handling.append(handled - started)
        ticking.append(time.perf_counter_ns() - handled)
    return {"segment_processing_us": _percentiles(handling), "sync0_us": _percentiles(ticking)}


def master_round_trips(cycle_ms: float, duration_s: float, root: Path) -> dict:
    """pysoem against the segment process over a veth pair (module docstring)."""
    reason = unavailable_reason()
    try:
        import pysoem  # noqa: F401
    except ImportError:
        reason = reason or "needs pysoem (pip install pysoem)"
    if reason:
        return {"not_measured": reason}
    layout = RigLayout(base_port=free_base_port(count=len(ROLES) + 3), prefix="bench-ecat")
    logs = root / "ethercat" / "logs"
    histogram = root / "ethercat" / "cyclictest.json"
    interval_us = round(cycle_ms * 1e3)
    figures: dict = {"cycle_ms": cycle_ms, "seconds": duration_s}
    with VethCable() as cable, Launcher(layout, logs) as launcher:
        launcher.start_segment(cable.segment_end, 0, cycle_ms)
        _wait_for_segment(logs / "drive1.log")
        tester = None
        if cyclictest_available():
            histogram.parent.mkdir(parents=True, exist_ok=True)
            tester = start_cyclictest(
                interval_us, duration_s + 20, REALTIME_PRIORITIES["master"] + 1, histogram
            )
        completed = subprocess.run(
            [
                *cable.launch(),
                sys.executable,
                "-m",
                "hil.soem_probe",
                cable.master_end,
                str(round(cycle_ms * 1e6)),
                repr(duration_s),
            ],
            capture_output=True,
            text=True,
            timeout=duration_s + 120,
        )
        if tester is not None:
            tester.terminate()
            tester.wait(timeout=30)
            with contextlib.suppress(OSError, ValueError, KeyError):
                figures["cyclictest"] = read_cyclictest(histogram, interval_us).to_dict()
        if completed.returncode != 0:
            figures["error"] = completed.stderr.strip().splitlines()[-1:] or ["no output"]
            return figures
        probe = json.loads(completed.stdout.strip().splitlines()[-1])
        probe["complete_share"] = round(probe["complete"] / max(1, probe["exchanges"]), 6)
        figures["pysoem"] = probe
        launcher.stop()
    figures["segment"] = _segment_summary(logs / "drive1.log")
    return figures


def _wait_for_segment(log: Path) -> None:
    deadline = time.monotonic() + SEGMENT_READY_S
    while time.monotonic() < deadline:
        if log.exists() and "segment: six drives on" in log.read_text():
            return
        time.sleep(0.2)
    raise RuntimeError(f"the segment did not come up within {SEGMENT_READY_S} s (see {log})")


def _segment_summary(log: Path) -> dict | None:
    for line in reversed(log.read_text().splitlines()):
        if line.startswith(SUMMARY_PREFIX):
            return json.loads(line.removeprefix(SUMMARY_PREFIX))
    return None


def ethercat_figures(cycle_ms: float, duration_s: float, root: Path) -> dict:
    """Both parts (module docstring)."""
    print("bench: EtherCAT segment, in-process frames…", file=sys.stderr)
    figures = segment_cost(cycle_ms)
    print(
        f"bench: EtherCAT segment and pysoem at {cycle_ms:g} ms, {duration_s} s…", file=sys.stderr
    )
    figures |= master_round_trips(cycle_ms, duration_s, root)
    return figures
