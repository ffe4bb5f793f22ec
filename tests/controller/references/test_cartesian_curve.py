"""The curves of experiment 1: closed, C², of the documented size and height."""

from __future__ import annotations

import numpy as np
import pytest

from controller.references.cartesian_curve import (
    CURVES,
    PLANE_HEIGHT_M,
    TOOL_POINTING_DOWN,
    FigureEight,
    SpaceCurve,
)

PHASES = np.linspace(0.0, 2.0 * np.pi, 2001)


def _sampled(curve) -> np.ndarray:
    return np.array([curve.position(phase)[0] for phase in PHASES])


@pytest.mark.parametrize("curve", list(CURVES.values()), ids=list(CURVES))
def test_closed_with_its_derivatives(curve) -> None:
    start, end = curve.position(0.0), curve.position(2.0 * np.pi)
    for at_start, at_end in zip(start, end, strict=True):
        np.testing.assert_allclose(at_end, at_start, atol=1e-15)


@pytest.mark.parametrize("curve", list(CURVES.values()), ids=list(CURVES))
def test_derivatives_match_finite_differences(curve) -> None:
    step = 1e-5
    for phase in np.linspace(0.0, 2.0 * np.pi, 37):
        before, here, after = (curve.position(phase + k * step) for k in (-1, 0, 1))
        np.testing.assert_allclose((after[0] - before[0]) / (2 * step), here[1], atol=1e-9)
        np.testing.assert_allclose((after[1] - before[1]) / (2 * step), here[2], atol=1e-9)


def test_figure_eight_size_and_plane() -> None:
    points = _sampled(FigureEight())
    np.testing.assert_allclose(points.min(axis=0), [0.40, -0.10, PLANE_HEIGHT_M], atol=1e-6)
    np.testing.assert_allclose(points.max(axis=0), [0.50, 0.10, PLANE_HEIGHT_M], atol=1e-6)
    np.testing.assert_allclose(points[0], [0.45, 0.0, PLANE_HEIGHT_M], atol=1e-15)
    # It crosses itself at the centre: phase π comes back to the start point.
    np.testing.assert_allclose(FigureEight().position(np.pi)[0], points[0], atol=1e-15)


def test_space_curve_size_and_no_self_crossing() -> None:
    points = _sampled(SpaceCurve())
    np.testing.assert_allclose(points.min(axis=0), [0.40, -0.10, PLANE_HEIGHT_M - 0.05], atol=1e-6)
    np.testing.assert_allclose(points.max(axis=0), [0.50, 0.10, PLANE_HEIGHT_M + 0.05], atol=1e-6)
    # The figure-eight's crossing is split 100 mm in height.
    top, bottom = SpaceCurve().position(0.0)[0], SpaceCurve().position(np.pi)[0]
    np.testing.assert_allclose(top - bottom, [0.0, 0.0, 0.1], atol=1e-15)
    # Not planar: the centred points span three dimensions.
    singular_values = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
    assert singular_values[-1] > 0.05 * singular_values[0]


def test_tool_points_down() -> None:
    rotation = TOOL_POINTING_DOWN
    np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(rotation) == pytest.approx(1.0)
    np.testing.assert_allclose(rotation[:, 0], [0.0, 0.0, -1.0])  # tool axis = flange x


def test_names_match_the_scenario_names() -> None:
    from contract.scenario import CURVE_NAMES

    assert set(CURVES) == set(CURVE_NAMES)
    assert all(curve.name == name for name, curve in CURVES.items())
