"""The arm's joint frames from its joint positions, computed directly.

viser's URDF helper poses an arm through yourdfpy's scene graph, which updates every
link and visual: about 2.4 ms a pose here, the dearest part of a page refresh (and what
the dashboard takes from the rig's CPU). For a chain of revolute and fixed joints each
joint frame is its fixed origin turned about its axis, a few quaternion products, so
:class:`JointFrames` gives the same frames in a few tens of microseconds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

Quaternion = tuple[float, float, float, float]
"""Rotation as (w, x, y, z)."""


def quaternion_from_matrix(rotation: np.ndarray) -> Quaternion:
    """The unit quaternion (w ≥ 0) of a 3×3 rotation matrix."""
    m = np.asarray(rotation, dtype=float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        w, x, y, z = (
            0.25 * s,
            (m[2, 1] - m[1, 2]) / s,
            (m[0, 2] - m[2, 0]) / s,
            (m[1, 0] - m[0, 1]) / s,
        )
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        w, x, y, z = (
            (m[2, 1] - m[1, 2]) / s,
            0.25 * s,
            (m[0, 1] + m[1, 0]) / s,
            (m[0, 2] + m[2, 0]) / s,
        )
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        w, x, y, z = (
            (m[0, 2] - m[2, 0]) / s,
            (m[0, 1] + m[1, 0]) / s,
            0.25 * s,
            (m[1, 2] + m[2, 1]) / s,
        )
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        w, x, y, z = (
            (m[1, 0] - m[0, 1]) / s,
            (m[0, 2] + m[2, 0]) / s,
            (m[1, 2] + m[2, 1]) / s,
            0.25 * s,
        )
    sign = -1.0 if w < 0.0 else 1.0
    return (sign * w, sign * x, sign * y, sign * z)


def multiply(a: Quaternion, b: Quaternion) -> Quaternion:
    """The rotation ``a`` then, in its frame, ``b``: the Hamilton product a·b."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


@dataclass(frozen=True)
class Joint:
    """One joint of the chain, as the URDF gives it."""

    origin: np.ndarray
    """Parent link frame → joint frame at zero position, 4×4."""
    axis: tuple[float, float, float]
    """Unit rotation axis in the joint frame (unused for a fixed joint)."""
    actuated_index: int | None
    """Index of its position in the joint vector; None: fixed."""


class JointFrames:
    """Each joint's frame (parent link → child link) at given joint positions."""

    def __init__(self, joints: Sequence[Joint]) -> None:
        self._joints = list(joints)
        self._origins = [
            (
                quaternion_from_matrix(joint.origin[:3, :3]),
                tuple(float(v) for v in joint.origin[:3, 3]),
            )
            for joint in self._joints
        ]

    def __len__(self) -> int:
        return len(self._joints)

    def frames(self, position_rad: Sequence[float]) -> list[tuple[Quaternion, tuple[float, ...]]]:
        """(wxyz, position [m]) of every joint frame, in the order of the joints."""
        out = []
        for joint, (rotation, translation) in zip(self._joints, self._origins, strict=True):
            if joint.actuated_index is not None:
                half = 0.5 * float(position_rad[joint.actuated_index])
                sine = math.sin(half)
                ax, ay, az = joint.axis
                rotation = multiply(rotation, (math.cos(half), ax * sine, ay * sine, az * sine))
            out.append((rotation, translation))
        return out


def joint_frames_from_urdf(urdf_joints, actuated_names: Sequence[str]) -> JointFrames:
    """:class:`JointFrames` of yourdfpy joints (revolute, continuous or fixed only).

    Raises ValueError for another joint type or a mimic joint: then the scene graph
    must pose the arm.
    """
    joints = []
    for joint in urdf_joints:
        if getattr(joint, "mimic", None) is not None:
            raise ValueError(f"joint {joint.name} mimics another")
        origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)
        if joint.type == "fixed":
            joints.append(Joint(origin, (0.0, 0.0, 1.0), None))
        elif joint.type in ("revolute", "continuous"):
            axis = np.asarray(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), float)
            axis = axis / np.linalg.norm(axis)
            joints.append(
                Joint(
                    origin,
                    (float(axis[0]), float(axis[1]), float(axis[2])),
                    list(actuated_names).index(joint.name),
                )
            )
        else:
            raise ValueError(f"joint {joint.name} is {joint.type}")
    return JointFrames(joints)


def rotate(rotation: Quaternion, vector: Sequence[float]) -> tuple[float, float, float]:
    """``vector`` turned by the unit quaternion ``rotation``."""
    w, x, y, z = rotation
    vx, vy, vz = vector
    # v + 2 r × (r × v + w v), r = (x, y, z): the rotation without a matrix.
    cx = y * vz - z * vy + w * vx
    cy = z * vx - x * vz + w * vy
    cz = x * vy - y * vx + w * vz
    return (
        vx + 2.0 * (y * cz - z * cy),
        vy + 2.0 * (z * cx - x * cz),
        vz + 2.0 * (x * cy - y * cx),
    )


def chain_position(frames: Sequence[tuple[Quaternion, Sequence[float]]]) -> np.ndarray:
    """Where the last frame of a chain is [m], each frame given in its parent's."""
    rotation: Quaternion = (1.0, 0.0, 0.0, 0.0)
    position = (0.0, 0.0, 0.0)
    for frame_rotation, translation in frames:
        offset = rotate(rotation, translation)
        position = (position[0] + offset[0], position[1] + offset[1], position[2] + offset[2])
        rotation = multiply(rotation, frame_rotation)
    return np.array(position)


class FlangeKinematics:
    """The flange's position [m] in the base frame from the joint positions, by the
    chain of joint frames from the URDF's root to ``flange_link``.

    What the trails and the Cartesian error of the page are drawn with: the same URDF
    as the controller's model (pinocchio), the same positions to rounding (checked in
    the tests), without that model's dependencies.
    """

    def __init__(self, urdf_path, flange_link: str, actuated_names: Sequence[str]) -> None:
        import yourdfpy

        urdf = yourdfpy.URDF.load(str(urdf_path), build_scene_graph=False, load_meshes=False)
        parent_joint = {joint.child: joint for joint in urdf.robot.joints}
        chain = []
        link = flange_link
        while link in parent_joint:
            joint = parent_joint[link]
            chain.append(joint)
            link = joint.parent
        if not chain:
            raise ValueError(f"link {flange_link!r} has no joint above it in {urdf_path}")
        self._frames = joint_frames_from_urdf(list(reversed(chain)), actuated_names)

    def flange_position(self, position_rad: Sequence[float]) -> np.ndarray:
        """Flange position [m], shape (3,)."""
        return chain_position(self._frames.frames(position_rad))
