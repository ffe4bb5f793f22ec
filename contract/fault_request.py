"""Fault-injection requests: the JSON a client sends to the process that applies a fault.

One wire contract for the CLI (``hil inject``), the dashboard and scenario timelines.
A request is a JSON object naming the fault and its parameters, e.g.::

    {"fault": "frame_loss", "probability": 0.2, "burst_cycles": 0, "duration_s": 0.5}

sent as the payload of a zenoh query to the queryable of the process that applies it:
``{prefix}/inject/slave/{slave}`` for a drive's faults, ``{prefix}/inject/plant`` for
the arm's. The process answers with one JSON object:

* ``{"ok": true, "fault": name, "cycle": k}``: accepted; it takes effect in the
  process's cycle k (null if the process has not run a cycle yet: then its first);
* ``{"ok": false, "error": why}``: refused, nothing changed.

Faults (``duration_s`` below is common to all, see :func:`parse_fault_request`):

=================  ======  ===============================================================
fault              target  parameters
=================  ======  ===============================================================
``jitter``         slave   ``model``: a jitter model's text, e.g. ``"gaussian:std=100us"``
                           (:func:`contract.jitter.parse_jitter`); replaces the
                           drive's own model while active
``frame_loss``     slave   ``probability`` in [0, 1] per cycle, ``burst_cycles`` ≥ 0
                           (the next N cycles lost for sure); either or both
``encoder_noise``  slave   ``std_counts`` ≥ 0: Gaussian noise on the position [counts]
``encoder_glitch`` slave   ``counts`` ≠ 0: one wrong reading, the next cycle (an event)
``encoder_resolution`` slave ``counts_per_step`` ≥ 1: a coarser encoder (position rounded
                           down to whole steps)
``latency``        slave   ``latency_us`` in [0, 10000]: added frame transit; beyond the
                           output lead (0.5 ms) every set-point misses its Sync0
``torque_limit``   slave   ``per_mille`` in 1 .. the joint's max torque (0x6072's bound)
``drive_fault``    slave   ``error_code`` 0x0001..0xFFFF (default 0x2310): a CiA 402 Fault
``push``           plant   ``torques_nm``: 6 external joint torques [N·m]; ``duration_s``
                           required, ≤ 10 s
``payload``        plant   ``mass_kg`` in [0, 10], ``offset_m``: 3 values within ±0.3 m
                           (null: keep the current offset)
``clear``          both    removes every injected fault of that target
=================  ======  ===============================================================

``duration_s``: null (or absent) keeps the fault until a ``clear``; a number > 0 ends
it after that long, counted in the applying process's own cycles
(round(duration_s / T), at least one), so in lockstep a fault that takes effect at a
given cycle ends at a given cycle. ``drive_fault`` and ``clear`` are events and take
none: a CiA 402 Fault stays until the master's fault reset, which ``clear`` does not do.

Every request class is frozen and checked in ``__post_init__``: a request that exists
is a valid request. Errors are :class:`~contract.errors.FaultRequestError` and say what was
expected and what came.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import MISSING, dataclass, fields
from typing import Any, ClassVar, Literal

from contract.arm import ENCODER_COUNTS_PER_MOTOR_REV, JOINT_COUNT, JOINTS
from contract.errors import ConfigError, FaultRequestError
from contract.keys import Keys
from contract.scenario import MAX_PAYLOAD_KG, MAX_PAYLOAD_OFFSET_M

PLANT = "plant"
"""The plant as a target (a slave is its number, 1 to 6)."""

Target = int | Literal["plant"]
"""Where a request goes: a slave number 1..6, or :data:`PLANT`."""

MAX_DURATION_S = 86_400.0
"""Longest ``duration_s`` [s] (a day; longer is what null, until cleared, is for)."""

MAX_BURST_CYCLES = 1_000_000
"""Longest burst of lost frames [cycles]."""

MAX_ENCODER_NOISE_COUNTS = float(ENCODER_COUNTS_PER_MOTOR_REV)
"""Largest encoder noise standard deviation [counts]: one motor revolution."""

MAX_TORQUE_LIMIT_PER_MILLE = max(joint.max_torque_per_mille for joint in JOINTS)
"""Largest torque limit of any joint [‰ of rated]; each joint's own bound is checked
by :func:`check_target`."""

MAX_LATENCY_US = 10_000.0
"""Largest added frame latency [µs]: ten cycles at 1 kHz."""

MAX_GLITCH_COUNTS = ENCODER_COUNTS_PER_MOTOR_REV * 100
"""Largest encoder glitch [counts]: a hundred motor revolutions."""

MAX_RESOLUTION_STEP_COUNTS = ENCODER_COUNTS_PER_MOTOR_REV
"""Coarsest encoder step [counts]: one per motor revolution."""

DEFAULT_DRIVE_FAULT_CODE = 0x2310
"""Error code (0x603F) of an injected drive fault unless one is given: CiA 402's
"continuous over-current", the trip a servo drive most often reports."""

MAX_PUSH_DURATION_S = 10.0
"""Longest push [s]: a push is a disturbance, not a way to drive the arm."""

PUSH_MAX_TORQUE_NM = tuple(joint.max_torque_nm for joint in JOINTS)
"""Largest external torque per joint [N·m]: the joint's peak motor torque, so that its
drive could hold against the push."""


def _fail(fault: str, message: str) -> FaultRequestError:
    return FaultRequestError(f"{fault}: {message}")


def _came(value: object) -> str:
    return f"{value!r} ({type(value).__name__})"


def _number(fault: str, name: str, value: object) -> float:
    # bool is an int to Python, never a number in a request.
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(fault, f"{name} must be a number, got {_came(value)}")
    if not math.isfinite(value):
        raise _fail(fault, f"{name} must be finite, got {value!r}")
    return float(value)


def _whole(fault: str, name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _fail(fault, f"{name} must be a whole number, got {_came(value)}")
    return value


def _in_range(fault: str, name: str, value: float, low: float, high: float, unit: str) -> None:
    if not low <= value <= high:
        raise _fail(fault, f"{name} must be in [{low:g}, {high:g}]{unit}, got {value!r}")


def _numbers(fault: str, name: str, value: object, count: int) -> tuple[float, ...]:
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
        raise _fail(fault, f"{name} must be a list of {count} numbers, got {_came(value)}")
    if len(value) != count:
        raise _fail(fault, f"{name} must be {count} numbers, got {len(value)}: {list(value)!r}")
    return tuple(_number(fault, f"{name}[{i}]", v) for i, v in enumerate(value))


def _duration(fault: str, value: object, maximum: float = MAX_DURATION_S) -> float | None:
    if value is None:
        return None
    seconds = _number(fault, "duration_s", value)
    if not 0.0 < seconds <= maximum:
        raise _fail(fault, f"duration_s must be > 0 and ≤ {maximum:g} s (or null), got {value!r}")
    return seconds


def _no_duration(fault: str, value: object, why: str) -> None:
    if value is not None:
        raise _fail(fault, f"takes no duration_s ({why}), got {value!r}")


class _Request:
    """What every request class shares: its name, its targets, JSON and a log text."""

    fault: ClassVar[str]
    """Name in the request's ``fault`` key."""
    targets: ClassVar[frozenset[str]]
    """Where it may go: ``"slave"``, ``"plant"`` or both."""
    event: ClassVar[bool] = False
    """Happens once (no duration): a drive fault, a clear."""

    def to_json(self) -> dict[str, Any]:
        """The request as a JSON-ready object (every field, defaults included)."""
        out: dict[str, Any] = {"fault": self.fault}
        for item in fields(self):  # type: ignore[arg-type]
            value = getattr(self, item.name)
            out[item.name] = list(value) if isinstance(value, tuple) else value
        return out

    def describe(self) -> str:
        """One line for a log, e.g. ``torque_limit per_mille=500 for 1.5 s``."""
        words = [self.fault]
        for item in fields(self):  # type: ignore[arg-type]
            value = getattr(self, item.name)
            if item.name == "duration_s":
                continue
            if item.name == "error_code":
                words.append(f"error_code=0x{value:04X}")
            elif isinstance(value, tuple):
                words.append(f"{item.name}={','.join(f'{v:g}' for v in value)}")
            else:
                words.append(f"{item.name}={value}")
        if not self.event:
            duration = getattr(self, "duration_s", None)
            words.append("until cleared" if duration is None else f"for {duration:g} s")
        return " ".join(words)


_SLAVE = frozenset({"slave"})
_PLANT = frozenset({PLANT})


@dataclass(frozen=True)
class JitterRequest(_Request):
    """A drive's Sync0 jitter model replaced for a while."""

    fault: ClassVar[str] = "jitter"
    targets: ClassVar[frozenset[str]] = _SLAVE

    model: str
    """Jitter model text, ``kind[:key=value,...]`` (:func:`contract.jitter.parse_jitter`),
    e.g. ``"gaussian:std=100us"``, ``"spike:period=100,spike=300us"``."""
    duration_s: float | None = None
    """How long [s]; None: until cleared."""

    def __post_init__(self) -> None:
        if not isinstance(self.model, str):
            raise _fail(
                self.fault,
                f"model must be a text like 'gaussian:std=20us', got {_came(self.model)}",
            )
        # The text form is the drives' (as for ``hil run --jitter``); reading it here lets
        # a client refuse a bad model before sending. Lazy: the module pulls in numpy.
        from contract.jitter import parse_jitter

        try:
            parse_jitter(self.model)
        except ConfigError as error:
            raise _fail(self.fault, f"model: {error}") from None
        object.__setattr__(self, "duration_s", _duration(self.fault, self.duration_s))


@dataclass(frozen=True)
class FrameLossRequest(_Request):
    """Output frames that never reach a slave: no set-point, working counter 0, the
    watchdog counting (the slave's reply still goes out, so lockstep goes on)."""

    fault: ClassVar[str] = "frame_loss"
    targets: ClassVar[frozenset[str]] = _SLAVE

    probability: float = 0.0
    """Chance that a cycle's frame is lost, drawn each cycle [0, 1]."""
    burst_cycles: int = 0
    """Cycles lost for sure from the first one on [cycles]; then ``probability`` applies."""
    duration_s: float | None = None
    """How long [s]; None: until cleared (a burst alone ends with the burst)."""

    def __post_init__(self) -> None:
        probability = _number(self.fault, "probability", self.probability)
        _in_range(self.fault, "probability", self.probability, 0.0, 1.0, "")
        burst = _whole(self.fault, "burst_cycles", self.burst_cycles)
        _in_range(self.fault, "burst_cycles", burst, 0, MAX_BURST_CYCLES, " cycles")
        if probability == 0.0 and burst == 0:
            raise _fail(self.fault, "needs probability > 0 or burst_cycles > 0, got neither")
        object.__setattr__(self, "probability", probability)
        object.__setattr__(self, "duration_s", _duration(self.fault, self.duration_s))

    def describe(self) -> str:
        words = [self.fault]
        if self.burst_cycles:
            words.append(f"burst_cycles={self.burst_cycles}")
        if self.probability:
            words.append(f"probability={self.probability:g}")
        if self.duration_s is not None:
            words.append(f"for {self.duration_s:g} s")
        elif self.probability:
            words.append("until cleared")
        return " ".join(words)


@dataclass(frozen=True)
class EncoderNoiseRequest(_Request):
    """Gaussian noise on a drive's latched position (and so on its velocity)."""

    fault: ClassVar[str] = "encoder_noise"
    targets: ClassVar[frozenset[str]] = _SLAVE

    std_counts: float
    """Standard deviation of the noise, rounded to whole counts each cycle [counts]."""
    duration_s: float | None = None
    """How long [s]; None: until cleared."""

    def __post_init__(self) -> None:
        std = _number(self.fault, "std_counts", self.std_counts)
        _in_range(self.fault, "std_counts", std, 0.0, MAX_ENCODER_NOISE_COUNTS, " counts")
        object.__setattr__(self, "std_counts", std)
        object.__setattr__(self, "duration_s", _duration(self.fault, self.duration_s))


@dataclass(frozen=True)
class LatencyRequest(_Request):
    """Extra transit time of the frames to a drive: beyond the output lead, set-points
    arrive after Sync0 and are missed."""

    fault: ClassVar[str] = "latency"
    targets: ClassVar[frozenset[str]] = _SLAVE

    latency_us: float
    """Added master → slave transit [µs], in [0, :data:`MAX_LATENCY_US`]."""
    duration_s: float | None = None
    """How long [s]; None: until cleared."""

    def __post_init__(self) -> None:
        value = _number(self.fault, "latency_us", self.latency_us)
        _in_range(self.fault, "latency_us", value, 0.0, MAX_LATENCY_US, " µs")
        object.__setattr__(self, "latency_us", value)
        object.__setattr__(self, "duration_s", _duration(self.fault, self.duration_s))


@dataclass(frozen=True)
class EncoderGlitchRequest(_Request):
    """One wrong encoder reading: ``counts`` added to the next cycle's latched position."""

    fault: ClassVar[str] = "encoder_glitch"
    targets: ClassVar[frozenset[str]] = _SLAVE
    event: ClassVar[bool] = True

    counts: int
    """The glitch [counts], nonzero, within ±:data:`MAX_GLITCH_COUNTS`."""
    duration_s: None = None
    """Always None: one cycle."""

    def __post_init__(self) -> None:
        value = _whole(self.fault, "counts", self.counts)
        if value == 0 or abs(value) > MAX_GLITCH_COUNTS:
            raise _fail(
                self.fault, f"counts must be nonzero within ±{MAX_GLITCH_COUNTS}, got {value}"
            )
        _no_duration(self.fault, self.duration_s, "a glitch is one cycle")


@dataclass(frozen=True)
class EncoderResolutionRequest(_Request):
    """A coarser encoder: the latched position rounded down to whole steps of counts."""

    fault: ClassVar[str] = "encoder_resolution"
    targets: ClassVar[frozenset[str]] = _SLAVE

    counts_per_step: int
    """Counts of the drive's encoder per step of the coarser one, 2 ..
    :data:`MAX_RESOLUTION_STEP_COUNTS` (1: the drive's own)."""
    duration_s: float | None = None
    """How long [s]; None: until cleared."""

    def __post_init__(self) -> None:
        value = _whole(self.fault, "counts_per_step", self.counts_per_step)
        _in_range(self.fault, "counts_per_step", value, 1, MAX_RESOLUTION_STEP_COUNTS, " counts")
        object.__setattr__(self, "duration_s", _duration(self.fault, self.duration_s))


@dataclass(frozen=True)
class TorqueLimitRequest(_Request):
    """A lower torque limit on a drive, clamping like its max torque (0x6072) does."""

    fault: ClassVar[str] = "torque_limit"
    targets: ClassVar[frozenset[str]] = _SLAVE

    per_mille: int
    """Torque limit [‰ of rated], 1 .. the joint's max torque (the lower of this and
    0x6072 applies)."""
    duration_s: float | None = None
    """How long [s]; None: until cleared."""

    def __post_init__(self) -> None:
        value = _whole(self.fault, "per_mille", self.per_mille)
        _in_range(self.fault, "per_mille", value, 1, MAX_TORQUE_LIMIT_PER_MILLE, " ‰")
        object.__setattr__(self, "duration_s", _duration(self.fault, self.duration_s))


@dataclass(frozen=True)
class DriveFaultRequest(_Request):
    """A drive detects a fault: CiA 402 transition 13 to Fault, with an error code."""

    fault: ClassVar[str] = "drive_fault"
    targets: ClassVar[frozenset[str]] = _SLAVE
    event: ClassVar[bool] = True

    error_code: int = DEFAULT_DRIVE_FAULT_CODE
    """Error code (0x603F) the drive reports, 0x0001..0xFFFF."""
    duration_s: None = None
    """Always None: the Fault stays until the master's fault reset."""

    def __post_init__(self) -> None:
        code = _whole(self.fault, "error_code", self.error_code)
        if not 0x0001 <= code <= 0xFFFF:
            raise _fail(self.fault, f"error_code must be in 0x0001..0xFFFF, got {code:#x}")
        _no_duration(self.fault, self.duration_s, "a Fault stays until the master's fault reset")


@dataclass(frozen=True)
class ClearRequest(_Request):
    """Remove every injected fault of the target (a drive's CiA 402 Fault stays: that
    is the master's fault reset)."""

    fault: ClassVar[str] = "clear"
    targets: ClassVar[frozenset[str]] = _SLAVE | _PLANT
    event: ClassVar[bool] = True

    duration_s: None = None
    """Always None: clearing is an event."""

    def __post_init__(self) -> None:
        _no_duration(self.fault, self.duration_s, "clearing is an event")


@dataclass(frozen=True)
class PushRequest(_Request):
    """External torques on the arm's joints for a while, as if someone pushed it."""

    fault: ClassVar[str] = "push"
    targets: ClassVar[frozenset[str]] = _PLANT

    torques_nm: tuple[float, ...]
    """External torque per joint, joint 1 first [N·m]; each within ± the joint's peak
    motor torque (:data:`PUSH_MAX_TORQUE_NM`)."""
    duration_s: float
    """How long [s], > 0 and ≤ :data:`MAX_PUSH_DURATION_S` (required)."""

    def __post_init__(self) -> None:
        torques = _numbers(self.fault, "torques_nm", self.torques_nm, JOINT_COUNT)
        for joint, (torque, bound) in enumerate(zip(torques, PUSH_MAX_TORQUE_NM, strict=True)):
            if abs(torque) > bound:
                raise _fail(
                    self.fault,
                    f"torques_nm[{joint}] (joint {joint + 1}) must be within ±{bound:g} N·m "
                    f"(its peak torque), got {torque:g}",
                )
        if self.duration_s is None:
            raise _fail(self.fault, f"needs duration_s, at most {MAX_PUSH_DURATION_S:g} s")
        duration = _duration(self.fault, self.duration_s, MAX_PUSH_DURATION_S)
        object.__setattr__(self, "torques_nm", torques)
        object.__setattr__(self, "duration_s", duration)


@dataclass(frozen=True)
class PayloadRequest(_Request):
    """A different payload on the flange: mass and centre of mass."""

    fault: ClassVar[str] = "payload"
    targets: ClassVar[frozenset[str]] = _PLANT

    mass_kg: float
    """Payload mass [kg], in [0, :data:`~contract.scenario.MAX_PAYLOAD_KG`]."""
    offset_m: tuple[float, float, float] | None = None
    """Payload centre of mass in the flange frame [m], each within
    ±:data:`~contract.scenario.MAX_PAYLOAD_OFFSET_M`; None: keep the current offset."""
    duration_s: float | None = None
    """How long [s] before the payload the plant started with returns; None: until
    cleared."""

    def __post_init__(self) -> None:
        mass = _number(self.fault, "mass_kg", self.mass_kg)
        _in_range(self.fault, "mass_kg", self.mass_kg, 0.0, MAX_PAYLOAD_KG, " kg")
        object.__setattr__(self, "mass_kg", mass)
        if self.offset_m is not None:
            offset = _numbers(self.fault, "offset_m", self.offset_m, 3)
            for axis, value in zip("xyz", offset, strict=True):
                if abs(value) > MAX_PAYLOAD_OFFSET_M:
                    raise _fail(
                        self.fault,
                        f"offset_m {axis} must be within ±{MAX_PAYLOAD_OFFSET_M:g} m, "
                        f"got {value:g}",
                    )
            object.__setattr__(self, "offset_m", offset)
        object.__setattr__(self, "duration_s", _duration(self.fault, self.duration_s))

    def describe(self) -> str:
        offset = "current" if self.offset_m is None else ",".join(f"{v:g}" for v in self.offset_m)
        duration = "until cleared" if self.duration_s is None else f"for {self.duration_s:g} s"
        return f"{self.fault} mass_kg={self.mass_kg:g} offset_m={offset} {duration}"


FaultRequest = (
    JitterRequest
    | FrameLossRequest
    | EncoderNoiseRequest
    | EncoderGlitchRequest
    | EncoderResolutionRequest
    | LatencyRequest
    | TorqueLimitRequest
    | DriveFaultRequest
    | ClearRequest
    | PushRequest
    | PayloadRequest
)
"""Any request."""

REQUEST_CLASSES: dict[str, type] = {
    cls.fault: cls
    for cls in (
        JitterRequest,
        FrameLossRequest,
        EncoderNoiseRequest,
        EncoderGlitchRequest,
        EncoderResolutionRequest,
        LatencyRequest,
        TorqueLimitRequest,
        DriveFaultRequest,
        ClearRequest,
        PushRequest,
        PayloadRequest,
    )
}
"""Request class by fault name."""


def parse_fault_request(obj: object) -> FaultRequest:
    """The request a JSON object describes; FaultRequestError with the reason if none.

    Refused: anything but an object, a missing or unknown ``fault``, unknown or missing
    keys, wrong types (``true`` is not a number, ``1.0`` is not a whole number) and
    out-of-range values.
    """
    if not isinstance(obj, Mapping):
        raise FaultRequestError(f"a fault request must be a JSON object, got {_came(obj)}")
    names = sorted(REQUEST_CLASSES)
    if "fault" not in obj:
        raise FaultRequestError(f"a fault request needs 'fault', one of {names}; got {dict(obj)}")
    name = obj["fault"]
    if not isinstance(name, str) or name not in REQUEST_CLASSES:
        raise FaultRequestError(f"unknown fault {name!r}: expected one of {names}")
    cls = REQUEST_CLASSES[name]
    accepted = [item.name for item in fields(cls)]
    unknown = sorted(str(key) for key in obj if key != "fault" and key not in accepted)
    if unknown:
        raise _fail(name, f"unknown key(s) {unknown}: it takes {accepted}")
    missing = [
        item.name
        for item in fields(cls)
        if item.default is MISSING and item.default_factory is MISSING and item.name not in obj
    ]
    if missing:
        raise _fail(name, f"missing key(s) {missing}: it takes {accepted}")
    return cls(**{key: value for key, value in obj.items() if key != "fault"})


def describe_target(target: Target) -> str:
    """``"slave 3"`` or ``"plant"``, for messages."""
    return PLANT if target == PLANT else f"slave {target}"


def check_target(request: FaultRequest, target: Target) -> None:
    """Refuse a request its target cannot apply (FaultRequestError with the reason).

    Checks the target itself (a slave number 1..6 or :data:`PLANT`), that the fault is
    one of that target's, and the bounds that depend on the joint (a torque limit
    within the joint's own max torque).
    """
    if target == PLANT:
        side = PLANT
    elif isinstance(target, int) and not isinstance(target, bool) and 1 <= target <= JOINT_COUNT:
        side = "slave"
    else:
        raise FaultRequestError(
            f"a fault's target must be a slave 1..{JOINT_COUNT} or {PLANT!r}, got {target!r}"
        )
    if side not in request.targets:
        where = "the plant" if PLANT in request.targets else "a slave"
        raise _fail(
            request.fault,
            f"is not a fault of {describe_target(target)}: send it to {where}",
        )
    if isinstance(request, TorqueLimitRequest):
        limit = JOINTS[int(target) - 1].max_torque_per_mille
        if request.per_mille > limit:
            raise _fail(
                request.fault,
                f"per_mille must be ≤ {limit} ‰ (slave {target}'s max torque), "
                f"got {request.per_mille}",
            )


def target_key(keys: Keys, target: Target) -> str:
    """The queryable a request for ``target`` goes to."""
    return keys.inject_plant if target == PLANT else keys.inject_slave(int(target))


def announcement_key(keys: Keys, target: Target) -> str:
    """Where ``target`` announces its active faults (:mod:`contract.injection_service`)."""
    return keys.active_faults_plant if target == PLANT else keys.active_faults_slave(int(target))


def accepted_reply(request: FaultRequest, cycle: int | None) -> dict[str, Any]:
    """The reply of a process that applied ``request`` from its cycle ``cycle``."""
    return {"ok": True, "fault": request.fault, "cycle": cycle}


def refused_reply(reason: str) -> dict[str, Any]:
    """The reply of a process that refused a request, saying why."""
    return {"ok": False, "error": reason}
