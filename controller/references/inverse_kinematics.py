"""Inverse kinematics of the flange for a position with a fixed tool orientation.

The pose error e = [p_d − p(q); log(R_d R(q)ᵀ)] (position [m], rotation vector [rad],
both in the base frame) is driven to zero by damped least squares Newton steps with
the flange Jacobian J(q) in LOCAL_WORLD_ALIGNED (linear velocity of the flange origin
and angular velocity, both in base axes). The damping λ² = μ ‖e‖² shrinks with the
error, so the last steps are plain Newton steps and converge quadratically to the
tolerance (1e-10 m / rad by default), while far from the solution the steps stay
short. Successive points of a path are warm-started from the previous solution, so
the solver stays on one branch (elbow up, wrist not flipped) and needs one or two
steps per point.

With the orientation fixed the flange's angular velocity and acceleration are zero,
so the joint rates follow analytically:

    q̇ = J⁻¹ [ṗ; 0],    q̈ = J⁻¹ ([p̈; 0] − J̇ q̇)

where J̇ q̇ is the flange's classical acceleration at q̈ = 0 (pinocchio's
``getFrameClassicalAcceleration``). q_r, q̇_r and q̈_r are then continuous wherever
the Cartesian path is C² and J is regular.
"""

from __future__ import annotations

import numpy as np
import pinocchio

from contract.arm import FLANGE_FRAME, JOINT_COUNT, JOINTS, URDF_PATH
from contract.errors import ConfigError
from controller.laws.law import Reference
from controller.model.mass_solve import solve

ELBOW_UP_SEED_RAD = tuple(np.radians((0.0, 20.0, -10.0, 0.0, 80.0, 0.0)))
"""Start guess for a first solve [rad]: the home pose with the tool pitched straight
down (J2 + J3 + J5 = 90°), which picks the elbow-up, wrist-not-flipped branch."""


class InverseKinematicsError(ConfigError):
    """No joint solution within the limits for a requested flange pose."""


_IDENTITY = np.eye(6)

_POSITION_MIN = np.array([joint.position_min_rad for joint in JOINTS])
_POSITION_MAX = np.array([joint.position_max_rad for joint in JOINTS])


class FlangeInverseKinematics:
    """Joint positions, velocities and accelerations that put the flange on a path
    with a fixed orientation."""

    def __init__(
        self,
        rotation: np.ndarray,
        model: pinocchio.Model | None = None,
        tolerance: float = 1e-10,
        max_iterations: int = 100,
        damping: float = 1e-2,
        max_step_rad: float = 0.5,
        max_condition_number: float = 1e6,
    ) -> None:
        """``rotation``: the flange orientation in the base frame (3 × 3, proper rotation).

        ``model``: a kinematic model of the arm (e.g. ``DynamicsModel().model``); the
        nominal URDF when None. ``tolerance`` [m and rad] bounds the norms of the
        position and of the orientation error at a solution. ``damping`` is μ of the
        damping λ² = μ ‖e‖² [1/m² ≈ 1/rad²]. ``max_step_rad`` caps one Newton step.
        ``max_condition_number`` of J rejects poses next to a singularity, where q̇
        would blow up.
        """
        rotation = np.asarray(rotation, dtype=float)
        if rotation.shape != (3, 3) or not np.allclose(
            rotation @ rotation.T, np.eye(3), atol=1e-12
        ):
            raise ConfigError(f"tool orientation must be a 3 × 3 rotation matrix, got {rotation}")
        if not np.isclose(np.linalg.det(rotation), 1.0, atol=1e-12):
            raise ConfigError(
                f"tool orientation must be a proper rotation (det +1), got det "
                f"{np.linalg.det(rotation):.6f}"
            )
        if tolerance <= 0 or max_iterations < 1 or damping < 0 or max_step_rad <= 0:
            raise ConfigError(
                "IK needs tolerance > 0, max_iterations ≥ 1, damping ≥ 0 and max_step_rad > 0; "
                f"got {tolerance}, {max_iterations}, {damping}, {max_step_rad}"
            )
        self.rotation = rotation.copy()
        """Fixed flange orientation R_d in the base frame."""
        self.rotation.setflags(write=False)
        self.tolerance = tolerance
        """Convergence bound on ‖position error‖ [m] and ‖orientation error‖ [rad]."""
        self.max_iterations = max_iterations
        """Newton steps allowed per solve."""
        self.damping = damping
        """μ in λ² = μ ‖e‖²."""
        self.max_step_rad = max_step_rad
        """Largest norm of one Newton step [rad]."""
        self.max_condition_number = max_condition_number
        """Largest condition number of J accepted at a solution."""
        if model is None:
            model = pinocchio.buildModelFromUrdf(str(URDF_PATH))
        if model.nv != JOINT_COUNT:
            raise ConfigError(f"IK expects a model with {JOINT_COUNT} joints, got {model.nv}")
        self._model = model
        self._data = model.createData()
        self._flange = model.getFrameId(FLANGE_FRAME)

    def forward(self, position_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Flange position [m] and orientation (rotation matrix) in the base frame."""
        pinocchio.framesForwardKinematics(self._model, self._data, np.asarray(position_rad))
        placement = self._data.oMf[self._flange]
        return placement.translation.copy(), placement.rotation.copy()

    def jacobian(self, position_rad: np.ndarray) -> np.ndarray:
        """J(q): [linear; angular] flange velocity in base axes per joint rate (6 × 6)."""
        return pinocchio.computeFrameJacobian(
            self._model,
            self._data,
            np.asarray(position_rad),
            self._flange,
            pinocchio.LOCAL_WORLD_ALIGNED,
        )

    def solve_position(
        self, target_m: np.ndarray, initial_rad: np.ndarray | tuple[float, ...] = ELBOW_UP_SEED_RAD
    ) -> np.ndarray:
        """q [rad] with the flange at ``target_m`` [m] and orientation R_d, within the limits.

        Newton from ``initial_rad`` (the previous solution along a path). Raises
        :class:`InverseKinematicsError` when it does not converge or the solution
        leaves the joint limits.
        """
        target = np.asarray(target_m, dtype=float)
        q = np.array(initial_rad, dtype=float)
        position_error = orientation_error = np.inf
        for _ in range(self.max_iterations + 1):
            pinocchio.computeJointJacobians(self._model, self._data, q)
            pinocchio.updateFramePlacement(self._model, self._data, self._flange)
            placement = self._data.oMf[self._flange]
            error = np.concatenate(
                (
                    target - placement.translation,
                    pinocchio.log3(self.rotation @ placement.rotation.T),
                )
            )
            position_error = float(np.linalg.norm(error[:3]))
            orientation_error = float(np.linalg.norm(error[3:]))
            if position_error <= self.tolerance and orientation_error <= self.tolerance:
                self._check_solution(target, q)
                return q
            jacobian = pinocchio.getFrameJacobian(
                self._model, self._data, self._flange, pinocchio.LOCAL_WORLD_ALIGNED
            )
            squared_damping = self.damping * float(error @ error)
            step = jacobian.T @ solve(jacobian @ jacobian.T + squared_damping * _IDENTITY, error)
            step_norm = float(np.linalg.norm(step))
            if step_norm > self.max_step_rad:
                step *= self.max_step_rad / step_norm
            q = q + step
        raise InverseKinematicsError(
            f"IK did not converge to {self.tolerance:g} m/rad for flange position "
            f"{np.round(target, 6).tolist()} m in {self.max_iterations} steps: left "
            f"{position_error:.3g} m and {orientation_error:.3g} rad (out of reach, or "
            f"the start guess {np.round(np.degrees(initial_rad), 3).tolist()} deg is too far)"
        )

    def _check_solution(self, target: np.ndarray, q: np.ndarray) -> None:
        outside = (q < _POSITION_MIN) | (q > _POSITION_MAX)
        if outside.any():
            joint = int(np.argmax(outside))
            spec = JOINTS[joint]
            raise InverseKinematicsError(
                f"IK for flange position {np.round(target, 6).tolist()} m: {spec.name} at "
                f"{np.degrees(q[joint]):.3f} deg leaves its limits "
                f"[{np.degrees(spec.position_min_rad):.1f}, "
                f"{np.degrees(spec.position_max_rad):.1f}] deg"
            )
        # numpy.linalg.cond's 2-norm: the largest singular value over the smallest.
        singular_values = np.linalg.svd(
            pinocchio.getFrameJacobian(
                self._model, self._data, self._flange, pinocchio.LOCAL_WORLD_ALIGNED
            ),
            compute_uv=False,
        )
        with np.errstate(divide="ignore", invalid="ignore"):
            condition = singular_values[0] / singular_values[-1]
        if not condition <= self.max_condition_number:  # a singular J's is inf (or NaN)
            raise InverseKinematicsError(
                f"IK for flange position {np.round(target, 6).tolist()} m: the pose "
                f"{np.round(np.degrees(q), 3).tolist()} deg is next to a singularity "
                f"(condition number of J {condition:.3g} > {self.max_condition_number:g})"
            )

    def solve(
        self,
        position_m: np.ndarray,
        velocity_m_s: np.ndarray,
        acceleration_m_s2: np.ndarray,
        initial_rad: np.ndarray | tuple[float, ...] = ELBOW_UP_SEED_RAD,
    ) -> Reference:
        """q, q̇ = J⁻¹[ṗ; 0], q̈ = J⁻¹([p̈; 0] − J̇q̇) for a flange point p [m], ṗ [m/s], p̈ [m/s²].

        Raises :class:`InverseKinematicsError` as :meth:`solve_position`.
        """
        q = self.solve_position(position_m, initial_rad)
        # solve_position leaves the joint Jacobians of q in data.
        jacobian = pinocchio.getFrameJacobian(
            self._model, self._data, self._flange, pinocchio.LOCAL_WORLD_ALIGNED
        )
        twist = np.concatenate((np.asarray(velocity_m_s, dtype=float), np.zeros(3)))
        dq = solve(jacobian, twist)
        pinocchio.forwardKinematics(self._model, self._data, q, dq, np.zeros(JOINT_COUNT))
        drift = pinocchio.getFrameClassicalAcceleration(
            self._model, self._data, self._flange, pinocchio.LOCAL_WORLD_ALIGNED
        ).vector
        wanted = np.concatenate((np.asarray(acceleration_m_s2, dtype=float), np.zeros(3)))
        ddq = solve(jacobian, wanted - drift)
        return Reference(q, dq, ddq)
