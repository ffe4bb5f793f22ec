"""Joint-space references with continuous first and second derivatives.

A trajectory is ``sample(t) -> Reference`` with analytic derivatives. All start at
rest; those with a duration also end at rest. Names for the CLI are in
:data:`TRAJECTORIES`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from contract.arm import HOME_POSE_DEG, JOINT_COUNT, JOINTS
from contract.errors import ConfigError
from controller.laws.law import Reference


def smoothstep(t: float, duration: float) -> tuple[float, float, float]:
    """Quintic 0 → 1 over [0, duration] with zero 1st and 2nd derivatives at both ends.

    Returns s, ds/dt, d²s/dt².
    """
    if t <= 0.0:
        return 0.0, 0.0, 0.0
    if t >= duration:
        return 1.0, 0.0, 0.0
    x = t / duration
    s = x**3 * (10 - 15 * x + 6 * x * x)
    ds = 30 * x * x * (1 - x) ** 2 / duration
    dds = 60 * x * (1 - x) * (1 - 2 * x) / duration**2
    return s, ds, dds


class Trajectory(Protocol):
    """What the master follows: a reference at any time of the run."""

    name: str
    """Name in results."""
    duration_s: float | None
    """Length [s] (the reference is at rest at both ends), or None: forever."""

    def sample(self, t: float) -> Reference:
        """The reference at ``t`` [s] after the start."""
        ...


@dataclass(frozen=True)
class JointTestTrajectory:
    """q_r = home + w(t) · A · sin(ω t): sines per joint under a smooth envelope w.

    The envelope rises over ``ramp_s`` and, with a duration, falls over the last
    ``ramp_s``, so the reference starts and ends at rest at ``home``.
    """

    home_rad: tuple[float, ...]
    """Centre pose [rad]."""
    amplitude_rad: tuple[float, ...]
    """Per-joint amplitude [rad]."""
    frequency_hz: tuple[float, ...]
    """Per-joint frequency [Hz]."""
    ramp_s: float = 1.0
    """Envelope rise (and fall) time [s]."""
    duration_s: float | None = None
    """Total length [s]; None repeats forever."""
    name: str = "joint_test"
    """Name in results."""

    def __post_init__(self) -> None:
        for field_name in ("home_rad", "amplitude_rad", "frequency_hz"):
            if len(getattr(self, field_name)) != JOINT_COUNT:
                raise ConfigError(f"{field_name} needs {JOINT_COUNT} values")
        if self.ramp_s <= 0:
            raise ConfigError(f"ramp must be > 0 s, got {self.ramp_s}")
        if self.duration_s is not None and self.duration_s < 2 * self.ramp_s:
            raise ConfigError(
                f"duration must be at least twice the ramp ({2 * self.ramp_s} s), "
                f"got {self.duration_s} s"
            )
        for spec, home, amplitude in zip(JOINTS, self.home_rad, self.amplitude_rad, strict=True):
            if (
                not spec.position_min_rad
                <= home - abs(amplitude)
                <= home + abs(amplitude)
                <= spec.position_max_rad
            ):
                raise ConfigError(f"{spec.name}: home ± amplitude leaves the joint limits")
        # The constant arrays of sample(), made once (not fields: equality and replace()
        # stay those of the numbers above).
        omega = 2 * np.pi * np.asarray(self.frequency_hz)
        object.__setattr__(self, "_omega", omega)
        object.__setattr__(self, "_omega_squared", omega**2)
        object.__setattr__(self, "_amplitude", np.asarray(self.amplitude_rad))
        object.__setattr__(self, "_home", np.asarray(self.home_rad))

    def sample(self, t: float) -> Reference:
        rise = smoothstep(t, self.ramp_s)
        if self.duration_s is None:
            w, dw, ddw = rise
        else:
            fall = smoothstep(self.duration_s - t, self.ramp_s)
            w = rise[0] * fall[0]
            dw = rise[1] * fall[0] - rise[0] * fall[1]
            ddw = rise[2] * fall[0] - 2 * rise[1] * fall[1] + rise[0] * fall[2]
        omega, amplitude = self._omega, self._amplitude
        sine, cosine = np.sin(omega * t), np.cos(omega * t)
        position = self._home + amplitude * w * sine
        velocity = amplitude * (dw * sine + w * omega * cosine)
        acceleration = amplitude * (
            ddw * sine + 2 * dw * omega * cosine - w * self._omega_squared * sine
        )
        return Reference(position, velocity, acceleration)


@dataclass(frozen=True)
class PointToPoint:
    """A quintic move from ``start_rad`` to ``goal_rad`` in ``duration_s``, then hold."""

    start_rad: tuple[float, ...]
    """Start pose [rad]."""
    goal_rad: tuple[float, ...]
    """Goal pose [rad]."""
    duration_s: float
    """Move time [s]."""

    def sample(self, t: float) -> Reference:
        s, ds, dds = smoothstep(t, self.duration_s)
        delta = np.asarray(self.goal_rad) - np.asarray(self.start_rad)
        return Reference(np.asarray(self.start_rad) + s * delta, ds * delta, dds * delta)


def move_duration(
    start_rad: Sequence[float], goal_rad: Sequence[float], speed_fraction=0.2
) -> float:
    """A comfortable time for a quintic move: peak speed ``speed_fraction`` of the limits [s]."""
    delta = np.abs(np.asarray(goal_rad) - np.asarray(start_rad))
    limits = np.array([j.velocity_max_rad_s for j in JOINTS]) * speed_fraction
    # A quintic's peak speed is 1.875 times its mean speed.
    return float(max(0.5, np.max(1.875 * delta / limits)))


def joint_test(duration_s: float | None) -> JointTestTrajectory:
    """The default smooth joint-space test trajectory around home (about ±20–40°)."""
    return JointTestTrajectory(
        home_rad=tuple(np.radians(HOME_POSE_DEG)),
        amplitude_rad=tuple(np.radians((30.0, 20.0, 20.0, 40.0, 30.0, 60.0))),
        frequency_hz=(0.25, 0.3, 0.35, 0.4, 0.45, 0.5),
        ramp_s=1.0 if duration_s is None or duration_s >= 2.0 else duration_s / 2,
        duration_s=duration_s,
    )


@dataclass(frozen=True)
class HoldPose:
    """Stand still at one pose: what re-enabling the drives after a fault runs.

    With ``position_rad`` None the pose is wherever the arm is when the run starts (the
    master fills it in from the encoders), so re-enabling never moves the arm.
    """

    position_rad: tuple[float, ...] | None = None
    """Pose to hold [rad]; None: the measured pose at the start of the run."""
    duration_s: float | None = None
    """How long [s]; None: until stopped."""
    name: str = "hold"
    """Name in results."""

    def sample(self, t: float) -> Reference:
        if self.position_rad is None:
            raise ConfigError("hold: the pose is not known before the run starts")
        position = np.asarray(self.position_rad, dtype=float)
        zero = np.zeros_like(position)
        return Reference(position, zero, zero)


def hold(duration_s: float | None) -> HoldPose:
    """Hold the pose the arm is in when the run starts."""
    return HoldPose(None, duration_s)


TRAJECTORIES = {"joint_test": joint_test, "hold": hold}
"""Trajectory names for ``--trajectory``: factories taking the duration [s] or None."""
