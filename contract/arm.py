"""Facts about the emulated arm, an XB4-like 6-DoF manipulator.

One place for the numbers every process needs: joint limits, gear ratios, encoder
resolution, motor torque ratings and the friction of the true robot. Kinematic and
inertial data live in the URDF (:data:`URDF_PATH`); this module holds what a URDF
cannot say. Sources and choices are documented in the README ("The arm").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

JOINT_COUNT = 6
"""Number of actuated joints (and of EtherCAT slaves)."""

JOINT_NAMES = ("joint1", "joint2", "joint3", "joint4", "joint5", "joint6")
"""URDF names of the actuated joints, base to flange."""

FLANGE_FRAME = "flange"
"""URDF link (and pinocchio frame) of the tool flange."""

URDF_PATH = Path(str(resources.files("contract") / "robot" / "xb4.urdf"))
"""The nominal CAD model, read by pinocchio (controller) and PyBullet (plant)."""

HOME_POSE_DEG = (0.0, 20.0, -10.0, 0.0, 60.0, 0.0)
"""The rig's home pose [deg]: upper arm leaning forward, tool pitched down. The plant
starts here by default and the joint test trajectory is centred on it."""

ENCODER_COUNTS_PER_MOTOR_REV = 1 << 17
"""17-bit absolute motor encoder [counts / motor revolution]."""


def _deg(values: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(math.radians(v) for v in values)


@dataclass(frozen=True)
class JointSpec:
    """What one joint and its drive train are."""

    name: str
    """URDF joint name."""
    position_min_rad: float
    """Lower position limit [rad]."""
    position_max_rad: float
    """Upper position limit [rad]."""
    velocity_max_rad_s: float
    """Velocity limit [rad/s]."""
    acceleration_max_rad_s2: float
    """Acceleration limit [rad/s²]."""
    gear_ratio: float
    """Motor revolutions per joint revolution."""
    motor_rated_torque_nm: float
    """Motor rated torque, CiA 402 object 0x6076 [N·m at the motor]."""
    max_torque_per_mille: int
    """Peak torque, CiA 402 object 0x6072 [per mille of rated]."""
    coulomb_nm: float
    """Coulomb friction of the true robot [N·m at the joint]."""
    viscous_nm_s_rad: float
    """Viscous friction of the true robot [N·m·s/rad at the joint]."""
    rotor_inertia_kg_m2: float
    """Rotor inertia reflected through the gear (armature) [kg·m² at the joint]."""

    @property
    def rated_torque_nm(self) -> float:
        """Rated torque at the joint [N·m] (gear efficiency taken as 1)."""
        return self.motor_rated_torque_nm * self.gear_ratio

    @property
    def max_torque_nm(self) -> float:
        """Peak torque at the joint [N·m]."""
        return self.rated_torque_nm * self.max_torque_per_mille / 1000.0

    @property
    def counts_per_rad(self) -> float:
        """Encoder counts per radian of joint travel."""
        return ENCODER_COUNTS_PER_MOTOR_REV * self.gear_ratio / (2.0 * math.pi)


_POSITION_MIN = _deg((-170.0, -84.0, -188.0, -170.0, -117.0, -360.0))
_POSITION_MAX = _deg((170.0, 130.0, 50.0, 170.0, 117.0, 360.0))
_VELOCITY_MAX = _deg((310.0, 240.0, 310.0, 250.0, 295.0, 500.0))
_ACCELERATION_MAX = _deg((1500.0, 1500.0, 1500.0, 1750.0, 1500.0, 2500.0))
_GEAR_RATIO = (81.0, 81.0, 81.0, 72.857, 81.0, 50.0)
# Motor rated torques [N·m at the motor], standard servo ratings (400/200/100/50 W class):
# the worst static gravity load with a 1.2 kg payload is under 60 % of the rated joint
# torque (J2 42 %, J3 20 %); J1 is sized for friction at 2 rad/s plus 10 rad/s² of the
# stretched arm (47 %), J4-J6 for friction at 2 rad/s (44 %, 21 %, 30 %). See docs/arm.md.
_MOTOR_RATED_TORQUE = (1.27, 1.27, 0.64, 0.32, 0.32, 0.16)
_MAX_TORQUE_PER_MILLE = (3000, 3000, 3000, 3000, 3000, 3000)
_COULOMB = (9.35, 11.64, 4.77, 3.63, 2.58, 1.78)
_VISCOUS = (7.81, 13.27, 7.86, 3.35, 1.42, 0.319)
_ROTOR_INERTIA = (0.0, 3.556, 0.344, 0.148, 0.0486, 0.0338)

JOINTS: tuple[JointSpec, ...] = tuple(
    JointSpec(
        name=JOINT_NAMES[i],
        position_min_rad=_POSITION_MIN[i],
        position_max_rad=_POSITION_MAX[i],
        velocity_max_rad_s=_VELOCITY_MAX[i],
        acceleration_max_rad_s2=_ACCELERATION_MAX[i],
        gear_ratio=_GEAR_RATIO[i],
        motor_rated_torque_nm=_MOTOR_RATED_TORQUE[i],
        max_torque_per_mille=_MAX_TORQUE_PER_MILLE[i],
        coulomb_nm=_COULOMB[i],
        viscous_nm_s_rad=_VISCOUS[i],
        rotor_inertia_kg_m2=_ROTOR_INERTIA[i],
    )
    for i in range(JOINT_COUNT)
)
"""The six joints, base to flange."""
