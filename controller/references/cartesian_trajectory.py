"""Joint references of the experiments of method.md §7, from Cartesian paths.

:class:`CartesianTrajectory` (experiment 1) runs the flange along a closed curve of
:mod:`controller.references.cartesian_curve` with the tool orientation fixed. The phase rate
rises from 0 to its cruise value over ``ramp_s`` with a quintic smoothstep and falls
back to 0 over the last ``ramp_s`` the same way, so the flange starts and ends at
rest at the curve's start point and the phase has continuous first, second and
third derivatives. The Cartesian path is then C² in time, and so are the joint
references from inverse kinematics: q_r, q̇_r, q̈_r are computed analytically
(:mod:`controller.references.inverse_kinematics`) at every point of the cycle grid when the
trajectory is built, and :meth:`CartesianTrajectory.sample` interpolates linearly
between grid points (exact at grid points, the instants the master samples).

:class:`RepeatabilityTrajectory` (experiment 2) moves the flange between an away
pose and the target several times with joint-space quintic moves, dwelling at rest
at the target; the stop position is read at the end of each dwell.

:func:`case_trajectory` builds the reference of a scenario case (:mod:`contract.scenario`).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pinocchio

from contract.errors import ConfigError
from contract.scenario import Case
from controller.laws.law import Reference
from controller.references.cartesian_curve import (
    CURVES,
    PLANE_HEIGHT_M,
    TOOL_ORIENTATION,
    CartesianCurve,
)
from controller.references.inverse_kinematics import ELBOW_UP_SEED_RAD, FlangeInverseKinematics
from controller.references.trajectory import smoothstep

REPEATABILITY_TARGET_M = (0.44995, -0.00003, PLANE_HEIGHT_M)
"""The target of experiment 2: (449.95, −0.03) mm in the plane of the 2-D curve [m]."""

AWAY_OFFSET_M = (-0.1 / math.sqrt(2.0), 0.1 / math.sqrt(2.0), 0.0)
"""[choice] Where the away pose of experiment 2 is, relative to the target [m]: 100 mm
in the plane, diagonally (toward the base and to +y), so that J1, J2, J3, J5 and J6 all
move between the two poses."""


def _smoothstep_integral(x: float) -> float:
    """∫₀ˣ s(u) du of the quintic smoothstep s on [0, 1] (1/2 at x = 1)."""
    return x**4 * (2.5 - 3.0 * x + x * x)


def _phase(
    t: float, cruise_rate: float, ramp_s: float, duration_s: float
) -> tuple[float, float, float]:
    """φ [rad], φ̇ [rad/s], φ̈ [rad/s²] at time t for a rate ramped in and out by smoothsteps.

    φ̇ = cruise_rate · s(t / ramp) at the start and cruise_rate · s((T − t) / ramp) at
    the end; φ covers cruise_rate · (T − ramp) in all.
    """
    total = cruise_rate * (duration_s - ramp_s)
    if t <= 0.0:
        return 0.0, 0.0, 0.0
    if t >= duration_s:
        return total, 0.0, 0.0
    if t < ramp_s:
        rate, rate_derivative, _ = smoothstep(t, ramp_s)
        phase = cruise_rate * ramp_s * _smoothstep_integral(t / ramp_s)
        return phase, cruise_rate * rate, cruise_rate * rate_derivative
    remaining = duration_s - t
    if remaining < ramp_s:
        rate, rate_derivative, _ = smoothstep(remaining, ramp_s)
        phase = total - cruise_rate * ramp_s * _smoothstep_integral(remaining / ramp_s)
        return phase, cruise_rate * rate, -cruise_rate * rate_derivative
    return cruise_rate * (t - ramp_s / 2.0), cruise_rate, 0.0


def _grid_index(t: float, cycle_s: float, last: int) -> tuple[int, float]:
    """Grid point at or below t and the fraction to the next one (0 at grid points)."""
    position = t / cycle_s
    nearest = round(position)
    # A time written as k·cycle_s may land a hair below k; treat it as the grid point.
    if abs(position - nearest) < 1e-9:
        return min(max(nearest, 0), last), 0.0
    if position <= 0.0:
        return 0, 0.0
    index = math.floor(position)
    if index >= last:
        return last, 0.0
    return index, position - index


class CartesianTrajectory:
    """The flange runs ``loops`` times along a closed curve with the tool orientation
    fixed; joint references precomputed on the cycle grid."""

    def __init__(
        self,
        curve: CartesianCurve,
        loops: int = 1,
        speed: float = 1.0,
        loop_s: float = 10.0,
        ramp_s: float = 2.0,
        cycle_s: float = 1e-3,
        rotation: np.ndarray = TOOL_ORIENTATION,
        seed_rad: tuple[float, ...] = ELBOW_UP_SEED_RAD,
        model: pinocchio.Model | None = None,
        name: str | None = None,
    ) -> None:
        """``speed`` multiplies the phase rate of 1× (one loop per ``loop_s`` [s]), so the
        joint velocities at a point of the curve are ``speed`` times those of 1×.
        ``ramp_s`` [s] is the rise (and fall) time of the phase rate, ``cycle_s`` [s] the
        grid step. ``seed_rad`` [rad] is the start guess of the first IK solve and picks
        the branch. ``model`` is the kinematic model (nominal URDF when None).
        Raises :class:`~controller.references.inverse_kinematics.InverseKinematicsError` when a
        point has no solution within the limits.
        """
        if isinstance(loops, bool) or not isinstance(loops, int) or loops < 1:
            raise ConfigError(f"loops must be an integer ≥ 1, got {loops!r}")
        for label, value in (
            ("speed", speed),
            ("loop_s", loop_s),
            ("ramp_s", ramp_s),
            ("cycle_s", cycle_s),
        ):
            if not math.isfinite(value) or value <= 0:
                raise ConfigError(f"{label} must be > 0, got {value!r}")
        loops_time_s = loops * loop_s / speed
        if loops_time_s < ramp_s:
            raise ConfigError(
                f"{loops} loop(s) of {loop_s} s at {speed}× take {loops_time_s:.3f} s, less than "
                f"the ramp ({ramp_s} s): the phase rate would not reach its cruise value"
            )
        self.name = name if name is not None else curve.name
        """Name in results."""
        self.curve = curve
        """The Cartesian curve followed."""
        self.loops = loops
        """Number of loops."""
        self.speed = speed
        """Speed factor (phase rate relative to one loop per ``loop_s``)."""
        self.loop_s = loop_s
        """Time of one loop at 1× [s]."""
        self.ramp_s = ramp_s
        """Rise and fall time of the phase rate [s]."""
        self.cycle_s = cycle_s
        """Grid step [s]."""
        self.duration_s = loops_time_s + ramp_s
        """Total length, ramps included [s]; the reference holds its end at rest after."""
        self.cruise_phase_rate_rad_s = 2.0 * math.pi * speed / loop_s
        """Phase rate between the ramps [rad/s]."""

        kinematics = FlangeInverseKinematics(rotation, model)
        self.rotation = kinematics.rotation
        """Fixed flange orientation in the base frame."""
        count = math.ceil(self.duration_s / cycle_s - 1e-9) + 1
        self.times_s = np.arange(count) * cycle_s
        """Grid instants [s], from 0 to the first at or after ``duration_s``."""
        positions = np.empty((count, 6))
        velocities = np.empty((count, 6))
        accelerations = np.empty((count, 6))
        flange = np.empty((count, 3))
        guess = np.asarray(seed_rad, dtype=float)
        for index, t in enumerate(self.times_s):
            phase, rate, rate_derivative = _phase(
                float(t), self.cruise_phase_rate_rad_s, ramp_s, self.duration_s
            )
            point, tangent, curvature = curve.position(phase)
            reference = kinematics.solve(
                point,
                tangent * rate,
                curvature * rate * rate + tangent * rate_derivative,
                guess,
            )
            positions[index] = reference.position_rad
            velocities[index] = reference.velocity_rad_s
            accelerations[index] = reference.acceleration_rad_s2
            flange[index] = point
            # Taylor prediction of the next point: one Newton step then suffices.
            guess = (
                reference.position_rad
                + cycle_s * reference.velocity_rad_s
                + 0.5 * cycle_s**2 * reference.acceleration_rad_s2
            )
        for array in (positions, velocities, accelerations, flange):
            array.setflags(write=False)
        self.position_rad = positions
        """q_r on the grid [rad], shape (N, 6)."""
        self.velocity_rad_s = velocities
        """q̇_r on the grid [rad/s], shape (N, 6)."""
        self.acceleration_rad_s2 = accelerations
        """q̈_r on the grid [rad/s²], shape (N, 6)."""
        self.flange_position_m = flange
        """Desired flange position p_d on the grid [m], shape (N, 3)."""
        self.start_position_rad = positions[0]
        """q_r(0) [rad]: where the arm must be, at rest, when the run starts (read-only, as
        the object may be shared: :func:`case_trajectory`)."""

    def _interpolate(self, array: np.ndarray, t: float) -> np.ndarray:
        index, fraction = _grid_index(t, self.cycle_s, len(self.times_s) - 1)
        if fraction == 0.0:
            return array[index].copy()
        return (1.0 - fraction) * array[index] + fraction * array[index + 1]

    def sample(self, t: float) -> Reference:
        """The reference at time t [s] (at rest at the start before 0 and at the end after)."""
        return Reference(
            self._interpolate(self.position_rad, t),
            self._interpolate(self.velocity_rad_s, t),
            self._interpolate(self.acceleration_rad_s2, t),
        )

    def cartesian_position(self, t: float) -> np.ndarray:
        """Desired flange position at time t [s], in the base frame [m]."""
        return self._interpolate(self.flange_position_m, t)


class RepeatabilityTrajectory:
    """Experiment 2: ``repetitions`` times away → target, dwell at rest, target → away."""

    def __init__(
        self,
        repetitions: int = 6,
        target_m: tuple[float, float, float] = REPEATABILITY_TARGET_M,
        away_offset_m: tuple[float, float, float] = AWAY_OFFSET_M,
        move_s: float = 1.5,
        dwell_s: float = 1.0,
        away_dwell_s: float = 0.5,
        rotation: np.ndarray = TOOL_ORIENTATION,
        seed_rad: tuple[float, ...] = ELBOW_UP_SEED_RAD,
        model: pinocchio.Model | None = None,
        name: str = "repeatability",
    ) -> None:
        """Each repetition: a quintic joint move of ``move_s`` [s] from the away pose to
        the target, ``dwell_s`` [s] at rest there (the stop position is recorded at its
        end), the reverse move, and ``away_dwell_s`` [s] at rest at the away pose. The
        away pose is the IK solution at ``target_m + away_offset_m`` [m]; the joint-space
        moves do not keep the tool orientation in between, only at the two poses.
        """
        if isinstance(repetitions, bool) or not isinstance(repetitions, int) or repetitions < 1:
            raise ConfigError(f"repetitions must be an integer ≥ 1, got {repetitions!r}")
        for label, value in (("move_s", move_s), ("dwell_s", dwell_s)):
            if not math.isfinite(value) or value <= 0:
                raise ConfigError(f"{label} must be > 0, got {value!r}")
        if not math.isfinite(away_dwell_s) or away_dwell_s < 0:
            raise ConfigError(f"away_dwell_s must be ≥ 0, got {away_dwell_s!r}")
        self.name = name
        """Name in results."""
        self._kinematics = FlangeInverseKinematics(rotation, model)
        self.target_position_m = np.array(target_m, dtype=float)
        """Where the flange should stop [m]."""
        self.away_position_m = self.target_position_m + np.asarray(away_offset_m, dtype=float)
        """Where each approach starts [m]."""
        self.target_rad = self._kinematics.solve_position(self.target_position_m, seed_rad)
        """Joint positions at the target [rad]."""
        self.away_rad = self._kinematics.solve_position(self.away_position_m, self.target_rad)
        """Joint positions at the away pose [rad] (same branch as the target)."""
        for array in (self.target_position_m, self.away_position_m, self.target_rad, self.away_rad):
            array.setflags(write=False)
        self.start_position_rad = self.away_rad.copy()
        """q_r(0) [rad]: the run starts at rest at the away pose."""
        self.move_s = move_s
        """Time of one move [s]."""
        self.dwell_s = dwell_s
        """Time at rest at the target [s]."""
        self.away_dwell_s = away_dwell_s
        """Time at rest at the away pose [s]."""
        self.repetitions = repetitions
        """Number of stops at the target."""
        self.period_s = 2.0 * move_s + dwell_s + away_dwell_s
        """Time of one repetition [s]."""
        self.duration_s = repetitions * self.period_s
        """Total length [s]; the reference holds the away pose at rest after."""
        self.stop_times_s = tuple(j * self.period_s + move_s + dwell_s for j in range(repetitions))
        """The instants at the end of each dwell, when the stop position is read [s]."""

    def sample(self, t: float) -> Reference:
        """The reference at time t [s]."""
        delta = self.target_rad - self.away_rad
        if t <= 0.0 or t >= self.duration_s:
            zero = np.zeros_like(delta)
            return Reference(self.away_rad.copy(), zero, zero.copy())
        local = t - math.floor(t / self.period_s) * self.period_s
        if local < self.move_s:
            s, ds, dds = smoothstep(local, self.move_s)
        elif local < self.move_s + self.dwell_s:
            s, ds, dds = 1.0, 0.0, 0.0
        else:
            back, dback, ddback = smoothstep(local - self.move_s - self.dwell_s, self.move_s)
            s, ds, dds = 1.0 - back, -dback, -ddback
        return Reference(self.away_rad + s * delta, ds * delta, dds * delta)

    def cartesian_position(self, t: float) -> np.ndarray:
        """Desired flange position at time t [s]: forward kinematics of q_r(t) [m]."""
        position, _ = self._kinematics.forward(self.sample(t).position_rad)
        return position


def case_trajectory(case: Case, cycle_s: float = 1e-3) -> CartesianTrajectory:
    """The experiment-1 reference of a scenario case (the same object for the same curve,
    loops, speed, times and cycle: it is read-only, and its inverse kinematics, a fifth
    of a 12 s case's run in-process, are then solved once per process)."""
    if case.curve not in CURVES:
        raise ConfigError(
            f"case {case.name}: curve must be one of {sorted(CURVES)}, got {case.curve!r}"
        )
    return _case_trajectory(
        case.curve, case.loops, case.speed, case.loop_s, case.ramp_s, cycle_s, case.name
    )


@functools.lru_cache(maxsize=8)
def _case_trajectory(
    curve: str, loops: int, speed: float, loop_s: float, ramp_s: float, cycle_s: float, name: str
) -> CartesianTrajectory:
    return CartesianTrajectory(
        CURVES[curve],
        loops=loops,
        speed=speed,
        loop_s=loop_s,
        ramp_s=ramp_s,
        cycle_s=cycle_s,
        name=f"case_{name}",
    )
