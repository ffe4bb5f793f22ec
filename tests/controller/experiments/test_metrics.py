"""Metrics against hand-computed values and brute force."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from controller.experiments.metrics import iso_pose_repeatability, mrmse, smallest_enclosing_circle


def test_mrmse_by_hand() -> None:
    errors = np.array([[1.0, 0.0, -2.0], [-1.0, 3.0, 2.0], [1.0, 4.0, 2.0], [-1.0, 0.0, -2.0]])
    rms, largest = mrmse(errors)
    np.testing.assert_allclose(rms, [1.0, 2.5, 2.0])
    assert largest == 2.5
    with pytest.raises(ValueError, match="shape"):
        mrmse(np.zeros(3))


def _brute_force_circle(points: np.ndarray) -> float:
    """Smallest radius among the circles on every pair and triple that hold every point."""
    points = points - points.mean(axis=0)
    candidates = []
    for a, b in itertools.combinations(points, 2):
        candidates.append(((a + b) / 2, np.linalg.norm(a - b) / 2))
    for a, b, c in itertools.combinations(points, 3):
        matrix = 2 * np.array([b - a, c - a])
        if abs(np.linalg.det(matrix)) < 1e-12:
            continue
        centre = np.linalg.solve(matrix, [b @ b - a @ a, c @ c - a @ a])
        candidates.append((centre, np.linalg.norm(a - centre)))
    return min(
        radius
        for centre, radius in candidates
        if np.all(np.linalg.norm(points - centre, axis=1) <= radius * (1 + 1e-9) + 1e-15)
    )


@pytest.mark.parametrize("count", [2, 3, 4, 6, 9, 12])
def test_smallest_enclosing_circle_against_brute_force(count: int) -> None:
    rng = np.random.default_rng(count)
    for _ in range(20):
        # Stop positions of a repeatability test: a few µm around the target, in mm.
        points = np.array([449.95, -0.03]) + rng.normal(0.0, 0.01, size=(count, 2))
        centre, radius = smallest_enclosing_circle(points)
        assert np.all(np.linalg.norm(points - centre, axis=1) <= radius * (1 + 1e-9))
        assert radius == pytest.approx(_brute_force_circle(points), rel=1e-9)


def test_smallest_enclosing_circle_by_hand() -> None:
    centre, radius = smallest_enclosing_circle(np.array([[1.0, 2.0]]))
    np.testing.assert_allclose(centre, [1.0, 2.0])
    assert radius == 0.0
    # An equilateral triangle: the circumcircle.
    triangle = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, math.sqrt(3.0)]])
    centre, radius = smallest_enclosing_circle(triangle)
    np.testing.assert_allclose(centre, [1.0, 1 / math.sqrt(3.0)], atol=1e-12)
    assert radius == pytest.approx(2 / math.sqrt(3.0))
    # An obtuse triangle: the circle on its longest side.
    centre, radius = smallest_enclosing_circle(np.array([[0.0, 0.0], [4.0, 0.0], [2.0, 0.5]]))
    np.testing.assert_allclose(centre, [2.0, 0.0], atol=1e-12)
    assert radius == pytest.approx(2.0)
    # Collinear points and repeats.
    line = np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 3.0], [1.0, 1.0], [2.0, 2.0]])
    centre, radius = smallest_enclosing_circle(line)
    np.testing.assert_allclose(centre, [1.5, 1.5], atol=1e-12)
    assert radius == pytest.approx(1.5 * math.sqrt(2.0))
    centre, radius = smallest_enclosing_circle(np.array([[5.0, 5.0]] * 4))
    assert radius == 0.0
    # Co-circular points (every triple gives the same circle) and one inside.
    angles = np.linspace(0.0, 2 * math.pi, 8, endpoint=False) + 0.1
    ring = np.c_[3.0 + 2.0 * np.cos(angles), -1.0 + 2.0 * np.sin(angles)]
    centre, radius = smallest_enclosing_circle(np.vstack([ring, [[3.5, -1.2]]]))
    np.testing.assert_allclose(centre, [3.0, -1.0], atol=1e-12)
    assert radius == pytest.approx(2.0)


def test_smallest_enclosing_circle_of_spread_points() -> None:
    rng = np.random.default_rng(7)
    for count in (5, 10):
        points = rng.uniform(-1.0, 1.0, size=(count, 2))
        centre, radius = smallest_enclosing_circle(points)
        assert np.all(np.linalg.norm(points - centre, axis=1) <= radius * (1 + 1e-12))
        assert radius == pytest.approx(_brute_force_circle(points), rel=1e-9)


def test_iso_pose_repeatability_by_hand() -> None:
    # Four points on a unit square's corners around the origin: every l_j = √2, S_l = 0.
    square = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    assert iso_pose_repeatability(square) == pytest.approx(math.sqrt(2.0))
    # 3-D, distances from the mean (0, 0, 0): 1, 1, 2, 2 → l̄ = 1.5, S_l = √(1/3).
    points = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, -2.0, 0.0]])
    assert iso_pose_repeatability(points) == pytest.approx(1.5 + 3 * math.sqrt(1 / 3))
    with pytest.raises(ValueError, match="n ≥ 2"):
        iso_pose_repeatability(np.zeros((1, 3)))
