"""An identified model of the arm: its file, and a DynamicsModel that evaluates it.

File format (JSON, UTF-8), version 1::

    {
      "format": "xb4-hil identified model",
      "version": 1,
      "nominal_urdf": {"file": "xb4.urdf", "sha256": "<hex of the file's bytes>"},
      "standard_parameters": {
        "names": ["J1.m", "J1.mc_x", …, "J6.fo"],      # 84, controller.model.regressor layout
        "units": ["kg", "kg·m", …, "N·m"]
      },
      "base_parameters": {
        "names": ["J1.Izz + J1.Ia + 0.00376225·J2.m − …", …],   # r readable combinations
        "units": ["kg·m²", …],                  # the unit of each leading parameter
        "independent": [9, 11, …],              # r standard indices, ascending
        "values": [0.61, …]                     # π_b, r values
      },
      "regrouping": [[…84…], …],                # P, r rows: π_b = P π_standard
      "metadata": {…}                           # free-form: condition number, validation
    }                                           # RMS, date, seed, trajectory, …

The standard layout (names, units) is that of :mod:`controller.model.regressor`: per joint the
ten inertial parameters of pinocchio's ``Inertia.toDynamicParameters()`` about the joint
frame origin, then Ia, fv, fc, fo. Units: SI, angles in rad. The URDF entry says which
kinematics P was derived for; its hash is a record, not a check (a comment edit changes
it). What is checked, when a model is built, is that P fits the URDF's kinematics:
W = W_b P at a few random states.

:func:`load_identified` rejects, with a :class:`contract.errors.ConfigError` naming the file,
what was expected and what came: unreadable files, JSON errors, another format or
version, another standard layout, inconsistent shapes, non-finite numbers, a P that is
not the identity in its independent columns, a base name that does not lead with its
independent parameter.

:class:`IdentifiedModel` evaluates the identified dynamics at control rate with
pinocchio's CRBA and RNEA. Those need a full standard parameter set, and the base
parameters fix only r = 58 of 84 directions; the model takes the standard set closest to
the nominal CAD values (URDF inertias, catalogue rotor inertias, no friction) that has the
identified base parameters, the minimum-norm correction

    π_s = π_cad + Pᵀ (P Pᵀ)⁻¹ (π_b − P π_cad).

Any π_s with P π_s = π_b gives the same torques for every (q, q̇, q̈) (τ = W_b P π_s), so
M(q) (take q̇ = 0 and vary q̈), g(q) and C(q, q̇) q̇ are those of the base parameters;
which π_s is taken only matters for how readable it is. Each body's ten values are loaded
with ``pinocchio.Inertia.FromDynamicParameters``, which stores (m, c = mc/m, I_C); that
is exact for any m ≠ 0 even when the body is not physically consistent (negative mass,
an inertia that breaks the triangle inequality), and CRBA and RNEA are linear in the
parameters, so the algorithms stay right. m = 0 with mc ≠ 0 cannot be represented and is
rejected. With the true robot's exact base parameters (seeds 0–2) link 2's body comes out
inconsistent (J2.Iyy and J2.Ia share one base parameter; the correction splits the
rotor's deviation from its catalogue value, up to ±0.36 kg·m², half onto link 2's Iyy of
about 0.2 kg·m²), for seed 1 also links 5 and 6; M(q) is
still the true one, positive definite at every random state tried (smallest eigenvalue
≈ 0.03 kg·m², the wrist), also from fits to torques with 1 N·m of noise.

Friction, as :meth:`IdentifiedModel.friction` (method.md §1 f_ric, a function of q̇ only):
fv·q̇ + fc·sign(q̇) + fo, sign(0) = 0. The offset fo is a constant torque, not friction,
but it enters the dynamics the same way (τ = M q̈ + h + f_ric) and the control laws
compensate f_ric, so it is included there.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio

from contract.arm import JOINT_COUNT, JOINTS, URDF_PATH
from contract.errors import ConfigError
from controller.model.base_parameters import BaseParameters, random_joint_states
from controller.model.dynamics_model import DynamicsModel
from controller.model.regressor import (
    ARMATURE_OFFSET,
    COULOMB_OFFSET,
    INERTIAL_PARAMETERS_PER_JOINT,
    PARAMETER_NAMES,
    PARAMETER_UNITS,
    PARAMETERS_PER_JOINT,
    STANDARD_PARAMETER_COUNT,
    TORQUE_OFFSET_OFFSET,
    VISCOUS_OFFSET,
    parameter_index,
    stacked_regressor,
    standard_parameters,
)

COULOMB_SMOOTHING_RAD_S = 0.05
"""Default v_s of :class:`IdentifiedModel`'s smoothed Coulomb term [rad/s]; equal to
the velocity below which identification leaves rows out."""

FORMAT = "xb4-hil identified model"
"""Value of the file's ``format`` key."""

VERSION = 1
"""Version of the file layout this module reads and writes."""

_KINEMATIC_CHECK_STATES = 8
_KINEMATIC_CHECK_TOLERANCE = 1e-8
_MIN_BODY_MASS_KG = 1e-9


def _indices(offset: int) -> list[int]:
    return [parameter_index(joint, offset) for joint in range(JOINT_COUNT)]


ARMATURE_INDICES = _indices(ARMATURE_OFFSET)
"""Standard indices of Ia, per joint."""
VISCOUS_INDICES = _indices(VISCOUS_OFFSET)
"""Standard indices of fv, per joint."""
COULOMB_INDICES = _indices(COULOMB_OFFSET)
"""Standard indices of fc, per joint."""
TORQUE_OFFSET_INDICES = _indices(TORQUE_OFFSET_OFFSET)
"""Standard indices of fo, per joint."""


def file_sha256(path: Path) -> str:
    """Hex SHA-256 of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass(frozen=True, eq=False)
class IdentifiedParameters:
    """What an identification produced: base parameter values and their meaning."""

    base: BaseParameters
    """The regrouping: which combination of standard parameters each value is."""
    values: np.ndarray
    """π_b, one value per base parameter [unit of its leading standard parameter]."""
    nominal_urdf_file: str
    """File name of the URDF whose kinematics P was derived for."""
    nominal_urdf_sha256: str
    """Hex SHA-256 of that URDF's bytes (a record, see the module docstring)."""
    metadata: Mapping[str, Any] = field(default_factory=dict)
    """Free-form, JSON-serialisable: condition number, validation RMS, date, seed, …"""

    def __post_init__(self) -> None:
        values = np.array(self.values, dtype=float)
        if values.shape != (self.base.count,):
            raise ValueError(
                f"base parameter values: expected {self.base.count}, got shape {values.shape}"
            )
        values.setflags(write=False)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "metadata", dict(self.metadata))

    @classmethod
    def from_base(
        cls,
        base: BaseParameters,
        values: np.ndarray,
        metadata: Mapping[str, Any] | None = None,
        nominal_urdf_path: Path = URDF_PATH,
    ) -> IdentifiedParameters:
        """Record ``values`` of ``base`` for the kinematics of ``nominal_urdf_path``."""
        return cls(
            base=base,
            values=np.asarray(values, dtype=float),
            nominal_urdf_file=Path(nominal_urdf_path).name,
            nominal_urdf_sha256=file_sha256(nominal_urdf_path),
            metadata=dict(metadata or {}),
        )

    @property
    def units(self) -> tuple[str, ...]:
        """Unit of each base parameter: that of its leading standard parameter."""
        return tuple(PARAMETER_UNITS[i] for i in self.base.independent)


def _json_default(value: Any) -> Any:
    # Metadata often carries numpy scalars and arrays.
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    raise TypeError(f"metadata: {type(value).__name__} is not JSON-serialisable")


def save_identified(path: Path, parameters: IdentifiedParameters) -> None:
    """Write ``parameters`` to ``path`` in the format of the module docstring."""
    document = {
        "format": FORMAT,
        "version": VERSION,
        "nominal_urdf": {
            "file": parameters.nominal_urdf_file,
            "sha256": parameters.nominal_urdf_sha256,
        },
        "standard_parameters": {"names": list(PARAMETER_NAMES), "units": list(PARAMETER_UNITS)},
        "base_parameters": {
            "names": list(parameters.base.names),
            "units": list(parameters.units),
            "independent": list(parameters.base.independent),
            "values": parameters.values.tolist(),
        },
        "regrouping": parameters.base.regrouping.tolist(),
        "metadata": parameters.metadata,
    }
    try:
        text = _to_json(document, "")
    except ValueError as error:
        raise ConfigError(f"{path}: cannot write non-finite numbers ({error})") from error
    Path(path).write_text(text + "\n", encoding="utf-8")


def _to_json(value: Any, indent: str) -> str:
    """Indented JSON with each list of numbers on one line (a row of P, the values)."""
    inner = indent + "  "
    if isinstance(value, Mapping) and value:
        items = [
            f"{inner}{json.dumps(str(key))}: {_to_json(item, inner)}" for key, item in value.items()
        ]
        return "{\n" + ",\n".join(items) + "\n" + indent + "}"
    if isinstance(value, list) and not all(
        isinstance(item, int | float | np.generic) for item in value
    ):
        rows = [inner + _to_json(item, inner) for item in value]
        return "[\n" + ",\n".join(rows) + "\n" + indent + "]"
    # allow_nan=False: NaN and Infinity are not JSON, and load_identified rejects them.
    return json.dumps(value, ensure_ascii=False, allow_nan=False, default=_json_default)


_JSON_KINDS = {dict: "object", list: "array", str: "string"}


def _get(document: Mapping[str, Any], key: str, kind: type, where: str, path: Path) -> Any:
    if key not in document:
        raise ConfigError(f"{path}: expected key '{where}{key}', missing")
    value = document[key]
    if not isinstance(value, kind):
        raise ConfigError(
            f"{path}: '{where}{key}': expected a JSON {_JSON_KINDS[kind]}, got "
            f"{type(value).__name__} {value!r:.80}"
        )
    return value


_ALL_NUMBERS = object()


def _non_number(values: Any) -> Any:
    """The first entry of a nested list that is not a JSON number, or ``_ALL_NUMBERS``."""
    if isinstance(values, list):
        for value in values:
            found = _non_number(value)
            if found is not _ALL_NUMBERS:
                return found
        return _ALL_NUMBERS
    # numpy would turn "0.5", True and null into numbers (or NaN): refuse them.
    is_number = isinstance(values, int | float) and not isinstance(values, bool)
    return _ALL_NUMBERS if is_number else values


def _numbers(values: Any, shape: tuple[int, ...], what: str, path: Path) -> np.ndarray:
    wrong = _non_number(values)
    if wrong is not _ALL_NUMBERS:
        raise ConfigError(f"{path}: {what}: expected numbers, got {wrong!r:.80}")
    try:
        array = np.array(values, dtype=float)
    except (TypeError, ValueError) as error:  # ragged nesting
        raise ConfigError(
            f"{path}: {what}: expected a regular array of shape {shape}, got {error}"
        ) from error
    if array.shape != shape:
        raise ConfigError(f"{path}: {what}: expected shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        bad = np.argwhere(~np.isfinite(array))[0].tolist()
        raise ConfigError(
            f"{path}: {what}: expected finite numbers, got {array[tuple(bad)]} at index {bad}"
        )
    return array


def load_identified(path: Path) -> IdentifiedParameters:
    """Read a file written by :func:`save_identified`, checking it (module docstring)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise ConfigError(f"{path}: cannot read the identified model ({error})") from error
    try:
        document = json.loads(text)
    except json.JSONDecodeError as error:
        raise ConfigError(f"{path}: expected JSON, got a syntax error: {error}") from error
    if not isinstance(document, dict):
        raise ConfigError(f"{path}: expected a JSON object, got {type(document).__name__}")
    found_format = document.get("format")
    if found_format != FORMAT:
        raise ConfigError(f"{path}: expected format {FORMAT!r}, got {found_format!r}")
    found_version = document.get("version")
    if found_version != VERSION:
        raise ConfigError(f"{path}: expected version {VERSION}, got {found_version!r}")

    urdf = _get(document, "nominal_urdf", dict, "", path)
    urdf_file = _get(urdf, "file", str, "nominal_urdf.", path)
    urdf_sha256 = _get(urdf, "sha256", str, "nominal_urdf.", path)

    standard = _get(document, "standard_parameters", dict, "", path)
    for key, expected in (("names", PARAMETER_NAMES), ("units", PARAMETER_UNITS)):
        found = _get(standard, key, list, "standard_parameters.", path)
        if tuple(found) != expected:
            mismatch = next(
                (i for i, (a, b) in enumerate(zip(found, expected, strict=False)) if a != b),
                min(len(found), len(expected)),
            )
            raise ConfigError(
                f"{path}: standard_parameters.{key}: expected the {STANDARD_PARAMETER_COUNT} "
                f"of controller.model.regressor, differs at index {mismatch} "
                f"(expected {expected[mismatch] if mismatch < len(expected) else 'end'!r}, "
                f"got {found[mismatch] if mismatch < len(found) else 'end'!r})"
            )

    base_document = _get(document, "base_parameters", dict, "", path)
    independent_raw = _get(base_document, "independent", list, "base_parameters.", path)
    if not all(isinstance(i, int) and not isinstance(i, bool) for i in independent_raw):
        raise ConfigError(
            f"{path}: base_parameters.independent: expected integers, got {independent_raw!r:.80}"
        )
    count = len(independent_raw)
    names = _get(base_document, "names", list, "base_parameters.", path)
    if len(names) != count or not all(isinstance(name, str) for name in names):
        raise ConfigError(
            f"{path}: base_parameters.names: expected {count} strings (one per independent "
            f"index), got {len(names)} entries"
        )
    values = _numbers(
        _get(base_document, "values", list, "base_parameters.", path),
        (count,),
        "base_parameters.values",
        path,
    )
    regrouping = _numbers(
        _get(document, "regrouping", list, "", path),
        (count, STANDARD_PARAMETER_COUNT),
        "regrouping",
        path,
    )
    try:
        base = BaseParameters(tuple(independent_raw), regrouping, tuple(names))
    except ValueError as error:
        raise ConfigError(f"{path}: {error}") from error
    for index, name in zip(base.independent, names, strict=True):
        leading = PARAMETER_NAMES[index]
        if name.split(" ", 1)[0] != leading:
            raise ConfigError(
                f"{path}: base parameter of independent index {index}: expected a name "
                f"leading with {leading!r}, got {name!r:.80}"
            )
    metadata = document.get("metadata", {})
    if not isinstance(metadata, dict):
        raise ConfigError(f"{path}: metadata: expected a JSON object, got {metadata!r:.80}")
    return IdentifiedParameters(base, values, urdf_file, urdf_sha256, metadata)


def physically_consistent(inertial: np.ndarray) -> bool:
    """Whether ten dynamic parameters [m, mc, I about the frame origin] can be a body.

    True iff the pseudo-inertia [[tr(I)/2·1 − I, mc], [mcᵀ, m]] is positive definite
    (Wensing et al. 2017): positive mass, and a positive inertia about the COM that obeys
    the triangle inequality.
    """
    mass = inertial[0]
    first_moment = np.asarray(inertial[1:4])
    ixx, ixy, iyy, ixz, iyz, izz = inertial[4:10]
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    pseudo = np.zeros((4, 4))
    pseudo[:3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    pseudo[:3, 3] = first_moment
    pseudo[3, :3] = first_moment
    pseudo[3, 3] = mass
    return bool(np.linalg.eigvalsh(pseudo)[0] > 0.0)


class IdentifiedModel(DynamicsModel):
    """The arm as identified: base parameters mapped to the standard set nearest CAD.

    Same API as :class:`controller.model.dynamics_model.DynamicsModel`; ``friction``
    includes viscous, Coulomb and offset terms (module docstring).

    **[choice]** At control rate the Coulomb term is fc·tanh(q̇ / v_s), not fc·sign(q̇):
    the laws evaluate friction at an estimated velocity (a backward difference, an
    observer's estimate or the reference's), and sign() of it chatters by ±fc around
    every reversal. Measured on case I with this model: NSC 0.141° with sign, 0.013°
    with v_s = 0.05 rad/s; IDC 0.131° and 0.107°. v_s defaults to the identification's
    own threshold (:data:`controller.identification.least_squares.SLOW_RAD_S`): below it
    the data say nothing about Coulomb friction, so the model makes no claim there either.
    """

    def __init__(
        self,
        parameters: IdentifiedParameters,
        urdf_path: Path = URDF_PATH,
        coulomb_smoothing_rad_s: float = COULOMB_SMOOTHING_RAD_S,
    ) -> None:
        if not coulomb_smoothing_rad_s > 0:
            raise ConfigError(f"Coulomb smoothing must be > 0 rad/s, got {coulomb_smoothing_rad_s}")
        super().__init__(urdf_path, name="identified")
        self.coulomb_smoothing_rad_s = coulomb_smoothing_rad_s
        """v_s of the smoothed Coulomb term [rad/s] (class docstring)."""
        self.parameters = parameters
        """The identified base parameters this model evaluates."""
        _check_kinematics(self.model, parameters.base, urdf_path)
        cad = standard_parameters(
            self.model,
            armature_kg_m2=[joint.rotor_inertia_kg_m2 for joint in JOINTS],
            viscous_nm_s_rad=np.zeros(JOINT_COUNT),
            coulomb_nm=np.zeros(JOINT_COUNT),
            offset_nm=np.zeros(JOINT_COUNT),
        )
        self.cad_parameters = cad
        """π_cad, the nominal standard set the correction starts from."""
        standard = parameters.base.closest_standard(parameters.values, cad)
        standard.setflags(write=False)
        self.standard_parameters = standard
        """π_s, the 84 standard parameters loaded into the pinocchio model."""
        for joint in range(JOINT_COUNT):
            start = PARAMETERS_PER_JOINT * joint
            self.model.inertias[joint + 1] = _inertia(
                standard[start : start + INERTIAL_PARAMETERS_PER_JOINT], joint
            )
        self.model.armature = standard[ARMATURE_INDICES].copy()
        self.data = self.model.createData()
        self.viscous_nm_s_rad = standard[VISCOUS_INDICES].copy()
        """fv per joint [N·m·s/rad]."""
        self.coulomb_nm = standard[COULOMB_INDICES].copy()
        """fc per joint [N·m]."""
        self.offset_nm = standard[TORQUE_OFFSET_INDICES].copy()
        """fo per joint [N·m]."""

    @classmethod
    def from_file(cls, path: Path, urdf_path: Path = URDF_PATH) -> IdentifiedModel:
        """Load an identified model file (:func:`load_identified`) and build the model."""
        return cls(load_identified(path), urdf_path)

    def friction(self, velocity_rad_s: np.ndarray) -> np.ndarray:
        """fv·q̇ + fc·tanh(q̇ / v_s) + fo [N·m]; fo is the constant torque offset."""
        velocity = np.asarray(velocity_rad_s, dtype=float)
        return (
            self.viscous_nm_s_rad * velocity
            + self.coulomb_nm * np.tanh(velocity / self.coulomb_smoothing_rad_s)
            + self.offset_nm
        )

    def physically_consistent_bodies(self) -> tuple[bool, ...]:
        """Per joint, whether π_s's body could be a real one (:func:`physically_consistent`).

        Not needed by the algorithms; a report figure.
        """
        return tuple(
            physically_consistent(
                self.standard_parameters[
                    PARAMETERS_PER_JOINT * joint : PARAMETERS_PER_JOINT * joint
                    + INERTIAL_PARAMETERS_PER_JOINT
                ]
            )
            for joint in range(JOINT_COUNT)
        )


def _inertia(parameters: np.ndarray, joint: int) -> pinocchio.Inertia:
    if abs(parameters[0]) < _MIN_BODY_MASS_KG:
        # Pinocchio stores c = mc / m: a massless body with a first moment is not representable.
        raise ConfigError(
            f"J{joint + 1}: the standard set has a body mass of {parameters[0]:.3g} kg; "
            f"expected |m| ≥ {_MIN_BODY_MASS_KG} kg to represent it in pinocchio"
        )
    inertia = pinocchio.Inertia.FromDynamicParameters(np.asarray(parameters, dtype=float))
    round_trip = inertia.toDynamicParameters()
    if not np.allclose(round_trip, parameters, rtol=1e-9, atol=1e-12):
        raise ConfigError(
            f"J{joint + 1}: pinocchio did not keep the body's dynamic parameters: expected "
            f"{parameters.tolist()}, got {round_trip.tolist()}"
        )
    return inertia


def _check_kinematics(model: pinocchio.Model, base: BaseParameters, urdf_path: Path) -> None:
    # A P derived for other kinematics would silently give wrong torques: check W = W_b P.
    stacked = stacked_regressor(model, *random_joint_states(_KINEMATIC_CHECK_STATES, seed=7))
    error = np.linalg.norm(stacked - base.base_regressor(stacked) @ base.regrouping)
    scale = np.linalg.norm(stacked)
    if not math.isfinite(error) or error > _KINEMATIC_CHECK_TOLERANCE * scale:
        raise ConfigError(
            f"the regrouping does not fit the kinematics of {urdf_path}: expected "
            f"W = W_b P to {_KINEMATIC_CHECK_TOLERANCE:g} relative, got {error / scale:.3g}"
        )
