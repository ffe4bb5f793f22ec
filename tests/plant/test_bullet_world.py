"""The C API's world sends what PyBullet's Python functions send: the same bits."""

from __future__ import annotations

import os
import tempfile

import numpy as np
import pybullet
import pytest

from contract.arm import JOINT_COUNT, JOINT_NAMES
from plant.bullet_world import BulletError, BulletWorld
from plant.truth import build_true_robot

SUBSTEP_S = 2.5e-4


@pytest.fixture(scope="module")
def urdf_path():
    handle, path = tempfile.mkstemp(suffix=".urdf")
    with os.fdopen(handle, "w") as file:
        file.write(build_true_robot().urdf)
    yield path
    os.unlink(path)


def python_run(path: str, torques: np.ndarray, hold: list[float]) -> np.ndarray:
    """The sequence through PyBullet's Python functions: joint positions and velocities
    after each step."""
    client = pybullet.connect(pybullet.DIRECT)
    try:
        pybullet.setGravity(0, 0, -9.81, physicsClientId=client)
        pybullet.setPhysicsEngineParameter(
            fixedTimeStep=SUBSTEP_S, numSubSteps=0, physicsClientId=client
        )
        body = pybullet.loadURDF(
            path,
            useFixedBase=True,
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=client,
        )
        names = [
            pybullet.getJointInfo(body, i, physicsClientId=client)[1].decode()
            for i in range(pybullet.getNumJoints(body, physicsClientId=client))
        ]
        joints = [names.index(name) for name in JOINT_NAMES]
        for index in range(len(names)):
            pybullet.changeDynamics(
                body,
                index,
                linearDamping=0.0,
                angularDamping=0.0,
                jointDamping=0.0,
                physicsClientId=client,
            )
        for joint, q in zip(joints, (0.1, 0.5, -0.4, 0.2, 0.3, -0.1), strict=True):
            pybullet.resetJointState(body, joint, q, 0.05, physicsClientId=client)
        # Joint 6 braked (a position motor), the others free (velocity motors, small force).
        pybullet.setJointMotorControlArray(
            body,
            joints[5:],
            pybullet.POSITION_CONTROL,
            targetPositions=hold,
            targetVelocities=[0.0],
            forces=[3.0],
            positionGains=[1.0],
            velocityGains=[1.0],
            physicsClientId=client,
        )
        pybullet.setJointMotorControlArray(
            body,
            joints[:5],
            pybullet.VELOCITY_CONTROL,
            targetVelocities=[0.0] * 5,
            forces=[0.2] * 5,
            physicsClientId=client,
        )
        states = []
        for row in torques:
            pybullet.setJointMotorControlArray(
                body,
                joints,
                pybullet.TORQUE_CONTROL,
                forces=row.tolist(),
                physicsClientId=client,
            )
            pybullet.stepSimulation(physicsClientId=client)
            read = pybullet.getJointStates(body, joints, physicsClientId=client)
            states.append([s[0] for s in read] + [s[1] for s in read])
        return np.array(states)
    finally:
        pybullet.disconnect(physicsClientId=client)


def world_run(path: str, torques: np.ndarray, hold: list[float]) -> np.ndarray:
    """The same sequence through :class:`BulletWorld`."""
    world = BulletWorld()
    try:
        world.set_gravity(0.0, 0.0, -9.81)
        world.set_time_step(SUBSTEP_S, sub_steps=0)
        body = world.load_urdf(path, fixed_base=True, flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
        names = [joint for joint, _ in world.joint_names(body)]
        joints = [names.index(name) for name in JOINT_NAMES]
        for index in range(len(names)):
            world.remove_damping(body, index)
        for joint, q in zip(joints, (0.1, 0.5, -0.4, 0.2, 0.3, -0.1), strict=True):
            world.reset_joint(body, joint, q, 0.05)
        world.position_motors(body, joints[5:], hold, [3.0])
        world.velocity_motors(body, joints[:5], [0.2] * 5)
        indices = np.array(joints, dtype=np.int32)
        dofs = world.velocity_dofs(body, joints)
        positions, velocities = np.zeros(JOINT_COUNT), np.zeros(JOINT_COUNT)
        states = []
        for row in torques:
            world.torque_step_read(body, dofs, row, indices, positions, velocities)
            states.append(np.concatenate([positions, velocities]))
        again = np.zeros(JOINT_COUNT), np.zeros(JOINT_COUNT)
        world.read_joints(body, indices, *again)
        assert np.array_equal(np.concatenate(again), states[-1])
        return np.array(states)
    finally:
        world.close()


def test_same_bits_as_pybullets_python_functions(urdf_path) -> None:
    torques = np.random.default_rng(3).normal(0.0, 5.0, (400, JOINT_COUNT))
    hold = [-0.12]
    python = python_run(urdf_path, torques, hold)
    world = world_run(urdf_path, torques, hold)
    assert np.abs(python[-1] - python[0]).max() > 1e-3  # the arm moved
    assert np.array_equal(world, python)


def test_joint_names_and_links(urdf_path) -> None:
    world = BulletWorld()
    try:
        body = world.load_urdf(urdf_path, fixed_base=True, flags=0)
        names = world.joint_names(body)
        assert [joint for joint, _ in names[:JOINT_COUNT]] == list(JOINT_NAMES)
        assert names[0][1] == "link1"
    finally:
        world.close()


def test_refusals_are_clear_errors() -> None:
    world = BulletWorld()
    with pytest.raises(BulletError, match="could not load the URDF file"):
        world.load_urdf("/nonexistent/arm.urdf", fixed_base=True, flags=0)
    with pytest.raises(BulletError, match="refused the joint states of body 7"):
        world.read_joints(7, np.zeros(1, np.int32), np.zeros(1), np.zeros(1))
    world.close()
    world.close()  # idempotent
    with pytest.raises(BulletError, match="closed"):
        world.set_gravity(0.0, 0.0, -9.81)
