"""The master's cycle: what a realtime bring-up that cannot get its replies says."""

from __future__ import annotations

import math
import re

import numpy as np

from contract.pacing import Pacing
from controller.master.bus import ReplyStatistics
from controller.master.bus_cycle import MasterConfig
from hil.local_rig import local_master

ANSWERED_EVERY = 4
"""The slow bus below answers one cycle in this many, each reply three cycles late."""


class SlowBus:
    """A local bus whose slaves answer too late for the cycle (a machine too slow)."""

    def __init__(self, bus) -> None:
        self._bus = bus
        self.slave_count = bus.slave_count
        self._taken = 0

    def receive(self, cycle: int, deadline: float | None) -> dict:
        self._bus.receive(cycle, deadline)  # the drives and the plant run; the reply is late
        if cycle % ANSWERED_EVERY == 0:
            self._taken += self.slave_count
        return {}

    def reply_statistics(self) -> ReplyStatistics:
        return ReplyStatistics(self._taken, self._taken, np.full(self._taken, 3))

    def __getattr__(self, name: str):
        return getattr(self._bus, name)


def test_a_realtime_bring_up_without_replies_names_what_it_measured_and_a_cycle_to_try():
    config = MasterConfig(pacing=Pacing.REALTIME, enable_timeout_cycles=60, duration_s=1.0)
    master, bus = local_master(config)
    master.bus = SlowBus(bus)
    try:
        result = master.run()
    finally:
        bus.arm.close()
    error = result["error"]
    assert error.startswith("bring-up: drives not in Operation enabled"), error
    assert "did not come back within the 1 ms cycle" in error, error
    assert "half of them came within 3 cycles of their frame, 90 % within 3 cycles" in error
    answered = re.search(r"the slaves answered (\d+) cycles a second against the bus's 1000", error)
    # About one cycle in ANSWERED_EVERY (a few more at the edges of a short run).
    assert answered and 0.8 * 1000 / ANSWERED_EVERY < int(answered[1]) < 1000 / 2, error
    # A cycle at least as long as the slaves' own pace.
    suggested = re.search(r"try --cycle-ms (\d+)", error)
    rate = int(answered[1])  # rounded to the unit: either side of it
    pace_ms = {math.ceil(1000 / (rate + 0.5)), math.ceil(1000 / (rate - 0.5))}
    assert suggested and int(suggested[1]) in pace_ms, error
    assert result["timing"]["late_replies"] == result["timing"]["replies_taken"] > 0
    assert result["timing"]["reply_delay_cycles"]["p50"] == 3


def test_a_lockstep_run_reports_no_reply_figures_and_no_hint():
    master, bus = local_master(MasterConfig(duration_s=0.05))
    try:
        result = master.run()
    finally:
        bus.arm.close()
    assert result["error"] is None
    assert "late_replies" not in result["timing"]


class _Diverging:
    """A law whose torques turn NaN after a few cycles (a user's law gone wrong)."""

    name = "diverging"

    def __init__(self) -> None:
        self.calls = 0

    def reset(self, model, cycle_s, position_rad) -> None:
        self.model = model

    def compute(self, control_input) -> np.ndarray:
        self.calls += 1
        q = control_input.measured_position_rad
        torques = self.model.gravity(q)
        return torques * math.nan if self.calls > 30 else torques


def test_a_law_that_gives_non_finite_torques_stops_the_run_saying_so():
    master, bus = local_master(MasterConfig(duration_s=1.0), law=_Diverging())
    try:
        result = master.run()
    finally:
        bus.arm.close()
    assert result["error"].startswith("the control law 'diverging' gave torques [nan")
    assert "expected 6 finite values [N·m]" in result["error"]
    assert master.phase.name == "STOPPED"


def test_a_peak_torque_beyond_the_target_torque_range_is_refused_at_bring_up():
    import pytest

    from contract.errors import BringUpError
    from controller.master.scaling import SlaveScaling

    with pytest.raises(BringUpError, match="0x6072 max torque must be at most 32767"):
        SlaveScaling.from_objects(1, 1000, 40000, 131072, 1, 50, 1)


def test_a_lockstep_run_paced_to_the_clock_never_runs_ahead_of_it_and_gives_the_same_bits():
    import dataclasses
    import time

    def run(paced: bool) -> tuple[dict, float]:
        config = MasterConfig(duration_s=0.2, cycle_s=2e-3, paced=paced)
        master, bus = local_master(config)
        try:
            start = time.perf_counter()
            result = master.run()
            elapsed = time.perf_counter() - start
            return (
                {k: v for k, v in result.items() if k not in ("timing", "paced")},
                elapsed,
                (dataclasses.astuple(master.trace.arrays())),
            )
        finally:
            bus.arm.close()

    paced, paced_s, paced_trace = run(True)
    flat_out, _, trace = run(False)
    # A sleep ends late, never early: the paced run takes at least its bus time.
    assert paced_s >= (paced["bus_cycles"] - 1) * 2e-3
    assert paced == flat_out
    for a, b in zip(paced_trace, trace, strict=True):
        assert (a is None and b is None) or np.array_equal(a, b, equal_nan=True)


def test_pacing_to_the_clock_is_refused_in_realtime():
    import pytest

    from contract.errors import ConfigError

    with pytest.raises(ConfigError, match="for lockstep"):
        MasterConfig(pacing=Pacing.REALTIME, paced=True)


class _Limp(_Diverging):
    """A law that gives up after 30 cycles: zero torque, the arm falls off its path."""

    name = "limp"

    def compute(self, control_input) -> np.ndarray:
        self.calls += 1
        torques = self.model.gravity(control_input.measured_position_rad)
        return torques if self.calls <= 30 else np.zeros(6)


def test_an_arm_off_its_path_is_stopped_by_the_following_error_window_brakes_on():
    from contract.cia402 import CONTROLWORD_QUICK_STOP
    from contract.following_error import FollowingErrorWindow

    window = FollowingErrorWindow(time_ms=50.0)
    master, bus = local_master(MasterConfig(duration_s=3.0, following_error=window), law=_Limp())
    frames = []
    send = bus.send
    bus.send = lambda frame: (frames.append(frame), send(frame))
    try:
        result = master.run()
    finally:
        bus.arm.close()
    trip = result["following_error"]
    assert trip["window_deg"] == [10.0] * 6 and trip["time_ms"] == 50.0
    assert trip["outside_cycles"] == 51 and abs(trip["error_deg"]) > 10.0
    assert result["error"].startswith(f"following error on J{trip['joint']}: ")
    assert result["error_cycle"] == trip["cycle"] + 1 == result["stop_cycle"]
    # The quick stop goes out in the frame of the cycle that tripped, to every drive.
    stopping = next(f for f in frames if f.cycle == result["stop_cycle"])
    assert {rx.controlword for rx in stopping.outputs} == {CONTROLWORD_QUICK_STOP}
    assert master.phase.name == "STOPPED"


def test_the_same_arm_without_supervision_runs_to_its_end():
    master, bus = local_master(MasterConfig(duration_s=1.0, following_error=None), law=_Limp())
    try:
        result = master.run()
    finally:
        bus.arm.close()
    assert result["error"] is None and result["following_error"] is None
    assert result["following_error_window"] == "off"
