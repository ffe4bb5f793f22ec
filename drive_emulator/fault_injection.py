"""Faults injected into one drive at run time: explicit, seeded, counted in cycles.

:class:`InjectedFaults` holds what fault-injection requests (:mod:`contract.fault_request`)
asked of one drive; :meth:`~drive_emulator.drive.Drive.cycle` asks it once per cycle
what they do to that cycle (:meth:`InjectedFaults.next_cycle`):

* ``jitter``: the Sync0 offset comes from the injected model instead of the drive's
  own (which is still drawn, and discarded, so its sequence does not shift);
* ``frame_loss``: the cycle's frame is lost, first for ``burst_cycles`` cycles, then
  with ``probability`` each cycle; the drive runs the cycle as if the frame never came;
* ``encoder_noise``: whole counts drawn from N(0, std²) are added to the latched position;
* ``encoder_glitch``: ``counts`` added to the next cycle's latched position, once;
* ``encoder_resolution``: the latched position rounded down to whole steps;
* ``latency``: the frame's transit grows; past the output lead it misses Sync0;
* ``torque_limit``: the torque is clamped to the lower of this and 0x6072;
* ``drive_fault``: the power state machine's fault is raised once, with the code;
* ``clear``: everything above is removed, including a drive fault not yet raised.

A new request of a kind replaces the active one of that kind. Durations count the
drive's own cycles, round(duration_s / T) and at least one, from the first cycle after
the request. Random draws come from a generator of their own, seeded from the drive's
seed and slave and apart from the jitter's, so injecting a fault never shifts the
drive's jitter sequence; draws are made only while a random fault is active, in a
fixed order (jitter, frame loss, encoder noise). In lockstep, the same requests taking
effect at the same cycles give the same bits run after run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from contract.fault_request import (
    ClearRequest,
    DriveFaultRequest,
    EncoderGlitchRequest,
    EncoderNoiseRequest,
    EncoderResolutionRequest,
    FaultRequest,
    FrameLossRequest,
    JitterRequest,
    LatencyRequest,
    TorqueLimitRequest,
    check_target,
)
from contract.jitter import JitterModel, parse_jitter

INJECTION_STREAM = 0x696E6A
"""Second word of the injection generator's seed ("inj"); the jitter's is 0x64."""


@dataclass(frozen=True)
class CycleFaults:
    """What the injected faults do to one cycle of a drive."""

    sync0_offset_s: float | None
    """Sync0 offset from k·T drawn from the injected jitter model [s]; None: the drive's own."""
    frame_lost: bool
    """The cycle's output frame never reaches the slave."""
    encoder_noise_counts: int
    """Added to the latched position [counts]."""
    torque_limit_per_mille: int | None
    """Torque limit on top of 0x6072 [‰ of rated]; None: none."""
    fault_code: int | None
    """Error code of a drive fault to raise this cycle; None: none."""
    added_latency_s: float = 0.0
    """Extra master → slave transit of this cycle's frame [s]."""
    encoder_step_counts: int = 1
    """The latched position is rounded down to whole multiples of this [counts]."""


NO_FAULTS = CycleFaults(None, False, 0, None, None)
"""A cycle without injected faults."""


@dataclass
class _Active:
    """One active fault and how long it has left."""

    request: FaultRequest
    """What was asked."""
    cycles_left: int | None
    """Cycles it still applies to, this one included; None: until cleared."""
    burst_left: int = 0
    """Frame loss: cycles of its burst still to lose."""
    jitter: JitterModel | None = None
    """Jitter: the model, read once from the request's text."""


class InjectedFaults:
    """The faults injected into one drive (see the module docstring)."""

    def __init__(self, slave: int, cycle_s: float, seed: int) -> None:
        self.slave = slave
        """The drive's bus position; requests are checked against its joint."""
        self.cycle_s = cycle_s
        """Bus cycle T [s], to count durations in cycles."""
        self._rng = np.random.default_rng(np.random.SeedSequence([seed, INJECTION_STREAM, slave]))
        self._active: dict[str, _Active] = {}
        self._fault_code: int | None = None
        self._glitch_counts = 0

    @property
    def active(self) -> bool:
        """Whether any injected fault still acts."""
        return bool(self._active) or self._fault_code is not None or self._glitch_counts != 0

    def describe(self) -> list[str]:
        """The active faults, one text each (for status and logs)."""
        texts = [entry.request.describe() for entry in self._active.values()]
        if self._fault_code is not None:
            texts.append(f"drive_fault error_code=0x{self._fault_code:04X} (next cycle)")
        if self._glitch_counts:
            texts.append(f"encoder_glitch counts={self._glitch_counts} (next cycle)")
        return texts

    def cycles(self, duration_s: float | None) -> int | None:
        """A duration in this drive's cycles (at least one); None stays None."""
        return None if duration_s is None else max(1, round(duration_s / self.cycle_s))

    def apply(self, request: FaultRequest) -> None:
        """Take a request from the next cycle on; FaultRequestError if it is not a drive's."""
        check_target(request, self.slave)
        if isinstance(request, ClearRequest):
            self._active.clear()
            self._fault_code = None
            self._glitch_counts = 0
        elif isinstance(request, EncoderGlitchRequest):
            self._glitch_counts = request.counts
        elif isinstance(request, DriveFaultRequest):
            self._fault_code = request.error_code
        elif isinstance(request, FrameLossRequest):
            cycles = self.cycles(request.duration_s)
            if request.probability == 0.0:
                # A burst alone is over when the burst is.
                cycles = (
                    request.burst_cycles if cycles is None else min(cycles, request.burst_cycles)
                )
            self._active[request.fault] = _Active(request, cycles, burst_left=request.burst_cycles)
        elif isinstance(request, JitterRequest):
            self._active[request.fault] = _Active(
                request, self.cycles(request.duration_s), jitter=parse_jitter(request.model)
            )
        elif isinstance(
            request,
            (EncoderNoiseRequest, TorqueLimitRequest, LatencyRequest, EncoderResolutionRequest),
        ):
            self._active[request.fault] = _Active(request, self.cycles(request.duration_s))
        else:  # check_target refuses every other kind; this guards a new one forgotten here
            raise TypeError(f"no drive behaviour for {type(request).__name__}")

    def next_cycle(self, cycle: int) -> CycleFaults:
        """What the faults do to cycle ``cycle`` (call once per cycle); counts them down."""
        if not self.active:
            return NO_FAULTS
        offset_s = None
        lost = False
        noise = 0
        limit = None
        jitter = self._active.get(JitterRequest.fault)
        if jitter is not None and jitter.jitter is not None:
            offset_s = jitter.jitter.draw(self._rng, cycle)
        loss = self._active.get(FrameLossRequest.fault)
        if loss is not None:
            if loss.burst_left > 0:
                lost = True
                loss.burst_left -= 1
            elif loss.request.probability > 0.0:  # type: ignore[union-attr]
                lost = bool(self._rng.random() < loss.request.probability)  # type: ignore[union-attr]
        encoder = self._active.get(EncoderNoiseRequest.fault)
        if encoder is not None:
            std = encoder.request.std_counts  # type: ignore[union-attr]
            noise = round(float(self._rng.normal(0.0, std))) if std > 0 else 0
        torque = self._active.get(TorqueLimitRequest.fault)
        if torque is not None:
            limit = torque.request.per_mille  # type: ignore[union-attr]
        latency = self._active.get(LatencyRequest.fault)
        added_latency_s = latency.request.latency_us * 1e-6 if latency is not None else 0.0  # type: ignore[union-attr]
        resolution = self._active.get(EncoderResolutionRequest.fault)
        step = resolution.request.counts_per_step if resolution is not None else 1  # type: ignore[union-attr]
        noise += self._glitch_counts
        self._glitch_counts = 0
        code, self._fault_code = self._fault_code, None
        for name, entry in list(self._active.items()):
            if entry.cycles_left is not None:
                entry.cycles_left -= 1
                if entry.cycles_left <= 0:
                    del self._active[name]
        return CycleFaults(offset_s, lost, noise, limit, code, added_latency_s, step)
