"""The four laws in closed loop with the pinocchio arm of :mod:`tests.controller.simulation`.

Each run: 3 s along sines of 12–20° at 0.2–0.5 Hz about home (1 s smooth envelope in
and out), T = 1 ms, encoder quantisation, one cycle of transport delay, torques clamped
to the drives' peaks. Without disturbance the arm is exactly the controller's model, so
what is left is quantisation, delay and each law's own dynamics; with
:data:`DISTURBANCE_NM` a constant joint torque the model does not know acts throughout
(the arm starts at rest held against it; every law starts with a zero estimate).

Tracking is scored like the rig's MRMSE_J: the largest per-joint RMS of encoder
position minus reference over the whole run. The bounds below sit about 1.5–2 times
above what was measured when they were set (measured values in the comments).
"""

from __future__ import annotations

from dataclasses import replace
from functools import cache

import numpy as np
import pytest

from controller.laws import LAWS, Nsc
from controller.laws.gains import NSC_PAPER, NSC_STABLE
from tests.controller.simulation import ClosedLoopRun, simulate, true_arm

DURATION_S = 3.0
"""Simulated time per run [s]."""

DISTURBANCE_NM = (10.0, 10.0, 5.0, 2.0, 2.0, 0.8)
"""Constant external joint torque [N·m], about 10 % of each joint's rated torque."""

SETTLED_S = 1.5
"""Estimates are scored from here on [s]: the observers have met the step in the
disturbance at t = 0 (RIDC/DSTC time constant 1/Ld = 29 ms) and the envelope is up."""

TRACKING_BOUND_DEG = {
    # Measured MRMSE_J: idc 0.0016, ridc 0.0015, dstc 0.0008, nsc 0.000056 deg (nsc
    # 0.00046 with the paper's L1 = 8 on joints 1–2, whose limit cycle set it then).
    ("idc", False): 0.003,
    ("ridc", False): 0.003,
    ("dstc", False): 0.0015,
    ("nsc", False): 0.0001,
    # Measured: idc 0.863 deg (joint 1: τ_e / (M11 Kp) ≈ 10 / (0.6 · 1000) rad), ridc
    # 0.048, dstc 0.039, nsc 0.035 deg, all dominated by the first 0.1 s, before the
    # estimates have caught up with the disturbance.
    ("idc", True): 1.2,
    ("ridc", True): 0.08,
    ("dstc", True): 0.06,
    ("nsc", True): 0.06,
}
"""Upper bounds of MRMSE_J [deg] by (law, with disturbance)."""

OBSERVER_ADVANTAGE = 0.1
"""With the disturbance, an observer-based law's MRMSE_J is below this fraction of
IDC's (measured 0.04–0.06)."""

NSC_VELOCITY_BOUND_RAD_S = np.array([2.5e-4, 2.5e-4, 1.5e-4, 1.5e-4, 1.5e-4, 1.5e-4])
"""RMS of x̂2 − q̇ from :data:`SETTLED_S` on, per joint [rad/s]. Measured 0.6–1.3·10⁻⁴ on
joints 1–2 and 4–6.5·10⁻⁵ on joints 3–6 (with the paper's L1 = 8 on joints 1–2, whose
discrete limit cycle set the floor, 2.3–2.8·10⁻³ there); the backward difference of the
baselines scores 4·10⁻⁴–1.5·10⁻³ (half a cycle late)."""

NSC_DISTURBANCE_BOUND_RAD_S2 = np.array([0.05, 0.05, 0.03, 0.03, 0.03, 0.03])
"""RMS of ẑ3 − d from :data:`SETTLED_S` on, per joint [rad/s²]. Measured 0.013–0.028 on
joints 1–2 (0.35–0.41 with the paper's L1 = 8 there) and 0.009–0.014 on joints 3–6 (true
d up to 19 rad/s² on joint 1)."""

RIPPLE_WINDOW = 51
"""Cycles of the moving average :func:`_torque_ripple` subtracts (51 ms: longer than one
period of the 23 Hz oscillation, short against the 0.2–0.5 Hz reference)."""

OBSERVER_DISTURBANCE_BOUND_RAD_S2 = 0.3
"""RMS of d̂ − d of RIDC and DSTC from :data:`SETTLED_S` on, any joint [rad/s²];
measured at most 0.18 (joint 1, where d = τ_e / M11 changes with the pose and the
first-order observer lags it by 1/Ld)."""


@cache
def _run(name: str, disturbed: bool) -> ClosedLoopRun:
    return simulate(LAWS[name](), DURATION_S, DISTURBANCE_NM if disturbed else None)


def _torque_ripple(run: ClosedLoopRun, joint: int) -> np.ndarray:
    """Joint ``joint``'s (0-based) torque from :data:`SETTLED_S` on minus its moving
    average over :data:`RIPPLE_WINDOW` cycles [N·m]."""
    torque = run.torque_nm[run.time_s >= SETTLED_S, joint]
    smooth = np.convolve(torque, np.ones(RIPPLE_WINDOW) / RIPPLE_WINDOW, mode="valid")
    start = RIPPLE_WINDOW // 2
    return torque[start : start + smooth.size] - smooth


def _dominant_frequency_hz(ripple: np.ndarray, cycle_s: float = 1e-3) -> float:
    spectrum = np.abs(np.fft.rfft(ripple - ripple.mean()))
    return float(np.fft.rfftfreq(ripple.size, cycle_s)[np.argmax(spectrum)])


@pytest.mark.parametrize("disturbed", [False, True], ids=["no disturbance", "disturbance"])
@pytest.mark.parametrize("name", sorted(LAWS))
def test_tracking_error_is_within_its_bound(name: str, disturbed: bool) -> None:
    run = _run(name, disturbed)
    assert run.max_rms_error_deg() < TRACKING_BOUND_DEG[name, disturbed]


@pytest.mark.parametrize("name", ["ridc", "dstc", "nsc"])
def test_observers_beat_idc_under_a_constant_disturbance(name: str) -> None:
    idc = _run("idc", True).max_rms_error_deg()
    assert idc > 0.5  # the disturbance matters: without an observer it costs 0.86°
    assert _run(name, True).max_rms_error_deg() < OBSERVER_ADVANTAGE * idc


@pytest.mark.parametrize("disturbed", [False, True], ids=["no disturbance", "disturbance"])
def test_nsc_estimates_converge(disturbed: bool) -> None:
    run = _run("nsc", disturbed)
    velocity = run.estimate_rms_error("velocity_rad_s", SETTLED_S)
    disturbance = run.estimate_rms_error("disturbance_rad_s2", SETTLED_S)
    assert np.all(velocity < NSC_VELOCITY_BOUND_RAD_S)
    assert np.all(disturbance < NSC_DISTURBANCE_BOUND_RAD_S2)


@pytest.mark.parametrize("name", ["ridc", "dstc"])
def test_disturbance_observer_estimates_converge(name: str) -> None:
    run = _run(name, True)
    error = run.estimate_rms_error("disturbance_rad_s2", SETTLED_S)
    assert np.all(error < OBSERVER_DISTURBANCE_BOUND_RAD_S2)


def test_nsc_with_the_paper_gains_tracks_far_worse() -> None:
    # The divergent observer of joints 3–6 (method.md §6) in closed loop: a bounded but
    # violent oscillation, torques at the clamp; measured MRMSE_J 1.16° (default 0.000056°).
    run = simulate(Nsc(preset="paper"), DURATION_S)
    assert run.max_rms_error_deg() > 100 * _run("nsc", False).max_rms_error_deg()


def test_paper_observer_gains_of_joints_1_2_are_fragile_to_an_armature_error() -> None:
    # A finding, not a wish, and why the check asks for the limit cycle below one count:
    # with 10 % less rotor inertia than the model (joint 2's armature is 3.6 of its
    # 4.7 kg·m²), the limit cycle of the paper's joint 1–2 observer (L1 = 8, joints 3–6
    # as in the stable preset) grows into an oscillation of joint 2's torque; measured
    # 22.7 Hz, ripple 71.6 N·m RMS, ẑ3 error 11.8 rad/s² RMS on joint 2 (3.9 on joint 3),
    # MRMSE_J 0.030°. The stable preset (L1 = 10 there, headroom 2.36 → 4.65) does not
    # oscillate: measured ripple 0.15 N·m RMS, ẑ3 error at most 0.03 rad/s² RMS on any
    # joint, MRMSE_J 0.000048°.
    arm = true_arm(armature_scale=0.9)
    paper_1_2 = replace(NSC_STABLE, l1=(NSC_PAPER.l1[0], NSC_PAPER.l1[1], *NSC_STABLE.l1[2:]))
    assert paper_1_2.l1 == (8.0,) * 6
    fragile = simulate(Nsc(gains=paper_1_2), DURATION_S, arm=arm)
    ripple = _torque_ripple(fragile, 1)
    assert np.sqrt(np.mean(ripple**2)) > 20.0
    assert 15.0 < _dominant_frequency_hz(ripple) < 30.0
    assert fragile.estimate_rms_error("disturbance_rad_s2", SETTLED_S)[1] > 3.0

    default = Nsc()
    assert default.gains == NSC_STABLE
    calm = simulate(default, DURATION_S, arm=arm)
    assert np.sqrt(np.mean(_torque_ripple(calm, 1) ** 2)) < 0.3
    assert np.all(calm.estimate_rms_error("disturbance_rad_s2", SETTLED_S) < 0.1)
    assert calm.max_rms_error_deg() < 1e-4 < fragile.max_rms_error_deg() / 100
