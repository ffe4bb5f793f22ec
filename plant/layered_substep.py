"""One sub-step of the arm's joints as one compiled call: friction with its layers, the
reducers' torque and the motors' side advanced.

The physics is that of :mod:`plant.friction`, :mod:`plant.strain_wave_gear` and
:mod:`plant.joint_flexibility` (their docstrings say what each term is); this module is
only its arithmetic, per joint in a loop compiled by numba, because the same arithmetic
as some forty NumPy operations on six-element arrays cost 25–30 µs a sub-step, almost
all of it the operations' dispatch; compiled, it costs about a microsecond and a half
(the call's arguments). The scalar functions of those modules that the loop calls
(:func:`elastic_torque`, :func:`hysteresis_after`, :func:`layered_friction_at`) live here
too, and are imported there: numba's cache notices an edit only in the file of the
function it compiled, so a callee in another file could change under a stale kernel.

Bits: every operation is the one the NumPy code did, in the same order, in IEEE double
precision (numba contracts nothing into fused multiply-adds without ``fastmath``, and
NumPy's error model makes a division by zero an infinity, as NumPy does, not an
exception). The transcendental functions are the C library's. NumPy's own ``tanh`` (a
SIMD kernel) rounds otherwise on every processor, so it is left to NumPy: the caller
passes tanh(q̇/v_ε) in (:func:`smoothed_directions`). NumPy's ``exp`` is the C
library's except where NumPy takes its AVX-512 kernel: there (and only there, as for the
ideal arm's bits, docs/benchmark.md) the Stribeck bump's and the hysteresis' last bits
differ from the NumPy code's; the tests run without it.

A rigid joint among flexible ones, or every joint of an arm without springs (the ideal
arm too), gets its link's torque τ − τ_f; a flexible joint's link gets the reducer's
torque and its motor side moves.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

if TYPE_CHECKING:
    from plant.friction import FrictionLayers
    from plant.joint_flexibility import FlexibleJoints

# Rows of the per-joint parameters (:attr:`LayeredSubstep.parameters`).
FLEXIBLE = 0
INVERSE_INERTIA = 1
K1 = 2
K2 = 3
K3 = 4
KNEE1 = 5
KNEE2 = 6
T1 = 7
T2 = 8
HYSTERESIS_LIMIT = 9
HYSTERESIS_STIFFNESS = 10
DAMPING = 11
HALF_BAND = 12
HOLDING_TORQUE = 13
GEAR_RATIO = 14
COULOMB = 15
VISCOUS = 16
PARAMETER_ROWS = 17

# Rows of the motor sides' state (:attr:`plant.joint_flexibility.FlexibleJoints.motor_state`).
MOTOR_ANGLE = 0
MOTOR_SPEED = 1
HYSTERESIS = 2
FOLLOWED_TWIST = 3
MOTOR_STATE_ROWS = 4

# Entries of the scalars (LayeredSubstep._constants).
SUBSTEP_S = 0
RIPPLE_FRACTION = 1
RIPPLE_PERIODS = 2
STRIBECK_RATIO = 3
STRIBECK_VELOCITY = 4

# Bits of the switches.
CURVED = 1
HYSTERETIC = 2
BANDED = 4
THERMAL = 8
ANY_FLEXIBLE = 16
EXTERNAL = 32


@njit(cache=True, error_model="numpy")
def elastic_torque(
    twist_rad: float,
    k1_nm_rad: float,
    k2_nm_rad: float,
    k3_nm_rad: float,
    knee1_rad: float,
    knee2_rad: float,
    t1_nm: float,
    t2_nm: float,
) -> float:
    """The torque the flexspline's elasticity passes at ``twist_rad`` [N·m], one joint: the
    inverse of :func:`twist_at_torque`, with its knees ``knee1_rad`` = T₁/K₁ and
    ``knee2_rad`` = knee1 + (T₂ − T₁)/K₂ computed once by the caller (:func:`knees`).
    Compiled: the sub-step below calls it per joint (:mod:`plant.strain_wave_gear`
    says what the curve is)."""
    size = abs(twist_rad)
    if size <= knee1_rad:
        torque = k1_nm_rad * size
    elif size <= knee2_rad:
        torque = t1_nm + k2_nm_rad * (size - knee1_rad)
    else:
        torque = t2_nm + k3_nm_rad * (size - knee2_rad)
    return math.copysign(torque, twist_rad)


@njit(cache=True, error_model="numpy")
def hysteresis_after(
    hysteresis_nm: float,
    twist_change_rad: float,
    limit_nm: float,
    stiffness_nm_rad: float,
) -> float:
    """τ_h after the twist changed by ``twist_change_rad`` [N·m], one joint: Dahl's
    equation solved exactly for a change of one sign,
    τ_h → s·τ_max + (τ_h − s·τ_max)·e^(−σ·|Δφ|/τ_max). ``limit_nm`` must be > 0 (a joint
    without hysteresis: any value with σ = 0, which leaves τ_h as it is). Compiled."""
    decay = math.exp(-stiffness_nm_rad * abs(twist_change_rad) / limit_nm)
    if twist_change_rad > 0.0:
        target = limit_nm
    elif twist_change_rad < 0.0:
        target = -limit_nm
    else:
        target = 0.0 * limit_nm
    return hysteresis_nm * decay + target * (1.0 - decay)


@njit(cache=True, error_model="numpy")
def layered_friction_at(
    velocity_rad_s: float,
    direction: float,
    motor_angle_rad: float,
    coulomb_nm: float,
    viscous_nm_s_rad: float,
    ripple_fraction: float,
    ripple_periods_per_motor_revolution: float,
    stribeck_ratio: float,
    stribeck_velocity_rad_s: float,
) -> float:
    """One joint's :func:`layered_friction_torque` [N·m], compiled, with ``direction`` =
    tanh(q̇/v_ε) given: NumPy's tanh (its own SIMD kernel) rounds otherwise than the C
    library's, and the plant's bits are NumPy's."""
    coulomb = coulomb_nm
    if ripple_fraction:
        periods = ripple_periods_per_motor_revolution
        coulomb = coulomb * (1.0 + ripple_fraction * math.sin(periods * motor_angle_rad))
    if stribeck_ratio != 1.0:
        bump = (stribeck_ratio - 1.0) * coulomb_nm
        ratio = velocity_rad_s / stribeck_velocity_rad_s
        coulomb = coulomb + bump * math.exp(-ratio * ratio)
    return coulomb * direction + viscous_nm_s_rad * velocity_rad_s


@njit(cache=True, error_model="numpy")
def layered_substep(
    link_positions: np.ndarray,
    link_velocities: np.ndarray,
    motor_torques: np.ndarray,
    external_torques: np.ndarray,
    braked: np.ndarray,
    directions: np.ndarray,
    motor_state: np.ndarray,
    friction_loss_j: np.ndarray,
    parameters: np.ndarray,
    constants: np.ndarray,
    switches: int,
    link_torques: np.ndarray,
) -> None:
    """One sub-step: ``link_torques`` [N·m] (what PyBullet's links get) written, the motor
    side (``motor_state``'s rows: angles [rad], speeds [rad/s], τ_h [N·m], the twist τ_h
    last followed [rad]) and the friction losses [J] advanced in place.

    ``directions`` is tanh(q̇_f/v_ε) at the friction's speeds (:func:`smoothed_directions`);
    ``braked`` which motors' brakes hold; ``external_torques`` a push on the links, read
    only with the :data:`EXTERNAL` switch. Without :data:`ANY_FLEXIBLE` there is no motor
    side: friction acts at the links' speeds and ``motor_state`` is not read."""
    substep_s = constants[SUBSTEP_S]
    flexible_arm = switches & ANY_FLEXIBLE
    for joint in range(link_torques.shape[0]):
        # Friction acts on the motor side: a flexible arm's motors (a rigid joint's motor
        # state is its link's, FlexibleJoints.follow_rigid), else the links.
        velocity = motor_state[MOTOR_SPEED, joint] if flexible_arm else link_velocities[joint]
        position = motor_state[MOTOR_ANGLE, joint] if flexible_arm else link_positions[joint]
        friction = layered_friction_at(
            velocity,
            directions[joint],
            position * parameters[GEAR_RATIO, joint],
            parameters[COULOMB, joint],
            parameters[VISCOUS, joint],
            constants[RIPPLE_FRACTION],
            constants[RIPPLE_PERIODS],
            constants[STRIBECK_RATIO],
            constants[STRIBECK_VELOCITY],
        )
        if switches & THERMAL:
            friction_loss_j[joint] += abs(friction * velocity) * substep_s
        motor_torque = motor_torques[joint]
        pushed = motor_torque
        if switches & EXTERNAL:
            pushed = motor_torque + external_torques[joint]
        if not flexible_arm or parameters[FLEXIBLE, joint] == 0.0:
            link_torques[joint] = pushed - friction
            continue
        deflection = motor_state[MOTOR_ANGLE, joint] - link_positions[joint]
        relative = velocity - link_velocities[joint]
        if switches & BANDED:
            half = parameters[HALF_BAND, joint]
            deflection = deflection - min(max(deflection, -half), half)
            if deflection == 0.0:
                relative = relative * 0.0
        k1 = parameters[K1, joint]
        if switches & CURVED:
            elastic = elastic_torque(
                deflection,
                k1,
                parameters[K2, joint],
                parameters[K3, joint],
                parameters[KNEE1, joint],
                parameters[KNEE2, joint],
                parameters[T1, joint],
                parameters[T2, joint],
            )
        else:
            elastic = k1 * deflection
        if switches & HYSTERETIC:
            hysteresis = hysteresis_after(
                motor_state[HYSTERESIS, joint],
                deflection - motor_state[FOLLOWED_TWIST, joint],
                parameters[HYSTERESIS_LIMIT, joint],
                parameters[HYSTERESIS_STIFFNESS, joint],
            )
            motor_state[HYSTERESIS, joint] = hysteresis
            motor_state[FOLLOWED_TWIST, joint] = deflection
            elastic = elastic + hysteresis
        spring = elastic + parameters[DAMPING, joint] * relative
        step = substep_s * parameters[INVERSE_INERTIA, joint]
        free = velocity + step * (motor_torque - spring - friction)
        if braked[joint]:
            grip = step * parameters[HOLDING_TORQUE, joint]
            # It sticks when it can stop the motor within the sub-step, else slips.
            free = 0.0 if abs(free) <= grip else free - math.copysign(1.0, free) * grip
        motor_state[MOTOR_SPEED, joint] = free
        motor_state[MOTOR_ANGLE, joint] = motor_state[MOTOR_ANGLE, joint] + substep_s * free
        link = spring
        if switches & EXTERNAL:
            link = spring + external_torques[joint]
        link_torques[joint] = link


class LayeredSubstep:
    """:func:`layered_substep` with one arm's parameters: called once per sub-step."""

    def __init__(
        self,
        flexible: FlexibleJoints | None,
        friction_layers: FrictionLayers,
        brake_torque_nm: np.ndarray,
        gear_ratios: np.ndarray,
        substep_s: float,
        smoothing_rad_s: float,
    ) -> None:
        count = len(gear_ratios)
        self.parameters = np.zeros((PARAMETER_ROWS, count))
        """Per joint (columns), the rows named above; the friction's rows follow the
        joints' temperature (:meth:`set_friction`)."""
        self._switches = 0
        if flexible is not None:
            flexible.fill_parameters(self.parameters)
            self._switches = flexible.switches()
        if friction_layers.thermal:
            self._switches |= THERMAL
        self.parameters[HOLDING_TORQUE] = brake_torque_nm
        self.parameters[GEAR_RATIO] = gear_ratios
        self._constants = np.array(
            [
                substep_s,
                friction_layers.ripple_fraction,
                friction_layers.ripple_periods_per_motor_revolution,
                friction_layers.stribeck_ratio,
                friction_layers.stribeck_velocity_rad_s,
            ]
        )
        self._flexible = flexible
        self._smoothing_rad_s = smoothing_rad_s
        self._link_torques = np.zeros(count)
        self._no_external = np.zeros(count)
        self._no_motor_state = np.zeros((MOTOR_STATE_ROWS, count))
        # The first call loads the compiled code (numba's cache, some 0.3 s; a first run
        # compiles it, half a second more): here, not in a process's first cycle.
        scratch = np.zeros(count)
        layered_substep(
            scratch,
            scratch,
            scratch,
            scratch,
            np.zeros(count, dtype=bool),
            scratch,
            np.zeros((MOTOR_STATE_ROWS, count)),
            np.zeros(count),
            np.zeros((PARAMETER_ROWS, count)),
            np.zeros_like(self._constants),
            0,
            np.zeros(count),
        )

    def set_friction(self, coulomb_nm: np.ndarray, viscous_nm_s_rad: np.ndarray) -> None:
        """The motor sides' Coulomb [N·m] and viscous [N·m·s/rad] friction from now on."""
        self.parameters[COULOMB] = coulomb_nm
        self.parameters[VISCOUS] = viscous_nm_s_rad

    def __call__(
        self,
        link_positions: np.ndarray,
        link_velocities: np.ndarray,
        motor_torques: np.ndarray,
        external_torques: np.ndarray | None,
        braked: np.ndarray,
        friction_loss_j: np.ndarray,
    ) -> np.ndarray:
        """The links' torques for this sub-step [N·m] (an array this object reuses: read it
        before the next call); the motor sides and ``friction_loss_j`` advanced."""
        flexible = self._flexible
        if flexible is not None:
            flexible.follow_rigid(link_positions, link_velocities)
            directions = smoothed_directions(flexible.velocities, self._smoothing_rad_s)
            motor_state = flexible.motor_state
        else:
            directions = smoothed_directions(link_velocities, self._smoothing_rad_s)
            motor_state = self._no_motor_state
        switches = self._switches
        if external_torques is None:
            external_torques = self._no_external
        else:
            switches |= EXTERNAL
        layered_substep(
            link_positions,
            link_velocities,
            motor_torques,
            external_torques,
            braked,
            directions,
            motor_state,
            friction_loss_j,
            self.parameters,
            self._constants,
            switches,
            self._link_torques,
        )
        return self._link_torques


@njit(cache=True, error_model="numpy")
def ramped_torques(
    previous_nm: np.ndarray,
    new_nm: np.ndarray,
    offsets_s: np.ndarray,
    substep_ends_s: np.ndarray,
    substep_s: float,
    shares: np.ndarray,
    ramped_nm: np.ndarray,
    applied_nm: np.ndarray,
) -> None:
    """Each sub-step's (rows of ``ramped_nm``) mean torque of each joint [N·m], the
    torque switching from ``previous_nm`` to ``new_nm`` at the joint's offset in the
    cycle [s]: share·new + (1 − share)·previous, written previous + share·(new −
    previous), where share (written to ``shares``, same shape) is the part of the sub-step
    after the switch, clipped to [0, 1]; ``applied_nm`` their mean over the cycle (rows
    summed first to last, then divided by their count). NumPy's arithmetic, per element,
    in its order."""
    substeps, joints = ramped_nm.shape
    for joint in range(joints):
        previous = previous_nm[joint]
        step = new_nm[joint] - previous
        total = 0.0
        for row in range(substeps):
            share = (substep_ends_s[row] - offsets_s[joint]) / substep_s
            # np.maximum(·, 0) then np.minimum(·, 1): NaN stays NaN, as there.
            share = share if (share >= 0.0 or share != share) else 0.0
            share = share if (share <= 1.0 or share != share) else 1.0
            shares[row, joint] = share
            torque = previous + share * step
            ramped_nm[row, joint] = torque
            total = torque if row == 0 else total + torque
        applied_nm[joint] = total / substeps


def smoothed_directions(velocities_rad_s: np.ndarray, smoothing_rad_s: float) -> np.ndarray:
    """tanh(q̇/v_ε), friction's smoothed sign, by NumPy (the ideal arm's bits)."""
    return np.tanh(velocities_rad_s / smoothing_rad_s)
