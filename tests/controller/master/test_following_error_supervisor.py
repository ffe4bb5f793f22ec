"""controller.master.following_error_supervisor: when a joint trips, and which."""

import numpy as np

from contract.following_error import FollowingErrorWindow
from controller.master.following_error_supervisor import FollowingErrorSupervisor

WINDOW = FollowingErrorWindow((10.0, 10.0, 10.0, 10.0, 5.0, 5.0), time_ms=10.0)


def errors_deg(**joints) -> np.ndarray:
    error = np.zeros(6)
    for name, value in joints.items():
        error[int(name[1:]) - 1] = value
    return np.radians(error)


def test_a_joint_trips_once_it_has_been_outside_longer_than_the_time_out() -> None:
    supervisor = FollowingErrorSupervisor(WINDOW, cycle_s=1e-3)
    for _ in range(10):  # 10 ms outside: not longer than the time-out yet
        assert supervisor.update(errors_deg(j5=6.0)) is None
    trip = supervisor.update(errors_deg(j5=6.0))
    assert trip is not None and trip.joint == 5 and trip.outside_cycles == 11
    assert np.isclose(trip.error_deg, 6.0)
    assert trip.message(1e-3) == (
        "following error on J5: +6.00° outside its ±5° window for 11 ms (time-out 10 ms)"
    )
    assert trip.as_dict(1234)["cycle"] == 1234 and trip.as_dict(1234)["joint"] == 5


def test_coming_back_inside_starts_the_count_again() -> None:
    supervisor = FollowingErrorSupervisor(WINDOW, cycle_s=1e-3)
    for _ in range(100):
        for _ in range(10):
            assert supervisor.update(errors_deg(j1=-12.0)) is None
        assert supervisor.update(errors_deg(j1=-9.0)) is None


def test_a_zero_time_out_trips_at_the_first_cycle_outside_and_nan_is_outside() -> None:
    supervisor = FollowingErrorSupervisor(FollowingErrorWindow(time_ms=0.0), cycle_s=5e-3)
    assert supervisor.update(errors_deg(j3=9.9)) is None
    error = errors_deg()
    error[3] = np.nan
    trip = supervisor.update(error)
    assert trip is not None and trip.joint == 4


def test_of_joints_tripping_together_the_one_farthest_out_is_named() -> None:
    supervisor = FollowingErrorSupervisor(WINDOW, cycle_s=1e-3)
    trip = None
    for _ in range(11):
        trip = supervisor.update(errors_deg(j1=15.0, j6=-9.0))  # 1.5 and 1.8 widths out
    assert trip is not None and trip.joint == 6


def test_the_time_out_counts_in_cycles_of_the_bus() -> None:
    supervisor = FollowingErrorSupervisor(WINDOW, cycle_s=5e-3)
    assert supervisor.update(errors_deg(j2=11.0)) is None
    assert supervisor.update(errors_deg(j2=11.0)) is None
    assert supervisor.update(errors_deg(j2=11.0)) is not None  # 15 ms > 10 ms
