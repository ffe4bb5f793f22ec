"""Profiles: which of the arm's and drives' non-idealities a rig has, with what values.

Every non-ideality is a layer of its own where the real effect lives (the plant:
:mod:`plant.joint_flexibility`, :mod:`plant.friction`, :mod:`plant.spring_brake`, the hard
stops of :mod:`plant.truth`; the drive: :mod:`drive_emulator.current_loop`,
:mod:`drive_emulator.encoder`), off by default. A profile names a coherent set of them:

* ``ideal``: every layer off, the rig as it always was and the default, bit for bit;
* ``realistic``: every layer on with the typical values of :data:`REALISTIC` (each field's
  docstring gives its source or range).

The plant and the drives each take the profile's name (``--profile``) and build their
own layers from these numbers; a serving master switches them between runs (a start
request's ``profile``: the plant's ``sync`` names it, each drive gets it in
:data:`PROFILE_OBJECT`). This module holds numbers only, so that every role may read it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from pathlib import Path

from contract.errors import ConfigError

ARC_MINUTE_RAD = math.radians(1.0 / 60.0)
"""One arc-minute [rad]."""


@dataclass(frozen=True)
class Profile:
    """The values of every non-ideal layer; the defaults are the ideal rig's."""

    name: str = "ideal"
    """What the profile is called: one of :data:`PROFILE_NAMES`, or a profile file's
    (:mod:`contract.profile_file`)."""

    # ---------------------------------------------------------------- plant
    joint_stiffness_nm_rad: tuple[float, ...] = (0.0,) * 6
    """Harmonic-drive torsional stiffness per joint [N·m/rad], K₁ of a stiffening curve
    (below T₁); 0: rigid."""
    joint_stiffness_k2_nm_rad: tuple[float, ...] = (0.0,) * 6
    """K₂, the stiffness between T₁ and T₂ [N·m/rad]; 0: one stiffness at every torque."""
    joint_stiffness_k3_nm_rad: tuple[float, ...] = (0.0,) * 6
    """K₃, the stiffness above T₂ [N·m/rad]; 0: K₂ goes on."""
    joint_torque_t1_nm: tuple[float, ...] = (0.0,) * 6
    """T₁, where K₁ gives way to K₂ [N·m]."""
    joint_torque_t2_nm: tuple[float, ...] = (0.0,) * 6
    """T₂, where K₂ gives way to K₃ [N·m]."""
    gear_hysteresis_loss_rad: tuple[float, ...] = (0.0,) * 6
    """Width of each reducer's hysteresis loop at zero torque, the catalogues' hysteresis
    loss [rad]; 0: none."""
    gear_hysteresis_sharpness: float = 1.5
    """How sharply those loops turn at a reversal: their Dahl stiffness over K₁ (no
    catalogue gives it; :mod:`plant.strain_wave_gear`)."""
    joint_damping_nm_s_rad: tuple[float, ...] = (0.0,) * 6
    """Damping across each reducer [N·m·s/rad]."""
    lost_motion_rad: tuple[float, ...] = (0.0,) * 6
    """Total backlash of each reducer, a dead band [rad] (spur and cycloidal gears; a
    strain-wave gear has none: its lost motion is its hysteresis loop)."""
    motor_inertia_kg_m2: tuple[float | None, ...] = (None,) * 6
    """Rotor inertia through the gear [kg·m² at the joint]; None: the true robot's armature."""
    output_friction_fraction: float = 0.0
    """The share of each joint's Coulomb friction in its output bearing, on the link's side
    of the reducer (what holds a link within its lost motion)."""
    stribeck_ratio: float = 1.0
    """Breakaway over Coulomb friction; 1: no Stribeck effect."""
    stribeck_velocity_rad_s: float = 0.05
    """Speed over which friction falls from breakaway to Coulomb [rad/s at the joint]."""
    friction_ripple_fraction: float = 0.0
    """Ripple of the Coulomb friction with the motor's angle, a fraction of it."""
    friction_ripple_periods_per_motor_revolution: float = 2.0
    """Periods of that ripple per motor revolution."""
    heat_capacity_j_k: float = 0.0
    """A joint's thermal capacity [J/K]; 0: no thermal drift of friction."""
    thermal_resistance_k_w: float = 0.5
    """Joint to air [K/W]."""
    coulomb_per_kelvin: float = 0.0
    """Relative change of Coulomb friction per kelvin of warming [1/K]."""
    viscous_per_kelvin: float = 0.0
    """Relative change of viscous friction per kelvin of warming [1/K]."""
    brake_engage_s: float = 0.0
    """Holding brakes' engagement delay [s]."""
    brake_release_s: float = 0.0
    """Holding brakes' release delay [s]."""
    hard_stop_overtravel_rad: float = 0.0
    """How far beyond each joint's limit its mechanical stop sits [rad]."""

    # ---------------------------------------------------------------- drive
    current_loop_hz: float | None = None
    """Bandwidth of the drives' current loops, a first-order torque lag [Hz]; None: none."""
    torque_ripple_fraction: float = 0.0
    """Motor torque ripple (cogging), a fraction of the joint's rated torque."""
    torque_constant_error: tuple[float, ...] = (0.0,) * 6
    """Each drive's torque-constant error: the torque made is (1 + this) × asked."""
    encoder_noise_counts: float = 0.0
    """Standard deviation of the encoders' noise [counts]."""
    encoder_latency_s: float = 0.0
    """The encoders' own latency before the latch [s]."""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ConfigError(f"profile: expected a name, got {self.name!r}")
        for key in (
            "joint_stiffness_nm_rad",
            "joint_stiffness_k2_nm_rad",
            "joint_stiffness_k3_nm_rad",
            "joint_torque_t1_nm",
            "joint_torque_t2_nm",
            "gear_hysteresis_loss_rad",
            "joint_damping_nm_s_rad",
            "lost_motion_rad",
            "motor_inertia_kg_m2",
            "torque_constant_error",
        ):
            if len(getattr(self, key)) != 6:
                raise ConfigError(f"profile {self.name}: {key} needs 6 values, one per joint")


SHIPPED_DIRECTORY = Path(__file__).parent / "profiles"
"""Where the profile files shipped with the rig are (``xb4-paper.toml``: its name is
``xb4-paper``)."""

BUILT_IN_NAMES = ("ideal", "realistic")
"""The profiles defined here."""

PROFILE_NAMES = BUILT_IN_NAMES + tuple(
    sorted(path.stem for path in SHIPPED_DIRECTORY.glob("*.toml"))
)
"""The profiles every process knows by name (``--profile``, a scenario's ``profile``
key, the switch between runs): the built-in ones, then the shipped files. Any other
profile file is given by its path when a rig starts."""

LAUNCH_PROFILE_NUMBER = 255
"""The drive's profile number (:data:`PROFILE_OBJECT`) for the profile it was started
with when that is a file of the user's, not one of :data:`PROFILE_NAMES`."""

DEFAULT_PROFILE = "ideal"
"""The profile of a rig that names none: the regression tests' bit-exact one."""

IDEAL = Profile()
"""Every layer off."""

REALISTIC = Profile(
    name="realistic",
    # Strain-wave gears, sizes 25, 25, 20, 17, 17 from the base (J1–J5 at ratios over 50),
    # as Harmonic Drive's catalogue gives them (CHA series engineering data 1018854
    # 12/2015, tables 50.1–50.4: the gear sets of the CSG/CSF units): K₁, K₂, K₃ between
    # T₁ and T₂, and a hysteresis loss under 1 arc-minute, taken as 1′. J6's size 14
    # (ratio 50: K₁ 3.4·10³, K₃ 5.7·10³ N·m/rad) against an empty flange's 2.5·10⁻⁴ kg·m²
    # would ring at 590–760 Hz, beyond what four sub-steps of 0.25 ms integrate: J6 keeps
    # one stiffness, 2.5·10³ N·m/rad (503 Hz), without a loop. (A rigid J6 beside the
    # others' output-bearing friction spoilt the identification of J5 and J6: 19 % and
    # 77 % validation torque error against 2.7 % and 2.2 %; not understood yet.)
    joint_stiffness_nm_rad=(3.1e4, 3.1e4, 1.6e4, 1.0e4, 1.0e4, 0.25e4),
    joint_stiffness_k2_nm_rad=(5.0e4, 5.0e4, 2.5e4, 1.4e4, 1.4e4, 0.0),
    joint_stiffness_k3_nm_rad=(5.7e4, 5.7e4, 2.9e4, 1.6e4, 1.6e4, 0.0),
    joint_torque_t1_nm=(14.0, 14.0, 7.0, 3.9, 3.9, 0.0),
    joint_torque_t2_nm=(48.0, 48.0, 25.0, 12.0, 12.0, 0.0),
    gear_hysteresis_loss_rad=(ARC_MINUTE_RAD,) * 5 + (0.0,),
    # A modal damping ratio of 3 % at the home pose (2–4 % measured on an industrial
    # arm's joints), the hysteresis loops' on top; no backlash.
    joint_damping_nm_s_rad=(4.1, 8.1, 2.3, 0.42, 0.29, 0.048),
    # J1's identified armature is 0; a 400 W servo's rotor (0.3·10⁻⁴ kg·m²) through 81:1.
    motor_inertia_kg_m2=(0.2, None, None, None, None, None),
    # A crossed-roller output bearing's friction: some 10 % of a joint's (HD catalogues'
    # no-load running torques against the joints' Coulomb friction).
    output_friction_fraction=0.1,
    # Breakaway 1.1–1.5 × Coulomb, Stribeck speed of some 10 mrad/s at the joint
    # (harmonic-drive joints: Kennedy & Desai 2005; Wolf et al. 2018).
    stribeck_ratio=1.3,
    stribeck_velocity_rad_s=0.05,
    # Twice per wave-generator revolution, some 10 % of the Coulomb term (Tuttle &
    # Seering 1996).
    friction_ripple_fraction=0.1,
    friction_ripple_periods_per_motor_revolution=2.0,
    # A joint of a few kg of aluminium and steel (≈ 2 kJ/K) in still air (0.5 K/W): a
    # time constant of some 17 min; warm grease thins, viscous friction falls ≈ 1 %/K,
    # Coulomb less (Bittencourt & Gunnarsson 2012).
    heat_capacity_j_k=2000.0,
    thermal_resistance_k_w=0.5,
    coulomb_per_kelvin=-0.003,
    viscous_per_kelvin=-0.01,
    # Permanent-magnet servo brakes: engagement 10–50 ms, release 20–100 ms.
    brake_engage_s=0.030,
    brake_release_s=0.050,
    # Mechanical stops a few degrees beyond the software limits.
    hard_stop_overtravel_rad=math.radians(2.0),
    # Servo drives close their current loops at 1–4 kHz.
    current_loop_hz=1500.0,
    # Cogging and ripple of a few per cent of rated torque.
    torque_ripple_fraction=0.02,
    # Torque constants within their ±5 % tolerance, one per drive.
    torque_constant_error=(0.03, -0.02, 0.015, -0.025, 0.02, -0.01),
    # A count of noise on a 17-bit encoder; serial absolute encoders (BiSS-C, EnDat 2.2)
    # answer some 10–60 µs after the request.
    encoder_noise_counts=1.0,
    encoder_latency_s=30e-6,
)
"""Every layer on, with the typical values its comments cite."""

PROFILES = {profile.name: profile for profile in (IDEAL, REALISTIC)}

PROFILE_OBJECT = 0x2000
"""The emulated drive's manufacturer-specific object (subindex 0, UNSIGNED8) holding its
profile's number, the index in :data:`PROFILE_NAMES` (or :data:`LAUNCH_PROFILE_NUMBER`):
the master writes it by SDO to switch a running rig's drives (not while a drive's
operation is enabled)."""


def profile_named(name: str) -> Profile:
    """The profile called ``name`` (built in or shipped), or a ConfigError that lists the
    names."""
    if name in PROFILES:
        return PROFILES[name]
    if isinstance(name, str) and name in PROFILE_NAMES:
        from contract.profile_file import read_profile_file

        return read_profile_file(SHIPPED_DIRECTORY / f"{name}.toml")
    raise ConfigError(f"profile: expected one of {list(PROFILE_NAMES)}, got {name!r}")


def profile_number(profile: Profile) -> int:
    """The number a drive reports for ``profile`` (:data:`PROFILE_OBJECT`)."""
    if profile.name in PROFILE_NAMES:
        return PROFILE_NAMES.index(profile.name)
    return LAUNCH_PROFILE_NUMBER


def with_overrides(profile: Profile, overrides: dict) -> Profile:
    """``profile`` with some of its values replaced (a scenario's ``[layers]`` table,
    ``--layers``): keys are :class:`Profile` fields but ``name``; a per-joint value is a
    list of 6. The layers check their ranges when they are built."""
    if not isinstance(overrides, dict):
        raise ConfigError(f"layers: expected a table of profile values, got {overrides!r}")
    known = {f.name: f for f in fields(Profile) if f.name != "name"}
    changes = {}
    for key, value in overrides.items():
        if key not in known:
            raise ConfigError(f"layers: unknown key {key!r}; expected one of {sorted(known)}")
        default = getattr(IDEAL, key)
        if isinstance(default, tuple):
            if not isinstance(value, (list, tuple)) or len(value) != len(default):
                raise ConfigError(
                    f"layers: {key} expected {len(default)} values, one per joint, got {value!r}"
                )
            value = tuple(value)
            entries = value
        else:
            entries = (value,)
        for entry in entries:
            number = isinstance(entry, (int, float)) and not isinstance(entry, bool)
            if not (number and math.isfinite(entry)) and not (entry is None and key in NULLABLE):
                raise ConfigError(f"layers: {key} expected numbers, got {value!r}")
        changes[key] = value
    return replace(profile, **changes)


NULLABLE = frozenset({"motor_inertia_kg_m2", "current_loop_hz"})
"""Profile values that may be None (the robot's own armature, no current-loop lag)."""
