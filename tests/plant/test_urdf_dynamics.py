"""The nominal URDF: pinocchio (controller) and PyBullet (plant) must read the same arm.

Forward kinematics of the flange and inverse dynamics (RNEA) are compared at random
configurations within the joint limits of :mod:`contract.arm`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pybullet as p
import pytest

from contract.arm import FLANGE_FRAME, JOINT_NAMES, JOINTS, URDF_PATH

SAMPLES = 50
GRAVITY = 9.81

Q_MIN = np.array([j.position_min_rad for j in JOINTS])
Q_MAX = np.array([j.position_max_rad for j in JOINTS])
QD_MAX = np.array([j.velocity_max_rad_s for j in JOINTS])
QDD_MAX = np.array([j.acceleration_max_rad_s2 for j in JOINTS])


@pytest.fixture(scope="module")
def model() -> pin.Model:
    return pin.buildModelFromUrdf(str(URDF_PATH))


@pytest.fixture(scope="module")
def bullet():
    """A DIRECT PyBullet client with the arm loaded: (client id, body id, flange link index)."""
    client = p.connect(p.DIRECT)
    try:
        # Without URDF_USE_INERTIA_FROM_FILE PyBullet recomputes the inertia from the
        # collision shapes (none here), which is wrong by about 1 N·m in the torques.
        body = p.loadURDF(
            str(URDF_PATH),
            useFixedBase=True,
            flags=p.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=client,
        )
        infos = [
            p.getJointInfo(body, i, physicsClientId=client)
            for i in range(p.getNumJoints(body, physicsClientId=client))
        ]
        movable = [info[1].decode() for info in infos if info[2] != p.JOINT_FIXED]
        assert movable == list(JOINT_NAMES)
        # Movable joints come first, so the DoF order is the joint index order.
        assert [info[1].decode() for info in infos[:6]] == list(JOINT_NAMES)
        links = [info[12].decode() for info in infos]
        yield client, body, links.index(FLANGE_FRAME)
    finally:
        p.disconnect(client)


def _random_q(rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(Q_MIN, Q_MAX)


def test_pinocchio_model(model: pin.Model) -> None:
    assert model.nq == 6
    assert model.nv == 6
    assert tuple(model.names[1:]) == JOINT_NAMES
    np.testing.assert_allclose(model.lowerPositionLimit, Q_MIN, atol=1e-9)
    np.testing.assert_allclose(model.upperPositionLimit, Q_MAX, atol=1e-9)
    np.testing.assert_allclose(model.velocityLimit, QD_MAX, atol=1e-9)
    np.testing.assert_allclose(model.effortLimit, [j.max_torque_nm for j in JOINTS], rtol=1e-9)

    data = model.createData()
    frame = model.getFrameId(FLANGE_FRAME)
    pin.framesForwardKinematics(model, data, np.zeros(6))
    np.testing.assert_allclose(data.oMf[frame].translation, [0.398, 0.0, 0.6295], atol=1e-12)
    np.testing.assert_allclose(data.oMf[frame].rotation, np.eye(3), atol=1e-12)


def test_pinocchio_mass(model: pin.Model) -> None:
    # Inertia 0 is the base link, merged into the universe.
    assert sum(inertia.mass for inertia in model.inertias[1:]) == pytest.approx(19.0)
    assert sum(inertia.mass for inertia in model.inertias) == pytest.approx(25.0)


def test_pybullet_reads_urdf_inertia(model: pin.Model, bullet) -> None:
    client, body, flange = bullet
    for i in range(6):
        mass, _, diagonal, com, orientation, *_ = p.getDynamicsInfo(body, i, physicsClientId=client)
        inertia = model.inertias[i + 1]
        assert mass == pytest.approx(inertia.mass, rel=1e-12)
        np.testing.assert_allclose(com, inertia.lever, atol=1e-12)
        # The URDF tensors are diagonal in the link axes, so no principal-axis rotation.
        np.testing.assert_allclose(orientation, [0.0, 0.0, 0.0, 1.0], atol=1e-12)
        np.testing.assert_allclose(diagonal, np.diag(inertia.inertia), rtol=1e-12)
    # A link without <inertial> would get PyBullet's default 1 kg; the flange must be massless.
    assert p.getDynamicsInfo(body, flange, physicsClientId=client)[0] == 0.0


def _rotation(quaternion_xyzw) -> np.ndarray:
    return np.array(p.getMatrixFromQuaternion(quaternion_xyzw)).reshape(3, 3)


def test_flange_forward_kinematics_agree(model: pin.Model, bullet) -> None:
    """Flange pose from PyBullet and pinocchio agree to 1e-9 at random configurations.

    getLinkState's worldLinkFrame pose (indices 4/5) is composed on the client side as
    ``com * localInertial.inverse()`` with Bullet's single-precision b3Transform, so it
    carries float32 rounding (about 3e-8 m, 3e-7 in the rotation). The same composition
    is done here in double from the COM pose (0/1) and the local inertial frame (2/3),
    which PyBullet returns in double; 4/5 are checked to single precision.
    """
    client, body, flange = bullet
    data = model.createData()
    frame = model.getFrameId(FLANGE_FRAME)
    rng = np.random.default_rng(20240601)
    for _ in range(SAMPLES):
        q = _random_q(rng)
        pin.framesForwardKinematics(model, data, q)
        expected = data.oMf[frame]
        for i, qi in enumerate(q):
            p.resetJointState(body, i, float(qi), physicsClientId=client)
        state = p.getLinkState(body, flange, computeForwardKinematics=True, physicsClientId=client)
        com_rotation = _rotation(state[1])
        inertial_rotation = _rotation(state[3])
        rotation = com_rotation @ inertial_rotation.T
        position = np.array(state[0]) - rotation @ np.array(state[2])
        np.testing.assert_allclose(position, expected.translation, rtol=0, atol=1e-9)
        np.testing.assert_allclose(rotation, expected.rotation, rtol=0, atol=1e-9)
        # worldLinkFramePosition / Orientation: the same frame, float32-rounded.
        np.testing.assert_allclose(state[4], expected.translation, rtol=0, atol=1e-6)
        np.testing.assert_allclose(_rotation(state[5]), expected.rotation, rtol=0, atol=1e-6)


@pytest.mark.parametrize("gravity", [0.0, GRAVITY], ids=["no-gravity", "gravity"])
def test_inverse_dynamics_agree(model: pin.Model, bullet, gravity: float) -> None:
    client, body, _ = bullet
    # PyBullet's default gravity is 0; its inverse dynamics uses the world's gravity.
    p.setGravity(0.0, 0.0, -gravity, physicsClientId=client)
    model = model.copy()
    model.gravity.linear = np.array([0.0, 0.0, -gravity])
    data = model.createData()
    rng = np.random.default_rng(7 + int(gravity))
    for _ in range(SAMPLES):
        q = _random_q(rng)
        qd = rng.uniform(-QD_MAX, QD_MAX)
        qdd = rng.uniform(-QDD_MAX, QDD_MAX)
        expected = pin.rnea(model, data, q, qd, qdd)
        actual = np.array(
            p.calculateInverseDynamics(
                body, q.tolist(), qd.tolist(), qdd.tolist(), physicsClientId=client
            )
        )
        np.testing.assert_allclose(actual, expected, rtol=1e-8, atol=1e-6)
