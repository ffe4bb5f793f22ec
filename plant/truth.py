"""The true robot: the nominal URDF made imperfect, as a real arm is.

Built from the nominal CAD model by seeded, documented changes:

* each moving link's mass scaled by U(1 − p, 1 + p), its centre of mass moved by
  U(−c, c) per axis, and its principal moments of inertia scaled by U(1 − p, 1 + p)
  (redrawn until the triangle inequality of a physical body holds);
  p = ``inertia_perturbation`` (default 10 %), c = ``com_perturbation_m`` (5 mm);
* each joint's rotor inertia reflected through its gear (armature: the catalogue
  value ``JointSpec.rotor_inertia_kg_m2`` scaled by U(1 − p, 1 + p)), added to the
  diagonal of the mass matrix by the plant (PyBullet has no armature, and a
  link-mounted rotor cannot stand in for it: a body with 3.6 kg·m² about one axis
  and almost none about the others breaks the triangle inequality PyBullet checks);
* a payload on the flange: a point-like mass (a 3 cm sphere) at an offset from the
  flange frame; mass 0 is allowed (a 1 µg stand-in keeps PyBullet's link valid);
  :func:`with_payload` gives the same robot with another payload (a payload change
  injected at run time), everything else unchanged;
* friction per joint from :mod:`contract.arm` (applied by the plant, not in the URDF);
* the joints' hard stops: the URDF's limits, where PyBullet stops a joint dead (an
  inelastic, rigid constraint); at the limits of :mod:`contract.arm` by default, or
  ``hard_stop_overtravel_rad`` beyond them (a real arm's mechanical stops sit a few
  degrees past its software limits).

The controller never sees any of this; tests and reports use it as ground truth.
"""

from __future__ import annotations

import dataclasses
import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from contract.arm import FLANGE_FRAME, JOINTS, URDF_PATH
from contract.errors import ConfigError

PAYLOAD_LINK = "payload"
"""Name of the payload link the true robot adds to the flange."""

MAX_OVERTRAVEL_RAD = math.radians(10.0)
"""Farthest a hard stop may sit beyond a joint's limit [rad]."""

_MIN_MASS_KG = 1e-6
_SPHERE_RADIUS_M = 0.03


@dataclass(frozen=True)
class LinkInertia:
    """Inertial parameters of one link, in the link frame."""

    name: str
    """URDF link name."""
    mass_kg: float
    """Mass [kg]."""
    com_m: tuple[float, float, float]
    """Centre of mass in the link frame [m]."""
    inertia_kg_m2: tuple[float, float, float, float, float, float]
    """Inertia about the COM, axes of the link frame: ixx, ixy, ixz, iyy, iyz, izz [kg·m²]."""


@dataclass(frozen=True)
class TrueRobot:
    """Everything the plant simulates and the controller must not read."""

    urdf: str
    """URDF text of the true robot (perturbed inertias, rotors, payload link)."""
    links: tuple[LinkInertia, ...]
    """Inertial parameters of the moving links as simulated."""
    rotor_inertia_kg_m2: np.ndarray
    """Armature per joint: rotor inertia reflected through the gear [kg·m²]."""
    coulomb_nm: np.ndarray
    """Coulomb friction per joint [N·m]."""
    viscous_nm_s_rad: np.ndarray
    """Viscous friction per joint [N·m·s/rad]."""
    payload_kg: float
    """Payload mass on the flange [kg]."""
    payload_offset_m: tuple[float, float, float]
    """Payload centre of mass in the flange frame [m]."""
    seed: int
    """Seed the perturbation was drawn with."""
    parameters: dict = field(default_factory=dict)
    """The perturbation settings, for logs."""


def _perturbed_inertia(rng, inertia: np.ndarray, spread: float) -> np.ndarray:
    moments, axes = np.linalg.eigh(inertia)
    for _ in range(100):
        scaled = moments * rng.uniform(1 - spread, 1 + spread, 3)
        a, b, c = np.sort(scaled)
        if a + b >= c:
            return axes @ np.diag(scaled) @ axes.T
    raise ConfigError(f"could not draw a physical inertia within ±{spread:.0%} of {moments}")


def _floats(text: str | None, count: int) -> list[float]:
    values = [float(v) for v in (text or "").split()]
    if len(values) != count:
        raise ConfigError(f"URDF: expected {count} numbers, got {text!r}")
    return values


def build_true_robot(
    seed: int = 0,
    payload_kg: float = 0.0,
    payload_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.03),
    inertia_perturbation: float = 0.10,
    com_perturbation_m: float = 0.005,
    nominal_urdf: str | None = None,
    hard_stop_overtravel_rad: float = 0.0,
) -> TrueRobot:
    """Draw the true robot for ``seed`` from the nominal URDF (see the module docstring).

    ``hard_stop_overtravel_rad`` puts each joint's mechanical stop that far beyond its
    limits [rad] (0: the stops are at the limits)."""
    _check_overtravel(hard_stop_overtravel_rad)
    if not 0.0 <= inertia_perturbation < 1.0:
        raise ConfigError(f"inertia perturbation must be in [0, 1), got {inertia_perturbation}")
    if not 0.0 <= com_perturbation_m <= 0.05:
        raise ConfigError(f"COM perturbation must be in [0, 0.05] m, got {com_perturbation_m}")
    _check_payload(payload_kg, payload_offset_m)

    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x7275]))
    root = ET.fromstring(nominal_urdf if nominal_urdf is not None else URDF_PATH.read_text())
    joints = {j.get("name"): j for j in root.iter("joint")}
    moving = {joints[spec.name].find("child").get("link") for spec in JOINTS}
    if hard_stop_overtravel_rad:
        _set_hard_stops(root, hard_stop_overtravel_rad)

    links = []
    for link in root.iter("link"):
        name = link.get("name")
        inertial = link.find("inertial")
        if name not in moving and name != FLANGE_FRAME:
            continue  # the fixed base does not move
        if inertial is None:
            continue
        origin = inertial.find("origin")
        if origin is not None and any(_floats(origin.get("rpy", "0 0 0"), 3)):
            raise ConfigError(f"URDF link {name}: inertial rpy must be 0 for the perturbation")
        mass_element = inertial.find("mass")
        inertia_element = inertial.find("inertia")
        mass = float(mass_element.get("value")) * rng.uniform(
            1 - inertia_perturbation, 1 + inertia_perturbation
        )
        com = np.array(_floats(origin.get("xyz") if origin is not None else "0 0 0", 3))
        com = com + rng.uniform(-com_perturbation_m, com_perturbation_m, 3)
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        ixx, ixy, ixz, iyy, iyz, izz = (float(inertia_element.get(k, "0")) for k in keys)
        tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        tensor = _perturbed_inertia(rng, tensor, inertia_perturbation)
        values = (
            tensor[0, 0],
            tensor[0, 1],
            tensor[0, 2],
            tensor[1, 1],
            tensor[1, 2],
            tensor[2, 2],
        )
        mass_element.set("value", repr(float(mass)))
        if origin is None:
            origin = ET.SubElement(inertial, "origin")
        origin.set("xyz", " ".join(repr(float(v)) for v in com))
        origin.set("rpy", "0 0 0")
        for key, value in zip(keys, values, strict=True):
            inertia_element.set(key, repr(float(value)))
        links.append(LinkInertia(name, float(mass), tuple(com), tuple(float(v) for v in values)))

    payload = ET.SubElement(root, "link", name=PAYLOAD_LINK)
    _set_payload_inertial(ET.SubElement(payload, "inertial"), payload_kg, payload_offset_m)
    joint = ET.SubElement(root, "joint", name="payload_joint", type="fixed")
    ET.SubElement(joint, "parent", link=FLANGE_FRAME)
    ET.SubElement(joint, "child", link=PAYLOAD_LINK)
    ET.SubElement(joint, "origin", xyz="0 0 0", rpy="0 0 0")

    return TrueRobot(
        urdf=ET.tostring(root, encoding="unicode"),
        links=tuple(links),
        rotor_inertia_kg_m2=np.array([j.rotor_inertia_kg_m2 for j in JOINTS])
        * rng.uniform(1 - inertia_perturbation, 1 + inertia_perturbation, len(JOINTS)),
        coulomb_nm=np.array([j.coulomb_nm for j in JOINTS]),
        viscous_nm_s_rad=np.array([j.viscous_nm_s_rad for j in JOINTS]),
        payload_kg=float(payload_kg),
        payload_offset_m=tuple(float(v) for v in payload_offset_m),
        seed=seed,
        parameters={
            "inertia_perturbation": inertia_perturbation,
            "com_perturbation_m": com_perturbation_m,
            "hard_stop_overtravel_rad": hard_stop_overtravel_rad,
        },
    )


def with_payload(
    robot: TrueRobot, payload_kg: float, payload_offset_m: Sequence[float]
) -> TrueRobot:
    """``robot`` with another payload (mass [kg], centre of mass in the flange frame [m]).

    Only the payload link changes; the perturbed links, rotors and friction stay those
    the seed drew. Same bounds as :func:`build_true_robot`.
    """
    offset = tuple(float(v) for v in payload_offset_m)
    _check_payload(payload_kg, offset)
    root = ET.fromstring(robot.urdf)
    link = next((li for li in root.iter("link") if li.get("name") == PAYLOAD_LINK), None)
    if link is None or link.find("inertial") is None:
        raise ConfigError(f"the true robot's URDF has no {PAYLOAD_LINK!r} link with an inertial")
    inertial = link.find("inertial")
    for child in list(inertial):
        inertial.remove(child)
    _set_payload_inertial(inertial, payload_kg, offset)
    return dataclasses.replace(
        robot,
        urdf=ET.tostring(root, encoding="unicode"),
        payload_kg=float(payload_kg),
        payload_offset_m=offset,
    )


def with_hard_stops(robot: TrueRobot, overtravel_rad: float) -> TrueRobot:
    """``robot`` with its hard stops ``overtravel_rad`` beyond the joints' limits [rad]."""
    _check_overtravel(overtravel_rad)
    root = ET.fromstring(robot.urdf)
    _set_hard_stops(root, overtravel_rad)
    return dataclasses.replace(
        robot,
        urdf=ET.tostring(root, encoding="unicode"),
        parameters={**robot.parameters, "hard_stop_overtravel_rad": overtravel_rad},
    )


def _check_overtravel(overtravel_rad: float) -> None:
    if not 0.0 <= overtravel_rad <= MAX_OVERTRAVEL_RAD:
        raise ConfigError(
            f"hard-stop overtravel must be in [0, {math.degrees(MAX_OVERTRAVEL_RAD):g}]°, "
            f"got {math.degrees(overtravel_rad):g}°"
        )


def _set_hard_stops(root: ET.Element, overtravel_rad: float) -> None:
    joints = {j.get("name"): j for j in root.iter("joint")}
    for spec in JOINTS:
        limit = joints[spec.name].find("limit")
        limit.set("lower", repr(spec.position_min_rad - overtravel_rad))
        limit.set("upper", repr(spec.position_max_rad + overtravel_rad))


def _check_payload(payload_kg: float, payload_offset_m: Sequence[float]) -> None:
    if not 0.0 <= payload_kg <= 10.0:
        raise ConfigError(f"payload must be in [0, 10] kg, got {payload_kg}")
    if len(payload_offset_m) != 3 or not all(abs(v) <= 0.3 for v in payload_offset_m):
        raise ConfigError(f"payload offset must be 3 values within ±0.3 m, got {payload_offset_m}")


def _set_payload_inertial(
    inertial: ET.Element, payload_kg: float, payload_offset_m: Sequence[float]
) -> None:
    """Fill a payload link's ``<inertial>``: a small solid sphere at the offset."""
    mass = max(payload_kg, _MIN_MASS_KG)
    sphere = 0.4 * mass * _SPHERE_RADIUS_M**2
    ET.SubElement(inertial, "origin", xyz=" ".join(repr(float(v)) for v in payload_offset_m))
    ET.SubElement(inertial, "mass", value=repr(mass))
    ET.SubElement(
        inertial,
        "inertia",
        ixx=repr(sphere),
        ixy="0",
        ixz="0",
        iyy=repr(sphere),
        iyz="0",
        izz=repr(sphere),
    )
