"""Table I, the NSC observer check, the stable preset and the preset resolution."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from contract.arm import JOINTS
from contract.errors import ConfigError
from controller.laws import gains as gains_module
from controller.laws.gains import (
    DSTC_PAPER,
    IDC_PAPER,
    LAW_NAMES,
    NSC_PAPER,
    NSC_STABLE,
    PRESETS,
    RIDC_PAPER,
    DstcGains,
    IdcGains,
    NscGains,
    RidcGains,
    choose_gains,
    observer_check,
    resolve_preset,
    resolved_preset_name,
)

ONE_COUNT_RAD = min(2 * math.pi / (2**17 * joint.gear_ratio) for joint in JOINTS)
"""The finest encoder count of the arm (joints with a 1:81 gear) [rad]."""


def test_table_one_as_printed() -> None:
    assert IDC_PAPER.kp == (1000.0, 1000.0, 1000.0, 10000.0, 10000.0, 10000.0)
    assert IDC_PAPER.kd == (40.0, 40.0, 40.0, 50.0, 50.0, 50.0)
    assert (RIDC_PAPER.kp, RIDC_PAPER.kd) == (IDC_PAPER.kp, IDC_PAPER.kd)
    assert RIDC_PAPER.ld == DSTC_PAPER.ld == (35.0,) * 6
    assert DSTC_PAPER.k1 == (50.0, 50.0, 50.0, 100.0, 100.0, 100.0)
    assert DSTC_PAPER.k2 == (6.0, 6.0, 6.0, 15.0, 15.0, 15.0)
    assert DSTC_PAPER.k3 == (25.0, 25.0, 25.0, 50.0, 50.0, 50.0)
    assert NSC_PAPER.l1 == (8.0, 8.0, 5.0, 5.0, 5.0, 5.0)
    assert NSC_PAPER.l2 == (50.0, 50.0, 40.0, 40.0, 40.0, 40.0)
    assert NSC_PAPER.l3 == (300.0, 300.0, 200.0, 200.0, 200.0, 200.0)
    assert (NSC_PAPER.ell, NSC_PAPER.sigma) == (10.0, -0.1)
    assert NSC_PAPER.k1 == (5.0, 5.0, 5.0, 25.0, 25.0, 20.0)
    assert NSC_PAPER.k2 == (1.0, 1.0, 1.0, 15.0, 15.0, 15.0)


def test_encoder_count_per_joint() -> None:
    counts = observer_check(NSC_PAPER).encoder_count_rad
    assert counts == tuple(1 / joint.counts_per_rad for joint in JOINTS)
    np.testing.assert_allclose(
        counts, [2 * math.pi / (2**17 * ratio) for ratio in (81, 81, 81, 72.857, 81, 50)]
    )
    assert min(counts) == ONE_COUNT_RAD == pytest.approx(5.918e-7, rel=1e-3)


def test_paper_nsc_gains_fail_the_check_on_every_joint_for_two_reasons() -> None:
    check = observer_check(NSC_PAPER)
    assert check.l1_times_l2 == (400.0, 400.0, 200.0, 200.0, 200.0, 200.0)
    assert check.l3 == NSC_PAPER.l3
    np.testing.assert_allclose(check.margin_ratio, [4 / 3, 4 / 3, 1, 1, 1, 1])
    # Joints 1–2 pass method.md's condition, joints 3–6 do not.
    assert check.hurwitz == (True, True, False, False, False, False)
    # Joints 1–2: headroom 2.36, limit cycle 2.36^(1/σ) = 1.9·10⁻⁴ rad, 320 counts.
    assert check.headroom[:2] == pytest.approx((2.357, 2.357), abs=1e-3)
    assert check.limit_cycle_scale_rad[:2] == pytest.approx((1.891e-4, 1.891e-4), rel=1e-3)
    assert all(
        cycle > 300 * count
        for cycle, count in zip(
            check.limit_cycle_scale_rad[:2], check.encoder_count_rad[:2], strict=True
        )
    )
    # Joints 3–6: on the boundary explicit Euler is unstable at any ℓ, no headroom at all.
    assert check.headroom[2:] == (0.0,) * 4
    assert check.limit_cycle_scale_rad[2:] == (math.inf,) * 4
    assert check.limit_cycle_below_count == (False,) * 6
    assert check.passes == (False,) * 6
    assert check.failing_joints == (1, 2, 3, 4, 5, 6)
    assert not check.ok
    summary = check.summary()
    assert "FAILS on joints 1, 2, 3, 4, 5, 6" in summary
    for joint in (1, 2):
        assert (
            f"J{joint} Hurwitz ok (400/300=1.33), limit cycle 1.9e-4 rad ≥ 1 count 5.9e-7 rad"
            in summary
        )
    for joint in (3, 4, 5, 6):
        assert f"J{joint} not Hurwitz (200/200=1.00), Euler diverges" in summary


def test_stable_preset_changes_only_l1_and_passes_on_every_joint() -> None:
    assert replace(NSC_STABLE, l1=NSC_PAPER.l1) == NSC_PAPER
    assert NSC_STABLE.l1 == (10.0, 10.0, 8.0, 8.0, 8.0, 8.0)
    check = observer_check(NSC_STABLE)
    assert check.ok
    assert check.hurwitz == (True,) * 6
    assert check.passes == (True,) * 6
    assert check.failing_joints == ()
    np.testing.assert_allclose(check.margin_ratio, [5 / 3, 5 / 3, 1.6, 1.6, 1.6, 1.6])
    np.testing.assert_allclose(check.headroom, [4.652] * 2 + [4.740] * 4, atol=1e-3)
    np.testing.assert_allclose(
        check.limit_cycle_scale_rad, [2.106e-7] * 2 + [1.745e-7] * 4, rtol=1e-3
    )
    # The criterion the preset was chosen by: the discrete limit cycle below one count.
    assert all(scale < ONE_COUNT_RAD for scale in check.limit_cycle_scale_rad)
    summary = check.summary()
    assert summary.startswith("NSC observer check at T = 1 ms") and ": ok; " in summary
    assert "J1 Hurwitz ok (500/300=1.67), limit cycle 2.1e-7 rad < 1 count 5.9e-7 rad" in summary
    assert "J6 Hurwitz ok (320/200=1.60), limit cycle 1.7e-7 rad < 1 count 9.6e-7 rad" in summary


def test_the_stable_l1_values_are_the_round_numbers_above_the_one_count_threshold() -> None:
    # Joints 1–2 need L1 ≥ 9.59, joints 3–6 L1 ≥ 7.65: one step below each fails by the
    # limit-cycle criterion alone, while staying Hurwitz.
    smaller = observer_check(replace(NSC_PAPER, l1=(9.0, 9.0, 7.0, 7.0, 7.0, 7.0)))
    assert smaller.hurwitz == (True,) * 6
    assert smaller.passes == (False,) * 6
    assert all(scale > 5 * ONE_COUNT_RAD for scale in smaller.limit_cycle_scale_rad)
    threshold = observer_check(replace(NSC_PAPER, l1=(9.6, 9.6, 7.66, 7.66, 7.66, 7.66)))
    assert threshold.ok


def test_check_depends_on_the_cycle() -> None:
    # Twice the cycle halves every headroom: the stable preset's limit cycles grow by
    # 2¹⁰ and it fails on every joint, while staying Hurwitz.
    slower = observer_check(NSC_STABLE, cycle_s=2e-3)
    assert slower.hurwitz == (True,) * 6 and slower.passes == (False,) * 6
    assert slower.limit_cycle_scale_rad[0] == pytest.approx(
        2**10 * observer_check(NSC_STABLE).limit_cycle_scale_rad[0]
    )
    assert "T = 2 ms" in slower.summary() and "limit cycle 2.2e-4 rad ≥ 1 count" in slower.summary()
    # Ten times the cycle leaves no headroom at all (4.65 / 10 < 1): Euler diverges.
    slowest = observer_check(NSC_STABLE, cycle_s=1e-2)
    assert slowest.limit_cycle_scale_rad == (math.inf,) * 6
    assert "J1 Hurwitz ok (500/300=1.67), Euler diverges (headroom 0.47 ≤ 1)" in slowest.summary()
    # Half the cycle would let the paper's joints 1–2 pass (headroom 4.71).
    faster = observer_check(NSC_PAPER, cycle_s=5e-4)
    assert faster.passes == (True, True, False, False, False, False)
    with pytest.raises(ConfigError, match="cycle > 0"):
        observer_check(NSC_PAPER, cycle_s=0.0)


def test_default_preset_is_the_stable_one_on_every_joint() -> None:
    # The paper's gains fail the check on every joint at 1 ms, so "default" takes the
    # stable variant throughout.
    default = resolve_preset("nsc", "default")
    assert isinstance(default, NscGains)
    assert default == NSC_STABLE
    assert default.l1 == (10.0, 10.0, 8.0, 8.0, 8.0, 8.0)
    assert (default.l2, default.l3) == (NSC_PAPER.l2, NSC_PAPER.l3)
    assert resolve_preset("nsc", "paper") == NSC_PAPER
    assert resolve_preset("nsc", "stable") == NSC_STABLE
    assert resolved_preset_name("nsc", "default") == "stable"
    assert resolved_preset_name("nsc", "paper") == "paper"
    assert resolved_preset_name("nsc", "stable") == "stable"


def test_default_merges_per_joint_where_the_paper_passes() -> None:
    # The per-joint merge itself: were the paper's joints 1–2 to pass (as they would at
    # 0.5 ms), the default would keep them and take joints 3–6 from the stable preset.
    merged = gains_module._per_joint_merge(
        NSC_PAPER, NSC_STABLE, tuple(not p for p in observer_check(NSC_PAPER, 5e-4).passes)
    )
    assert merged.l1 == (8.0, 8.0, 8.0, 8.0, 8.0, 8.0)


@pytest.mark.parametrize(
    ("law", "paper"), [("idc", IDC_PAPER), ("ridc", RIDC_PAPER), ("dstc", DSTC_PAPER)]
)
def test_laws_without_observer_condition_use_the_paper_gains_for_every_preset(
    law: str, paper: object
) -> None:
    for preset in PRESETS:
        assert resolve_preset(law, preset) == paper
        assert resolved_preset_name(law, preset) == "paper"


def test_unknown_law_or_preset() -> None:
    with pytest.raises(ConfigError, match=r"expected a law among .*got 'pid'"):
        resolve_preset("pid", "paper")
    with pytest.raises(ConfigError, match=r"expected a preset among .*got 'fast'"):
        resolve_preset("nsc", "fast")
    assert set(LAW_NAMES) == {"idc", "ridc", "dstc", "nsc"}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"l1": (8.0, 8.0, 5.0)}, r"NscGains\.l1: expected 6 finite values > 0, got \[8\.0, 8\.0"),
        ({"l2": (50.0, 50.0, 40.0, 40.0, 40.0, -1.0)}, r"NscGains\.l2: expected .*-1\.0\]"),
        ({"k1": (5.0, 5.0, 5.0, 25.0, 25.0, math.nan)}, r"NscGains\.k1: expected .*nan\]"),
        ({"k2": "fast"}, r"NscGains\.k2: expected .*got 'fast'"),
        ({"sigma": 0.0}, r"NscGains\.sigma: expected a value in \(−1/3, 0\), got 0\.0"),
        ({"sigma": -0.34}, r"NscGains\.sigma: expected a value in \(−1/3, 0\), got -0\.34"),
        ({"ell": 0.0}, r"NscGains\.ell: expected a finite value > 0 \[1/s\], got 0\.0"),
        ({"ell": "ten"}, r"NscGains: expected numbers for ell and sigma, got 'ten'"),
    ],
)
def test_bad_nsc_gains_say_what_was_expected_and_what_came(change: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        replace(NSC_PAPER, **change)


def test_bad_baseline_gains() -> None:
    with pytest.raises(ConfigError, match=r"IdcGains\.kp: expected 6 finite values > 0"):
        IdcGains(kp=(1.0,) * 5, kd=IDC_PAPER.kd)
    with pytest.raises(ConfigError, match=r"RidcGains\.ld: expected .*got \[0\.0"):
        RidcGains(kp=IDC_PAPER.kp, kd=IDC_PAPER.kd, ld=(0.0,) * 6)
    with pytest.raises(ConfigError, match=r"DstcGains\.k3: expected .*got 3\.0"):
        DstcGains(ld=DSTC_PAPER.ld, k1=DSTC_PAPER.k1, k2=DSTC_PAPER.k2, k3=3.0)  # type: ignore[arg-type]


def test_gains_normalise_to_float_tuples_and_serialise() -> None:
    gains = IdcGains(kp=[1, 2, 3, 4, 5, 6], kd=np.ones(6))  # type: ignore[arg-type]
    assert gains.kp == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0) and gains.kd == (1.0,) * 6
    assert json.loads(json.dumps(NSC_PAPER.as_dict()))["l3"] == list(NSC_PAPER.l3)
    paper = json.loads(json.dumps(observer_check(NSC_PAPER).as_dict()))
    assert paper["ok"] is False
    assert paper["hurwitz"] == [True, True, False, False, False, False]
    assert paper["limit_cycle_below_count"] == [False] * 6
    assert paper["passes"] == [False] * 6
    assert paper["limit_cycle_scale_rad"][2:] == [None] * 4
    assert paper["encoder_count_rad"] == [1 / joint.counts_per_rad for joint in JOINTS]
    assert json.loads(json.dumps(observer_check(NSC_STABLE).as_dict()))["passes"] == [True] * 6


def test_choose_gains() -> None:
    assert choose_gains("nsc", None, "paper", NscGains) == (NSC_PAPER, "paper")
    assert choose_gains("idc", IDC_PAPER, "default", IdcGains) == (IDC_PAPER, "custom")
    with pytest.raises(ConfigError, match="either explicit gains or a preset"):
        choose_gains("idc", IDC_PAPER, "paper", IdcGains)
    with pytest.raises(ConfigError, match="expected gains of type NscGains, got IdcGains"):
        choose_gains("nsc", IDC_PAPER, "default", NscGains)
