"""What hil tune searches (hil/campaigns/gain_search.py)."""

from __future__ import annotations

import pytest

from contract.errors import ConfigError
from controller.laws.gains import DSTC_PAPER, NSC_PAPER, NSC_STABLE, resolve_preset
from hil.campaigns.gain_search import (
    UNFINISHED_SCORE,
    default_parameters,
    refusal,
    search_space,
    trial_gains,
    trial_score,
)


@pytest.mark.parametrize("law", ["idc", "ridc", "dstc", "nsc"])
def test_the_default_parameters_are_the_default_gains(law: str) -> None:
    parameters = default_parameters(law)
    assert set(parameters) == {value.name for value in search_space(law)}
    assert trial_gains(law, parameters) == resolve_preset(law, "default")
    for value in search_space(law):
        assert value.low <= parameters[value.name] <= value.high


def test_a_factor_scales_every_joint_and_a_value_is_itself() -> None:
    parameters = {**default_parameters("dstc"), "k2_factor": 2.0}
    gains = trial_gains("dstc", parameters)
    assert gains.k2 == tuple(2.0 * v for v in DSTC_PAPER.k2) and gains.k1 == DSTC_PAPER.k1
    nsc = trial_gains("nsc", {**default_parameters("nsc"), "ell": 15.0, "sigma": -0.05})
    assert (nsc.ell, nsc.sigma, nsc.l1) == (15.0, -0.05, NSC_STABLE.l1)


def test_nsc_gains_that_fail_the_observer_check_are_refused() -> None:
    assert refusal(NSC_STABLE) is None
    assert "FAILS on joints 1, 2, 3, 4, 5, 6" in refusal(NSC_PAPER)
    assert refusal(DSTC_PAPER) is None  # no observer condition


def test_a_trial_scores_the_mean_and_an_unfinished_run_scores_worst() -> None:
    assert trial_score([{"m": 1.0}, {"m": 3.0}], "m") == 2.0
    stopped = {"m": 0.1, "error": "10 cycles in a row"}
    assert trial_score([{"m": 1.0}, stopped], "m") == (1.0 + UNFINISHED_SCORE) / 2
    assert trial_score([None], "m") == UNFINISHED_SCORE
    with pytest.raises(ConfigError, match="at least one run"):
        trial_score([], "m")


def test_a_law_without_a_search_space_is_refused() -> None:
    with pytest.raises(ConfigError, match="--law: expected one of"):
        search_space("my_law:GravityPd")


def test_a_trial_the_following_error_window_stopped_scores_worst_not_by_its_short_run() -> None:
    stopped = {
        "m": 0.01,  # a tenth of a second of tracking, before the arm left its path
        "error": "following error on J2: +10.40° outside its ±10° window for 101 ms",
        "following_error": {"joint": 2, "error_deg": 10.4, "cycle": 812},
    }
    assert trial_score([stopped], "m") == UNFINISHED_SCORE
