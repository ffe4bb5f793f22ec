"""The tracking history: errors in the documented units, a window over bus time, and a
fresh start when a new master begins at a lower cycle."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contract.arm import HOME_POSE_DEG
from contract.wire import MasterPhase, Telemetry
from controller.model.dynamics_model import DynamicsModel
from dashboard.tracking_history import TrackingHistory

HOME_RAD = tuple(math.radians(v) for v in HOME_POSE_DEG)


def telemetry(cycle: int, reference: tuple[float, ...], measured: tuple[float, ...]) -> Telemetry:
    zeros = (0.0,) * len(reference)
    return Telemetry(cycle, 0, MasterPhase.RUNNING, 18, 18, 0, 0, 0, 0, reference, measured, zeros)


def straight_line(position_rad: np.ndarray) -> np.ndarray:
    """A stand-in kinematics: the flange 1 m along x per radian of joint 1."""
    return np.array([position_rad[0], 0.0, 0.0])


def test_joint_error_is_measured_minus_reference_in_degrees() -> None:
    history = TrackingHistory(straight_line)
    reference = (0.1, 0.2, 0.0, 0.0, 0.0, 0.0)
    measured = (0.1 + math.radians(0.5), 0.2 - math.radians(2.0), 0.0, 0.0, 0.0, 0.0)
    history.add(telemetry(10, reference, measured))
    window = history.window(1e-3)
    assert window.size == 1
    assert window.joint_error_deg[0] == pytest.approx([0.5, -2.0, 0, 0, 0, 0])
    assert window.time_s[0] == pytest.approx(0.010)


def test_cartesian_error_is_the_flange_distance_in_millimetres() -> None:
    history = TrackingHistory(straight_line)
    history.add(telemetry(10, (0.300,) + (0.0,) * 5, (0.3025,) + (0.0,) * 5))
    window = history.window(1e-3)
    assert window.cartesian_error_mm[0] == pytest.approx(2.5)
    assert window.desired_flange_m[0] == pytest.approx([0.300, 0, 0])
    assert window.actual_flange_m[0] == pytest.approx([0.3025, 0, 0])


def test_the_flange_path_is_the_controllers_forward_kinematics() -> None:
    """Same numbers as the model the run is scored with (MRMSE_C)."""
    model = DynamicsModel()
    history = TrackingHistory(model.flange_position)
    history.add(telemetry(10, HOME_RAD, HOME_RAD))
    window = history.window(1e-3)
    assert window.desired_flange_m[0] == pytest.approx(model.flange_position(np.array(HOME_RAD)))
    assert window.cartesian_error_mm[0] == 0.0


def test_only_the_last_window_of_bus_time_is_kept() -> None:
    history = TrackingHistory(straight_line, window_s=1.0)
    for cycle in range(0, 3001, 10):
        history.add(telemetry(cycle, (0.0,) * 6, (0.0,) * 6))
    window = history.window(1e-3)
    assert window.time_s[0] == pytest.approx(2.0) and window.time_s[-1] == pytest.approx(3.0)
    # At a 2 ms cycle the same cycles span twice the bus time.
    assert history.window(2e-3).time_s[0] == pytest.approx(6.0 - 1.0)


def test_samples_are_bounded_in_number() -> None:
    history = TrackingHistory(straight_line, window_s=1e9, max_samples=50)
    for cycle in range(200):
        history.add(telemetry(cycle, (0.0,) * 6, (0.0,) * 6))
    assert history.window(1e-3).size == 50


def test_a_new_master_starting_at_a_lower_cycle_starts_the_history_afresh() -> None:
    history = TrackingHistory(straight_line)
    for cycle in (100, 110, 120):
        history.add(telemetry(cycle, (0.0,) * 6, (0.0,) * 6))
    history.add(telemetry(0, (0.0,) * 6, (0.0,) * 6))
    assert history.window(1e-3).size == 1


def test_an_empty_history_gives_empty_arrays_of_the_right_shapes() -> None:
    window = TrackingHistory(straight_line).window(1e-3)
    assert window.size == 0
    assert window.desired_flange_m.shape == (0, 3)
    assert window.cartesian_error_mm.shape == (0,)
