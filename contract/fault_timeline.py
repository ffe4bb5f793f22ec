"""Faults on a run's timeline: at t = 2 s, on slave 3, frame loss 20 % for 0.5 s.

A scenario file lists them as an array of tables, each a fault request
(:mod:`contract.fault_request`) with when and where::

    [[faults]]
    at_s = 2.0            # along the tracked run [s] (t = 0 where the trace starts)
    target = "slave 3"    # or "plant"
    fault = "frame_loss"
    probability = 0.2
    duration_s = 0.5

and ``hil run --fault "2.0 slave 3 frame_loss probability=0.2 duration_s=0.5"`` adds one
from the command line. The master sends each to the process that applies it in the
cycle whose run time reaches ``at_s``, before that cycle's frame: in lockstep the fault
then acts from that very cycle, so a seed and a timeline give the same bits every run.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from contract.errors import FaultRequestError
from contract.fault_request import (
    FaultRequest,
    Target,
    check_target,
    describe_target,
    parse_fault_request,
)
from contract.fault_text import parse_words, take_target

MAX_AT_S = 86_400.0
"""Latest time a fault may be placed at [s] (a day)."""

TIME_TOLERANCE_S = 1e-9
"""A cycle at ``at_s`` less this counts as reaching it (floating-point run times)."""


@dataclass(frozen=True)
class TimedFault:
    """One fault of a timeline."""

    at_s: float
    """When, along the tracked run [s]: t = 0 at the trace's first row (after any
    approach move), as in ``result.json`` and ``trace.npz``."""
    target: Target
    """A slave 1..6 or ``"plant"``."""
    request: FaultRequest
    """What to inject."""

    def __post_init__(self) -> None:
        at = self.at_s
        if isinstance(at, bool) or not isinstance(at, (int, float)) or not math.isfinite(at):
            raise FaultRequestError(f"at_s must be a number of seconds, got {at!r}")
        if not 0.0 <= at <= MAX_AT_S:
            raise FaultRequestError(f"at_s must be in [0, {MAX_AT_S:g}] s, got {at}")
        object.__setattr__(self, "at_s", float(at))
        check_target(self.request, self.target)

    def describe(self) -> str:
        """One line, e.g. ``at 2 s, slave 3: frame_loss probability=0.2 for 0.5 s``."""
        return f"at {self.at_s:g} s, {describe_target(self.target)}: {self.request.describe()}"


def timed_fault_from_table(table: Mapping[str, object], source: str) -> TimedFault:
    """A timed fault from a scenario file's ``[[faults]]`` table."""

    if not isinstance(table, Mapping):
        raise FaultRequestError(f"{source}: each [[faults]] entry is a table, got {table!r}")
    values = dict(table)
    for key in ("at_s", "target"):
        if key not in values:
            raise FaultRequestError(f"{source}: a [[faults]] entry needs {key!r}, got {values}")
    at_s, target_text = values.pop("at_s"), values.pop("target")
    if isinstance(target_text, int) and not isinstance(target_text, bool):
        target_text = f"slave {target_text}"
    if not isinstance(target_text, str):
        raise FaultRequestError(f"{source}: target is 'slave N' or 'plant', got {target_text!r}")
    try:
        target, rest = take_target(target_text.split())
        if rest:
            raise FaultRequestError(f"target is 'slave N' or 'plant', got {target_text!r}")
        return TimedFault(at_s, target, parse_fault_request(values))  # type: ignore[arg-type]
    except FaultRequestError as error:
        raise FaultRequestError(f"{source}: [[faults]] {error}") from None


def parse_timed_fault(text: str) -> TimedFault:
    """``"2.0 slave 3 frame_loss probability=0.2 duration_s=0.5"`` (``hil run --fault``)."""

    words = text.split()
    if len(words) < 3:
        raise FaultRequestError(
            f"a timed fault is 'AT_S slave N|plant FAULT [key=value ...]', got {text!r}"
        )
    try:
        at_s = float(words[0])
    except ValueError:
        raise FaultRequestError(
            f"a timed fault starts with its time [s], got {words[0]!r}"
        ) from None
    target, request = parse_words(words[1], words[2:])
    return TimedFault(at_s, target, request)


class FaultTimeline:
    """A run's timed faults in time order; :meth:`due` hands each out once."""

    def __init__(self, faults: Iterable[TimedFault] = ()) -> None:
        # Stable: faults at the same time go out in the order they were given.
        self._faults = sorted(faults, key=lambda fault: fault.at_s)
        self._next = 0

    def __len__(self) -> int:
        return len(self._faults)

    def due(self, time_s: float) -> list[TimedFault]:
        """The faults whose time has come by run time ``time_s`` [s], not handed out yet."""
        start = self._next
        while (
            self._next < len(self._faults)
            and self._faults[self._next].at_s <= time_s + TIME_TOLERANCE_S
        ):
            self._next += 1
        return self._faults[start : self._next]
