"""Base parameters: the independent combinations of the 84 standard parameters.

Not every standard parameter (:mod:`controller.model.regressor`) moves the joint torques, and
some move them only together with others. Stack the regressor W over many random
(q, q̇, q̈) within the limits of :data:`contract.arm.JOINTS` (:func:`random_joint_states`):

1. a QR decomposition with column pivoting, W Π = Q R, gives the rank r: the number of
   |R_ii| > tolerance · |R_11| (on the XB4 the kept ratios are above 4e-3, the dropped
   ones below 1e-15, so the decision is not close);
2. which r columns to keep is a choice among equivalent sets. Pivoting alone picks by
   column norm, a set that changes with the random samples (seeds 0–5 gave six
   different sets: J1.Ia or J1.Izz, J2.Ia or J2.Iyy, …), which would make the base
   parameters, their names and a saved model depend on the seed. So the set is made
   canonical: the columns are taken in standard order and each is kept if it is not in
   the span of those kept before it (Gram–Schmidt, same threshold). A parameter of a
   body nearer the base thus leads, and the later ones fold into it, as in the
   classical regrouping rules. The count must equal the pivoted rank (checked);
3. with W_b = W P1 (the kept columns) and W_d = W P2 (the others), W_d = W_b K to
   rounding, K = R1⁻¹ R2 of the QR of [W_b W_d] (computed as the least-squares solution
   of W_b K = W_d, the same thing), so

       τ = W π = W_b (π_1 + K π_2) = W_b π_b,   π_b = P π,   P = [I  K] permuted back
       (shape r × 84, P[:, independent] = I).

   Coefficients of K below 1e-10 (rounding of a structural zero) are set to 0.

The structure depends only on the kinematics, not on the masses, so one P serves the
nominal and the true robot, and it does not depend on the seed (P agrees to 3e-15 across
seeds). Base parameter i is led by standard parameter ``independent[i]``, in standard
order.

On the XB4 URDF, **r = 58** of 84: 36 inertial combinations, the rotor inertias of
J3–J6 and all 18 friction and offset terms. The other 26:

* unidentifiable (zero column: they never move a torque), 9: J1's mass, first moments
  and every inertia entry except Izz. J1 turns about a fixed vertical axis through its
  frame origin, so only its moment about that axis acts;
* regrouped (folded into base parameters with coefficients), 17:

  - J1.Ia into J1.Izz and J2.Ia into J2.Iyy: the rotor turns exactly as the body does
    about the joint axis when no joint before has a component along it (J2 ⟂ J1);
    for J3…J6 some joint before has a component along their axis (J3 ∥ J2), so the
    body turns about it faster or slower than the rotor and their Ia stay separate;
  - the mass of J2…J6: a body's mass acts on the bodies before as a point mass at its
    frame origin (e.g. J2.mc_z + 0.275·J3.m + …, 0.275 m the J2–J3 offset; J1.Izz +
    0.00376·J2.m, 0.00376 m² the squared distance of J2's origin from J1's axis);
  - the first moment along the joint axis (J2.mc_y, J3.mc_y, J4.mc_x, J5.mc_y,
    J6.mc_x): it has no lever arm about its own joint;
  - one moment perpendicular to the joint axis (J2.Izz, J3.Izz, J4.Izz, J5.Izz,
    J6.Izz): only the difference of the two perpendicular moments acts on the own
    joint (J6.Iyy − J6.Izz), the rest on the joints before.

The exact list with coefficients is :meth:`BaseParameters.describe`; for example
J3.mc_x − 0.1633·J4.m + J4.mc_x + 0.28·J5.m + 0.28·J6.m.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio
import scipy.linalg

from contract.arm import JOINT_COUNT, JOINTS
from controller.model.regressor import PARAMETER_NAMES, STANDARD_PARAMETER_COUNT, stacked_regressor

DEFAULT_SAMPLES = 200
"""Random (q, q̇, q̈) samples stacked for the decomposition (1200 regressor rows)."""

DEFAULT_RANK_TOLERANCE = 1e-8
"""|R_ii| / |R_11| below which a pivoted column is taken as dependent. On the XB4 the
kept ratios stay above 1e-3 and the dropped ones below 1e-15: any value between works."""

_COEFFICIENT_CLEANUP = 1e-10
"""|K| below this is rounding of a structural zero (≈ 1e-15 here); the smallest real
coefficient on the XB4 is 1.0e-3 (a squared lever arm in m²)."""


def random_joint_states(count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``count`` random (q [rad], q̇ [rad/s], q̈ [rad/s²]), each of shape (count, 6).

    Uniform within the position, velocity and acceleration limits of :data:`contract.arm.JOINTS`;
    deterministic for ``seed``.
    """
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x6261]))
    position_min = np.array([joint.position_min_rad for joint in JOINTS])
    position_max = np.array([joint.position_max_rad for joint in JOINTS])
    velocity_max = np.array([joint.velocity_max_rad_s for joint in JOINTS])
    acceleration_max = np.array([joint.acceleration_max_rad_s2 for joint in JOINTS])
    position = rng.uniform(position_min, position_max, (count, JOINT_COUNT))
    velocity = rng.uniform(-velocity_max, velocity_max, (count, JOINT_COUNT))
    acceleration = rng.uniform(-acceleration_max, acceleration_max, (count, JOINT_COUNT))
    return position, velocity, acceleration


def _first_independent_columns(stacked: np.ndarray, threshold: float) -> list[int]:
    """Indices of the columns not in the span of the columns before them (residual norm
    above ``threshold``), in order: a Gram–Schmidt pass, orthogonalised twice."""
    basis = np.zeros((stacked.shape[0], 0))
    independent = []
    for index in range(stacked.shape[1]):
        residual = stacked[:, index].copy()
        for _ in range(2):
            residual -= basis @ (basis.T @ residual)
        norm = float(np.linalg.norm(residual))
        if norm > threshold:
            basis = np.column_stack([basis, residual / norm])
            independent.append(index)
    return independent


def _format_coefficient(coefficient: float) -> str:
    if abs(coefficient - 1.0) < 1e-12:
        return ""
    return f"{coefficient:.6g}·"


def describe_combination(index: int, row: np.ndarray) -> str:
    """Readable form of one base parameter, e.g. "J3.Iyy + J3.Ia + 0.0756·J4.m".

    ``index`` is its leading standard parameter, ``row`` its row of P.
    """
    text = PARAMETER_NAMES[index]
    for other in np.flatnonzero(row):
        if other == index:
            continue
        coefficient = float(row[other])
        sign = "+" if coefficient > 0 else "−"
        text += f" {sign} {_format_coefficient(abs(coefficient))}{PARAMETER_NAMES[other]}"
    return text


@dataclass(frozen=True, eq=False)
class BaseParameters:
    """Which combinations of the standard parameters the torques determine: π_b = P π."""

    independent: tuple[int, ...]
    """Standard indices of the independent regressor columns, ascending; base parameter i
    is led by standard parameter ``independent[i]`` and W_b = W[:, independent]."""
    regrouping: np.ndarray
    """P, shape (r, 84): π_b = P π_standard and W = W_b P. P[:, independent] = I."""
    names: tuple[str, ...]
    """Readable form of each base parameter (:func:`describe_combination`)."""

    def __post_init__(self) -> None:
        regrouping = np.array(self.regrouping, dtype=float)
        count = len(self.independent)
        if regrouping.shape != (count, STANDARD_PARAMETER_COUNT):
            raise ValueError(
                f"regrouping matrix: expected shape ({count}, {STANDARD_PARAMETER_COUNT}), "
                f"got {regrouping.shape}"
            )
        if list(self.independent) != sorted(set(self.independent)) or not all(
            0 <= i < STANDARD_PARAMETER_COUNT for i in self.independent
        ):
            raise ValueError(
                f"independent indices: expected distinct ascending values in "
                f"[0, {STANDARD_PARAMETER_COUNT}), got {list(self.independent)}"
            )
        if not np.all(np.isfinite(regrouping)):
            raise ValueError("regrouping matrix: expected finite values, got NaN or infinity")
        if not np.allclose(regrouping[:, list(self.independent)], np.eye(count), atol=1e-12):
            raise ValueError("regrouping matrix: expected the identity in the independent columns")
        if len(self.names) != count:
            raise ValueError(f"base parameter names: expected {count}, got {len(self.names)}")
        regrouping.setflags(write=False)
        object.__setattr__(self, "regrouping", regrouping)
        object.__setattr__(self, "independent", tuple(int(i) for i in self.independent))

    @classmethod
    def from_regrouping(cls, independent: Sequence[int], regrouping: np.ndarray) -> BaseParameters:
        """From the independent indices and P, naming each combination."""
        rows = np.asarray(regrouping, dtype=float)
        names = tuple(
            describe_combination(index, row) for index, row in zip(independent, rows, strict=False)
        )
        return cls(tuple(int(i) for i in independent), rows, names)

    @classmethod
    def from_random_samples(
        cls,
        model: pinocchio.Model,
        samples: int = DEFAULT_SAMPLES,
        seed: int = 0,
        tolerance: float = DEFAULT_RANK_TOLERANCE,
    ) -> BaseParameters:
        """By QR with column pivoting of W stacked over random states (module docstring).

        Deterministic for ``seed``. ``model`` gives the kinematics (its inertias are not
        used: W does not depend on them).
        """
        if samples * JOINT_COUNT < STANDARD_PARAMETER_COUNT:
            raise ValueError(
                f"need at least {STANDARD_PARAMETER_COUNT // JOINT_COUNT} samples, got {samples}"
            )
        stacked = stacked_regressor(model, *random_joint_states(samples, seed))
        # mode="r": Q is not needed, and forming it costs more than the decomposition.
        triangular, _ = scipy.linalg.qr(stacked, mode="r", pivoting=True)
        diagonal = np.abs(np.diag(triangular))
        rank = int(np.sum(diagonal > tolerance * diagonal[0]))
        independent = _first_independent_columns(stacked, tolerance * diagonal[0])
        if len(independent) != rank:
            raise ValueError(
                f"rank decision unclear: pivoted QR gives {rank} independent columns, the "
                f"in-order selection {len(independent)} (tolerance {tolerance}); use more "
                f"samples or another tolerance"
            )
        dependent = [i for i in range(STANDARD_PARAMETER_COUNT) if i not in set(independent)]
        # K = R1⁻¹ R2 of the QR of W with the independent columns first: W_d = W_b K.
        coefficients = np.linalg.lstsq(stacked[:, independent], stacked[:, dependent], rcond=None)[
            0
        ]
        coefficients[np.abs(coefficients) < _COEFFICIENT_CLEANUP] = 0.0
        regrouping = np.zeros((rank, STANDARD_PARAMETER_COUNT))
        regrouping[:, independent] = np.eye(rank)
        regrouping[:, dependent] = coefficients
        return cls.from_regrouping(independent, regrouping)

    @property
    def count(self) -> int:
        """r, the number of base parameters."""
        return len(self.independent)

    @property
    def unidentifiable(self) -> tuple[int, ...]:
        """Standard indices whose column of W is zero (all-zero column of P)."""
        return tuple(int(i) for i in np.flatnonzero(~np.any(self.regrouping != 0.0, axis=0)))

    @property
    def regrouped(self) -> tuple[int, ...]:
        """Standard indices that are not independent but fold into a base parameter."""
        independent = set(self.independent)
        unidentifiable = set(self.unidentifiable)
        return tuple(
            i
            for i in range(STANDARD_PARAMETER_COUNT)
            if i not in independent and i not in unidentifiable
        )

    def base_regressor(self, stacked: np.ndarray) -> np.ndarray:
        """W_b = W[:, independent] for a regressor of shape (…, 84)."""
        return np.asarray(stacked)[..., list(self.independent)]

    def stacked_base_regressor(
        self,
        model: pinocchio.Model,
        position_rad: np.ndarray,
        velocity_rad_s: np.ndarray,
        acceleration_rad_s2: np.ndarray,
    ) -> np.ndarray:
        """W_b for N samples of shape (N, 6) each: (6N, r), rows 6i … 6i+5 sample i.

        ``functools.partial(base.stacked_base_regressor, model)`` is the
        ``base_regressor(q, q̇, q̈)`` callable an excitation design needs.
        """
        return self.base_regressor(
            stacked_regressor(model, position_rad, velocity_rad_s, acceleration_rad_s2)
        )

    def base_values(self, standard: np.ndarray) -> np.ndarray:
        """π_b = P π for a standard parameter vector of length 84."""
        return self.regrouping @ np.asarray(standard, dtype=float)

    def closest_standard(self, base_values: np.ndarray, nominal: np.ndarray) -> np.ndarray:
        """The standard vector nearest ``nominal`` (Euclidean) whose base parameters are
        ``base_values``: π = π_nom + Pᵀ (P Pᵀ)⁻¹ (π_b − P π_nom).

        The minimum-norm correction leaves every unidentifiable parameter at its nominal
        value and spreads each regrouped combination's change over its members in
        proportion to their coefficients. The distance mixes units (kg, kg·m, kg·m², …);
        the nominal value of a parameter, not its unit, is what the result stays near.
        """
        nominal = np.asarray(nominal, dtype=float)
        residual = np.asarray(base_values, dtype=float) - self.regrouping @ nominal
        gram = self.regrouping @ self.regrouping.T
        return nominal + self.regrouping.T @ np.linalg.solve(gram, residual)

    def describe(self) -> str:
        """The regrouping, one line per base parameter, then the unidentifiable ones."""
        lines = [f"{self.count} base parameters of {STANDARD_PARAMETER_COUNT}:"]
        lines += [f"  {i:2d}  {name}" for i, name in enumerate(self.names)]
        lines.append(
            "unidentifiable: " + ", ".join(PARAMETER_NAMES[i] for i in self.unidentifiable)
        )
        return "\n".join(lines)
