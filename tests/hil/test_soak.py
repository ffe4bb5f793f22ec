"""What a realtime soak must hold beside the machine's own limit."""

from __future__ import annotations

import json
import os

from hil.soak import cpu_s, realtime_targets, state_ages


def test_short_working_counters_are_judged_against_twice_the_machines_late_wake_ups() -> None:
    ages = {"within_one_cycle_share": 0.999, "oldest_cycles": 2}
    figures, problems = realtime_targets(0.002, 0.0015, ages)
    assert figures["short_wkc_allowed"] == 0.003 and problems == []
    _, problems = realtime_targets(0.004, 0.0015, ages)
    assert len(problems) == 1 and "more than the 0.300 %" in problems[0]
    # A quiet machine still allows 0.1 %.
    figures, problems = realtime_targets(0.0009, 0.0, ages)
    assert figures["short_wkc_allowed"] == 0.001 and problems == []


def test_a_stale_plant_state_fails_the_soak_and_no_cyclictest_judges_no_counter() -> None:
    figures, problems = realtime_targets(
        0.5, None, {"within_one_cycle_share": 0.9, "oldest_cycles": 30}
    )
    assert figures["short_wkc_allowed"] is None
    assert len(problems) == 1 and "at most one cycle old at 90.00 %" in problems[0]


def test_the_worst_drive_process_speaks_for_the_rig(tmp_path) -> None:
    for first, within, oldest in ((1, 0.995, 3), (2, 0.999, 7)):
        summary = {
            "sync0s": 100,
            "fresh_share": 0.5,
            "within_one_cycle_share": within,
            "oldest_cycles": oldest,
        }
        path = tmp_path / f"drives-{first}-{first}.json"
        path.write_text(json.dumps({"slaves": [first], "plant_state_age": summary}))
    ages = state_ages(tmp_path)
    assert ages["processes"] == 2
    assert ages["within_one_cycle_share"] == 0.995 and ages["oldest_cycles"] == 7
    assert state_ages(tmp_path / "none")["within_one_cycle_share"] is None


def test_a_process_cpu_time_is_read_and_a_gone_one_is_none() -> None:
    assert cpu_s(os.getpid()) >= 0.0
    assert cpu_s(2**22 + 12345) is None


def test_the_master_is_judged_once_its_trace_has_filled_after_bring_up_and_approach() -> None:
    from controller.master.run_trace import DEFAULT_CAPACITY_CYCLES
    from hil.soak import SAMPLE_PERIOD_S, trace_fill_s

    fill = DEFAULT_CAPACITY_CYCLES * 2e-3 + 2 * SAMPLE_PERIOD_S
    assert trace_fill_s(2e-3) == fill
    assert trace_fill_s(2e-3, {"bring_up_cycles": 500, "approach_s": 4.5}) == 5.5 + fill


def test_memory_after_the_run_was_last_heard_is_not_the_runs() -> None:
    from hil.soak import ProcessSampler

    # The 7-minute soak's master: flat from 260 s, its report's 145 MB after the run.
    sampler = ProcessSampler()
    sampler.samples["master"] = [(t, 205_000) for t in range(260, 400, 20)] + [(400, 350_000)]
    assert sampler.report()["master"]["growth_kb_per_min"] > 10_000
    sampler.run_heard_until_s = 398.0
    assert sampler.report()["master"]["growth_kb_per_min"] == 0.0
    # A leak while the run goes on still shows.
    sampler.samples["master"] = [(t, 205_000 + 100 * t) for t in range(260, 400, 20)]
    assert sampler.report()["master"]["growth_kb_per_min"] == 6000.0


def test_one_allocation_step_is_not_a_leak_and_a_short_run_cannot_tell() -> None:
    from hil.soak import GROWTH_LIMIT_KB_PER_MIN, MIN_JUDGED_S, ProcessSampler

    # A 20 s soak's drive host: one step of 200 kB in its last 10 s (1.2 MB/min by slope).
    sampler = ProcessSampler()
    sampler.samples["drive1"] = [(0, 61_000), (5, 61_000), (10, 61_000), (15, 61_200), (20, 61_200)]
    figures = sampler.report()["drive1"]
    assert figures["growth_kb_per_min"] is None
    assert "allocation step" in figures["not_judged"] and figures["last_kb"] == 61_200
    # The same step in a 4-minute run: judged, and well under the limit.
    sampler.samples["drive1"] = [(t, 61_000 + 200 * (t > 150)) for t in range(0, 245, 5)]
    growth = sampler.report()["drive1"]["growth_kb_per_min"]
    assert growth is not None and 0 < growth < GROWTH_LIMIT_KB_PER_MIN / 4
    # A leak at the limit over the shortest judged stretch still shows.
    span = int(MIN_JUDGED_S)
    sampler.samples["drive1"] = [(t, 61_000 + 40 * t) for t in range(0, 2 * span + 5, 5)]
    assert sampler.report()["drive1"]["growth_kb_per_min"] == 2400.0


def test_the_sampler_hears_the_run_from_the_monitor() -> None:
    from hil.soak import ProcessSampler

    class Launcher:
        children = ()

    class Monitor:
        heard = None

        def last_heard_s(self):
            return self.heard

    sampler, monitor = ProcessSampler(period_s=0.0), Monitor()
    sampler.observe(Launcher(), monitor)
    assert sampler.run_heard_until_s is None
    monitor.heard = sampler._start + 12.5
    sampler.observe(Launcher(), monitor)
    assert sampler.run_heard_until_s == 12.5


def test_tracking_is_judged_against_the_same_timeline_in_lockstep() -> None:
    from hil.soak import tracking_check

    figures, problems = tracking_check({"mrmse_joint_deg": 0.15}, {"mrmse_joint_deg": 0.12})
    assert problems == [] and figures["ratio"] == 0.15 / 0.12
    # The 5 ms soak of the next issue: NSC diverged in realtime, 1.09° in lockstep.
    figures, problems = tracking_check({"mrmse_joint_deg": 59.0}, {"mrmse_joint_deg": 1.09})
    assert problems == [
        "the law tracked 54.13 times worse than in lockstep on the same timeline "
        "(MRMSE_J 59° against 1.09°; at most 1.5×)"
    ]
    stopped = {"mrmse_joint_deg": 0.1, "error": "following error on J1: …"}
    _, problems = tracking_check(stopped, {"mrmse_joint_deg": 0.1, "error": None})
    assert problems == [
        "the realtime run stopped (following error on J1: …) where lockstep ran to its end"
    ]
