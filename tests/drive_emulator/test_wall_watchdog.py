"""drive_emulator.wall_watchdog: the master's silence, not the drive process's stalls."""

from drive_emulator.wall_watchdog import WallWatchdog


def looks(watchdog: WallWatchdog, start_s: float, end_s: float, every_s: float = 0.01) -> float:
    """The loop looking every ``every_s`` from ``start_s`` to ``end_s``; the last silence."""
    silent, now = 0.0, start_s
    while now <= end_s + 1e-12:
        silent = watchdog.silent_s(now)
        now += every_s
    return silent


def test_a_master_that_stops_sending_is_silent_for_as_long_as_it_stopped() -> None:
    watchdog = WallWatchdog(0.0)
    watchdog.frame(0.0)
    assert abs(looks(watchdog, 0.01, 0.15) - 0.15) < 1e-9
    watchdog.frame(0.155)
    assert watchdog.silent_s(0.16) < 0.01 and watchdog.own_stalls == 0


def test_a_pause_of_the_drive_process_itself_is_not_the_masters_silence() -> None:
    watchdog = WallWatchdog(0.0)
    watchdog.frame(0.0)
    looks(watchdog, 0.01, 0.03)
    # The machine paused everything for 100 ms; the drive looks first when it resumes.
    silent = watchdog.silent_s(0.13)
    assert abs(silent - 0.03) < 1e-9 and watchdog.own_stalls == 1
    # The master, resumed too, sends; had it not, the silence would have grown again.
    assert abs(looks(watchdog, 0.14, 0.25) - 0.15) < 1e-9
