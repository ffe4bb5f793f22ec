"""What this machine itself gives a realtime thread, measured beside a run of the rig.

* **Wake-up lateness**: Debian's ``cyclictest`` (rt-tests), one SCHED_FIFO thread woken
  every cycle, for as long as the run, at the master's priority plus one: how late the
  machine wakes a thread that does nothing else, under the same load. That is the physical
  limit of the master's pacer here, and a short working counter that follows from a
  late wake-up is the machine's, not the rig's.
* **Steal time**: on a virtual machine, the share of time the hypervisor gave this
  machine's CPUs to someone else (``/proc/stat``), during the run.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

CYCLICTEST = "cyclictest"
"""The program (Debian: ``apt-get install rt-tests``)."""


@dataclass(frozen=True)
class WakeUpLateness:
    """cyclictest's wake-ups, in its histogram's 1 µs bins."""

    loops: int
    """Wake-ups measured."""
    p50_us: float
    """Median lateness [µs]."""
    p99_us: float
    """99th percentile [µs]."""
    p999_us: float
    """99.9th percentile [µs]."""
    max_us: float
    """Latest wake-up [µs]."""
    late_fraction: float
    """Share of wake-ups later than half a cycle: those after which a cycle's frame would
    leave too late for its replies (what the rig's short working counters are set
    against)."""

    def to_dict(self) -> dict:
        return {
            "loops": self.loops,
            "p50_us": self.p50_us,
            "p99_us": self.p99_us,
            "p99.9_us": self.p999_us,
            "max_us": self.max_us,
            "late_fraction": self.late_fraction,
        }


def cyclictest_available() -> bool:
    return shutil.which(CYCLICTEST) is not None


def start_cyclictest(
    interval_us: int, duration_s: float, priority: int, json_path: Path
) -> subprocess.Popen:
    """cyclictest for ``duration_s``, one thread at ``priority`` woken every ``interval_us``."""
    command = [
        CYCLICTEST,
        "--mlockall",
        f"--priority={priority}",
        f"--interval={interval_us}",
        f"--duration={max(1, round(duration_s))}s",
        "--quiet",
        "--histogram=100000",
        f"--json={json_path}",
    ]
    return subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def read_cyclictest(json_path: Path, interval_us: int) -> WakeUpLateness:
    """The figures of a finished cyclictest's JSON file (raises OSError, ValueError)."""
    document = json.loads(json_path.read_text())
    histogram = {int(k): int(v) for k, v in document["thread"]["0"]["histogram"].items()}
    loops = sum(histogram.values())
    if loops == 0:
        raise ValueError(f"{json_path}: cyclictest measured no wake-up")
    bins = sorted(histogram)

    def percentile(share: float) -> float:
        wanted, seen = share * loops, 0
        for latency in bins:
            seen += histogram[latency]
            if seen >= wanted:
                return float(latency)
        return float(bins[-1])

    late = sum(count for latency, count in histogram.items() if latency > interval_us / 2)
    return WakeUpLateness(
        loops=loops,
        p50_us=percentile(0.5),
        p99_us=percentile(0.99),
        p999_us=percentile(0.999),
        max_us=float(document["thread"]["0"].get("max", bins[-1])),
        late_fraction=late / loops,
    )


def cpu_times() -> list[int]:
    """The machine's CPU time counters (user … steal), from ``/proc/stat``."""
    with open("/proc/stat") as stat:
        return [int(v) for v in stat.readline().split()[1:9]]


def steal_share(before: list[int], after: list[int]) -> float:
    """Share of CPU time stolen by the hypervisor between two :func:`cpu_times`."""
    delta = [b - a for a, b in zip(before, after, strict=True)]
    total = sum(delta)
    return delta[7] / total if total > 0 else 0.0
