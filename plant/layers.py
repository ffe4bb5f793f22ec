"""The plant's layers a profile turns on (:mod:`contract.profile`), built from its numbers."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from contract.arm import JOINTS
from contract.profile import Profile
from plant.friction import FrictionLayers, drift_factors
from plant.joint_flexibility import JointFlexibility
from plant.spring_brake import BrakeTiming
from plant.truth import TrueRobot, with_hard_stops

if TYPE_CHECKING:  # PyBullet prints a banner on import: not for those that only build layers
    from plant.arm import ArmPlant


@dataclass(frozen=True)
class PlantLayers:
    """What :class:`~plant.arm.ArmPlant` and :func:`~plant.truth.build_true_robot` take."""

    flexibility: JointFlexibility
    """The reducers' twist and lost motion."""
    friction_layers: FrictionLayers
    """Stribeck, ripple and thermal drift of friction."""
    brake_timing: BrakeTiming
    """The brakes' delays."""
    hard_stop_overtravel_rad: float
    """Where the hard stops sit beyond the limits [rad]."""

    def arm_options(self) -> dict:
        """Keyword arguments of :class:`~plant.arm.ArmPlant`."""
        return {
            "flexibility": self.flexibility,
            "friction_layers": self.friction_layers,
            "brake_timing": self.brake_timing,
        }


def plant_layers(
    profile: Profile,
    brake_engage_s: float | None = None,
    brake_release_s: float | None = None,
    warm_k: float | None = None,
) -> PlantLayers:
    """The profile's plant layers; a brake delay or a joints' starting temperature rise
    ``warm_k`` [K] given here overrides the profile's."""
    return PlantLayers(
        flexibility=JointFlexibility(
            stiffness_nm_rad=profile.joint_stiffness_nm_rad,
            damping_nm_s_rad=profile.joint_damping_nm_s_rad,
            lost_motion_rad=profile.lost_motion_rad,
            motor_inertia_kg_m2=profile.motor_inertia_kg_m2,
            output_friction_nm=tuple(
                profile.output_friction_fraction * joint.coulomb_nm for joint in JOINTS
            ),
            stiffness_k2_nm_rad=profile.joint_stiffness_k2_nm_rad,
            stiffness_k3_nm_rad=profile.joint_stiffness_k3_nm_rad,
            torque_t1_nm=profile.joint_torque_t1_nm,
            torque_t2_nm=profile.joint_torque_t2_nm,
            hysteresis_loss_rad=profile.gear_hysteresis_loss_rad,
            hysteresis_sharpness=profile.gear_hysteresis_sharpness,
        ),
        friction_layers=FrictionLayers(
            stribeck_ratio=profile.stribeck_ratio,
            stribeck_velocity_rad_s=profile.stribeck_velocity_rad_s,
            ripple_fraction=profile.friction_ripple_fraction,
            ripple_periods_per_motor_revolution=profile.friction_ripple_periods_per_motor_revolution,
            heat_capacity_j_k=profile.heat_capacity_j_k,
            thermal_resistance_k_w=profile.thermal_resistance_k_w,
            coulomb_per_kelvin=profile.coulomb_per_kelvin,
            viscous_per_kelvin=profile.viscous_per_kelvin,
            initial_rise_k=0.0 if warm_k is None else warm_k,
        ),
        brake_timing=BrakeTiming(
            profile.brake_engage_s if brake_engage_s is None else brake_engage_s,
            profile.brake_release_s if brake_release_s is None else brake_release_s,
        ),
        hard_stop_overtravel_rad=profile.hard_stop_overtravel_rad,
    )


def check_springs(
    layers: PlantLayers,
    robot: TrueRobot,
    positions_rad: np.ndarray,
    substep_s: float,
) -> None:
    """Refuse a reducer whose mode the plant's sub-steps cannot follow at ``positions_rad``
    (what the plant checks when it resets there), before any process starts: against the
    link inertias pinocchio gives with the other joints free."""
    import pinocchio

    from plant.joint_flexibility import FlexibleJoints

    if layers.flexibility.ideal:
        return
    model = pinocchio.buildModelFromXML(robot.urdf)
    data = model.createData()
    mass = pinocchio.crba(model, data, np.asarray(positions_rad, dtype=float))
    mass = np.triu(mass) + np.triu(mass, 1).T
    link_inertia = 1.0 / np.diag(np.linalg.inv(mass))
    FlexibleJoints(layers.flexibility, robot.rotor_inertia_kg_m2).check_integrable(
        link_inertia, substep_s
    )


def rigid_equivalent(robot: TrueRobot, layers: PlantLayers) -> TrueRobot:
    """The rigid arm closest to ``robot`` with ``layers``: what a rigid model could at best
    identify. A flexible joint's motor inertia as its armature, friction at the joints'
    starting temperature; the reducers' twist, lost motion, the Stribeck bump, the ripple
    and the drive's layers have no counterpart in it."""
    flexibility = layers.flexibility
    armature = np.array(
        [
            own if given is None or stiffness == 0.0 else given
            for own, given, stiffness in zip(
                robot.rotor_inertia_kg_m2,
                flexibility.motor_inertia_kg_m2,
                flexibility.stiffness_nm_rad,
                strict=True,
            )
        ]
    )
    coulomb, viscous = drift_factors(
        layers.friction_layers, np.full(len(armature), layers.friction_layers.initial_rise_k)
    )
    # The output bearing's share does not drift (the plant warms the motor side's).
    bearing = np.where(flexibility.flexible, flexibility.output_friction_nm, 0.0)
    return dataclasses.replace(
        robot,
        rotor_inertia_kg_m2=armature,
        coulomb_nm=bearing + (robot.coulomb_nm - bearing) * coulomb,
        viscous_nm_s_rad=robot.viscous_nm_s_rad * viscous,
    )


def switch_profile(arm: ArmPlant, profile: Profile) -> None:
    """Give ``arm`` the layers of ``profile`` (its hard stops too), reset where it stands."""
    layers = plant_layers(profile)
    robot = with_hard_stops(arm.robot, layers.hard_stop_overtravel_rad)
    arm.set_layers(robot, **layers.arm_options())
