"""Table I, the NSC observer check, the stable preset and the preset resolution."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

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
from hil.arm import JOINTS
from hil.errors import ConfigError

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


def test_paper_nsc_gains_fail_the_check_on_joints_3_to_6_only() -> None:
    check = observer_check(NSC_PAPER)
    assert check.l1_times_l2 == (400.0, 400.0, 200.0, 200.0, 200.0, 200.0)
    assert check.l3 == NSC_PAPER.l3
    np.testing.assert_allclose(check.margin_ratio, [4 / 3, 4 / 3, 1, 1, 1, 1])
    assert check.hurwitz == (True, True, False, False, False, False)
    assert check.passes == (True, True, False, False, False, False)
    assert check.failing_joints == (3, 4, 5, 6)
    assert not check.ok
    assert "FAILS on joints 3, 4, 5, 6" in check.summary()
    # On the boundary, explicit Euler is unstable at any ℓ: no headroom at all.
    assert check.euler_headroom[2:] == (0.0,) * 4
    assert check.euler_headroom[0] == pytest.approx(2.357, abs=1e-3)


def test_stable_preset_changes_only_l1_of_joints_3_to_6_and_passes() -> None:
    assert replace(NSC_STABLE, l1=NSC_PAPER.l1) == NSC_PAPER
    assert NSC_STABLE.l1 == (8.0,) * 6
    check = observer_check(NSC_STABLE)
    assert check.ok
    assert check.hurwitz == (True,) * 6
    np.testing.assert_allclose(check.margin_ratio[2:], [1.6] * 4)
    # The criterion the preset was chosen by: the discrete limit cycle of joints 3–6
    # (about headroom^(1/σ) rad) below one encoder count.
    assert all(scale < ONE_COUNT_RAD for scale in check.limit_cycle_scale_rad[2:])
    # The smaller change L1 = 7 (ratio 1.4) would not meet it.
    smaller = observer_check(replace(NSC_PAPER, l1=(8.0, 8.0, 7.0, 7.0, 7.0, 7.0)))
    assert all(scale > 10 * ONE_COUNT_RAD for scale in smaller.limit_cycle_scale_rad[2:])


def test_check_depends_on_the_cycle() -> None:
    # Ten times the cycle leaves the paper's joints 1–2 without headroom (2.36 / 10 < 1).
    check = observer_check(NSC_PAPER, cycle_s=1e-2)
    assert check.hurwitz[:2] == (True, True)
    assert check.passes[:2] == (False, False)
    with pytest.raises(ConfigError, match="cycle > 0"):
        observer_check(NSC_PAPER, cycle_s=0.0)


def test_default_preset_takes_paper_where_the_check_passes() -> None:
    default = resolve_preset("nsc", "default")
    assert isinstance(default, NscGains)
    assert default.l1[:2] == NSC_PAPER.l1[:2] and default.l2[:2] == NSC_PAPER.l2[:2]
    assert default.l1[2:] == NSC_STABLE.l1[2:]
    assert default == NSC_STABLE
    assert resolve_preset("nsc", "paper") == NSC_PAPER
    assert resolve_preset("nsc", "stable") == NSC_STABLE
    assert resolved_preset_name("nsc", "default") == "stable"
    assert resolved_preset_name("nsc", "paper") == "paper"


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
    assert json.loads(json.dumps(observer_check(NSC_PAPER).as_dict()))["ok"] is False


def test_choose_gains() -> None:
    assert choose_gains("nsc", None, "paper", NscGains) == (NSC_PAPER, "paper")
    assert choose_gains("idc", IDC_PAPER, "default", IdcGains) == (IDC_PAPER, "custom")
    with pytest.raises(ConfigError, match="either explicit gains or a preset"):
        choose_gains("idc", IDC_PAPER, "paper", IdcGains)
    with pytest.raises(ConfigError, match="expected gains of type NscGains, got IdcGains"):
        choose_gains("nsc", IDC_PAPER, "default", NscGains)
