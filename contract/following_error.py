"""The following-error window: how far and how long a joint may lag its reference.

CiA 402 gives a drive in a position mode a following-error window (0x6065) and time-out
(0x6066): the drive faults when its actual position stays outside ``target ± window``
for longer than the time-out. In cyclic synchronous torque the drive is never told the
position target, so the master supervises instead, with the same two numbers per joint
(:mod:`controller.master.following_error_supervisor`); a trip is the master's safety
stop (quick stop, brakes on), as for a drive fault.

Defaults (:data:`DEFAULT_WINDOW_DEG`, :data:`DEFAULT_TIME_MS`), chosen for this arm from
what its runs do (``docs/supervision.md`` has the runs):

* good runs stay far inside 10°: over some 300 runs (``hil reproduce`` on both
  profiles, the shipped jitter, payload-burst and tuning campaigns, the realistic arm
  under 500 µs of Sync0 jitter) the largest error of any joint at any cycle was 1.8°
  (IDC, case III, J3);
* a lost arm is far outside it at once: NSC with gains tuned on the ideal arm, run on
  the realistic one, leaves ±10° on J1 and is at 13–55° 100 ms later (about 8 rad/s);
* the time-out is for a reading, not a motion: no good run comes within five times the
  window, so it only has to let one or two stale or noisy cycles pass (a late frame, an
  encoder step); 20 ms is 20 cycles at 1 ms, 4 at 5 ms, and a diverging arm travels
  about 9° more in it.

A :class:`FollowingErrorWindow` of ``None`` (``off``) turns the supervision off.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from contract.arm import JOINT_COUNT
from contract.errors import ConfigError

DEFAULT_WINDOW_DEG = 10.0
"""Half-width of each joint's window around its reference [deg]."""

DEFAULT_TIME_MS = 20.0
"""How long a joint may stay outside its window before the stop [ms]."""

MAX_TIME_MS = 10_000.0
"""Longest time-out accepted [ms]: beyond it the window supervises nothing."""

OFF = "off"
"""What the option and the scenario key say to turn the supervision off."""


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


@dataclass(frozen=True)
class FollowingErrorWindow:
    """Each joint's window [deg] and the time-out [ms] (module docstring)."""

    window_deg: tuple[float, ...] = (DEFAULT_WINDOW_DEG,) * JOINT_COUNT
    """Half-width of each joint's window around its reference [deg], joint 1 first; each
    finite and > 0."""
    time_ms: float = DEFAULT_TIME_MS
    """How long a joint may stay outside its window before the stop [ms], in
    [0, :data:`MAX_TIME_MS`]; 0 stops at the first cycle outside."""

    def __post_init__(self) -> None:
        window = self.window_deg
        if (
            not isinstance(window, tuple)
            or len(window) != JOINT_COUNT
            or not all(_is_number(v) and math.isfinite(v) and v > 0 for v in window)
        ):
            raise ConfigError(
                f"following-error window: expected {JOINT_COUNT} finite widths > 0 [deg], "
                f"got {window!r}"
            )
        if not (_is_number(self.time_ms) and 0.0 <= self.time_ms <= MAX_TIME_MS):
            raise ConfigError(
                f"following-error time: expected a time in [0, {MAX_TIME_MS:g}] ms, "
                f"got {self.time_ms!r}"
            )

    def describe(self) -> str:
        """``±10° on every joint for 20 ms`` or the widths joint by joint."""
        widths = set(self.window_deg)
        where = (
            f"±{self.window_deg[0]:g}° on every joint"
            if len(widths) == 1
            else "±" + "/".join(f"{v:g}" for v in self.window_deg) + "° (J1…J6)"
        )
        return f"{where} for {self.time_ms:g} ms"

    def as_dict(self) -> dict:
        """For results: the widths [deg] and the time-out [ms]."""
        return {"window_deg": list(self.window_deg), "time_ms": self.time_ms}


DEFAULT_WINDOW = FollowingErrorWindow()
"""The supervision every run gets unless told otherwise."""


def window_from_values(
    window: float | Sequence[float] | str | None,
    time_ms: float | None = None,
    source: str | None = None,
) -> FollowingErrorWindow | None:
    """The window an option or a scenario key gives: one width for every joint, one per
    joint, or ``"off"`` (None); ``time_ms`` None keeps the default time-out. Whatever
    else came is refused, naming ``source`` if given (a file's keys)."""
    if isinstance(window, str) and window.strip().lower() == OFF:
        return None
    if window is None:
        widths: tuple = (DEFAULT_WINDOW_DEG,) * JOINT_COUNT
    elif _is_number(window):
        widths = (float(window),) * JOINT_COUNT
    elif isinstance(window, (list, tuple)):
        widths = tuple(float(v) if _is_number(v) else v for v in window)
    else:
        raise ConfigError(
            f"{source or 'following-error window'}: expected a width [deg], {JOINT_COUNT} "
            f"widths or {OFF!r}, got {window!r}"
        )
    time = DEFAULT_TIME_MS if time_ms is None else time_ms
    if _is_number(time):
        time = float(time)
    try:
        return FollowingErrorWindow(widths, time)
    except ConfigError as error:
        if source is None:
            raise
        raise ConfigError(f"{source}: {error}") from None


def parse_window(text: str, time_ms: float | None = None) -> FollowingErrorWindow | None:
    """``--following-error``'s value: ``10``, ``10,10,8,8,5,5`` or ``off``."""
    if text.strip().lower() == OFF:
        return None
    try:
        values = [float(part) for part in text.split(",")]
    except ValueError:
        raise ConfigError(
            f"following-error window: expected a width [deg], {JOINT_COUNT} comma-separated "
            f"widths or {OFF!r}, got {text!r}"
        ) from None
    return window_from_values(values[0] if len(values) == 1 else values, time_ms)


def resolve_window(
    option: str | None,
    time_ms: float | None,
    case_window: float | Sequence[float] | str | None = None,
    case_time_ms: float | None = None,
) -> FollowingErrorWindow | None:
    """A run's window: the command line's (``option``, ``time_ms``) where given, else the
    scenario's keys (``following_error_window_deg``, ``following_error_time_ms``), else
    :data:`DEFAULT_WINDOW`."""
    time = time_ms if time_ms is not None else case_time_ms
    if option is not None:
        return parse_window(option, time)
    return window_from_values(case_window, time)
