"""The plant: the true robot (plant/truth.py), its friction (plant/friction.py) and the
PyBullet arm (plant/arm.py), in-process with a DIRECT client.

Dynamics are checked against pinocchio on the TRUE robot's URDF. Most checks use the
true robot with its friction set to zero, so that what is compared is the rigid-body
dynamics plus the armature the plant adds; friction gets its own tests.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from contract.arm import FLANGE_FRAME, HOME_POSE_DEG, JOINT_COUNT, JOINTS, URDF_PATH
from contract.errors import ConfigError
from plant.arm import GRAVITY_M_S2, ArmPlant
from plant.command import HOLD, JointCommand
from plant.friction import DEFAULT_SMOOTHING_RAD_S, friction_torque
from plant.truth import PAYLOAD_LINK, build_true_robot

CYCLE_S = 1e-3
HOME = np.radians(HOME_POSE_DEG)
Q_MIN = np.array([j.position_min_rad for j in JOINTS])
Q_MAX = np.array([j.position_max_rad for j in JOINTS])
COUNT_RAD = np.array([1.0 / j.counts_per_rad for j in JOINTS])
"""One encoder count of each joint [rad]."""
STANDSTILL_RAD_S = 0.01
"""The drives' standstill speed (DriveConfig.standstill_rad_s default)."""


# -------------------------------------------------------------------- helpers


def nominal_links() -> dict[str, dict]:
    """Mass, COM and inertia tensor of each moving link with inertia, read from the URDF."""
    root = ET.parse(URDF_PATH).getroot()
    joints = {j.get("name"): j for j in root.iter("joint")}
    moving = {joints[spec.name].find("child").get("link") for spec in JOINTS} | {FLANGE_FRAME}
    links = {}
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if link.get("name") not in moving or inertial is None:
            continue
        origin = inertial.find("origin")
        inertia = inertial.find("inertia")
        i = {k: float(inertia.get(k, "0")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        links[link.get("name")] = {
            "mass": float(inertial.find("mass").get("value")),
            "com": np.array([float(v) for v in origin.get("xyz").split()]),
            "inertia": np.array(
                [
                    [i["ixx"], i["ixy"], i["ixz"]],
                    [i["ixy"], i["iyy"], i["iyz"]],
                    [i["ixz"], i["iyz"], i["izz"]],
                ]
            ),
        }
    return links


def urdf_masses(urdf: str) -> dict[str, float]:
    root = ET.fromstring(urdf)
    return {
        link.get("name"): float(link.find("inertial/mass").get("value"))
        for link in root.iter("link")
        if link.find("inertial") is not None
    }


def tensor(values) -> np.ndarray:
    ixx, ixy, ixz, iyy, iyz, izz = values
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def pinocchio_model(robot, armature: bool) -> tuple[pinocchio.Model, pinocchio.Data]:
    model = pinocchio.buildModelFromXML(robot.urdf)
    model.gravity.linear = np.array([0.0, 0.0, -GRAVITY_M_S2])
    if armature:
        model.armature = np.asarray(robot.rotor_inertia_kg_m2, dtype=float)
    return model, model.createData()


def gravity_torque(robot, q: np.ndarray) -> np.ndarray:
    model, data = pinocchio_model(robot, armature=False)
    return pinocchio.computeGeneralizedGravity(model, data, q).copy()


def free(torques) -> list[JointCommand]:
    return [JointCommand(float(t), 0.0, False) for t in torques]


# ------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def robot():
    return build_true_robot(seed=3, payload_kg=1.0, payload_offset_m=(0.01, 0.0, 0.05))


@pytest.fixture(scope="module")
def frictionless(robot):
    zeros = np.zeros(JOINT_COUNT)
    return dataclasses.replace(robot, coulomb_nm=zeros, viscous_nm_s_rad=zeros)


@pytest.fixture(scope="module")
def arm(robot):
    with ArmPlant(robot, cycle_s=CYCLE_S) as plant:
        yield plant


@pytest.fixture(scope="module")
def rigid_arm(frictionless):
    """The true robot without friction."""
    with ArmPlant(frictionless, cycle_s=CYCLE_S) as plant:
        yield plant


# ----------------------------------------------------------------- true robot


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_true_robot_is_deterministic_per_seed(seed: int) -> None:
    first, second = build_true_robot(seed=seed), build_true_robot(seed=seed)
    assert first.urdf == second.urdf
    assert first.links == second.links
    np.testing.assert_array_equal(first.rotor_inertia_kg_m2, second.rotor_inertia_kg_m2)
    assert first.seed == seed


def test_true_robots_differ_across_seeds() -> None:
    robots = [build_true_robot(seed=seed) for seed in range(4)]
    assert len({r.urdf for r in robots}) == 4
    for a, b in itertools.pairwise(robots):
        for link_a, link_b in zip(a.links, b.links, strict=True):
            assert link_a.com_m != link_b.com_m
            if link_a.mass_kg > 0:  # the flange is massless in the nominal model
                assert link_a.mass_kg != link_b.mass_kg
        assert not np.array_equal(a.rotor_inertia_kg_m2, b.rotor_inertia_kg_m2)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.0, 0.05, 0.10, 0.3]))
def test_perturbations_stay_within_their_bounds(seed: int, spread: float) -> None:
    nominal = nominal_links()
    robot = build_true_robot(seed=seed, inertia_perturbation=spread, com_perturbation_m=0.005)
    assert {link.name for link in robot.links} == set(nominal)
    in_urdf = urdf_masses(robot.urdf)
    for link in robot.links:
        reference = nominal[link.name]
        mass = reference["mass"]
        assert (1 - spread) * mass <= link.mass_kg <= (1 + spread) * mass, link.name
        assert in_urdf[link.name] == link.mass_kg
        assert np.all(np.abs(np.array(link.com_m) - reference["com"]) <= 0.005 + 1e-15)
        perturbed = tensor(link.inertia_kg_m2)
        # Principal moments scaled by [1 − p, 1 + p]: in Loewner order the tensor lies
        # between the scaled nominal ones, so do its sorted eigenvalues.
        moments = np.linalg.eigvalsh(perturbed)
        reference_moments = np.linalg.eigvalsh(reference["inertia"])
        tolerance = 1e-12 * reference_moments.max()
        assert np.all(moments >= (1 - spread) * reference_moments - tolerance), link.name
        assert np.all(moments <= (1 + spread) * reference_moments + tolerance), link.name
        a, b, c = moments
        assert a + b >= c - tolerance, link.name  # a physical body
    catalogue = np.array([j.rotor_inertia_kg_m2 for j in JOINTS])
    assert np.all(robot.rotor_inertia_kg_m2 >= (1 - spread) * catalogue)
    assert np.all(robot.rotor_inertia_kg_m2 <= (1 + spread) * catalogue)


def test_no_perturbation_is_the_nominal_robot() -> None:
    nominal = nominal_links()
    robot = build_true_robot(seed=5, inertia_perturbation=0.0, com_perturbation_m=0.0)
    for link in robot.links:
        assert link.mass_kg == nominal[link.name]["mass"]
        np.testing.assert_array_equal(link.com_m, nominal[link.name]["com"])
        np.testing.assert_allclose(
            tensor(link.inertia_kg_m2), nominal[link.name]["inertia"], rtol=1e-12, atol=1e-15
        )
    np.testing.assert_array_equal(
        robot.rotor_inertia_kg_m2, [j.rotor_inertia_kg_m2 for j in JOINTS]
    )


def test_friction_comes_from_the_arm_facts(robot) -> None:
    np.testing.assert_array_equal(robot.coulomb_nm, [j.coulomb_nm for j in JOINTS])
    np.testing.assert_array_equal(robot.viscous_nm_s_rad, [j.viscous_nm_s_rad for j in JOINTS])


@pytest.mark.parametrize("payload", [0.0, 1.2, 10.0])
def test_payload_link(payload: float) -> None:
    offset = (0.02, -0.01, 0.04)
    robot = build_true_robot(seed=1, payload_kg=payload, payload_offset_m=offset)
    mass = urdf_masses(robot.urdf)[PAYLOAD_LINK]
    if payload == 0:
        assert 0 < mass <= 1e-6  # a stand-in that keeps PyBullet's link valid
    else:
        assert mass == payload
    assert robot.payload_kg == payload
    assert robot.payload_offset_m == offset
    model = pinocchio.buildModelFromXML(robot.urdf)
    nominal = pinocchio.buildModelFromUrdf(str(URDF_PATH))
    # Moving mass: the perturbed links (±10 %) plus the payload.
    moving = sum(inertia.mass for inertia in model.inertias[1:])
    reference = sum(inertia.mass for inertia in nominal.inertias[1:])
    assert 0.9 * reference + payload <= moving + 1e-12
    assert moving <= 1.1 * reference + max(payload, 1e-6) + 1e-12


@pytest.mark.parametrize(
    "arguments",
    [
        dict(payload_kg=-0.1),
        dict(payload_kg=10.01),
        dict(payload_kg=math.nan),
        dict(payload_kg=math.inf),
        dict(payload_offset_m=(0.0, 0.0)),
        dict(payload_offset_m=(0.0, 0.0, 0.31)),
        dict(payload_offset_m=(-0.4, 0.0, 0.0)),
        dict(inertia_perturbation=1.0),
        dict(inertia_perturbation=-0.01),
        dict(com_perturbation_m=0.051),
    ],
)
def test_build_rejects_bad_values(arguments) -> None:
    with pytest.raises(ConfigError) as error:
        build_true_robot(**arguments)
    assert "got" in str(error.value)


# -------------------------------------------------------------------- friction

velocities = st.floats(-50, 50, allow_nan=False)
coefficients = st.floats(0.01, 20)


@given(velocities, coefficients, coefficients)
def test_friction_opposes_motion(velocity: float, coulomb: float, viscous: float) -> None:
    torque = float(friction_torque(np.array(velocity), coulomb, viscous))
    if velocity == 0:
        assert torque == 0.0
    else:
        assert math.copysign(1.0, torque) == math.copysign(1.0, velocity)
    assert abs(torque) <= coulomb + viscous * abs(velocity) + 1e-12
    assert abs(torque) >= viscous * abs(velocity) - 1e-12
    assert float(friction_torque(np.array(-velocity), coulomb, viscous)) == -torque


@given(velocities, velocities, coefficients, coefficients)
def test_friction_is_monotone(a: float, b: float, coulomb: float, viscous: float) -> None:
    low, high = sorted((a, b))
    assert friction_torque(np.array(low), coulomb, viscous) <= friction_torque(
        np.array(high), coulomb, viscous
    )


def test_friction_reaches_coulomb_plus_viscous_away_from_rest() -> None:
    coulomb, viscous = np.array([9.35, 1.78]), np.array([7.81, 0.319])
    speed = 100 * DEFAULT_SMOOTHING_RAD_S
    expected = coulomb + viscous * speed
    np.testing.assert_allclose(friction_torque(np.full(2, speed), coulomb, viscous), expected)


# ------------------------------------------------------------------ the plant


@pytest.fixture(scope="module")
def braked_second(arm):
    """One second at home with every brake engaged: positions and velocities per cycle."""
    arm.reset(HOME)
    results = [arm.step([HOLD] * JOINT_COUNT) for _ in range(1000)]
    return np.array([r.positions_rad for r in results]), np.array(
        [r.velocities_rad_s for r in results]
    )


def test_engaged_brakes_hold_the_arm_at_standstill(braked_second) -> None:
    """Over 1 s the arm stays at what the drives call standstill (0.01 rad/s), and moves
    less than that speed would in the same second; the applied torque is zero."""
    positions, velocities = braked_second
    assert np.abs(velocities).max() < STANDSTILL_RAD_S
    assert np.abs(positions - HOME).max() < STANDSTILL_RAD_S * 1.0


def test_open_brakes_without_torque_let_the_arm_fall(arm) -> None:
    """The contrast to the test above: the same second with the brakes open."""
    arm.reset(HOME)
    for _ in range(1000):
        result = arm.step([JointCommand(0.0, 0.0, False)] * JOINT_COUNT)
    assert np.abs(result.positions_rad - HOME).max() > 10 * STANDSTILL_RAD_S * 1.0
    np.testing.assert_array_equal(result.applied_torques_nm, np.zeros(JOINT_COUNT))


def test_engaged_brakes_hold_within_one_encoder_count(braked_second) -> None:
    positions, _ = braked_second
    assert np.all(np.abs(positions[-1] - HOME) < COUNT_RAD)


@pytest.mark.parametrize("with_friction", [False, True], ids=["frictionless", "friction"])
def test_gravity_compensated_arm_at_rest_stays_at_rest(
    arm, rigid_arm, robot, with_friction: bool
) -> None:
    """Brakes open, τ = g(q) of the true robot: for 1 s no joint moves by an encoder count.
    Friction acts only in motion, so it makes no difference at rest."""
    plant = arm if with_friction else rigid_arm
    for pose in (HOME, np.radians([30.0, 60.0, -30.0, 45.0, -60.0, 90.0])):
        plant.reset(pose)
        commands = free(gravity_torque(robot, pose))
        for _ in range(1000):
            result = plant.step(commands)
        assert np.all(np.abs(result.positions_rad - pose) < COUNT_RAD)
        assert np.all(np.abs(result.velocities_rad_s) < COUNT_RAD / CYCLE_S)
        np.testing.assert_allclose(result.applied_torques_nm, gravity_torque(robot, pose))


SWITCH_CASES = [
    # (joint, torque before, torque after, offset as a fraction of T)
    (0, 0.0, 2.0, 0.5),  # half a cycle at twice the torque
    (1, 0.0, 2.0, 0.5),
    (1, 1.0, -1.0, 0.3),  # inside a sub-step (4 sub-steps of T/4)
    (2, 0.0, 2.0, 0.25),  # on a sub-step boundary
    (3, -0.5, 1.5, 0.8),
    (4, 0.0, 2.0, 0.55),
    (5, 0.3, -0.3, 0.1),
]


@pytest.mark.parametrize(("joint", "before", "after", "fraction"), SWITCH_CASES)
def test_a_switch_inside_the_cycle_delivers_the_time_weighted_impulse(
    rigid_arm, frictionless, joint: int, before: float, after: float, fraction: float
) -> None:
    """From rest, gravity compensated, brakes open: a switch from τ0 to τ1 at offset j
    changes the joint's velocity as the constant mean τ0·j/T + τ1·(1 − j/T) over the whole
    cycle does. Only second-order effects (the pose and speed changing within 1 ms) may
    differ: 1e-4 relative. Any error in where the switch lands is first-order: a switch
    moved by a tenth of a sub-step changes the impulse by 2.5 % of τ1·T."""
    g = gravity_torque(frictionless, HOME)
    mean = before * fraction + after * (1 - fraction)

    def velocity_change(torque: float, offset_s: float) -> tuple[float, float]:
        rigid_arm.reset(HOME)
        first = g.copy()
        first[joint] += before
        rigid_arm.step(free(first))
        _, start = rigid_arm.joint_state()
        second = g.copy()
        second[joint] += torque
        result = rigid_arm.step([JointCommand(float(t), offset_s, False) for t in second])
        return (
            result.velocities_rad_s[joint] - start[joint],
            result.applied_torques_nm[joint] - g[joint],
        )

    switched, switched_mean = velocity_change(after, fraction * CYCLE_S)
    constant, constant_mean = velocity_change(mean, 0.0)
    assert abs(constant) > 0
    assert switched == pytest.approx(constant, rel=1e-4)
    # The reported applied torque is the time average too.
    assert switched_mean == pytest.approx(mean, rel=1e-9, abs=1e-12)
    assert constant_mean == pytest.approx(mean, rel=1e-9, abs=1e-12)


def test_offset_is_clipped_to_the_cycle(rigid_arm, frictionless) -> None:
    g = gravity_torque(frictionless, HOME)
    rigid_arm.reset(HOME)
    rigid_arm.step(free(g))
    late = rigid_arm.step([JointCommand(float(t) + 1.0, 5 * CYCLE_S, False) for t in g])
    np.testing.assert_allclose(late.applied_torques_nm, g, rtol=1e-12, atol=1e-12)
    early = rigid_arm.step([JointCommand(float(t) + 1.0, -CYCLE_S, False) for t in g])
    np.testing.assert_allclose(early.applied_torques_nm, g + 1.0, rtol=1e-12)


def _poses() -> list[np.ndarray]:
    rng = np.random.default_rng(2024)
    centre, half = (Q_MIN + Q_MAX) / 2, (Q_MAX - Q_MIN) / 2
    return [HOME, np.zeros(JOINT_COUNT), *(centre + 0.7 * half * rng.uniform(-1, 1, (3, 6)))]


@pytest.mark.parametrize("pose_index", range(5))
def test_armature_accelerates_the_joints_as_aba_with_rotors(
    rigid_arm, frictionless, pose_index: int
) -> None:
    """From rest, all brakes open, τ = g(q) + δ with δ small: one cycle's velocity change
    over T is ABA's q̈ = (M + diag(Ia))⁻¹(τ − h) to 1e-4 (second-order effects of 1 ms of
    motion). Without the armature the answer would be off by tens of percent or more."""
    pose = _poses()[pose_index]
    rng = np.random.default_rng(pose_index)
    delta = rng.uniform(-1.0, 1.0, JOINT_COUNT)
    torque = gravity_torque(frictionless, pose) + delta
    rigid_arm.reset(pose)
    result = rigid_arm.step(free(torque))
    measured = result.velocities_rad_s / CYCLE_S
    with_rotors, data = pinocchio_model(frictionless, armature=True)
    expected = pinocchio.aba(with_rotors, data, pose, np.zeros(JOINT_COUNT), torque)
    scale = np.abs(expected).max()
    np.testing.assert_allclose(measured, expected, rtol=1e-4, atol=1e-4 * scale)
    rigid, rigid_data = pinocchio_model(frictionless, armature=False)
    without = pinocchio.aba(rigid, rigid_data, pose, np.zeros(JOINT_COUNT), torque)
    assert np.abs(without - measured).max() > 0.1 * scale


@pytest.mark.parametrize("free_joints", [(1,), (2,), (1, 2)], ids=str)
def test_free_joints_beside_braked_ones_accelerate_with_their_armature(
    rigid_arm, frictionless, free_joints: tuple[int, ...]
) -> None:
    """The braked joints are held (q̈ = 0), so the free ones follow the mass matrix
    restricted to them, plus their rotors: (M_FF + diag(Ia_F)) q̈_F = τ_F − g_F at rest.

    The brakes are constraint motors, not infinitely stiff: in the first sub-steps the
    held joints give a little and change the free joints' acceleration, hence 5 %.
    The error of the armature correction is a multiple of the expected value."""
    index = list(free_joints)
    g = gravity_torque(frictionless, HOME)
    commands = [HOLD] * JOINT_COUNT
    torque = np.zeros(JOINT_COUNT)
    for joint in index:
        torque[joint] = g[joint] + 1.0
        commands[joint] = JointCommand(float(torque[joint]), 0.0, False)
    rigid_arm.reset(HOME)
    result = rigid_arm.step(commands)
    model, data = pinocchio_model(frictionless, armature=False)
    mass = pinocchio.crba(model, data, HOME)
    mass = np.triu(mass) + np.triu(mass, 1).T
    reduced = mass[np.ix_(index, index)] + np.diag(frictionless.rotor_inertia_kg_m2[index])
    expected = np.linalg.solve(reduced, torque[index] - g[index])
    np.testing.assert_allclose(result.velocities_rad_s[index] / CYCLE_S, expected, rtol=0.05)


def test_a_spinning_free_joint_comes_to_rest(arm, robot) -> None:
    """J1 (vertical axis, no gravity torque) spun at 2 rad/s, brake open, no torque, the
    others braked: friction slows it without ever reversing it, to below the drive's
    velocity resolution (one count per cycle) within 1 s."""
    start = np.zeros(JOINT_COUNT)
    start[0] = 2.0
    arm.reset(HOME, start)
    commands = [JointCommand(0.0, 0.0, False), *[HOLD] * (JOINT_COUNT - 1)]
    speeds = [arm.step(commands).velocities_rad_s[0] for _ in range(1000)]
    speeds = np.array(speeds)
    resolution = COUNT_RAD[0] / CYCLE_S
    assert np.all(speeds >= 0.0)
    moving = speeds[:-1] > resolution
    assert moving.sum() > 10
    assert np.all(np.diff(speeds)[moving] < 0.0)
    assert speeds[0] < 2.0
    assert speeds[-1] < resolution


def test_friction_slows_a_joint_relative_to_the_frictionless_arm(arm, rigid_arm) -> None:
    start = np.zeros(JOINT_COUNT)
    start[0] = -1.0
    commands = [JointCommand(0.0, 0.0, False), *[HOLD] * (JOINT_COUNT - 1)]
    ends = []
    for plant in (arm, rigid_arm):
        plant.reset(HOME, start)
        for _ in range(20):
            result = plant.step(commands)
        ends.append(result.velocities_rad_s[0])
    with_friction, without = ends
    assert -1.0 < with_friction < 0.0  # slowed, not reversed
    # Without friction nothing but the braked joints' small coupling acts on J1.
    assert abs(with_friction + 1.0) > 1000 * abs(without + 1.0)


def test_an_engaged_brake_stops_a_moving_joint(arm) -> None:
    start = np.zeros(JOINT_COUNT)
    start[0] = 1.0
    arm.reset(HOME, start)
    for _ in range(10):
        result = arm.step([HOLD] * JOINT_COUNT)
    assert abs(result.velocities_rad_s[0]) < STANDSTILL_RAD_S


# ----------------------------------------------------------------- rejections


@pytest.mark.parametrize("count", [0, 5, 7])
def test_step_rejects_wrong_command_counts(arm, count: int) -> None:
    arm.reset(HOME)
    with pytest.raises(ConfigError) as error:
        arm.step([HOLD] * count)
    assert f"{JOINT_COUNT} commands" in str(error.value)
    assert f"got {count}" in str(error.value)


@pytest.mark.parametrize("joint", range(JOINT_COUNT))
@pytest.mark.parametrize("side", ["below", "above"])
def test_reset_rejects_poses_outside_the_limits(arm, joint: int, side: str) -> None:
    pose = HOME.copy()
    spec = JOINTS[joint]
    pose[joint] = spec.position_min_rad - 1e-3 if side == "below" else spec.position_max_rad + 1e-3
    with pytest.raises(ConfigError) as error:
        arm.reset(pose)
    assert spec.name in str(error.value)


def test_reset_accepts_the_limits_themselves(arm) -> None:
    arm.reset(Q_MIN)
    arm.reset(Q_MAX)
    positions, velocities = arm.joint_state()
    np.testing.assert_allclose(positions, Q_MAX, atol=1e-12)
    np.testing.assert_array_equal(velocities, np.zeros(JOINT_COUNT))


@pytest.mark.parametrize(
    ("positions", "velocities"),
    [(np.zeros(5), None), (np.zeros(7), None), (np.zeros(6), np.zeros(5))],
)
def test_reset_rejects_wrong_shapes(arm, positions, velocities) -> None:
    with pytest.raises(ConfigError):
        arm.reset(positions, velocities)


@pytest.mark.parametrize(
    "arguments",
    [
        dict(cycle_s=5e-5),
        dict(cycle_s=0.2),
        dict(substeps=0),
        dict(substeps=101),
        dict(substeps=2.5),
        dict(friction_smoothing_rad_s=0.0),
    ],
)
def test_plant_rejects_bad_settings(robot, arguments) -> None:
    with pytest.raises(ConfigError):
        ArmPlant(robot, **arguments)


@pytest.mark.parametrize("mass", [-0.1, 10.5, math.nan])
def test_payload_mass_change_rejects_bad_values(arm, mass: float) -> None:
    with pytest.raises(ConfigError):
        arm.set_payload_mass(mass)


def test_close_is_idempotent(robot) -> None:
    plant = ArmPlant(robot)
    plant.close()
    plant.close()


def test_a_joint_driven_past_its_limit_stops_at_its_hard_stop() -> None:
    """At the limit by default; ``hard_stop_overtravel_rad`` beyond it when set."""
    for overtravel in (0.0, math.radians(2.0)):
        robot = build_true_robot(seed=1, hard_stop_overtravel_rad=overtravel)
        with ArmPlant(robot) as arm:
            arm.reset(np.radians(HOME_POSE_DEG))
            commands = [JointCommand(0.0, 0.0, True)] * JOINT_COUNT
            commands[0] = JointCommand(150.0, 0.0, False)
            for _ in range(1500):
                result = arm.step(commands)
        assert result.positions_rad[0] == pytest.approx(
            JOINTS[0].position_max_rad + overtravel, abs=1e-6
        )
        assert abs(result.velocities_rad_s[0]) < 1e-6


def test_a_hard_stop_beyond_ten_degrees_is_refused() -> None:
    with pytest.raises(ConfigError, match="hard-stop overtravel"):
        build_true_robot(seed=1, hard_stop_overtravel_rad=math.radians(11.0))
