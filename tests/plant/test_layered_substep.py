"""The compiled sub-step of the non-ideal joints (plant/layered_substep.py), one joint at a
time against the physics its docstrings state; the whole arm's bits against the NumPy
code it replaced are the realistic fingerprints' (tests/hil/test_profiles.py)."""

from __future__ import annotations

import numpy as np
import pytest

from plant.friction import FrictionLayers, layered_friction_torque
from plant.joint_flexibility import FlexibleJoints, JointFlexibility
from plant.layered_substep import LayeredSubstep

SUBSTEP_S = 2.5e-4
SMOOTHING_RAD_S = 0.02
COULOMB = np.array([3.0, 2.0, 1.0, 0.5, 0.4, 0.3])
VISCOUS = np.array([2.0, 1.5, 1.0, 0.3, 0.2, 0.1])
HOLDING = np.full(6, 5.0)
GEARS = np.full(6, 100.0)
LAYERS = FrictionLayers(stribeck_ratio=1.3, ripple_fraction=0.1)


def substep(flexibility: JointFlexibility | None, layers: FrictionLayers = LAYERS):
    flexible = None if flexibility is None else FlexibleJoints(flexibility, [0.1] * 6)
    kernel = LayeredSubstep(flexible, layers, HOLDING, GEARS, SUBSTEP_S, SMOOTHING_RAD_S)
    kernel.set_friction(COULOMB, VISCOUS)
    return kernel, flexible


def test_rigid_joints_get_the_motor_torque_less_the_layered_friction() -> None:
    kernel, _ = substep(None)
    positions = np.linspace(-1.0, 1.0, 6)
    velocities = np.array([-0.3, -0.01, 0.0, 0.004, 0.05, 1.2])
    torques, external = np.arange(6.0), np.array([0.0, 1.0, 0.0, -2.0, 0.0, 0.5])
    loss = np.zeros(6)
    got = kernel(positions, velocities, torques, external, np.zeros(6, bool), loss).copy()
    friction = layered_friction_torque(
        velocities, positions * GEARS, COULOMB, VISCOUS, LAYERS, SMOOTHING_RAD_S
    )
    assert np.array_equal(got, torques + external - friction)
    assert not loss.any()  # no thermal layer, no losses counted


def test_a_spring_passes_its_torque_and_its_motor_side_moves_semi_implicitly() -> None:
    stiffness, damping = 1.0e4, 3.0
    kernel, flexible = substep(
        JointFlexibility(stiffness_nm_rad=(stiffness,) * 6, damping_nm_s_rad=(damping,) * 6),
        FrictionLayers(),
    )
    flexible.reset(np.zeros(6), np.zeros(6), np.zeros(6))
    flexible.motor_state[0] = 1e-4  # wound up by 0.1 mrad, at rest
    motor = np.full(6, 2.0)
    links = kernel(np.zeros(6), np.zeros(6), motor, None, np.zeros(6, bool), np.zeros(6))
    assert links == pytest.approx(np.full(6, stiffness * 1e-4))
    speed = SUBSTEP_S / 0.1 * (2.0 - stiffness * 1e-4 - 0.0)  # no friction at rest
    assert flexible.velocities == pytest.approx(np.full(6, speed))
    assert flexible.positions == pytest.approx(np.full(6, 1e-4 + SUBSTEP_S * speed))


def test_a_closed_brake_holds_a_slow_motor_and_lets_a_fast_one_slip_at_its_torque() -> None:
    kernel, flexible = substep(JointFlexibility(stiffness_nm_rad=(1.0e4,) * 6), FrictionLayers())
    flexible.reset(np.zeros(6), np.zeros(6), np.zeros(6))
    grip = SUBSTEP_S / 0.1 * HOLDING[0]
    flexible.motor_state[1] = [0.5 * grip, -0.5 * grip, 0.0, 3.0, -3.0, 3.0]
    braked = np.array([True, True, True, True, True, False])
    before = flexible.velocities.copy()
    kernel(np.zeros(6), before.copy(), np.zeros(6), None, braked, np.zeros(6))
    got = flexible.velocities
    assert got[:3].tolist() == [0.0, 0.0, 0.0]
    # Motor and link turn together: no twist rate, so only friction and the brake act.
    friction = COULOMB[3:5] * np.tanh(before[3:5] / SMOOTHING_RAD_S) + VISCOUS[3:5] * before[3:5]
    free = before[3:5] - SUBSTEP_S / 0.1 * friction
    assert got[3:5] == pytest.approx(free - np.sign(free) * grip, rel=1e-12)
    assert abs(got[5]) > abs(got[4])  # the joint without a brake slows less


def test_inside_its_dead_band_a_reducer_passes_nothing_not_even_damping() -> None:
    band = 0.002
    kernel, flexible = substep(
        JointFlexibility(
            stiffness_nm_rad=(1.0e4,) * 6,
            damping_nm_s_rad=(5.0,) * 6,
            lost_motion_rad=(band,) * 6,
        ),
        FrictionLayers(),
    )
    flexible.reset(np.zeros(6), np.zeros(6), np.zeros(6))
    flexible.motor_state[0] = [0.0, 0.4 * band, -0.4 * band, 0.6 * band, -0.6 * band, 0.0]
    flexible.motor_state[1] = 0.1
    links = kernel(np.zeros(6), np.zeros(6), np.zeros(6), None, np.zeros(6, bool), np.zeros(6))
    assert links[:3].tolist() == [0.0, 0.0, 0.0]
    assert links[3] == pytest.approx(1.0e4 * 0.1 * band + 5.0 * 0.1)
    assert links[4] == pytest.approx(-1.0e4 * 0.1 * band + 5.0 * 0.1)
