"""The controller's dynamic model of the arm, from a URDF, with pinocchio.

This is the *nominal* model (or, later, an identified one): what the controller
believes, never the plant's truth. The nominal model is the CAD URDF plus the
catalogue rotor inertias reflected through the gears (armature, :mod:`contract.arm`), as a
control engineer would assemble it before identification. M(q), the bias
h(q, q̇) = C(q, q̇) q̇ + g(q) and the flange pose are what the control laws need each cycle.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio

from contract.arm import FLANGE_FRAME, JOINT_COUNT, JOINTS, URDF_PATH
from controller.model.mass_solve import solve


class DynamicsModel:
    """Rigid-body model of the arm (joint order of :data:`contract.arm.JOINT_NAMES`)."""

    def __init__(
        self,
        urdf_path: Path = URDF_PATH,
        armature_kg_m2: Sequence[float] | None = None,
        name: str = "nominal",
    ) -> None:
        self.name = name
        """What this model is, for results ("nominal", "identified")."""
        self.model = pinocchio.buildModelFromUrdf(str(urdf_path))
        if self.model.nv != JOINT_COUNT:
            raise ValueError(f"{urdf_path}: expected {JOINT_COUNT} joints, got {self.model.nv}")
        if armature_kg_m2 is None:
            armature_kg_m2 = [joint.rotor_inertia_kg_m2 for joint in JOINTS]
        self.model.armature = np.asarray(armature_kg_m2, dtype=float)
        self.data = self.model.createData()
        self._flange = self.model.getFrameId(FLANGE_FRAME)
        self._lower = np.tril_indices(JOINT_COUNT, -1)

    def mass_matrix(self, position_rad: np.ndarray) -> np.ndarray:
        """M(q) [kg·m²], symmetric, armature on the diagonal."""
        # crba fills the upper triangle only. Mirrored by index rather than by two triu
        # masks (a third of the time); the + 0.0 keeps the bits of triu(M) + triu(M, 1).T,
        # which turns a -0.0 into 0.0.
        mass = np.array(pinocchio.crba(self.model, self.data, position_rad))
        mass[self._lower] = mass.T[self._lower]
        mass += 0.0
        return mass

    def bias(self, position_rad: np.ndarray, velocity_rad_s: np.ndarray) -> np.ndarray:
        """h(q, q̇) = C(q, q̇) q̇ + g(q) [N·m]."""
        return pinocchio.nonLinearEffects(self.model, self.data, position_rad, velocity_rad_s)

    def friction(self, velocity_rad_s: np.ndarray) -> np.ndarray:
        """f_ric(q̇) [N·m]: joint friction as the model knows it.

        The nominal CAD model knows none (zero); an identified model overrides this.
        """
        return np.zeros_like(np.asarray(velocity_rad_s, dtype=float))

    def drift(self, position_rad: np.ndarray, velocity_rad_s: np.ndarray) -> np.ndarray:
        """f(q, q̇) = −M(q)⁻¹ (C(q, q̇) q̇ + g(q) + f_ric(q̇)) [rad/s²] (method.md §1)."""
        load = self.bias(position_rad, velocity_rad_s) + self.friction(velocity_rad_s)
        return -solve(self.mass_matrix(position_rad), load)

    def gravity(self, position_rad: np.ndarray) -> np.ndarray:
        """g(q) [N·m]."""
        return pinocchio.computeGeneralizedGravity(self.model, self.data, position_rad)

    def inverse_dynamics(self, position_rad, velocity_rad_s, acceleration_rad_s2) -> np.ndarray:
        """τ = M(q) q̈ + h(q, q̇) [N·m] (recursive Newton–Euler)."""
        return pinocchio.rnea(
            self.model, self.data, position_rad, velocity_rad_s, acceleration_rad_s2
        )

    def flange_position(self, position_rad: np.ndarray) -> np.ndarray:
        """Flange origin in the base frame [m]."""
        pinocchio.framesForwardKinematics(self.model, self.data, position_rad)
        return self.data.oMf[self._flange].translation.copy()
