"""The strain-wave gear (plant/strain_wave_gear.py): the catalogue's stiffening curve and
its inverse, the mesh's hysteresis loop, and both measured back from the arm's truth."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from contract.arm import HOME_POSE_DEG, JOINT_COUNT
from plant.arm import ArmPlant
from plant.command import JointCommand
from plant.joint_flexibility import JointFlexibility
from plant.strain_wave_gear import (
    elastic_torque,
    hysteresis_after,
    hysteresis_torque_for_loss,
    knees,
    twist_at_torque,
)
from plant.truth import build_true_robot

ARC_MINUTE = math.radians(1.0 / 60.0)
# The catalogue's own worked example (Harmonic Drive CHA engineering data, section 4.2):
# a size 32 at 60 N·m twists 7.15·10⁻⁴ rad, 2.5 arc-minutes.
K1, K2, K3, T1, T2 = 6.7e4, 1.1e5, 1.2e5, 29.0, 108.0
HELD = [JointCommand(0.0, 0.0, True)] * JOINT_COUNT


def curve_torque(twist: float) -> float:
    knee1, knee2 = knees(K1, K2, T1, T2)
    return float(elastic_torque(twist, K1, K2, K3, knee1, knee2, T1, T2))


def test_the_catalogue_example_twists_as_the_catalogue_says() -> None:
    twist = float(twist_at_torque(60.0, K1, K2, K3, T1, T2))
    assert twist == pytest.approx(7.15e-4, abs=0.005e-4)
    assert math.degrees(twist) * 60 == pytest.approx(2.5, abs=0.05)
    assert float(twist_at_torque(-60.0, K1, K2, K3, T1, T2)) == -twist


@given(st.floats(-400.0, 400.0))
def test_the_elastic_torque_inverts_the_twist_on_every_piece(torque) -> None:
    twist = float(twist_at_torque(torque, K1, K2, K3, T1, T2))
    assert curve_torque(twist) == pytest.approx(torque, abs=1e-9)


def test_the_curve_stiffens_at_its_knees_and_is_continuous() -> None:
    knee1, knee2 = knees(K1, K2, T1, T2)
    for knee, below, above in ((knee1, K1, K2), (knee2, K2, K3)):
        assert curve_torque(knee * (1 - 1e-12)) == pytest.approx(curve_torque(knee), rel=1e-9)
        step = 1e-7
        assert (curve_torque(knee) - curve_torque(knee - step)) / step == pytest.approx(below)
        assert (curve_torque(knee + step) - curve_torque(knee)) / step == pytest.approx(above)


@given(
    st.floats(-5.0, 5.0),
    st.lists(st.floats(-1e-3, 1e-3), min_size=1, max_size=40),
)
def test_the_hysteresis_torque_never_leaves_its_bounds(start, changes) -> None:
    limit, stiffness = 4.0, 1e5
    torque = np.clip(start, -limit, limit)
    for change in changes:
        torque = hysteresis_after(torque, change, limit, stiffness)
        assert abs(torque) <= limit * (1 + 1e-12)


def test_the_hysteresis_update_is_exact_however_a_twist_is_cut() -> None:
    """Dahl's equation solved exactly: one change, or the same change in ten pieces."""
    limit, stiffness = 4.0, 1e5
    whole = hysteresis_after(-1.0, 3e-5, limit, stiffness)
    pieces = -1.0
    for _ in range(10):
        pieces = hysteresis_after(pieces, 3e-6, limit, stiffness)
    assert pieces == pytest.approx(whole, rel=1e-12)
    assert hysteresis_after(1.5, 0.0, limit, stiffness) == 1.5


def loop_twists(loss: float, sharpness: float = 1.5) -> tuple[float, float]:
    """The twists at zero output torque after loading to ±48 N·m (a size 25's T₂), on the
    way down and on the way up: the gear driven in twist through one cycle."""
    k1, k2, k3, t1, t2 = 3.1e4, 5.0e4, 5.7e4, 14.0, 48.0
    knee1, knee2 = knees(k1, k2, t1, t2)
    limit, stiffness = float(hysteresis_torque_for_loss(k1, loss)), sharpness * k1
    peak = float(twist_at_torque(48.0, k1, k2, k3, t1, t2))
    path = np.concatenate(
        [np.linspace(0, peak, 2000), np.linspace(peak, -peak, 4000), np.linspace(-peak, peak, 4000)]
    )
    hysteresis, previous, crossings = 0.0, 0.0, []
    last_torque = None
    for twist in path:
        hysteresis = float(hysteresis_after(hysteresis, twist - previous, limit, stiffness))
        previous = twist
        torque = float(elastic_torque(twist, k1, k2, k3, knee1, knee2, t1, t2)) + hysteresis
        if last_torque is not None and np.sign(torque) != np.sign(last_torque) and twist != 0:
            crossings.append(twist)
        last_torque = torque
    return crossings[-2], crossings[-1]


@pytest.mark.parametrize("loss_arc_minutes", [0.5, 1.0])
def test_the_loop_is_as_wide_as_the_catalogue_loss_at_zero_torque(loss_arc_minutes) -> None:
    down, up = loop_twists(loss_arc_minutes * ARC_MINUTE)
    assert down - up == pytest.approx(loss_arc_minutes * ARC_MINUTE, rel=0.05)


def one_gear(joint: int, **values) -> JointFlexibility:
    """Only ``joint`` (0-based) a strain-wave gear, a 0.2 kg·m² rotor on J1."""
    fields = {
        "stiffness_nm_rad": K1,
        "stiffness_k2_nm_rad": K2,
        "stiffness_k3_nm_rad": K3,
        "torque_t1_nm": T1,
        "torque_t2_nm": T2,
        **values,
    }
    per_joint = {}
    for name, value in fields.items():
        entries = [0.0] * JOINT_COUNT
        entries[joint] = value
        per_joint[name] = tuple(entries)
    inertia = [None] * JOINT_COUNT
    inertia[0] = 0.2
    return JointFlexibility(motor_inertia_kg_m2=tuple(inertia), **per_joint)


def arm_with(flexibility: JointFlexibility, substeps: int = 4) -> ArmPlant:
    arm = ArmPlant(build_true_robot(seed=1), substeps=substeps, flexibility=flexibility)
    arm.reset(np.radians(HOME_POSE_DEG))
    return arm


def test_the_arm_twists_as_the_catalogue_curve_under_pushes_below_and_above_its_knee() -> None:
    """J1 (no gravity), its motor braked: pushed by 20 then 60 N·m, the link gives as
    the curve's twist at each (K₁ below T₁, K₂ above)."""
    arm = arm_with(one_gear(0, damping_nm_s_rad=60.0))
    start, _ = arm.joint_state()
    push = np.zeros(JOINT_COUNT)
    for torque in (20.0, 60.0):
        push[0] = torque
        for _ in range(1500):
            result = arm.step(HELD, push)
        twist = result.positions_rad[0] - start[0]
        assert twist == pytest.approx(float(twist_at_torque(torque, K1, K2, K3, T1, T2)), rel=0.01)


def ring_down(flexibility: JointFlexibility) -> np.ndarray:
    """J1's link swinging after a short push, its motor braked: the swing's peaks."""
    arm = arm_with(flexibility)
    push = np.zeros(JOINT_COUNT)
    push[0] = 40.0
    arm.step(HELD, push)
    trace = np.array([arm.step(HELD).positions_rad[0] for _ in range(400)])
    swing = np.abs(trace - trace[-100:].mean())
    return np.array([swing[i : i + 40].max() for i in range(0, 320, 40)])


def test_the_hysteresis_loop_damps_a_swing_an_undamped_spring_keeps() -> None:
    springy = ring_down(one_gear(0))
    looped = ring_down(one_gear(0, hysteresis_loss_rad=ARC_MINUTE))
    assert springy[-1] > 0.8 * springy[0]  # no damping at all: it rings on
    assert looped[-1] < 0.3 * looped[0]  # the loop takes the energy out


def test_four_substeps_track_the_realistic_arm_as_sixteen_do() -> None:
    """NSC on the realistic arm (the gears' loops at their stiffest after every reversal):
    four sub-steps a cycle give the tracking of sixteen. The loops' transient stiffness
    (up to 2σ after a reversal) is why :meth:`FlexibleJoints.check_integrable` need not
    count it."""
    from controller.experiments.spec import ExperimentSpec, prepare
    from controller.master.bus_cycle import MasterConfig
    from hil.local_rig import local_master

    spec = ExperimentSpec(law="nsc", duration_s=2.0, model="nominal")
    errors = []
    for substeps in (4, 16):
        prepared = prepare(spec, 0.001)
        master, bus = local_master(
            MasterConfig(duration_s=2.0, trajectory=prepared.name),
            law=prepared.law,
            trajectory=prepared.trajectory,
            model=prepared.model,
            profile="realistic",
            substeps=substeps,
        )
        try:
            errors.append(master.run()["mrmse_joint_deg"])
        finally:
            bus.arm.close()
    assert errors[0] == pytest.approx(errors[1], rel=0.03)
