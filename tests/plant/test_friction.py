"""Friction's layers (plant/friction.py): each term alone, then measured from the arm."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contract.arm import HOME_POSE_DEG, JOINT_COUNT, JOINTS
from contract.errors import ConfigError
from plant.arm import ArmPlant
from plant.command import JointCommand
from plant.friction import (
    FrictionLayers,
    friction_torque,
    layered_friction_torque,
    warmed,
)
from plant.truth import build_true_robot

COULOMB = np.array([2.0])
VISCOUS = np.array([1.5])


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"stribeck_ratio": 0.9}, "stribeck ratio"),
        ({"stribeck_velocity_rad_s": 0.0}, "Stribeck velocity"),
        ({"ripple_fraction": 0.6}, "friction ripple"),
        ({"heat_capacity_j_k": -1.0}, "heat capacity"),
        ({"viscous_per_kelvin": -0.05}, "viscous drift"),
    ],
)
def test_bad_settings_are_refused(changes, message) -> None:
    with pytest.raises(ConfigError, match=message):
        FrictionLayers(**changes)


def test_with_every_layer_off_the_friction_is_the_ideal_one() -> None:
    layers = FrictionLayers()
    assert layers.ideal
    speeds = np.linspace(-1, 1, 41)
    got = layered_friction_torque(speeds, speeds * 7.0, COULOMB, VISCOUS, layers)
    np.testing.assert_allclose(got, friction_torque(speeds, COULOMB, VISCOUS), rtol=0, atol=1e-15)


def test_the_stribeck_bump_is_the_breakaway_friction_near_rest_and_gone_at_speed() -> None:
    layers = FrictionLayers(stribeck_ratio=1.4, stribeck_velocity_rad_s=0.05)
    slow = layered_friction_torque(np.array([0.2]), np.zeros(1), COULOMB, VISCOUS, layers)
    near_rest = layered_friction_torque(np.array([0.002]), np.zeros(1), COULOMB, VISCOUS, layers)
    assert slow[0] == pytest.approx(2.0 * 1.0 + 1.5 * 0.2, rel=1e-6)  # e^-16: Coulomb only
    ideal = friction_torque(np.array([0.002]), COULOMB, VISCOUS)
    # Near rest the whole breakaway friction 1.4·fc is in the tanh ramp.
    assert (near_rest[0] - 1.5 * 0.002) / (ideal[0] - 1.5 * 0.002) == pytest.approx(1.4, rel=0.01)


def test_the_ripple_follows_the_motor_angle_at_its_period_and_amplitude() -> None:
    layers = FrictionLayers(ripple_fraction=0.1, ripple_periods_per_motor_revolution=2.0)
    angles = np.linspace(0.0, 2 * math.pi, 401)
    speeds = np.full_like(angles, 1.0)
    got = layered_friction_torque(speeds, angles, COULOMB, np.zeros(1), layers)
    coulomb = got / math.tanh(1.0 / 0.02)
    assert coulomb.max() == pytest.approx(2.2, rel=1e-4)
    assert coulomb.min() == pytest.approx(1.8, rel=1e-4)
    crossings = np.count_nonzero(np.diff(np.signbit(coulomb - 2.0)))
    assert crossings == 4  # two periods per motor revolution


def test_a_joint_warms_as_a_first_order_thermal_mass() -> None:
    layers = FrictionLayers(heat_capacity_j_k=100.0, thermal_resistance_k_w=0.5)
    rise = np.zeros(1)
    for _ in range(500):
        rise = warmed(rise, np.array([20.0]), 0.1, layers)  # 50 s = one time constant
    assert rise[0] == pytest.approx(10.0 * (1 - math.exp(-1)), rel=1e-9)


def spinning(layers: FrictionLayers, torque_nm: float, cycles: int) -> tuple[ArmPlant, list]:
    """J1 (vertical axis) driven by a constant torque, the others braked."""
    arm = ArmPlant(build_true_robot(seed=2), friction_layers=layers)
    arm.reset(np.radians(HOME_POSE_DEG))
    commands = [JointCommand(0.0, 0.0, True)] * JOINT_COUNT
    commands[0] = JointCommand(torque_nm, 0.0, False)
    return arm, [arm.step(commands) for _ in range(cycles)]


def test_a_torque_between_coulomb_and_breakaway_friction_only_creeps() -> None:
    """1.2·fc on J1: the ideal joint speeds up to (T − fc)/fv, the Stribeck joint creeps."""
    coulomb = JOINTS[0].coulomb_nm
    _, ideal = spinning(FrictionLayers(), 1.2 * coulomb, 1500)
    _, sticky = spinning(FrictionLayers(stribeck_ratio=1.5), 1.2 * coulomb, 1500)
    expected = 0.2 * coulomb / JOINTS[0].viscous_nm_s_rad
    assert ideal[-1].velocities_rad_s[0] == pytest.approx(expected, rel=0.05)
    # The creep speed is where the layered friction meets the torque, a tenth of that.
    speeds = np.linspace(1e-4, expected, 20001)
    curve = layered_friction_torque(
        speeds,
        np.zeros_like(speeds),
        coulomb,
        JOINTS[0].viscous_nm_s_rad,
        FrictionLayers(stribeck_ratio=1.5),
    )
    creep = speeds[np.argmax(curve >= 1.2 * coulomb)]
    assert creep < 0.15 * expected
    assert sticky[-1].velocities_rad_s[0] == pytest.approx(creep, rel=0.02)


def test_friction_falls_as_the_joint_warms_and_the_joint_speeds_up() -> None:
    """A constant torque on J1 with a light thermal mass: the joint heats by its own
    friction loss, friction falls by the drift coefficients at the measured rise, and
    the steady speed is where the warmed friction equals the torque."""
    layers = FrictionLayers(
        heat_capacity_j_k=1.5,
        thermal_resistance_k_w=1.0,
        coulomb_per_kelvin=-0.005,
        viscous_per_kelvin=-0.015,
    )
    torque = 2.0 * JOINTS[0].coulomb_nm
    arm, results = spinning(layers, torque, 1800)  # 2.2 rad: short of the limit
    rise = arm.temperature_rise_k[0]
    speed = results[-1].velocities_rad_s[0]
    cold_speed = JOINTS[0].coulomb_nm / JOINTS[0].viscous_nm_s_rad
    assert rise > 5.0
    assert speed > 1.05 * cold_speed
    coulomb = JOINTS[0].coulomb_nm * (1 - 0.005 * rise)
    viscous = JOINTS[0].viscous_nm_s_rad * (1 - 0.015 * rise)
    # Quasi-static: the speed settles in I/fv ≈ 0.1 s, the temperature in 1.5 s.
    assert coulomb + viscous * speed == pytest.approx(torque, rel=0.02)
