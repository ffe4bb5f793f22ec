"""The figures of merit of method.md §7, as pure functions of recorded arrays.

* :func:`mrmse`: RMS of each column of an error record over the run, and the largest
  of them (MRMSE_J over the joints, MRMSE_C over the Cartesian axes x, y, z).
* :func:`smallest_enclosing_circle`: the paper's repeatability measure, the radius of
  the smallest circle that holds every stop position (in the plane of the target).
* :func:`iso_pose_repeatability`: ISO 9283 pose repeatability RP = l̄ + 3 S_l.

Units are those of the inputs.
"""

from __future__ import annotations

import math

import numpy as np


def mrmse(errors: np.ndarray) -> tuple[np.ndarray, float]:
    """RMS of each column of ``errors`` (N samples × k channels) and the largest of them."""
    errors = np.asarray(errors, dtype=float)
    if errors.ndim != 2 or errors.shape[0] == 0 or errors.shape[1] == 0:
        raise ValueError(f"errors must be an (N, k) array with N, k ≥ 1, got shape {errors.shape}")
    rms = np.sqrt(np.mean(errors**2, axis=0))
    return rms, float(rms.max())


Circle = tuple[np.ndarray, float]
"""Centre (shape (2,)) and radius, in the unit of the points."""


def _circle_of_two(a: np.ndarray, b: np.ndarray) -> Circle:
    centre = 0.5 * (a + b)
    return centre, float(np.linalg.norm(a - centre))


def _circle_of_three(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> Circle:
    """The circumcircle of a triangle, or for (nearly) collinear points the circle on the
    two farthest apart, which then holds the third."""
    ab, ac = b - a, c - a
    cross = ab[0] * ac[1] - ab[1] * ac[0]
    scale = max(float(ab @ ab), float(ac @ ac), 1e-300)
    if abs(cross) <= 1e-12 * scale:
        pairs = ((a, b), (a, c), (b, c))
        return max((_circle_of_two(p, q) for p, q in pairs), key=lambda circle: circle[1])
    # Circumcentre relative to a, from |x − a|² = |x − b|² = |x − c|².
    ab2, ac2 = float(ab @ ab), float(ac @ ac)
    offset = np.array([ac[1] * ab2 - ab[1] * ac2, ab[0] * ac2 - ac[0] * ab2]) / (2.0 * cross)
    return a + offset, float(np.linalg.norm(offset))


def smallest_enclosing_circle(points_xy: np.ndarray) -> Circle:
    """The smallest circle holding every point of ``points_xy`` (n × 2): centre and radius.

    Welzl's incremental algorithm, exact up to rounding. The points are taken in the
    order given (no shuffle, so the result is deterministic): O(n³) at worst, which is
    nothing for the tens of stops of a repeatability test.
    """
    points = np.asarray(points_xy, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or points.shape[0] == 0:
        raise ValueError(f"points must be an (n, 2) array with n ≥ 1, got shape {points.shape}")
    # Work relative to the mean: stops a few µm apart hundreds of mm from the origin
    # would otherwise lose their digits in the circumcentre's squares.
    origin = points.mean(axis=0)
    points = points - origin
    extent = float(np.max(np.abs(points)))
    # Slack for rounding so that points on the circle count as inside.
    slack = 1e-12 * max(extent, 1e-300)

    def holds(circle: Circle, point: np.ndarray) -> bool:
        return float(np.linalg.norm(point - circle[0])) <= circle[1] + slack

    circle: Circle = (points[0].copy(), 0.0)
    for i in range(1, len(points)):
        if holds(circle, points[i]):
            continue
        # points[i] is on the boundary of the smallest circle of points[: i + 1].
        circle = (points[i].copy(), 0.0)
        for j in range(i):
            if holds(circle, points[j]):
                continue
            circle = _circle_of_two(points[i], points[j])
            for k in range(j):
                if not holds(circle, points[k]):
                    circle = _circle_of_three(points[i], points[j], points[k])
    return circle[0] + origin, circle[1]


def iso_pose_repeatability(points: np.ndarray) -> float:
    """ISO 9283 pose repeatability RP = l̄ + 3 S_l of n ≥ 2 attained positions (n × d).

    l_j is the distance of position j from the mean position, l̄ their mean and S_l
    their sample standard deviation (n − 1 in the denominator). ISO 9283 asks for 30
    cycles.
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[0] < 2 or points.shape[1] == 0:
        raise ValueError(f"points must be an (n, d) array with n ≥ 2, got shape {points.shape}")
    distances = np.linalg.norm(points - points.mean(axis=0), axis=1)
    spread = math.sqrt(float(np.sum((distances - distances.mean()) ** 2)) / (len(points) - 1))
    return float(distances.mean() + 3.0 * spread)
