"""Posing the arm directly gives the frames viser's URDF helper computes, and the flange
where the controller's model (pinocchio) puts it."""

from __future__ import annotations

import numpy as np
import pytest
import viser
from viser.extras import ViserUrdf

from contract.arm import FLANGE_FRAME, JOINT_NAMES, JOINTS, URDF_PATH
from controller.model.dynamics_model import DynamicsModel
from dashboard.arm_pose import (
    FlangeKinematics,
    joint_frames_from_urdf,
    multiply,
    quaternion_from_matrix,
    rotate,
)
from hil.launcher import free_base_port


def test_quaternions_compose_as_rotation_matrices_do():
    rng = np.random.default_rng(1)
    for _ in range(20):
        a, b = (np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(2))
        a, b = (m * np.sign(np.linalg.det(m)) for m in (a, b))
        product = multiply(quaternion_from_matrix(a), quaternion_from_matrix(b))
        expected = quaternion_from_matrix(a @ b)
        assert np.allclose(product, expected, atol=1e-12) or np.allclose(
            product, -np.asarray(expected), atol=1e-12
        )


@pytest.fixture(scope="module")
def urdf_on_a_server():
    server = viser.ViserServer(host="127.0.0.1", port=free_base_port(count=1), verbose=False)
    yield ViserUrdf(server, URDF_PATH, root_node_name="/arm")
    server.stop()


def test_the_direct_frames_are_the_scene_graphs(urdf_on_a_server):
    arm = urdf_on_a_server
    frames = joint_frames_from_urdf(arm._joint_map_values, arm._urdf.actuated_joint_names)
    rng = np.random.default_rng(2)
    for _ in range(10):
        q = rng.uniform(-2.5, 2.5, size=6)
        arm.update_cfg(q)
        for (wxyz, position), handle in zip(frames.frames(q), arm._joint_frames, strict=True):
            sign = 1.0 if np.dot(wxyz, handle.wxyz) >= 0 else -1.0
            np.testing.assert_allclose(sign * np.asarray(wxyz), handle.wxyz, atol=1e-9)
            np.testing.assert_allclose(position, handle.position, atol=1e-12)


def test_a_quaternion_rotates_a_vector_as_its_matrix_does():
    rng = np.random.default_rng(3)
    for _ in range(20):
        matrix = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        matrix *= np.sign(np.linalg.det(matrix))
        vector = rng.normal(size=3)
        rotated = rotate(quaternion_from_matrix(matrix), vector)
        np.testing.assert_allclose(rotated, matrix @ vector, atol=1e-12)


def test_the_page_s_flange_is_the_controller_model_s():
    kinematics = FlangeKinematics(URDF_PATH, FLANGE_FRAME, JOINT_NAMES)
    model = DynamicsModel()
    rng = np.random.default_rng(4)
    for _ in range(50):
        q = np.array([rng.uniform(j.position_min_rad, j.position_max_rad) for j in JOINTS])
        np.testing.assert_allclose(
            kinematics.flange_position(q), model.flange_position(q), rtol=0, atol=1e-12
        )


def test_a_link_without_a_joint_above_it_has_no_chain():
    with pytest.raises(ValueError, match="no joint above it"):
        FlangeKinematics(URDF_PATH, "base_link", JOINT_NAMES)
