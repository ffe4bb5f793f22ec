"""A short soak as a user would run it (``hil soak``): realtime, drive host, jitter on two
drives in the middle, the recorder on; the recording holds every cycle, memory stays flat.

At a 5 ms cycle, which this kind of machine holds with room to spare (docs/benchmark.md):
the test is of the soak's checks and of a realtime run end to end, not of how short a
cycle the machine holds (that is ``hil bench``'s).
"""

from __future__ import annotations

import json
import re

import pytest

from hil.log import summarize
from tests.integration.conftest import assert_nothing_left

pytestmark = pytest.mark.integration


def test_a_short_soak_keeps_every_cycle_and_its_memory(rig):
    rig.start("soak", "--duration", "20", "--cycle-ms", "5", "--jitter-for-s", "6")
    assert rig.wait() == 0, rig.output()
    report = json.loads((rig.out / "soak.json").read_text())
    assert report["problems"] == [], report
    recording = report["recording"]
    assert recording["every_frame_recorded"] and recording["clean_end"]
    assert recording["missing_outside_the_inputs"] == {}
    assert recording["master_frames"] == report["result"]["bus_cycles"] > 4000
    # The master took (nearly) every slave's reply of every cycle, most of them in time.
    timing = rig.result()["timing"]
    assert timing["replies_taken"] >= 0.99 * 6 * report["result"]["bus_cycles"], timing
    assert timing["reply_delay_cycles"]["p50"] == 1, timing
    # Sampled, but 20 s is too short to tell a leak from one allocation step (hil/soak.py,
    # MIN_JUDGED_S; the judgement itself: tests/hil/test_soak.py).
    for role in ("plant", "drive1", "recorder"):
        figures = report["memory"][role]
        assert figures["samples"] >= 4 and figures["first_kb"] > 0, (role, figures)
        assert figures["growth_kb_per_min"] is None, (role, figures)
        assert "allocation step" in figures["not_judged"], (role, figures)
    # The jitter came and went on slaves 2 and 5, in the middle of the run.
    summary = summarize(rig.out / "soak.mcap")
    injections = [e for e in summary.events if e.kind == "injection"]
    assert sorted(re.search(r"slave (\d+):", e.text)[1] for e in injections) == ["2", "5"]
    assert all(6.0 <= e.cycle * 5e-3 <= 9.0 for e in injections), injections
    assert_nothing_left(rig)
