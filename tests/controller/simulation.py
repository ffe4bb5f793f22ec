"""An in-process closed loop for the control-law tests: a law against a pinocchio arm.

The "true" arm is the URDF of :data:`contract.arm.URDF_PATH` in pinocchio
(:class:`controller.model.dynamics_model.DynamicsModel`), optionally with its link inertias and
armature scaled, driven by pinocchio's articulated-body algorithm. Like the rig
(README, "Time"):

* the law runs once per cycle T on the encoder positions latched at t_k = k·T,
  quantised to one count, 2π / (2¹⁷ · gear) rad (gears of :data:`contract.arm.JOINTS`,
  rounded to the nearest count like the drive emulator);
* the torque computed at cycle k acts from t_{k+1} on (one cycle of transport delay),
  clamped to each joint's peak torque as the drive does, held constant over the cycle
  and integrated by classical Runge–Kutta in ``substeps`` steps;
* before the first command, the arm is at rest and held in equilibrium (the torque of
  the first cycle is the true arm's holding torque against gravity and the external
  torque), as after the rig's hold phase;
* an optional constant external joint torque τ_e acts throughout.

The ground truth recorded per cycle (position, velocity, lumped disturbance at t_k) is
for the tests only; the law sees nothing but :class:`controller.laws.law.ControlInput`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio

from contract.arm import HOME_POSE_DEG, JOINTS
from controller.laws.law import ControlInput, ControlLaw
from controller.model.dynamics_model import DynamicsModel
from controller.references.trajectory import JointTestTrajectory

COUNTS_PER_RAD = np.array([joint.counts_per_rad for joint in JOINTS])
"""Encoder resolution per joint [counts/rad]."""

MAX_TORQUE_NM = np.array([joint.max_torque_nm for joint in JOINTS])
"""Peak joint torques the drives clamp to [N·m]."""


def true_arm(inertia_scale: float = 1.0, armature_scale: float = 1.0) -> DynamicsModel:
    """The pinocchio arm with every link's mass and inertia times ``inertia_scale`` and
    the armature times ``armature_scale`` (1, 1: the controller's nominal model)."""
    arm = DynamicsModel(
        armature_kg_m2=[joint.rotor_inertia_kg_m2 * armature_scale for joint in JOINTS],
        name="truth",
    )
    for index in range(1, arm.model.njoints):
        inertia = arm.model.inertias[index]
        arm.model.inertias[index] = pinocchio.Inertia(
            inertia.mass * inertia_scale, inertia.lever, inertia.inertia * inertia_scale
        )
    arm.data = arm.model.createData()
    return arm


def test_trajectory(duration_s: float) -> JointTestTrajectory:
    """Sines of 10–20° at 0.2–0.5 Hz about home under a 1 s smooth envelope."""
    return JointTestTrajectory(
        home_rad=tuple(np.radians(HOME_POSE_DEG)),
        amplitude_rad=tuple(np.radians((15.0, 12.0, 15.0, 20.0, 15.0, 20.0))),
        frequency_hz=(0.2, 0.25, 0.3, 0.35, 0.4, 0.5),
        ramp_s=1.0,
        duration_s=duration_s,
    )


test_trajectory.__test__ = False  # a factory, not a test, for pytest


@dataclass(frozen=True)
class ClosedLoopRun:
    """Per-cycle records of one run, row k at t_k = k·T (shape (N, 6) unless said)."""

    time_s: np.ndarray
    """t_k [s], shape (N,)."""
    reference_rad: np.ndarray
    """q_r(t_k) [rad]."""
    measured_rad: np.ndarray
    """Encoder positions handed to the law [rad]."""
    true_position_rad: np.ndarray
    """True q(t_k) [rad]."""
    true_velocity_rad_s: np.ndarray
    """True q̇(t_k) [rad/s]."""
    true_disturbance_rad_s2: np.ndarray
    """Lumped disturbance at t_k against the controller's model,
    d = q̈ − f̂(q, q̇) − M̂(q)⁻¹ τ with τ the torque acting from t_k [rad/s²]."""
    torque_nm: np.ndarray
    """The law's commands [N·m]."""
    estimates: dict[str, np.ndarray]
    """The law's ``estimates()`` per cycle, by name (empty if it has none)."""

    def rms_error_rad(self, from_s: float = 0.0) -> np.ndarray:
        """RMS of measured − reference per joint from ``from_s`` on [rad], shape (6,)."""
        rows = self.time_s >= from_s
        error = self.measured_rad[rows] - self.reference_rad[rows]
        return np.sqrt(np.mean(error**2, axis=0))

    def max_rms_error_deg(self, from_s: float = 0.0) -> float:
        """MRMSE_J: the largest per-joint RMS tracking error [deg]."""
        return float(np.degrees(np.max(self.rms_error_rad(from_s))))

    def estimate_rms_error(self, name: str, from_s: float) -> np.ndarray:
        """RMS of the estimate ``name`` minus its truth from ``from_s`` on, per joint."""
        truth = {
            "velocity_rad_s": self.true_velocity_rad_s,
            "disturbance_rad_s2": self.true_disturbance_rad_s2,
        }[name]
        rows = self.time_s >= from_s
        return np.sqrt(np.mean((self.estimates[name][rows] - truth[rows]) ** 2, axis=0))


def _acceleration(arm: DynamicsModel, q, v, torque) -> np.ndarray:
    return pinocchio.aba(arm.model, arm.data, q, v, torque)


def _rk4_step(arm: DynamicsModel, q, v, torque, h):
    a1 = _acceleration(arm, q, v, torque)
    q2, v2 = q + 0.5 * h * v, v + 0.5 * h * a1
    a2 = _acceleration(arm, q2, v2, torque)
    q3, v3 = q + 0.5 * h * v2, v + 0.5 * h * a2
    a3 = _acceleration(arm, q3, v3, torque)
    q4, v4 = q + h * v3, v + h * a3
    a4 = _acceleration(arm, q4, v4, torque)
    q_next = q + h / 6.0 * (v + 2 * v2 + 2 * v3 + v4)
    v_next = v + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
    return q_next, v_next


def simulate(
    law: ControlLaw,
    duration_s: float,
    external_torque_nm: Sequence[float] | None = None,
    arm: DynamicsModel | None = None,
    model: DynamicsModel | None = None,
    cycle_s: float = 1e-3,
    substeps: int = 4,
) -> ClosedLoopRun:
    """Run ``law`` for ``duration_s`` along :func:`test_trajectory` (module docstring).

    ``arm`` is the truth (default: the nominal arm), ``model`` the law's model (default:
    the nominal model), ``external_torque_nm`` the constant τ_e [N·m] (default 0).
    """
    arm = arm or true_arm()
    model = model or DynamicsModel()
    trajectory = test_trajectory(duration_s)
    external = np.zeros(6) if external_torque_nm is None else np.asarray(external_torque_nm)
    q = np.asarray(trajectory.sample(0.0).position_rad, dtype=float).copy()
    v = np.zeros(6)
    acting = arm.gravity(q) - external  # held at rest until the first command acts
    law.reset(model, cycle_s, np.round(q * COUNTS_PER_RAD) / COUNTS_PER_RAD)
    has_estimates = callable(getattr(law, "estimates", None))
    steps = round(duration_s / cycle_s) + 1
    records: dict[str, list[np.ndarray]] = {
        key: [] for key in ("reference", "measured", "q", "v", "d", "torque")
    }
    estimates: dict[str, list[np.ndarray]] = {}
    h = cycle_s / substeps
    for k in range(steps):
        t = k * cycle_s
        reference = trajectory.sample(t)
        measured = np.round(q * COUNTS_PER_RAD) / COUNTS_PER_RAD
        command = np.asarray(law.compute(ControlInput(t, reference, measured)), dtype=float)
        true_acceleration = _acceleration(arm, q, v, acting + external)
        disturbance = (
            true_acceleration - model.drift(q, v) - np.linalg.solve(model.mass_matrix(q), acting)
        )
        for key, value in (
            ("reference", reference.position_rad),
            ("measured", measured),
            ("q", q),
            ("v", v),
            ("d", disturbance),
            ("torque", command),
        ):
            records[key].append(np.array(value, dtype=float))
        if has_estimates:
            for name, value in law.estimates().items():  # type: ignore[attr-defined]
                estimates.setdefault(name, []).append(np.array(value, dtype=float))
        for _ in range(substeps):
            q, v = _rk4_step(arm, q, v, acting + external, h)
        acting = np.clip(command, -MAX_TORQUE_NM, MAX_TORQUE_NM)
    return ClosedLoopRun(
        time_s=np.arange(steps) * cycle_s,
        reference_rad=np.array(records["reference"]),
        measured_rad=np.array(records["measured"]),
        true_position_rad=np.array(records["q"]),
        true_velocity_rad_s=np.array(records["v"]),
        true_disturbance_rad_s2=np.array(records["d"]),
        torque_nm=np.array(records["torque"]),
        estimates={name: np.array(rows) for name, rows in estimates.items()},
    )
