"""``hil soak``: a long realtime run as a user would leave one going, and what it left.

A drive-host rig in realtime (by default 10 minutes at 1 kHz, NSC on the joint test
trajectory, the default safety stop), with Sync0 jitter injected on two drives for a
minute in the middle and the recorder on. Meanwhile the resident memory of every process
is sampled. Afterwards:

* the recording (:mod:`hil.log`) must hold every cycle: every master frame and plant
  state; a reply that came late to the master is still in it (the drive sent it); only
  gaps of the slaves' inputs may show, and nothing else may be missing;
* memory must be flat: no process may grow by more than :data:`GROWTH_LIMIT_KB_PER_MIN`
  over the second half of the run (the first half holds start-up and warm-up); the
  master's run trace fills its preallocated rows for its first 250 s
  (:data:`controller.master.run_trace.DEFAULT_CAPACITY_CYCLES`), so the master is judged
  over what follows, and not at all in a shorter run (the report says so);
* the run must end as it was asked to (no safety stop, no watchdog fault).

``DIR/soak.json`` holds the figures and the verdict; the exit status is 0 when every
check passed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

GROWTH_LIMIT_KB_PER_MIN = 1024.0
"""Memory growth over the second half of a soak above which a process leaks [kB/min]."""

SAMPLE_PERIOD_S = 5.0
"""How often the processes' resident memory is read [s]."""

INPUT_TOPICS = ("ecat/in/", "ecat/inputs/")
"""The slaves' inputs, the only channels in which a soak may show gaps."""


def resident_kb(pid: int) -> int | None:
    """A process's resident memory [kB] (None once it is gone)."""
    try:
        with open(f"/proc/{pid}/status") as status:
            for line in status:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


@dataclass
class MemorySampler:
    """Resident memory of each launched process over time."""

    period_s: float = SAMPLE_PERIOD_S
    samples: dict[str, list[tuple[float, int]]] = field(default_factory=dict)
    """Per role: (seconds since the first sample, kB)."""
    _start: float | None = None
    _last: float = 0.0

    def observe(self, launcher) -> None:
        """Sample every child of ``launcher`` if a period has passed since the last time."""
        now = time.monotonic()
        if self._start is None:
            self._start = now
        elif now - self._last < self.period_s:
            return
        self._last = now
        for child in launcher.children:
            kb = resident_kb(child.process.pid)
            if kb is not None:
                self.samples.setdefault(child.role, []).append((now - self._start, kb))

    def report(self, settled_after_s: dict[str, float] | None = None) -> dict:
        """Per role: first, last and largest [kB], and the growth over the second half
        [kB/min] (a least-squares slope: a run's noise does not look like a leak), or
        after ``settled_after_s[role]`` if that is later (None: no such stretch)."""
        settled_after_s = settled_after_s or {}
        report = {}
        for role, samples in self.samples.items():
            times = np.array([t for t, _ in samples])
            kilobytes = np.array([kb for _, kb in samples], dtype=float)
            judged = times >= max(times[-1] / 2, settled_after_s.get(role, 0.0))
            growth = None
            if judged.sum() >= 3 and np.ptp(times[judged]) > 0:
                slope = np.polyfit(times[judged], kilobytes[judged], 1)[0]
                growth = round(float(slope) * 60.0, 1)
            report[role] = {
                "first_kb": int(kilobytes[0]),
                "last_kb": int(kilobytes[-1]),
                "max_kb": int(kilobytes.max()),
                "samples": len(samples),
                "growth_kb_per_min": growth,
            }
        return report


def trace_fill_s(cycle_s: float) -> float:
    """How long the master's run trace takes to fill its preallocated rows [s] (plus a
    margin for the approach and the samples' period)."""
    from controller.master.run_trace import DEFAULT_CAPACITY_CYCLES

    return DEFAULT_CAPACITY_CYCLES * cycle_s + 2 * SAMPLE_PERIOD_S


def recording_checks(path: Path, bus_cycles: int) -> dict:
    """What the recording holds, against what a complete soak must show."""
    from hil.log import summarize

    summary = summarize(path)
    channels = {c.topic: c for c in summary.channels}
    frames = channels.get("ecat/out")
    missing_elsewhere = {
        topic: channel.missing_cycles
        for topic, channel in channels.items()
        if channel.missing_cycles and not topic.startswith(INPUT_TOPICS)
    }
    input_gaps = {
        topic: channel.missing_cycles
        for topic, channel in channels.items()
        if channel.missing_cycles and topic.startswith(INPUT_TOPICS)
    }
    return {
        "clean_end": summary.clean_end,
        "master_frames": frames.messages if frames else 0,
        "bus_cycles": bus_cycles,
        "every_frame_recorded": bool(frames) and frames.messages == bus_cycles,
        "missing_outside_the_inputs": missing_elsewhere,
        "missing_inputs": input_gaps,
        "malformed": summary.malformed,
        "dropped": summary.dropped,
    }


def verdict(result: dict, memory: dict, recording: dict) -> list[str]:
    """Why the soak failed (empty: it passed)."""
    problems = []
    if result.get("error"):
        problems.append(f"the run ended in error: {result['error']}")
    for role, figures in memory.items():
        growth = figures["growth_kb_per_min"]
        if growth is not None and growth > GROWTH_LIMIT_KB_PER_MIN:
            problems.append(f"{role} grew by {growth:g} kB/min over the second half")
    if not recording["clean_end"]:
        problems.append("the recording has no clean end")
    if not recording["every_frame_recorded"]:
        problems.append(
            f"the recording holds {recording['master_frames']} master frames of "
            f"{recording['bus_cycles']} bus cycles"
        )
    if recording["missing_outside_the_inputs"]:
        problems.append(
            f"cycles missing outside the inputs: {recording['missing_outside_the_inputs']}"
        )
    if recording["malformed"] or recording["dropped"]:
        problems.append(
            f"{recording['malformed']} malformed and {recording['dropped']} dropped messages"
        )
    return problems
