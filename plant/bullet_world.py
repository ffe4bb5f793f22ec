"""One PyBullet world driven through Bullet's C API, in PyBullet's own library.

PyBullet's Python functions wrap a C API (``b3…``, exported by the same shared library):
each call parses keyword arguments, and ``getJointStates`` builds a tuple of ten Python
floats per joint (reaction forces included) that the plant throws away. Around the four
sub-steps of a bus cycle that wrapping cost about as much as the physics itself
(docs/benchmark.md). Here the setup goes through the C API with :mod:`ctypes`, and the
calls of a sub-step (set the torques, step, read the joints) are one compiled call
(numba, calling the C functions directly): the same commands, in the same order, that
PyBullet's Python functions send, so the physics and its bits are PyBullet's.

The world is PyBullet's ``DIRECT`` mode: a physics server in this process, no GUI.
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence

import llvmlite.binding as llvm
import numpy as np
import pybullet
from numba import njit, typeof, types

from contract.errors import HilError


class BulletError(HilError):
    """PyBullet refused a command (its answer is in the message)."""


# Bullet's status codes (SharedMemoryPublic.h, EnumSharedMemoryServerStatus): checked
# against the library by the tests, since PyBullet's module does not export them.
SYNC_BODY_INFO_COMPLETED = 66
SYNC_USER_DATA_COMPLETED = 100
URDF_LOADING_COMPLETED = 6
ACTUAL_STATE_UPDATE_COMPLETED = 21
STEP_FORWARD_SIMULATION_COMPLETED = 26
REMOVE_BODY_COMPLETED = 75
CLIENT_COMMAND_COMPLETED = 2

_LIBRARY_PATH = pybullet.__file__
# The compiled calls name the C functions; LLVM finds them in the loaded library.
llvm.load_library_permanently(_LIBRARY_PATH)
_library = ctypes.CDLL(_LIBRARY_PATH)

_POINTER = types.intp  # a handle, passed as the integer it is (x86-64 and AArch64 alike)
_INT = types.int32
_request_actual_state = types.ExternalFunction(
    "b3RequestActualStateCommandInit", _POINTER(_POINTER, _INT)
)
_submit = types.ExternalFunction("b3SubmitClientCommandAndWaitStatus", _POINTER(_POINTER, _POINTER))
_status_type = types.ExternalFunction("b3GetStatusType", _INT(_POINTER))
_get_joint_state = types.ExternalFunction(
    "b3GetJointState", _INT(_POINTER, _POINTER, _INT, _POINTER)
)
_joint_control = types.ExternalFunction(
    "b3JointControlCommandInit2", _POINTER(_POINTER, _INT, _INT)
)
_set_force = types.ExternalFunction(
    "b3JointControlSetDesiredForceTorque", _INT(_POINTER, _INT, types.float64)
)
_init_step = types.ExternalFunction("b3InitStepSimulationCommand", _POINTER(_POINTER))

_SENSOR_DOUBLES = 9
"""struct b3JointSensorState: position, velocity, six reaction terms, motor torque."""


@njit(cache=True)
def _read_joints(handle, body, joints, positions, velocities, sensor) -> int:
    """getJointStates' commands: the bodies' state, then each joint's; 0 if refused."""
    status = _submit(handle, _request_actual_state(handle, body))
    if _status_type(status) != ACTUAL_STATE_UPDATE_COMPLETED:
        return 0
    for i in range(joints.size):
        if _get_joint_state(handle, status, joints[i], sensor.ctypes.data) == 0:
            return 0
        positions[i] = sensor[0]
        velocities[i] = sensor[1]
    return 1


@njit(cache=True)
def _torque_step_read(
    handle,
    body,
    dofs,
    torques,
    inertias,
    accelerations,
    less_inertia,
    joints,
    positions,
    velocities,
    sensor,
) -> int:
    """setJointMotorControlArray(TORQUE_CONTROL) with each torque less its inertia's
    share if ``less_inertia`` (τ − I·q̈, in that order), stepSimulation, getJointStates."""
    command = _joint_control(handle, body, pybullet.TORQUE_CONTROL)
    for i in range(dofs.size):
        torque = torques[i]
        if less_inertia:
            torque = torque - inertias[i] * accelerations[i]
        _set_force(command, dofs[i], torque)
    _submit(handle, command)
    if _status_type(_submit(handle, _init_step(handle))) != STEP_FORWARD_SIMULATION_COMPLETED:
        return 0
    return _read_joints(handle, body, joints, positions, velocities, sensor)


class _JointInfo(ctypes.Structure):
    """struct b3JointInfo (SharedMemoryPublic.h)."""

    _fields_ = [
        ("link_name", ctypes.c_char * 1024),
        ("joint_name", ctypes.c_char * 1024),
        ("joint_type", ctypes.c_int),
        ("q_index", ctypes.c_int),
        ("u_index", ctypes.c_int),
        ("joint_index", ctypes.c_int),
        ("flags", ctypes.c_int),
        ("joint_damping", ctypes.c_double),
        ("joint_friction", ctypes.c_double),
        ("joint_lower_limit", ctypes.c_double),
        ("joint_upper_limit", ctypes.c_double),
        ("joint_max_force", ctypes.c_double),
        ("joint_max_velocity", ctypes.c_double),
        ("parent_frame", ctypes.c_double * 7),
        ("child_frame", ctypes.c_double * 7),
        ("joint_axis", ctypes.c_double * 3),
        ("parent_index", ctypes.c_int),
        ("q_size", ctypes.c_int),
        ("u_size", ctypes.c_int),
    ]


def _declare(name: str, result, *arguments) -> ctypes._CFuncPtr:
    function = getattr(_library, name)
    function.restype = result
    function.argtypes = list(arguments)
    return function


_H, _I, _D = ctypes.c_void_p, ctypes.c_int, ctypes.c_double
_c = {
    name: _declare(name, result, *arguments)
    for name, result, arguments in (
        ("b3ConnectPhysicsDirect", _H, ()),
        ("b3DisconnectSharedMemory", None, (_H,)),
        ("b3CanSubmitCommand", _I, (_H,)),
        ("b3SubmitClientCommandAndWaitStatus", _H, (_H, _H)),
        ("b3GetStatusType", _I, (_H,)),
        ("b3GetStatusBodyIndex", _I, (_H,)),
        ("b3InitSyncBodyInfoCommand", _H, (_H,)),
        ("b3InitSyncUserDataCommand", _H, (_H,)),
        ("b3InitPhysicsParamCommand", _H, (_H,)),
        ("b3PhysicsParamSetGravity", _I, (_H, _D, _D, _D)),
        ("b3PhysicsParamSetNumSubSteps", _I, (_H, _I)),
        ("b3PhysicsParamSetTimeStep", _I, (_H, _D)),
        ("b3LoadUrdfCommandInit", _H, (_H, ctypes.c_char_p)),
        ("b3LoadUrdfCommandSetFlags", _I, (_H, _I)),
        ("b3LoadUrdfCommandSetStartPosition", _I, (_H, _D, _D, _D)),
        ("b3LoadUrdfCommandSetStartOrientation", _I, (_H, _D, _D, _D, _D)),
        ("b3LoadUrdfCommandSetUseFixedBase", _I, (_H, _I)),
        ("b3GetNumJoints", _I, (_H, _I)),
        ("b3GetJointInfo", _I, (_H, _I, _I, ctypes.POINTER(_JointInfo))),
        ("b3InitChangeDynamicsInfo", _H, (_H,)),
        ("b3ChangeDynamicsInfoSetLinearDamping", _I, (_H, _I, _D)),
        ("b3ChangeDynamicsInfoSetAngularDamping", _I, (_H, _I, _D)),
        ("b3ChangeDynamicsInfoSetJointDamping", _I, (_H, _I, _I, _D)),
        ("b3CreatePoseCommandInit", _H, (_H, _I)),
        ("b3CreatePoseCommandSetJointPosition", _I, (_H, _H, _I, _D)),
        ("b3CreatePoseCommandSetJointVelocity", _I, (_H, _H, _I, _D)),
        ("b3InitRemoveBodyCommand", _H, (_H, _I)),
        ("b3JointControlCommandInit2", _H, (_H, _I, _I)),
        ("b3JointControlSetDesiredPosition", _I, (_H, _I, _D)),
        ("b3JointControlSetKp", _I, (_H, _I, _D)),
        ("b3JointControlSetDesiredVelocity", _I, (_H, _I, _D)),
        ("b3JointControlSetKd", _I, (_H, _I, _D)),
        ("b3JointControlSetMaximumForce", _I, (_H, _I, _D)),
    )
}


class BulletWorld:
    """A PyBullet physics world (DIRECT) with the calls the plant makes, each sending
    the commands PyBullet's Python function of the same name sends."""

    def __init__(self) -> None:
        handle = _c["b3ConnectPhysicsDirect"]()
        if not handle or not _c["b3CanSubmitCommand"](handle):
            raise BulletError("PyBullet could not start a DIRECT physics server")
        self._handle: int | None = handle
        self._submit_expecting(_c["b3InitSyncBodyInfoCommand"](handle), SYNC_BODY_INFO_COMPLETED)
        self._submit_expecting(_c["b3InitSyncUserDataCommand"](handle), SYNC_USER_DATA_COMPLETED)
        self._sensor = np.zeros(_SENSOR_DOUBLES)
        self._load_compiled_calls()

    def _load_compiled_calls(self) -> None:
        """Load the compiled calls now (from numba's cache, or compiled: tens of
        milliseconds or half a second), not in the first cycle of a run."""
        joints, values = np.zeros(0, dtype=np.int32), np.zeros(0)
        # Body −1 is none: PyBullet refuses the query, nothing else happens.
        _read_joints(self.handle, -1, joints, values, values, self._sensor)
        # A step would change the world: compiled for the arguments' types, not called.
        arguments = (self.handle, -1, joints, values, values, values, True, joints, values)
        arguments += (values, self._sensor)
        _torque_step_read.compile(tuple(typeof(argument) for argument in arguments))

    @property
    def handle(self) -> int:
        """The C API's client handle (raises once closed)."""
        if self._handle is None:
            raise BulletError("the PyBullet world is closed")
        return self._handle

    def _submit_expecting(self, command: int, expected: int | None = None) -> int:
        """Submit ``command``; its status handle (raises on another status than expected)."""
        status = _c["b3SubmitClientCommandAndWaitStatus"](self.handle, command)
        answered = _c["b3GetStatusType"](status)
        if expected is not None and answered != expected:
            raise BulletError(f"PyBullet answered status {answered}, expected {expected}")
        return status

    # ------------------------------------------------------------------ set-up

    def set_gravity(self, x_m_s2: float, y_m_s2: float, z_m_s2: float) -> None:
        """setGravity [m/s²]."""
        command = _c["b3InitPhysicsParamCommand"](self.handle)
        _c["b3PhysicsParamSetGravity"](command, x_m_s2, y_m_s2, z_m_s2)
        self._submit_expecting(command)

    def set_time_step(self, time_step_s: float, sub_steps: int = 0) -> None:
        """setPhysicsEngineParameter(fixedTimeStep [s], numSubSteps)."""
        command = _c["b3InitPhysicsParamCommand"](self.handle)
        _c["b3PhysicsParamSetNumSubSteps"](command, sub_steps)
        _c["b3PhysicsParamSetTimeStep"](command, time_step_s)
        self._submit_expecting(command)

    def load_urdf(self, path: str, *, fixed_base: bool, flags: int) -> int:
        """loadURDF at the origin; the body's id."""
        command = _c["b3LoadUrdfCommandInit"](self.handle, path.encode())
        _c["b3LoadUrdfCommandSetFlags"](command, flags)
        _c["b3LoadUrdfCommandSetStartPosition"](command, 0.0, 0.0, 0.0)
        _c["b3LoadUrdfCommandSetStartOrientation"](command, 0.0, 0.0, 0.0, 1.0)
        if fixed_base:
            _c["b3LoadUrdfCommandSetUseFixedBase"](command, 1)
        status = self._submit_expecting(command)
        if _c["b3GetStatusType"](status) != URDF_LOADING_COMPLETED:
            raise BulletError(f"PyBullet could not load the URDF file {path}")
        return _c["b3GetStatusBodyIndex"](status)

    def joint_names(self, body: int) -> list[tuple[str, str]]:
        """Each joint's name and its child link's name, by joint index."""
        names = []
        info = _JointInfo()
        for index in range(_c["b3GetNumJoints"](self.handle, body)):
            _c["b3GetJointInfo"](self.handle, body, index, ctypes.byref(info))
            names.append((info.joint_name.decode(), info.link_name.decode()))
        return names

    def velocity_dofs(self, body: int, joints: Sequence[int]) -> np.ndarray:
        """The joints' velocity indices (what a motor command addresses), int32."""
        info = _JointInfo()
        dofs = []
        for joint in joints:
            _c["b3GetJointInfo"](self.handle, body, joint, ctypes.byref(info))
            dofs.append(info.u_index)
        return np.array(dofs, dtype=np.int32)

    def remove_damping(self, body: int, link: int) -> None:
        """changeDynamics(linearDamping=0, angularDamping=0, jointDamping=0)."""
        command = _c["b3InitChangeDynamicsInfo"](self.handle)
        _c["b3ChangeDynamicsInfoSetLinearDamping"](command, body, 0.0)
        _c["b3ChangeDynamicsInfoSetAngularDamping"](command, body, 0.0)
        _c["b3ChangeDynamicsInfoSetJointDamping"](command, body, link, 0.0)
        self._submit_expecting(command)

    def reset_joint(self, body: int, joint: int, position: float, velocity: float) -> None:
        """resetJointState: position [rad], velocity [rad/s]."""
        command = _c["b3CreatePoseCommandInit"](self.handle, body)
        _c["b3CreatePoseCommandSetJointPosition"](self.handle, command, joint, position)
        _c["b3CreatePoseCommandSetJointVelocity"](self.handle, command, joint, velocity)
        self._submit_expecting(command)

    def remove_body(self, body: int) -> None:
        """removeBody."""
        command = _c["b3InitRemoveBodyCommand"](self.handle, body)
        self._submit_expecting(command, REMOVE_BODY_COMPLETED)

    # ------------------------------------------------------------------ motors

    def velocity_motors(self, body: int, joints: Sequence[int], forces_nm: Sequence[float]) -> None:
        """setJointMotorControlArray(VELOCITY_CONTROL), target 0, PyBullet's default gain:
        motors that hold each joint still with at most its force [N·m]."""
        command = _c["b3JointControlCommandInit2"](self.handle, body, pybullet.VELOCITY_CONTROL)
        for dof, force in zip(self.velocity_dofs(body, joints), forces_nm, strict=True):
            _c["b3JointControlSetDesiredVelocity"](command, dof, 0.0)
            _c["b3JointControlSetKd"](command, dof, 1.0)
            _c["b3JointControlSetMaximumForce"](command, dof, force)
        self._submit_expecting(command)

    def position_motors(
        self,
        body: int,
        joints: Sequence[int],
        positions_rad: Sequence[float],
        forces_nm: Sequence[float],
    ) -> None:
        """setJointMotorControlArray(POSITION_CONTROL), target velocity 0 and gains 1:
        motors that hold each joint at its position with at most its force [N·m]."""
        command = _c["b3JointControlCommandInit2"](self.handle, body, pybullet.POSITION_CONTROL)
        info = _JointInfo()
        for joint, position, force in zip(joints, positions_rad, forces_nm, strict=True):
            _c["b3GetJointInfo"](self.handle, body, joint, ctypes.byref(info))
            _c["b3JointControlSetDesiredPosition"](command, info.q_index, position)
            _c["b3JointControlSetKp"](command, info.u_index, 1.0)
            _c["b3JointControlSetDesiredVelocity"](command, info.u_index, 0.0)
            _c["b3JointControlSetKd"](command, info.u_index, 1.0)
            _c["b3JointControlSetMaximumForce"](command, info.u_index, force)
        self._submit_expecting(command)

    # ------------------------------------------------------------------ the sub-step

    def read_joints(
        self, body: int, joints: np.ndarray, positions: np.ndarray, velocities: np.ndarray
    ) -> None:
        """getJointStates into ``positions`` [rad] and ``velocities`` [rad/s] (joints: int32)."""
        if not _read_joints(self.handle, body, joints, positions, velocities, self._sensor):
            raise BulletError(f"PyBullet refused the joint states of body {body}")

    def torque_step_read(
        self,
        body: int,
        dofs: np.ndarray,
        torques_nm: np.ndarray,
        joints: np.ndarray,
        positions: np.ndarray,
        velocities: np.ndarray,
        inertias_kg_m2: np.ndarray | None = None,
        accelerations_rad_s2: np.ndarray | None = None,
    ) -> None:
        """Torques [N·m] on the joints' velocity indices ``dofs`` (less
        ``inertias_kg_m2`` · ``accelerations_rad_s2`` if given), one step, and the joints'
        new state into ``positions`` and ``velocities``: one compiled call."""
        less_inertia = accelerations_rad_s2 is not None
        if not _torque_step_read(
            self.handle,
            body,
            dofs,
            torques_nm,
            inertias_kg_m2 if less_inertia else torques_nm,
            accelerations_rad_s2 if less_inertia else torques_nm,
            less_inertia,
            joints,
            positions,
            velocities,
            self._sensor,
        ):
            raise BulletError(f"PyBullet refused a step of body {body}")

    def close(self) -> None:
        """Disconnect (idempotent)."""
        if self._handle is not None:
            _c["b3DisconnectSharedMemory"](self._handle)
            self._handle = None
