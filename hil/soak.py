"""``hil soak``: a long realtime run as a user would leave one going, and what it left.

A rig in realtime (by default the drive host, 10 minutes at 1 kHz, NSC on the joint
test trajectory, the default safety stop; ``--one-process-per-drive`` for the eight
processes), with Sync0 jitter injected on two drives for a minute in the middle and the
recorder on. Meanwhile the resident memory and CPU time of every process are sampled,
cyclictest (rt-tests, where installed) measures the machine's own wake-up lateness beside
it, and the drives count the plant state's age at each Sync0. Afterwards:

* the recording (:mod:`hil.log`) must hold every cycle: every master frame and plant
  state; a reply that came late to the master is still in it (the drive sent it); only
  gaps of the slaves' inputs may show, and nothing else may be missing;
* memory must be flat: no process may grow by more than :data:`GROWTH_LIMIT_KB_PER_MIN`
  over the second half of the run (the first half holds start-up and warm-up); the
  master's run trace fills its preallocated rows for its first 250 s
  (:data:`controller.master.run_trace.DEFAULT_CAPACITY_CYCLES`), so the master is judged
  over what follows, and not at all in a shorter run (the report says so);
* the run must end as it was asked to (no safety stop, no watchdog fault);
* the realtime targets (:func:`realtime_targets`): short working counters within twice
  the machine's late wake-ups (at least 0.1 %), the plant's state at most one cycle old
  at 99 % of the Sync0s.

``DIR/soak.json`` holds the figures and the verdict; the exit status is 0 when every
check passed.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

GROWTH_LIMIT_KB_PER_MIN = 1024.0
"""Memory growth over the second half of a soak above which a process leaks [kB/min]."""

ALLOCATION_STEP_KB = 1024.0
"""A step a process's resident memory takes at once without leaking [kB]: CPython takes
its small objects' memory in arenas of 1 MiB, and the C allocator grows its heap in steps
of that order (a module imported late, a buffer's first use)."""

MIN_JUDGED_S = 60.0 * ALLOCATION_STEP_KB / GROWTH_LIMIT_KB_PER_MIN
"""The shortest stretch a growth is judged over [s]: over less, one allocation step alone
reads as more than the limit (a 20 s soak judged its last 10 s, where a step of 200 kB
read as 1.2 MB/min and failed one soak in four)."""

SAMPLE_PERIOD_S = 5.0
"""How often the processes' resident memory is read [s]."""

INPUT_TOPICS = ("ecat/in/", "ecat/inputs/")
"""The slaves' inputs, the only channels in which a soak may show gaps."""

SHORT_WKC_FLOOR = 1e-3
"""Short working counters a soak may have whatever the machine (0.1 %)."""

FRESH_STATE_SHARE = 0.99
"""Share of Sync0s at which the plant's state must be at most one cycle old."""

TRACKING_RATIO_LIMIT = 1.5
"""Largest MRMSE_J of the realtime run over that of the same timeline in lockstep."""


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


_CLOCK_TICKS_PER_S = os.sysconf("SC_CLK_TCK")


def cpu_s(pid: int) -> float | None:
    """A process's CPU time so far, user and system, every thread [s] (None once gone)."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            # The command name (field 2) may hold spaces: count from its closing bracket.
            fields = stat.read().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return (int(fields[11]) + int(fields[12])) / _CLOCK_TICKS_PER_S


@dataclass
class ProcessSampler:
    """Resident memory and CPU time of each launched process over time."""

    period_s: float = SAMPLE_PERIOD_S
    samples: dict[str, list[tuple[float, int]]] = field(default_factory=dict)
    """Per role: (seconds since the first sample, kB)."""
    cpu: dict[str, list[tuple[float, float]]] = field(default_factory=dict)
    """Per role: (seconds since the first sample, CPU time so far [s])."""
    run_heard_until_s: float | None = None
    """When the master's telemetry was last heard [s since the first sample]: after it,
    the master builds its report (on a 10-minute run, some 150 MB for a few seconds),
    which is not the run's memory. None: not told."""
    _start: float | None = None
    _last: float = 0.0

    def observe(self, launcher, monitor=None) -> None:
        """Sample every child of ``launcher`` if a period has passed since the last time;
        ``monitor`` (a :class:`hil.monitor.TelemetryMonitor`) tells until when the run
        was heard cycling."""
        now = time.monotonic()
        if self._start is None:
            self._start = now
        elif now - self._last < self.period_s:
            return
        self._last = now
        heard = monitor.last_heard_s() if monitor is not None else None
        if heard is not None:
            self.run_heard_until_s = heard - self._start
        for child in launcher.children:
            kb = resident_kb(child.process.pid)
            if kb is not None:
                self.samples.setdefault(child.role, []).append((now - self._start, kb))
            used = cpu_s(child.process.pid)
            if used is not None:
                self.cpu.setdefault(child.role, []).append((now - self._start, used))

    def cpu_shares(self) -> dict[str, float]:
        """Per role, its CPU time over the wall time between its first and last samples,
        as a share of one CPU (every thread of the process)."""
        shares = {}
        for role, samples in self.cpu.items():
            (first_s, first_cpu), (last_s, last_cpu) = samples[0], samples[-1]
            if last_s > first_s:
                shares[role] = round((last_cpu - first_cpu) / (last_s - first_s), 3)
        return shares

    def report(self, settled_after_s: dict[str, float] | None = None) -> dict:
        """Per role: first, last and largest [kB], the growth over the second half of the
        run [kB/min] (a least-squares slope: a run's noise does not look like a leak), or
        after ``settled_after_s[role]`` if that is later (None, and ``not_judged`` says why:
        no stretch of at least :data:`MIN_JUDGED_S`), and
        every sample (seconds, kB), to tell a step from a slope. The second half ends
        where the run was last heard (:attr:`run_heard_until_s`), if known."""
        settled_after_s = settled_after_s or {}
        report = {}
        for role, samples in self.samples.items():
            times = np.array([t for t, _ in samples])
            kilobytes = np.array([kb for _, kb in samples], dtype=float)
            end_s = times[-1] if self.run_heard_until_s is None else self.run_heard_until_s
            start_s = max(end_s / 2, settled_after_s.get(role, 0.0))
            judged = (times >= start_s) & (times <= end_s)
            span_s = float(np.ptp(times[judged])) if judged.any() else 0.0
            growth, not_judged = None, None
            if start_s > end_s / 2 and (judged.sum() < 3 or span_s < MIN_JUDGED_S):
                not_judged = "the run is shorter than its buffers' fill time"
            elif judged.sum() < 3 or span_s < MIN_JUDGED_S:
                not_judged = (
                    f"its second half is {span_s:.0f} s, under the {MIN_JUDGED_S:.0f} s it "
                    "takes a leak to stand out from one allocation step"
                )
            else:
                slope = np.polyfit(times[judged], kilobytes[judged], 1)[0]
                growth = round(float(slope) * 60.0, 1)
            report[role] = {
                "first_kb": int(kilobytes[0]),
                "last_kb": int(kilobytes[-1]),
                "max_kb": int(kilobytes.max()),
                "samples": len(samples),
                "growth_kb_per_min": growth,
                "not_judged": not_judged,
                "series_s_kb": [[round(t, 1), kb] for t, kb in samples],
            }
        return report


def state_ages(directory: Path) -> dict:
    """The plant state's age at Sync0 over every drive process's statistics file in
    ``directory`` (:mod:`drive_emulator.state_age`): the worst share and the oldest."""
    files = sorted(directory.glob("drives-*.json")) if directory.is_dir() else []
    summaries = [json.loads(path.read_text())["plant_state_age"] for path in files]
    summaries = [s for s in summaries if s["sync0s"]]
    if not summaries:
        return {"processes": len(files), "within_one_cycle_share": None, "oldest_cycles": None}
    return {
        "processes": len(files),
        "sync0s": max(s["sync0s"] for s in summaries),
        "fresh_share": min(s["fresh_share"] for s in summaries),
        "within_one_cycle_share": min(s["within_one_cycle_share"] for s in summaries),
        "oldest_cycles": max(s["oldest_cycles"] for s in summaries),
    }


def realtime_targets(
    short_wkc_fraction: float, late_fraction: float | None, ages: dict
) -> tuple[dict, list[str]]:
    """What a realtime soak must hold beside the machine's own limit: short working
    counters at most max(2 × cyclictest's share of wake-ups later than half a cycle,
    :data:`SHORT_WKC_FLOOR`), the plant's state at most one cycle old at
    :data:`FRESH_STATE_SHARE` of the Sync0s. The figures, and what fell short."""
    allowed = max(2 * late_fraction, SHORT_WKC_FLOOR) if late_fraction is not None else None
    fresh = ages.get("within_one_cycle_share")
    figures = {
        "short_wkc_fraction": short_wkc_fraction,
        "cyclictest_late_fraction": late_fraction,
        "short_wkc_allowed": allowed,
        "state_within_one_cycle_share": fresh,
        "state_within_one_cycle_required": FRESH_STATE_SHARE,
    }
    problems = []
    if allowed is not None and short_wkc_fraction > allowed:
        problems.append(
            f"{100 * short_wkc_fraction:.3f} % of the cycles had a short working counter, "
            f"more than the {100 * allowed:.3f} % the machine allows (twice cyclictest's "
            f"{100 * late_fraction:.3f} % late wake-ups, at least {100 * SHORT_WKC_FLOOR:g} %)"
        )
    if fresh is not None and fresh < FRESH_STATE_SHARE:
        problems.append(
            f"the plant's state was at most one cycle old at {100 * fresh:.2f} % of the "
            f"Sync0s (oldest {ages['oldest_cycles']} cycles), less than "
            f"{100 * FRESH_STATE_SHARE:g} %"
        )
    return figures, problems


def trace_fill_s(cycle_s: float, result: dict | None = None) -> float:
    """When the master's run trace has filled its preallocated rows [s after the first
    sample]: its rows fill from the start of tracking, after the run's bring-up and
    approach (from ``result``, the master's), plus the samples' period twice."""
    from controller.master.run_trace import DEFAULT_CAPACITY_CYCLES

    before_s = 0.0
    if result is not None:
        before_s = result.get("bring_up_cycles", 0) * cycle_s + (result.get("approach_s") or 0.0)
    return before_s + DEFAULT_CAPACITY_CYCLES * cycle_s + 2 * SAMPLE_PERIOD_S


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


def tracking_check(realtime: dict, lockstep: dict) -> tuple[dict, list[str]]:
    """The realtime run's MRMSE_J beside its lockstep twin's, and what fell short: more
    than :data:`TRACKING_RATIO_LIMIT` times the twin's, or a run the twin completed
    that the realtime one did not."""
    ours, theirs = realtime.get("mrmse_joint_deg"), lockstep.get("mrmse_joint_deg")
    ratio = ours / theirs if ours is not None and theirs else None
    figures = {
        "realtime_mrmse_joint_deg": ours,
        "lockstep_mrmse_joint_deg": theirs,
        "ratio": ratio,
        "ratio_limit": TRACKING_RATIO_LIMIT,
        "lockstep_error": lockstep.get("error"),
    }
    problems = []
    if ratio is not None and ratio > TRACKING_RATIO_LIMIT:
        problems.append(
            f"the law tracked {ratio:.2f} times worse than in lockstep on the same timeline "
            f"(MRMSE_J {ours:.4g}° against {theirs:.4g}°; at most {TRACKING_RATIO_LIMIT:g}×)"
        )
    if realtime.get("error") and not lockstep.get("error"):
        problems.append(
            f"the realtime run stopped ({realtime['error']}) where lockstep ran to its end"
        )
    return figures, problems
