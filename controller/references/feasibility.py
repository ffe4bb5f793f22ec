"""Is a joint reference inside the arm's limits? Checked before a run, offline.

A reference is sampled on a grid (the trajectory's own cycle grid when it has one)
and each joint's position, velocity, acceleration and torque are compared with the
limits of :data:`contract.arm.JOINTS`. The torque is what the reference itself needs:

    τ = M(q_r) q̈_r + h(q_r, q̇_r) + f_c sign(q̇_r) + f_v q̇_r

* the rigid-body part by inverse dynamics of the controller's model (RNEA) with the
  payload added to the flange body as a small sphere (3 cm radius, point-like) at
  its offset in the flange frame: [approximation] the case's payload is what the
  true robot carries, and the planner knows its mass and where it sits;
* [choice] the friction part with the published Coulomb and viscous values of
  :mod:`contract.arm` (xb4.md), a datasheet figure a planner would use; the control laws
  never see it. At rest (q̇_r = 0) the Coulomb term is taken as 0: sticking friction
  only ever reduces the torque needed to hold a pose;
* [choice] a reserve (``torque_reserve``, 20 % of the peak torque by default) is
  kept back for feedback and for the model's error (the true inertias differ by about
  ±10 %): a reference is rejected when it needs more than 80 % of a joint's peak
  torque. Ratios in the report are always to the full peak torque.

Position is reported as how far into its range a joint goes: |q − q_mid| / half range,
0 at the middle of the range, 1 at a limit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import pinocchio

from contract.arm import FLANGE_FRAME, JOINT_COUNT, JOINTS
from contract.errors import ConfigError
from controller.laws.law import Reference
from controller.model.dynamics_model import DynamicsModel

QUANTITIES = ("position", "velocity", "acceleration", "torque")
"""What is checked, per joint, in this order."""

_UNITS = {"position": "deg", "velocity": "deg/s", "acceleration": "deg/s²", "torque": "N·m"}
_PAYLOAD_RADIUS_M = 0.03


class InfeasibleReferenceError(ConfigError):
    """A reference leaves a joint's position, velocity, acceleration or torque limit."""


class SampledTrajectory(Protocol):
    """What the check needs of a trajectory (a ``name`` too, if it has one, for messages)."""

    duration_s: float
    """Length [s]."""

    def sample(self, t: float) -> Reference:
        """The reference at time t [s]."""
        ...


@dataclass(frozen=True)
class Peak:
    """The largest use of one limit by one joint along a reference."""

    quantity: str
    """One of :data:`QUANTITIES`."""
    joint: str
    """URDF joint name."""
    value: float
    """The value at the peak, signed [rad, rad/s, rad/s² or N·m]."""
    limit: float
    """The limit it is compared with, on the side of ``value`` for positions [same unit]."""
    ratio: float
    """Use of the limit: |value| / |limit|, or for positions |q − q_mid| / half range."""
    time_s: float
    """When the peak occurs [s]."""

    def describe(self) -> str:
        """E.g. "joint2 velocity 312.40 deg/s against its limit ±240.00 deg/s (130.2 %) at
        t = 3.210 s" (positions and their limits in deg, the limit on the value's side)."""
        scale = 1.0 if self.quantity == "torque" else 180.0 / math.pi
        unit = _UNITS[self.quantity]
        if self.quantity == "position":
            limit = f"{self.limit * scale:.2f}"
        else:
            limit = f"±{abs(self.limit) * scale:.2f}"
        return (
            f"{self.joint} {self.quantity} {self.value * scale:.2f} {unit} against its limit "
            f"{limit} {unit} ({100 * self.ratio:.1f} %) at t = {self.time_s:.3f} s"
        )


@dataclass(frozen=True)
class FeasibilityReport:
    """Peak use of every limit by every joint along a reference that passed the check."""

    trajectory: str
    """Name of the reference checked."""
    payload_kg: float
    """Payload assumed on the flange [kg]."""
    torque_reserve: float
    """Fraction of the peak torque kept back for feedback (the torque threshold is
    1 − reserve of the peak)."""
    samples: int
    """Number of instants checked."""
    peaks: tuple[Peak, ...]
    """One per quantity and joint, in :data:`QUANTITIES` order, then joint order."""

    def ratios(self, quantity: str) -> np.ndarray:
        """Peak ratio of each joint for one quantity, shape (6,)."""
        if quantity not in QUANTITIES:
            raise ValueError(f"quantity must be one of {QUANTITIES}, got {quantity!r}")
        return np.array([peak.ratio for peak in self.peaks if peak.quantity == quantity])

    def worst(self, quantity: str | None = None) -> Peak:
        """The peak with the largest ratio (for one quantity, or over all)."""
        candidates = [p for p in self.peaks if quantity is None or p.quantity == quantity]
        return max(candidates, key=lambda peak: peak.ratio)


def payload_model(
    model: pinocchio.Model, payload_kg: float, payload_offset_m: Sequence[float]
) -> pinocchio.Model:
    """A copy of ``model`` with a point-like payload [kg] at an offset in the flange frame [m]."""
    loaded = pinocchio.Model(model)
    if payload_kg > 0.0:
        flange = loaded.frames[loaded.getFrameId(FLANGE_FRAME)]
        placement = flange.placement * pinocchio.SE3(
            np.eye(3), np.asarray(payload_offset_m, dtype=float)
        )
        loaded.appendBodyToJoint(
            flange.parentJoint,
            pinocchio.Inertia.FromSphere(payload_kg, _PAYLOAD_RADIUS_M),
            placement,
        )
    return loaded


def check_feasible(
    trajectory: SampledTrajectory,
    model: DynamicsModel,
    payload_kg: float = 0.0,
    payload_offset_m: Sequence[float] = (0.0, 0.0, 0.03),
    friction: bool = True,
    torque_reserve: float = 0.2,
    step_s: float | None = None,
) -> FeasibilityReport:
    """Check a reference against the joint limits; raise if it leaves one.

    ``step_s`` [s] is the sampling step; by default the trajectory's ``cycle_s`` if it
    has one, else 1 ms. ``friction`` adds the published joint friction to the torque.
    Raises :class:`InfeasibleReferenceError` naming, for the worst violation, the
    joint, the quantity, the value, the limit and the time (and listing the others).
    """
    if not 0.0 <= payload_kg <= 10.0:
        raise ConfigError(f"payload must be in [0, 10] kg, got {payload_kg}")
    if not 0.0 <= torque_reserve < 1.0:
        raise ConfigError(f"torque reserve must be in [0, 1), got {torque_reserve}")
    if step_s is None:
        step_s = float(getattr(trajectory, "cycle_s", 1e-3))
    if not step_s > 0.0:
        raise ConfigError(f"step must be > 0 s, got {step_s}")
    times = np.arange(math.floor(trajectory.duration_s / step_s + 1e-9) + 1) * step_s
    if times[-1] < trajectory.duration_s:
        times = np.append(times, trajectory.duration_s)
    references = [trajectory.sample(float(t)) for t in times]
    position = np.array([r.position_rad for r in references])
    velocity = np.array([r.velocity_rad_s for r in references])
    acceleration = np.array([r.acceleration_rad_s2 for r in references])

    loaded = payload_model(model.model, payload_kg, payload_offset_m)
    data = loaded.createData()
    torque = np.array(
        [
            pinocchio.rnea(loaded, data, q, dq, ddq)
            for q, dq, ddq in zip(position, velocity, acceleration, strict=True)
        ]
    )
    if friction:
        coulomb = np.array([joint.coulomb_nm for joint in JOINTS])
        viscous = np.array([joint.viscous_nm_s_rad for joint in JOINTS])
        torque = torque + coulomb * np.sign(velocity) + viscous * velocity

    peaks: list[Peak] = []
    for joint_index in range(JOINT_COUNT):
        spec = JOINTS[joint_index]
        middle = 0.5 * (spec.position_min_rad + spec.position_max_rad)
        half_range = 0.5 * (spec.position_max_rad - spec.position_min_rad)
        column = position[:, joint_index]
        k = int(np.argmax(np.abs(column - middle)))
        side = spec.position_max_rad if column[k] >= middle else spec.position_min_rad
        peaks.append(
            Peak(
                "position",
                spec.name,
                float(column[k]),
                side,
                float(abs(column[k] - middle) / half_range),
                float(times[k]),
            )
        )
    for quantity, values, limits in (
        ("velocity", velocity, [j.velocity_max_rad_s for j in JOINTS]),
        ("acceleration", acceleration, [j.acceleration_max_rad_s2 for j in JOINTS]),
        ("torque", torque, [j.max_torque_nm for j in JOINTS]),
    ):
        for joint_index in range(JOINT_COUNT):
            column = values[:, joint_index]
            k = int(np.argmax(np.abs(column)))
            limit = limits[joint_index]
            peaks.append(
                Peak(
                    quantity,
                    JOINTS[joint_index].name,
                    float(column[k]),
                    limit if column[k] >= 0 else -limit,
                    float(abs(column[k]) / limit),
                    float(times[k]),
                )
            )

    thresholds = {"position": 1.0, "velocity": 1.0, "acceleration": 1.0}
    thresholds["torque"] = 1.0 - torque_reserve
    violations = sorted(
        (peak for peak in peaks if peak.ratio > thresholds[peak.quantity]),
        key=lambda peak: peak.ratio,
        reverse=True,
    )
    name = str(getattr(trajectory, "name", type(trajectory).__name__))
    if violations:
        worst = violations[0]
        message = f"reference {name!r} is infeasible: {worst.describe()}"
        if worst.quantity == "torque" and torque_reserve > 0:
            message += f" (allowed: {100 * (1 - torque_reserve):.0f} % of the peak torque)"
        if len(violations) > 1:
            message += "; also " + "; ".join(peak.describe() for peak in violations[1:])
        raise InfeasibleReferenceError(message)
    return FeasibilityReport(
        trajectory=name,
        payload_kg=float(payload_kg),
        torque_reserve=float(torque_reserve),
        samples=len(times),
        peaks=tuple(peaks),
    )
