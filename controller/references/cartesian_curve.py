"""The closed Cartesian curves of experiment 1 (method.md §7), in the base frame.

A curve maps a phase φ [rad] to the flange position p(φ) [m] and its first two
derivatives with respect to the phase; one loop is φ ∈ [0, 2π] and every curve is
periodic in φ, smooth (C^∞) and closed. How fast the phase runs is the trajectory's
business (:mod:`controller.references.cartesian_trajectory`), not the curve's.

The paper's figures of its curves are not available, so this project defines them
(method.md §7 [choice]):

* [choice] The plane of the 2-D curve is horizontal at z = :data:`PLANE_HEIGHT_M`
  (0.30 m above the base's mounting plane). There the arm reaches every point of both
  curves with the elbow up and every joint well inside its limits (with the tool of
  :data:`TOOL_ORIENTATION`: J1 −16…9°, J2 30…56°, J3 −21…14°, J4 22…32°, J5 40…65°,
  J6 −31…−5°; J5 far from 0°, the wrist singularity; J2 far from the stretched arm).
* [choice] The tool points down, tilted by 20° about the base x axis
  (:data:`TOOL_ORIENTATION`). Exactly vertical (:data:`TOOL_POINTING_DOWN`: flange x,
  the tool axis, along −z; flange y along +y; flange z along +x) the arm's geometry,
  with no net lateral offset between J1 and the flange, keeps J4 at 0 and J6 equal to
  J1 all along, and the wrist would go untested.
* [choice] The figure-eight is the 1:2 Lissajous curve
  x = 0.450 + 0.050 sin 2φ, y = 0.100 sin φ, z = 0.300 [m]: 100 mm along x by
  200 mm along y, centred on (0.450, 0, 0.300) m, which is also where a loop starts
  and ends (the crossing point, passed at φ = 0 and φ = π).
* [choice] The space curve is the same figure-eight with z = 0.300 + 0.050 cos φ [m]:
  the two passes through the crossing point are 100 mm apart in height (at φ = 0 the
  top, at φ = π the bottom), so the curve does not cross itself, and it lies on the
  saddle x − 0.45 = 20 · y · (z − 0.30) [m], not in any plane.
  It starts and ends at (0.450, 0, 0.350) m.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

PLANE_HEIGHT_M = 0.30
"""Height of the 2-D curve's plane (and the 3-D curve's mid-height) above the base [m]."""

TOOL_POINTING_DOWN = np.array(
    [
        [0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0],
    ]
)
"""Fixed flange orientation of the experiments (columns: the flange axes in the base
frame): tool axis (flange x) along −z, flange y along +y, flange z along +x."""
TOOL_POINTING_DOWN.setflags(write=False)

TOOL_TILT_DEG = 20.0
"""Tilt of the experiments' tool from the vertical, about the base x axis [deg]."""


def _rotation_about_x(angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


TOOL_ORIENTATION = _rotation_about_x(np.radians(TOOL_TILT_DEG)) @ TOOL_POINTING_DOWN
"""[choice] The fixed flange orientation of the experiments: pointing down, tilted by
:data:`TOOL_TILT_DEG` towards −y. With the tool exactly vertical the arm's geometry keeps
J4 at 0 and J6 equal to J1 along both curves, so the wrist would never be tested; the
tilt makes J4, J5 and J6 all move."""
TOOL_ORIENTATION.setflags(write=False)

CurvePoint = tuple[np.ndarray, np.ndarray, np.ndarray]
"""p [m], dp/dφ [m/rad], d²p/dφ² [m/rad²], each of shape (3,)."""


class CartesianCurve(Protocol):
    """A closed curve of flange positions, one loop per 2π of phase."""

    name: str
    """Name in results and scenario files, e.g. "figure_eight"."""

    def position(self, phase: float) -> CurvePoint:
        """p(φ) [m], dp/dφ [m/rad] and d²p/dφ² [m/rad²] at phase φ [rad]."""
        ...


@dataclass(frozen=True)
class FigureEight:
    """x = x_c + a sin 2φ, y = y_c + b sin φ, z = z_c: a figure-eight in a horizontal plane."""

    centre_m: tuple[float, float, float] = (0.450, 0.0, PLANE_HEIGHT_M)
    """Centre (x_c, y_c, z_c), the crossing point where a loop starts and ends [m]."""
    half_length_x_m: float = 0.050
    """a: half the extent along x [m] (100 mm in all)."""
    half_length_y_m: float = 0.100
    """b: half the extent along y [m] (200 mm in all)."""
    name: str = "figure_eight"
    """Name in results and scenario files."""

    def position(self, phase: float) -> CurvePoint:
        a, b = self.half_length_x_m, self.half_length_y_m
        sine, cosine = np.sin(phase), np.cos(phase)
        sine2, cosine2 = np.sin(2 * phase), np.cos(2 * phase)
        centre = np.asarray(self.centre_m, dtype=float)
        position = centre + np.array([a * sine2, b * sine, 0.0])
        first = np.array([2 * a * cosine2, b * cosine, 0.0])
        second = np.array([-4 * a * sine2, -b * sine, 0.0])
        return position, first, second


@dataclass(frozen=True)
class SpaceCurve:
    """The figure-eight of :class:`FigureEight` with z = z_c + c cos φ: a closed 3-D curve."""

    centre_m: tuple[float, float, float] = (0.450, 0.0, PLANE_HEIGHT_M)
    """Centre (x_c, y_c, z_c) [m]; the curve spans z_c ± c."""
    half_length_x_m: float = 0.050
    """a: half the extent along x [m]."""
    half_length_y_m: float = 0.100
    """b: half the extent along y [m]."""
    half_height_m: float = 0.050
    """c: half the extent along z [m] (±50 mm)."""
    name: str = "space_curve"
    """Name in results and scenario files."""

    def position(self, phase: float) -> CurvePoint:
        a, b, c = self.half_length_x_m, self.half_length_y_m, self.half_height_m
        sine, cosine = np.sin(phase), np.cos(phase)
        sine2, cosine2 = np.sin(2 * phase), np.cos(2 * phase)
        centre = np.asarray(self.centre_m, dtype=float)
        position = centre + np.array([a * sine2, b * sine, c * cosine])
        first = np.array([2 * a * cosine2, b * cosine, -c * sine])
        second = np.array([-4 * a * sine2, -b * sine, -c * cosine])
        return position, first, second


CURVES: dict[str, CartesianCurve] = {
    FigureEight.name: FigureEight(),
    SpaceCurve.name: SpaceCurve(),
}
"""The curves of method.md §7 by scenario name."""
