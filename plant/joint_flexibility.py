"""Harmonic-drive joints: the motor and the link on either side of the reducer's twist.

A strain-wave reducer is the softest part of a small arm: the flexspline twists under
load, so the motor (where the encoder and the holding brake sit) and the link do not
turn together. Each flexible joint is a two-mass system,

    I_m·θ̈_m = τ_motor − τ_s − τ_f(θ̇_m) − τ_brake,
    τ_s = τ_e(dz(θ_m − q)) + τ_h + d·(θ̇_m − q̇),

with θ_m the motor's angle divided by the gear ratio [rad at the joint], I_m the rotor's
inertia reflected through the gear (the joint's armature) and d the damping across the
reducer. τ_e is the flexspline's elasticity: one stiffness k, or the catalogue's three
slopes K₁, K₂, K₃ between the torques T₁ and T₂ (:mod:`plant.strain_wave_gear`); τ_h the
hysteresis of the mesh, a loop of the catalogue's width (the *hysteresis loss*) that a
strain-wave gear has in place of backlash. ``dz`` is a dead band of total width
``lost_motion_rad`` in which the reducer carries no torque (and no damping): the backlash
of spur or cycloidal gears, off in a strain-wave gear. The link, PyBullet's rigid arm
without armature, gets τ_s; friction acts on the motor side, where a harmonic drive's
losses mostly are (wave-generator bearing, tooth meshing).

The motor side is integrated semi-implicitly per sub-step (the speed first, the angle
with the new speed; :mod:`plant.layered_substep` computes it); the brake holds the
motor, a Coulomb torque of at most its holding torque, stick or slip decided per
sub-step. The spring is explicit on the link side, so a joint whose mode rings faster
than :data:`MAX_MODE_PHASE_PER_SUBSTEP` radians per sub-step at its stiffest (the
steepest slope of τ_e) is refused (see
:meth:`FlexibleJoints.check_integrable`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from contract.errors import ConfigError
from plant import layered_substep as substep
from plant.strain_wave_gear import (
    DEFAULT_SHARPNESS,
    hysteresis_torque_for_loss,
    knees,
    twist_at_torque,
)

MAX_STIFFNESS_NM_RAD = 1e6
"""Stiffest reducer accepted [N·m/rad] (a size-65 harmonic drive is about 10⁵)."""

MAX_LOST_MOTION_RAD = math.radians(10.0 / 60.0)
"""Widest lost motion accepted: 10 arc-minutes [rad]."""

MAX_HYSTERESIS_LOSS_RAD = math.radians(10.0 / 60.0)
"""Widest hysteresis loop accepted at zero torque: 10 arc-minutes [rad]."""

MAX_MODE_PHASE_PER_SUBSTEP = 1.0
"""Largest ω·Δt of a joint's spring mode the explicit coupling integrates stably [rad]
(symplectic Euler's bound is 2; half of it leaves room for the coupling between joints)."""


@dataclass(frozen=True)
class JointFlexibility:
    """Per joint: 0 stiffness for a rigid joint (every joint rigid: the ideal arm)."""

    stiffness_nm_rad: tuple[float, ...] = (0.0,) * 6
    """Torsional stiffness of the reducer [N·m/rad], K₁ of a stiffening curve (below T₁);
    0: rigid."""
    damping_nm_s_rad: tuple[float, ...] = (0.0,) * 6
    """Damping across the reducer [N·m·s/rad]."""
    lost_motion_rad: tuple[float, ...] = (0.0,) * 6
    """Total width of the dead band (backlash, lost motion) [rad]."""
    motor_inertia_kg_m2: tuple[float | None, ...] = (None,) * 6
    """Rotor inertia reflected through the gear [kg·m² at the joint]; None: the true
    robot's armature for that joint."""
    output_friction_nm: tuple[float, ...] = (0.0,) * 6
    """Coulomb friction of the output bearing, on the link's side of the spring [N·m]: part
    of the joint's Coulomb friction (the motor side keeps the rest). It holds a link in
    its dead band; PyBullet applies it implicitly (a velocity motor to 0 capped at it),
    which stays stable on the lightest link."""
    stiffness_k2_nm_rad: tuple[float, ...] = (0.0,) * 6
    """K₂, the stiffness between T₁ and T₂ [N·m/rad]; 0: one stiffness for every torque."""
    stiffness_k3_nm_rad: tuple[float, ...] = (0.0,) * 6
    """K₃, the stiffness above T₂ [N·m/rad]; 0: K₂ goes on above T₂."""
    torque_t1_nm: tuple[float, ...] = (0.0,) * 6
    """T₁, where K₁ gives way to K₂ [N·m]."""
    torque_t2_nm: tuple[float, ...] = (0.0,) * 6
    """T₂, where K₂ gives way to K₃ [N·m]."""
    hysteresis_loss_rad: tuple[float, ...] = (0.0,) * 6
    """The width of the mesh's hysteresis loop at zero torque [rad] (the catalogue's
    hysteresis loss); 0: no hysteresis."""
    hysteresis_sharpness: float = DEFAULT_SHARPNESS
    """The loop's Dahl stiffness σ over K₁: how sharply it turns at a reversal
    (:mod:`plant.strain_wave_gear`)."""

    def __post_init__(self) -> None:
        count = len(self.stiffness_nm_rad)
        for name in (
            "damping_nm_s_rad",
            "lost_motion_rad",
            "motor_inertia_kg_m2",
            "output_friction_nm",
            "stiffness_k2_nm_rad",
            "stiffness_k3_nm_rad",
            "torque_t1_nm",
            "torque_t2_nm",
            "hysteresis_loss_rad",
        ):
            if len(getattr(self, name)) != count:
                raise ConfigError(
                    f"flexibility: {name} has {len(getattr(self, name))} values, "
                    f"stiffness_nm_rad {count}"
                )
        for joint in range(count):
            k = self.stiffness_nm_rad[joint]
            d = self.damping_nm_s_rad[joint]
            b = self.lost_motion_rad[joint]
            inertia = self.motor_inertia_kg_m2[joint]
            if not 0.0 <= k <= MAX_STIFFNESS_NM_RAD:
                raise ConfigError(
                    f"J{joint + 1}: stiffness must be in [0, {MAX_STIFFNESS_NM_RAD:g}] N·m/rad, "
                    f"got {k}"
                )
            if not 0.0 <= d <= 1e4:
                raise ConfigError(f"J{joint + 1}: damping must be in [0, 1e4] N·m·s/rad, got {d}")
            if not 0.0 <= b <= MAX_LOST_MOTION_RAD:
                raise ConfigError(
                    f"J{joint + 1}: lost motion must be in [0, 10] arc-minutes, got "
                    f"{math.degrees(b) * 60:g}'"
                )
            if not 0.0 <= self.output_friction_nm[joint] <= 1e3:
                raise ConfigError(
                    f"J{joint + 1}: output friction must be in [0, 1000] N·m, got "
                    f"{self.output_friction_nm[joint]}"
                )
            if inertia is not None and not 0.0 < inertia <= 100.0:
                raise ConfigError(
                    f"J{joint + 1}: motor inertia must be in (0, 100] kg·m², got {inertia}"
                )
            self._check_curve(joint)
        if not 0.0 < self.hysteresis_sharpness <= 100.0:
            raise ConfigError(
                f"flexibility: hysteresis sharpness must be in (0, 100], got "
                f"{self.hysteresis_sharpness}"
            )

    def _check_curve(self, joint: int) -> None:
        """The stiffening curve and the hysteresis of one joint, if it has them."""
        where = f"J{joint + 1}"
        k1 = self.stiffness_nm_rad[joint]
        k2, k3 = self.stiffness_k2_nm_rad[joint], self.stiffness_k3_nm_rad[joint]
        t1, t2 = self.torque_t1_nm[joint], self.torque_t2_nm[joint]
        loss = self.hysteresis_loss_rad[joint]
        for name, value in (("K2", k2), ("K3", k3)):
            if not 0.0 <= value <= MAX_STIFFNESS_NM_RAD:
                raise ConfigError(
                    f"{where}: {name} must be in [0, {MAX_STIFFNESS_NM_RAD:g}] N·m/rad, got {value}"
                )
        if (k2 > 0.0 or loss > 0.0) and k1 == 0.0:
            raise ConfigError(f"{where}: a stiffening curve or hysteresis needs K1 > 0 (rigid)")
        if k2 > 0.0 and not 0.0 < t1 <= 1e4:
            raise ConfigError(f"{where}: K2 needs T1 in (0, 1e4] N·m, got {t1}")
        if k3 > 0.0 and (k2 == 0.0 or not t1 < t2 <= 1e4):
            raise ConfigError(
                f"{where}: K3 needs K2 and T2 in (T1, 1e4] N·m, got K2 {k2}, T1 {t1}, T2 {t2}"
            )
        if not 0.0 <= loss <= MAX_HYSTERESIS_LOSS_RAD:
            raise ConfigError(
                f"{where}: hysteresis loss must be in [0, 10] arc-minutes, got "
                f"{math.degrees(loss) * 60:g}'"
            )

    @property
    def flexible(self) -> np.ndarray:
        """Which joints are flexible."""
        return np.asarray(self.stiffness_nm_rad) > 0.0

    @property
    def ideal(self) -> bool:
        """Whether every joint is rigid."""
        return not self.flexible.any()


def dead_band(deflection_rad: np.ndarray, width_rad: np.ndarray) -> np.ndarray:
    """The deflection the spring feels: 0 inside the band, measured from its edge outside
    (what the sub-step computes per joint, :mod:`plant.layered_substep`)."""
    half = 0.5 * width_rad
    return deflection_rad - np.minimum(np.maximum(deflection_rad, -half), half)


class FlexibleJoints:
    """The motor side of every flexible joint, with explicit state.

    Rigid joints are carried along with zero stiffness and ignored: their motor state
    is the link's (:meth:`encoder_state`).
    """

    def __init__(self, config: JointFlexibility, armature_kg_m2: Sequence[float]) -> None:
        self.config = config
        self.mask = config.flexible
        """Which joints are flexible."""
        self.output_friction = np.where(self.mask, config.output_friction_nm, 0.0)
        """The link side's Coulomb friction [N·m] (0 on rigid joints)."""
        self.stiffness = np.asarray(config.stiffness_nm_rad, dtype=float)
        self.damping = np.asarray(config.damping_nm_s_rad, dtype=float)
        self.lost_motion = np.asarray(config.lost_motion_rad, dtype=float)
        self.inertia = np.array(
            [
                armature if given is None else given
                for given, armature in zip(config.motor_inertia_kg_m2, armature_kg_m2, strict=True)
            ],
            dtype=float,
        )
        for joint in np.flatnonzero(self.mask & ~(self.inertia > 0.0)):
            raise ConfigError(
                f"J{joint + 1}: a flexible joint needs a motor inertia > 0 (the true robot's "
                "armature is 0 there): give it"
            )
        self._inverse_inertia = np.where(self.mask, 1.0 / np.where(self.mask, self.inertia, 1.0), 0)
        self._all_flexible = bool(self.mask.all())
        self._half_band = 0.5 * self.lost_motion if self.lost_motion.any() else None
        """Half the dead band [rad]; None when there is none (the arithmetic skips it)."""
        self.motor_state = np.zeros((substep.MOTOR_STATE_ROWS, len(self.mask)))
        """The motor sides' state, per joint: rows :attr:`positions`, :attr:`velocities`,
        :attr:`hysteresis_nm` and the twist the hysteresis last followed [rad]; changed in
        place, by :func:`plant.layered_substep.layered_substep` each sub-step."""
        self._build_curve(config)

    @property
    def positions(self) -> np.ndarray:
        """Motor angles divided by the gear ratio [rad at the joint]."""
        return self.motor_state[substep.MOTOR_ANGLE]

    @property
    def velocities(self) -> np.ndarray:
        """Motor speeds divided by the gear ratio [rad/s at the joint]."""
        return self.motor_state[substep.MOTOR_SPEED]

    @property
    def hysteresis_nm(self) -> np.ndarray:
        """The mesh's hysteresis torque τ_h now [N·m] (0 without a loop)."""
        return self.motor_state[substep.HYSTERESIS]

    def _build_curve(self, config: JointFlexibility) -> None:
        """The stiffening curves' and hysteresis loops' arrays, per joint. A joint with one
        stiffness has K₂ = K₃ = k and T₁ = T₂ = 0 (the curve's third piece is then k·φ, to
        the bit), a rigid one 1s (its torque is masked out)."""
        k1 = np.where(self.mask, self.stiffness, 1.0)
        given2 = np.asarray(config.stiffness_k2_nm_rad, dtype=float)
        given3 = np.asarray(config.stiffness_k3_nm_rad, dtype=float)
        self._curved = bool((given2 > 0.0).any())
        """Whether any joint stiffens with its torque (else one k each, the old bits)."""
        self._k1 = k1
        curved, steepens = given2 > 0.0, given3 > 0.0
        self._k2 = np.where(curved, given2, k1)
        self._k3 = np.where(steepens, given3, self._k2)
        self._t1 = np.where(curved, config.torque_t1_nm, 0.0)
        # Without K₃, K₂ goes on: T₂ = T₁ in the twist, its knee never reached.
        self._t2 = np.where(steepens, config.torque_t2_nm, self._t1)
        self._knee1, knee2 = knees(self._k1, self._k2, self._t1, self._t2)
        self._knee2 = np.where(curved & ~steepens, np.inf, knee2)
        loss = np.asarray(config.hysteresis_loss_rad, dtype=float)
        self._hysteretic = bool((loss > 0.0).any())
        """Whether any joint's mesh has a hysteresis loop."""
        self._hysteresis_limit = np.where(loss > 0.0, hysteresis_torque_for_loss(k1, loss), 1.0)
        self._hysteresis_stiffness = np.where(loss > 0.0, config.hysteresis_sharpness * k1, 0.0)
        self.stiffest_nm_rad = np.where(
            self.mask, np.maximum(np.maximum(self._k1, self._k2), self._k3), 0.0
        )
        """Each joint's stiffest slope of its elastic curve, what the sub-step must follow
        [N·m/rad] (0 on rigid joints). A hysteresis loop is stiffer for a moment after a
        reversal (by up to 2σ), but only over a twist of a fraction of its width and by a
        torque bounded by ± τ_max: four sub-steps give the realistic gears' swing within
        3 % of sixteen (tests/plant/test_strain_wave_gear.py)."""

    def reset(self, link_positions, link_velocities, static_torques_nm) -> None:
        """Start in static equilibrium: each spring wound up to carry ``static_torques_nm``
        (gravity at the pose), in contact on that side of its dead band, its hysteresis
        loop at rest (τ_h = 0)."""
        torque = np.asarray(static_torques_nm, dtype=float)
        if self._curved:
            elastic = twist_at_torque(torque, self._k1, self._k2, self._k3, self._t1, self._t2)
            wind = np.where(self.mask, elastic, 0.0)
        else:
            wind = np.where(self.mask, torque / np.where(self.mask, self.stiffness, 1.0), 0.0)
        self.motor_state[substep.FOLLOWED_TWIST] = wind
        self.motor_state[substep.HYSTERESIS] = 0.0
        wind += np.where(torque >= 0.0, 0.5, -0.5) * self.lost_motion
        linked = np.asarray(link_positions)
        self.motor_state[substep.MOTOR_ANGLE] = np.where(self.mask, linked + wind, linked)
        self.motor_state[substep.MOTOR_SPEED] = link_velocities

    def fill_parameters(self, parameters: np.ndarray) -> None:
        """Write the reducers' rows of the sub-step's parameters
        (:func:`plant.layered_substep.layered_substep`)."""
        rows = {
            substep.FLEXIBLE: self.mask,
            substep.INVERSE_INERTIA: self._inverse_inertia,
            substep.K1: self._k1,
            substep.K2: self._k2,
            substep.K3: self._k3,
            substep.KNEE1: self._knee1,
            substep.KNEE2: self._knee2,
            substep.T1: self._t1,
            substep.T2: self._t2,
            substep.HYSTERESIS_LIMIT: self._hysteresis_limit,
            substep.HYSTERESIS_STIFFNESS: self._hysteresis_stiffness,
            substep.DAMPING: self.damping,
            substep.HALF_BAND: 0.5 * self.lost_motion,
        }
        for row, values in rows.items():
            parameters[row] = values

    def switches(self) -> int:
        """The sub-step's switches for these reducers
        (:func:`plant.layered_substep.layered_substep`)."""
        return (
            substep.ANY_FLEXIBLE
            | (substep.CURVED if self._curved else 0)
            | (substep.HYSTERETIC if self._hysteretic else 0)
            | (substep.BANDED if self._half_band is not None else 0)
        )

    def follow_rigid(self, link_positions, link_velocities) -> None:
        """Rigid joints' motor state is their link's."""
        if self._all_flexible:
            return
        rigid = ~self.mask
        self.motor_state[substep.MOTOR_ANGLE, rigid] = np.asarray(link_positions)[rigid]
        self.motor_state[substep.MOTOR_SPEED, rigid] = np.asarray(link_velocities)[rigid]

    def mode_frequencies_rad_s(
        self, link_inertia_kg_m2: np.ndarray, stiffness_nm_rad: np.ndarray | None = None
    ) -> np.ndarray:
        """ω = √(k·(1/I_m + 1/I_l)) of each flexible joint against a link inertia [rad/s];
        k its low-torque stiffness K₁ unless given (e.g. :attr:`stiffest_nm_rad`)."""
        link = np.asarray(link_inertia_kg_m2, dtype=float)
        stiffness = self.stiffness if stiffness_nm_rad is None else stiffness_nm_rad
        return np.sqrt(stiffness * (self._inverse_inertia + 1.0 / link))

    def check_integrable(self, link_inertia_kg_m2: np.ndarray, substep_s: float) -> None:
        """Refuse a spring whose mode the sub-step cannot follow (explicit coupling)."""
        omega = self.mode_frequencies_rad_s(link_inertia_kg_m2, self.stiffest_nm_rad)
        for joint in np.flatnonzero(self.mask & (omega * substep_s > MAX_MODE_PHASE_PER_SUBSTEP)):
            limit_hz = MAX_MODE_PHASE_PER_SUBSTEP / substep_s / (2 * math.pi)
            raise ConfigError(
                f"J{joint + 1}: a stiffness of {self.stiffest_nm_rad[joint]:g} N·m/rad rings at "
                f"{omega[joint] / (2 * math.pi):.0f} Hz against the link's "
                f"{link_inertia_kg_m2[joint]:.2e} kg·m² and the motor's "
                f"{self.inertia[joint]:.2e} kg·m²; sub-steps of {substep_s * 1e3:g} ms follow "
                f"at most {limit_hz:.0f} Hz (more sub-steps, or a softer joint)"
            )
