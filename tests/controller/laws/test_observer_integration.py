"""The observers' integration schemes (controller/laws/observer_integration.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contract.errors import ConfigError
from controller.laws.observer_integration import Integration, parse_integration


@pytest.mark.parametrize(
    ("text", "method", "substeps"),
    [("euler", "euler", 1), ("euler:4", "euler", 4), ("rk4", "rk4", 1), (" rk4:2 ", "rk4", 2)],
)
def test_schemes_are_named_as_text(text, method, substeps) -> None:
    scheme = parse_integration(text)
    assert (scheme.method, scheme.substeps) == (method, substeps)
    assert parse_integration(scheme.text) == scheme


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("rk5", "expected one of"),
        ("euler:0", "1..100 sub-steps"),
        ("euler:x", "METHOD or METHOD:SUBSTEPS"),
        ("rk4:101", "1..100 sub-steps"),
        (4, "expected text"),
    ],
)
def test_a_bad_scheme_is_refused_with_what_was_expected(text, message) -> None:
    with pytest.raises(ConfigError, match=message):
        parse_integration(text)


def exponential(scheme: Integration, steps: int) -> float:
    """ẋ = −x from 1 over 1 s in ``steps`` calls."""
    state = (np.array([1.0]),)
    for _ in range(steps):
        state = scheme.step(lambda s: (-s[0],), state, 1.0 / steps)
    return float(state[0][0])


def test_each_scheme_has_its_order_of_accuracy() -> None:
    exact = math.exp(-1.0)
    euler = abs(exponential(Integration(), 10) - exact)
    euler_fine = abs(exponential(Integration("euler", 4), 10) - exact)
    rk4 = abs(exponential(Integration("rk4"), 10) - exact)
    rk4_fine = abs(exponential(Integration("rk4"), 20) - exact)
    assert euler_fine == pytest.approx(euler / 4, rel=0.1)  # first order in the step
    assert rk4 < 1e-5 and rk4 / rk4_fine == pytest.approx(16, rel=0.1)  # fourth order


def test_the_headroom_is_each_region_s_reach_along_the_poles() -> None:
    """Euler's disc reaches 2 along the negative real axis, RK4's region 2.785; N steps
    multiply either by N; a pole on the imaginary axis leaves no headroom."""
    real = [-1.0 + 0j]
    assert Integration().headroom(real, 1.0, 1.0) == pytest.approx(2.0)
    assert Integration("euler", 3).headroom(real, 1.0, 1.0) == pytest.approx(6.0)
    assert Integration("rk4").headroom(real, 1.0, 1.0) == pytest.approx(2.7853, abs=1e-4)
    assert Integration("rk4", 2).headroom(real, 1.0, 1.0) == pytest.approx(2 * 2.7853, abs=2e-4)
    assert Integration("rk4").headroom([-1e-13 + 1j], 1.0, 1.0) == 0.0
    # Scale and step enter as their product.
    assert Integration().headroom(real, 10.0, 1e-3) == pytest.approx(200.0)
