"""The NSC observer on known systems sampled every T = 1 ms (method.md §5, §6).

The plant is simulated exactly between samples (torque held over each cycle); the
observer is fed its exact positions and the torque acting over the step, so what is
measured is the observer itself and its explicit Euler discretisation.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pytest

from controller.laws.gains import NSC_PAPER, NSC_STABLE, NscGains, observer_check
from controller.laws.law import Reference
from controller.laws.nonsmooth_observer import (
    POSITION_MAX_RAD,
    POSITION_MIN_RAD,
    VELOCITY_MAX_RAD_S,
    NonsmoothObserver,
)

CYCLE_S = 1e-3
DISTURBANCE = 1.0  # constant d on every joint [rad/s²]
INPUT_AMPLITUDE = 2.0  # known input M⁻¹τ = 2 sin(2π t) [rad/s²]

EULER_VELOCITY_OFFSET = CYCLE_S * np.sqrt(DISTURBANCE**2 + INPUT_AMPLITUDE**2 / 2) / 2
"""RMS of T·q̈/2 [rad/s]: explicit Euler makes ẑ2 the velocity half a step ahead, so
this is the floor of the velocity error against the velocity at t_k (8.7·10⁻⁴)."""

STABLE_VELOCITY_BOUND = 1.2e-3
"""[rad/s] 1.4 × the Euler offset; measured 8.0·10⁻⁴ over 4.8–6 s on every joint."""
STABLE_DISTURBANCE_BOUND = 0.03
"""[rad/s²] measured over 4.8–6 s 0.0197 on joints 1–2 and 0.0135 on joints 3–6 (the
residual of the discrete limit cycle)."""
STABLE_POSITION_BOUND = 1e-6
"""[rad] measured 1.76·10⁻⁷ on joints 1–2 and 1.57·10⁻⁷ on joints 3–6, the limit-cycle
scales the check predicts (2.1·10⁻⁷, 1.7·10⁻⁷), below one encoder count (5.9·10⁻⁷)."""


def _rms(rows: np.ndarray, start_s: float, end_s: float) -> np.ndarray:
    segment = rows[round(start_s / CYCLE_S) : round(end_s / CYCLE_S)]
    return np.sqrt(np.mean(segment**2, axis=0))


def _double_integrator(gains: NscGains, duration_s: float) -> dict[str, np.ndarray]:
    """q̈ = u + d with a zero reference; estimate errors per cycle (rows), per joint."""
    observer = NonsmoothObserver(gains)
    zero = np.zeros(6)
    reference = Reference(zero, zero, zero)
    q, v = zero.copy(), zero.copy()
    observer.reset(q, v)
    errors: dict[str, list[np.ndarray]] = {"position": [], "velocity": [], "disturbance": []}
    for k in range(round(duration_s / CYCLE_S)):
        u = INPUT_AMPLITUDE * np.sin(2 * np.pi * k * CYCLE_S) * np.ones(6)
        estimate = observer.estimate
        errors["position"].append(q - estimate.position_error_rad)
        errors["velocity"].append(v - estimate.velocity_error_rad_s)
        errors["disturbance"].append(DISTURBANCE - estimate.disturbance_rad_s2)
        observer.update(q, reference, u, lambda x1, x2: np.zeros(6), CYCLE_S)
        a = u + DISTURBANCE
        q, v = q + CYCLE_S * v + 0.5 * CYCLE_S**2 * a, v + CYCLE_S * a
    return {name: np.array(rows) for name, rows in errors.items()}


@pytest.fixture(scope="module")
def paper_run() -> dict[str, np.ndarray]:
    return _double_integrator(NSC_PAPER, 6.0)


@pytest.fixture(scope="module")
def stable_run() -> dict[str, np.ndarray]:
    return _double_integrator(NSC_STABLE, 6.0)


def test_stable_preset_converges_on_a_double_integrator(stable_run) -> None:
    position = _rms(stable_run["position"], 4.8, 6.0)
    assert np.all(position < STABLE_POSITION_BOUND)
    assert np.all(_rms(stable_run["velocity"], 4.8, 6.0) < STABLE_VELOCITY_BOUND)
    assert np.all(_rms(stable_run["disturbance"], 4.8, 6.0) < STABLE_DISTURBANCE_BOUND)
    assert EULER_VELOCITY_OFFSET < STABLE_VELOCITY_BOUND
    # The limit cycle is where the check predicts it, and below one encoder count.
    check = observer_check(NSC_STABLE)
    scale = np.array(check.limit_cycle_scale_rad)
    assert np.all((0.5 * scale < position) & (position < 2 * scale))
    assert np.all(position < np.array(check.encoder_count_rad))


def test_paper_gains_diverge_on_joints_3_to_6(paper_run) -> None:
    # On the Hurwitz boundary explicit Euler is unstable: RMS position error measured
    # 0.36 rad over 1–2 s, 6.1 rad over 2.4–3.6 s, 86 rad over 4.8–6 s.
    early = _rms(paper_run["position"], 2.4, 3.6)[2:]
    late = _rms(paper_run["position"], 4.8, 6.0)[2:]
    assert np.all(late > 5 * early)
    assert np.all(late > 10.0)


def test_paper_gains_of_joints_1_2_chatter_at_one_millisecond(paper_run) -> None:
    # They are Hurwitz but their Euler headroom is only 2.36: a bounded limit cycle of
    # about 2.36^(1/σ) = 1.9·10⁻⁴ rad (measured 1.58·10⁻⁴ rad RMS, 270 encoder counts),
    # with a disturbance estimate error of 4.1 rad/s² RMS for a disturbance of 1 rad/s².
    # This is why they fail the check (limit cycle above one count).
    check = observer_check(NSC_PAPER)
    assert check.hurwitz[:2] == (True, True) and check.passes[:2] == (False, False)
    scale = check.limit_cycle_scale_rad[0]
    position = _rms(paper_run["position"], 4.8, 6.0)[:2]
    assert np.all((0.5 * scale < position) & (position < 2 * scale))
    assert np.all(position > 100 * np.array(check.encoder_count_rad[:2]))
    early = _rms(paper_run["disturbance"], 2.4, 3.6)[:2]
    late = _rms(paper_run["disturbance"], 4.8, 6.0)[:2]
    assert np.all((late > 1.0) & (late < 10.0))
    assert np.all(late < 1.2 * early)  # bounded: not growing


def _nonlinear_plant(
    gains: NscGains, duration_s: float
) -> tuple[dict[str, np.ndarray], Callable[[float], Reference]]:
    """q̈ = f(q, q̇) + u + d, f = −20 sin q − 2 q̇, tracked against a moving reference.

    The plant follows the reference's motion plus a small offset, so the observer's
    error coordinates and its model term f(⟨x̂1⟩, ⟨x̂2⟩) are both exercised.
    """

    def drift(x1: np.ndarray, x2: np.ndarray) -> np.ndarray:
        return -20.0 * np.sin(x1) - 2.0 * x2

    def reference(t: float) -> Reference:
        w = 2 * np.pi * 0.5
        return Reference(
            0.3 * np.sin(w * t) * np.ones(6),
            0.3 * w * np.cos(w * t) * np.ones(6),
            -0.3 * w**2 * np.sin(w * t) * np.ones(6),
        )

    observer = NonsmoothObserver(gains)
    q, v = np.full(6, 0.05), np.zeros(6)
    observer.reset(q - reference(0.0).position_rad, v - reference(0.0).velocity_rad_s)
    substeps = 20
    h = CYCLE_S / substeps
    errors: dict[str, list[np.ndarray]] = {"velocity": [], "disturbance": []}
    for k in range(round(duration_s / CYCLE_S)):
        t = k * CYCLE_S
        r = reference(t)
        u = r.acceleration_rad_s2 - drift(r.position_rad, r.velocity_rad_s) - DISTURBANCE
        estimate = observer.estimate
        errors["velocity"].append(v - (estimate.velocity_error_rad_s + r.velocity_rad_s))
        errors["disturbance"].append(DISTURBANCE - estimate.disturbance_rad_s2)
        observer.update(q - r.position_rad, r, u, drift, CYCLE_S)
        for _ in range(substeps):  # semi-implicit Euler, fine enough at T / 20
            v = v + h * (drift(q, v) + u + DISTURBANCE)
            q = q + h * v
    return {name: np.array(rows) for name, rows in errors.items()}, reference


def test_stable_preset_converges_on_a_nonlinear_plant() -> None:
    errors, _ = _nonlinear_plant(NSC_STABLE, 3.0)
    # Measured over 2–3 s: velocity 1.8·10⁻⁴ rad/s on joints 1–2 and 1.7·10⁻⁴ on joints
    # 3–6, disturbance 0.016 and 0.011 rad/s² (over the first 0.2 s: 2.4·10⁻³ and
    # 2.7·10⁻³ rad/s, 0.34 rad/s²).
    late_velocity = _rms(errors["velocity"], 2.0, 3.0)
    late_disturbance = _rms(errors["disturbance"], 2.0, 3.0)
    assert np.all(late_velocity < 5e-4)
    assert np.all(late_disturbance < 0.03)
    assert np.all(_rms(errors["disturbance"], 0.0, 0.2) > 10 * late_disturbance)


def test_clipping_uses_position_limits_and_symmetric_velocity_limits() -> None:
    observer = NonsmoothObserver(NSC_STABLE)
    observer.reset(np.full(6, 10.0), np.full(6, -100.0))
    zero = np.zeros(6)
    position, velocity = observer.clipped_state(Reference(zero, zero, zero))
    np.testing.assert_array_equal(position, POSITION_MAX_RAD)
    np.testing.assert_array_equal(velocity, -VELOCITY_MAX_RAD_S)
    observer.reset(np.full(6, -10.0), np.full(6, 0.1))
    position, velocity = observer.clipped_state(Reference(zero, zero, zero))
    np.testing.assert_array_equal(position, POSITION_MIN_RAD)
    np.testing.assert_array_equal(velocity, np.full(6, 0.1))


def test_reset_repeats_and_uses_the_given_start() -> None:
    gains = replace(NSC_STABLE, ell=12.0)
    observer = NonsmoothObserver(gains)
    with pytest.raises(RuntimeError, match="before reset"):
        observer.estimate  # noqa: B018
    zero = np.zeros(6)
    runs = []
    for _ in range(2):
        observer.reset(np.full(6, 0.01), zero)
        runs.append(
            [
                observer.update(zero, Reference(zero, zero, zero), zero, lambda a, b: zero, 1e-3)
                for _ in range(50)
            ]
        )
        assert runs[-1][-1].disturbance_rad_s2[0] != 0.0
    for first, second in zip(runs[0], runs[1], strict=True):
        np.testing.assert_array_equal(first.disturbance_rad_s2, second.disturbance_rad_s2)


def _held_double_integrator(gains: NscGains, duration_s: float) -> dict[str, np.ndarray]:
    """q̈ = u + d with u = 2 sin(2πt) − 400 q − 40 q̇ (known to the observer, held over
    each cycle): the motion stays small, as the error coordinates of a tracking arm do.
    The plant in 20 exact steps a cycle."""
    observer = NonsmoothObserver(gains)
    zero = np.zeros(6)
    reference = Reference(zero, zero, zero)
    q, v = zero.copy(), zero.copy()
    observer.reset(q, v)
    errors: dict[str, list[np.ndarray]] = {"position": [], "disturbance": []}
    for k in range(round(duration_s / CYCLE_S)):
        u = INPUT_AMPLITUDE * np.sin(2 * np.pi * k * CYCLE_S) - 400.0 * q - 40.0 * v
        estimate = observer.estimate
        errors["position"].append(q - estimate.position_error_rad)
        errors["disturbance"].append(DISTURBANCE - estimate.disturbance_rad_s2)
        observer.update(q, reference, u, lambda x1, x2: np.zeros(6), CYCLE_S)
        h, a = CYCLE_S / 20, u + DISTURBANCE
        for _ in range(20):
            q, v = q + h * v + 0.5 * h * h * a, v + h * a
    return {name: np.array(rows) for name, rows in errors.items()}


@pytest.fixture(scope="module")
def held_runs() -> dict[str, dict[str, np.ndarray]]:
    return {
        scheme: _held_double_integrator(replace(NSC_PAPER, observer_integration=scheme), 6.0)
        for scheme in ("euler", "euler:4", "rk4")
    }


@pytest.mark.parametrize("scheme", ["euler:4", "rk4"])
def test_a_finer_scheme_settles_the_paper_joints_1_2(held_runs, scheme) -> None:
    """The paper's joints 1–2 chatter at 1.6·10⁻⁴ rad with one Euler step a cycle; four
    steps or RK4 have the headroom (9.4, 40: the check of the scheme in use passes) and
    settle 20× lower, at the level the held measurement leaves (measured 7.6·10⁻⁶ and
    1.0·10⁻⁵ rad: within a step the estimate moves on while y_k stays)."""
    check = observer_check(replace(NSC_PAPER, observer_integration=scheme))
    assert check.passes[:2] == (True, True) and check.integration == scheme
    euler = _rms(held_runs["euler"]["position"], 4.8, 6.0)[:2]
    finer = _rms(held_runs[scheme]["position"], 4.8, 6.0)[:2]
    assert np.all(euler > 1e-4) and np.all(finer < euler / 10)
    assert np.all(_rms(held_runs[scheme]["disturbance"], 4.8, 6.0)[:2] < 0.05)


def test_rk4_holds_the_paper_s_marginal_joints_3_to_6_where_euler_diverges(held_runs) -> None:
    """L1·L2 = L3 puts two poles on the imaginary axis: Euler (even in four steps) grows
    on them, RK4's region covers a stretch of that axis and damps them a little. The
    check still fails those joints on Hurwitz: a marginal observer is not a stable one."""
    late = {scheme: _rms(run["position"], 4.8, 6.0)[2:] for scheme, run in held_runs.items()}
    assert np.all(late["euler"] > 1.0) and np.all(late["euler:4"] > 1e-2)
    assert np.all(late["rk4"] < 1e-4)
    assert observer_check(replace(NSC_PAPER, observer_integration="rk4")).passes[2:] == (False,) * 4


def test_one_euler_step_is_the_default_and_the_old_arithmetic() -> None:
    """``euler`` named or not: the same estimates, bit for bit."""
    named = _double_integrator(replace(NSC_STABLE, observer_integration="euler"), 0.5)
    unnamed = _double_integrator(NSC_STABLE, 0.5)
    for key in named:
        assert np.array_equal(named[key], unnamed[key])
