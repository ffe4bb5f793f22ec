"""The gains of the four laws: the paper's Table I, a stable NSC variant, and the check.

One frozen dataclass per law (:class:`IdcGains`, :class:`RidcGains`, :class:`DstcGains`,
:class:`NscGains`), validated on construction. Presets by name (method.md §6):

* ``paper``: Table I as printed, for every law;
* ``stable``: for NSC, :data:`NSC_STABLE` (below); for the other laws the paper's gains,
  since their only observer (the first-order disturbance observer) is stable for any
  Ld > 0 (its error obeys ė = −Ld e; explicit Euler at T keeps that for Ld·T < 2);
* ``default``: **[choice of method.md §6]** per joint, the paper's gains where
  :func:`observer_check` passes and the stable variant where it does not (for NSC at
  1 ms that is the stable variant on every joint, below); for the laws without an
  observer condition it is the paper's gains.

The NSC observer check (method.md §6)
-------------------------------------
The observer's linear part (σ = 0) has the characteristic polynomial
s³ + ℓL1 s² + ℓ²L2 s + ℓ³L3 per joint, Hurwitz only if L1·L2 > L3. As printed, joints
3–6 have 5·40 = 200 = L3: on the boundary (two poles on the imaginary axis, ±j·ℓ·√40).
Explicit Euler at T maps a pole s to 1 + sT, which for a pole on the imaginary axis
lies outside the unit circle, so the discretised observer diverges: on a double
integrator at T = 1 ms its position error (RMS) grows from 0.36 rad over 1–2 s to
6 rad over 2.4–3.6 s and 86 rad over 4.8–6 s.

**[choice, beyond method.md]** :func:`observer_check` is the engineering check, not
only method.md's condition: a joint passes when its linear part is Hurwitz (L1·L2 > L3,
method.md, kept as :attr:`ObserverCheck.hurwitz`) *and* the predicted discrete limit
cycle of its observer at T (:attr:`ObserverCheck.limit_cycle_scale_rad`) is below one
encoder count of that joint (:attr:`ObserverCheck.encoder_count_rad`, 2π/(2¹⁷·gear
ratio): 5.9·10⁻⁷ rad on joints 1, 2, 3, 5 (1:81), 6.6·10⁻⁷ on joint 4 (1:72.857),
9.6·10⁻⁷ on joint 6 (1:50)). Why method.md's condition is not enough: the non-smooth
observer is homogeneous of degree σ < 0, so as its error e shrinks it behaves like the
linear observer with ℓ·|e|^σ in place of ℓ; its effective gain grows without bound and
explicit Euler at a fixed T must become unstable below some error. With
:attr:`ObserverCheck.headroom` the factor by which ℓ may grow before Euler makes
the linear part unstable, the observer sits in a limit cycle of about headroom^(1/σ)
rad (inf when the headroom is ≤ 1: the discretised linear part itself diverges). With
σ = −0.1 the level goes as headroom⁻¹⁰, so a modest change in the gains moves it by
orders of magnitude. Measured on a double integrator at T = 1 ms (RMS position error
over 4.8–6 s against the prediction): the paper's joints 1–2 (headroom 2.36) 1.6·10⁻⁴
rad (270 counts), predicted 1.9·10⁻⁴, with a disturbance estimate error of 4.1 rad/s²
RMS for a disturbance of 1 rad/s²; L1 = 10 on joints 1–2 (headroom 4.65) 1.8·10⁻⁷ rad,
predicted 2.1·10⁻⁷ (0.020 rad/s²); L1 = 8 on joints 3–6 (headroom 4.74) 1.6·10⁻⁷ rad,
predicted 1.7·10⁻⁷ (0.013 rad/s²). Below one count the observer is limited by its
sensor, not by its integration scheme. Above it the limit cycle is not harmless: in
closed loop on an arm with 10 % less rotor inertia than the model, the paper's joint 1–2
observer (L1 = 8) turns it into a 23 Hz oscillation of joint 2's torque, about 70 N·m
RMS about its 51 ms moving average (0.15 N·m with the stable preset;
tests/controller/laws/test_closed_loop.py). Both verdicts are reported per joint, so a
result shows whether a joint fails method.md's condition or only the engineering one.

With this check Table I at 1 ms fails on **every** joint: joints 1–2 are Hurwitz (ratio
1.33) but their limit cycle is 1.9·10⁻⁴ rad, joints 3–6 are not Hurwitz. ``default``
therefore resolves to :data:`NSC_STABLE` on every joint.

The stable preset
-----------------
:data:`NSC_STABLE` changes one number per joint, L1: **from 8 to 10 on joints 1–2 and
from 5 to 8 on joints 3–6**; L2, L3, ℓ, σ, K1, K2 stay as printed. The criterion is the
check's: the discrete limit cycle below one encoder count, which at ℓ = 10, T = 1 ms
needs a headroom of (5.9·10⁻⁷)^(−0.1) = 4.20 on the 1:81 joints (4.15 on joint 4, 4.00
on joint 6).

* Joints 3–6 (L2 = 40, L3 = 200): raising L1 alone needs L1 ≥ 7.65 (×1.53), lowering
  L3 alone needs L3 ≤ 123 (×0.62, and it slows the disturbance estimate), and raising
  L2 alone never gets there (the headroom peaks at 3.12 near L2 = 86). L1 is the
  smallest single change; 8 is the next round number, and the paper's own on joints
  1–2. L1·L2 / L3 = 320 / 200 = 1.6; headroom 4.74, limit cycle ≈ 1.7·10⁻⁷ rad.
* The smaller changes that merely restore L1·L2 > L3 on joints 3–6 do not converge at
  1 ms: with L1 = 6 (ratio 1.2, headroom 1.56) the position error on a double
  integrator still grows (RMS 1.7, 4.7, 7.8 mrad over 1–2, 2.4–3.6, 4.8–6 s), and
  L1 = 6.67 (the ratio of the paper's joints 1–2, headroom 2.62) leaves a limit cycle of
  5·10⁻⁵ rad with a disturbance estimate error of 1.3 rad/s² RMS.
* Joints 1–2 (L2 = 50, L3 = 300): raising L1 alone needs L1 ≥ 9.59 (×1.20), raising L2
  alone L2 ≥ 64 (×1.28), lowering L3 alone L3 ≤ 250 (×0.84). Again L1 is the smallest
  change; 10 is the next round number. L1·L2 / L3 = 500 / 300 = 1.67; headroom 4.65,
  limit cycle ≈ 2.1·10⁻⁷ rad, about a third of a count.

The check depends on T: at 2 ms every headroom halves and the stable preset's limit
cycles grow by 2¹⁰ (it fails); at 0.5 ms the paper's joints 1–2 would pass.

The check judges the integration the gains name (``observer_integration``,
:mod:`controller.laws.observer_integration`): N Euler steps a cycle multiply every
headroom by N, RK4's larger region gives 17× Euler's on the paper's joints 1–2 (39.9
against 2.36). With four Euler steps or RK4 the paper's joints 1–2 pass; joints 3–6
still fail on Hurwitz, whatever the scheme. Presets resolve with one Euler step, the
default; a scheme named with them is applied on top.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, fields, replace

import numpy as np

from contract.arm import JOINT_COUNT, JOINTS
from contract.errors import ConfigError
from controller.laws.observer_integration import Integration, parse_integration

PRESETS = ("paper", "stable", "default")
"""Preset names :func:`resolve_preset` understands."""

LAW_NAMES = ("idc", "ridc", "dstc", "nsc")
"""Laws with gains in this module."""

NOMINAL_CYCLE_S = 1e-3
"""Bus cycle the stable preset was chosen for and the check assumes by default [s]."""


def _joint_values(owner: str, field_name: str, values: object) -> tuple[float, ...]:
    """``values`` as a tuple of 6 finite positive floats, or ConfigError saying why not."""
    expected = f"{owner}.{field_name}: expected {JOINT_COUNT} finite values > 0"
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        raise ConfigError(f"{expected}, got {values!r}")
    try:
        numbers = tuple(float(v) for v in values)
    except (TypeError, ValueError):
        raise ConfigError(f"{expected}, got {values!r}") from None
    if len(numbers) != JOINT_COUNT or not all(math.isfinite(v) and v > 0 for v in numbers):
        raise ConfigError(f"{expected}, got {list(numbers)}")
    return numbers


_SCALAR_FIELDS = frozenset({"ell", "sigma", "observer_integration"})
"""Fields that hold one number for all joints; every other field holds one per joint."""


def _validate_joint_fields(gains: object) -> None:
    """Normalise every per-joint field of a gains dataclass (frozen: via object)."""
    owner = type(gains).__name__
    for field in fields(gains):  # type: ignore[arg-type]
        if field.name not in _SCALAR_FIELDS:
            values = _joint_values(owner, field.name, getattr(gains, field.name))
            object.__setattr__(gains, field.name, values)


def _as_dict(gains: object) -> dict[str, list[float] | float | str]:
    """JSON-serialisable form: tuples as lists, numbers as floats; a field with a default
    (the observer's integration) only when it is not that default."""
    result: dict[str, list[float] | float | str] = {}
    for field in fields(gains):  # type: ignore[arg-type]
        value = getattr(gains, field.name)
        if isinstance(value, str):
            if value != field.default:
                result[field.name] = value
            continue
        result[field.name] = list(value) if isinstance(value, tuple) else float(value)
    return result


@dataclass(frozen=True)
class IdcGains:
    """Inverse dynamics control, τ = M (−f + ẍ_r − Kp z1 − Kd z2) (method.md §4)."""

    kp: tuple[float, ...]
    """Kp per joint, on the position error z1 [1/s²]."""
    kd: tuple[float, ...]
    """Kd per joint, on the velocity error z2 [1/s]."""

    def __post_init__(self) -> None:
        _validate_joint_fields(self)

    def as_dict(self) -> dict[str, list[float] | float]:
        """The gains as JSON-serialisable lists."""
        return _as_dict(self)


@dataclass(frozen=True)
class RidcGains:
    """IDC plus the disturbance observer (method.md §4)."""

    kp: tuple[float, ...]
    """Kp per joint, on the position error z1 [1/s²]."""
    kd: tuple[float, ...]
    """Kd per joint, on the velocity error z2 [1/s]."""
    ld: tuple[float, ...]
    """Ld per joint, the disturbance observer's gain: its error decays as exp(−Ld t) [1/s]."""

    def __post_init__(self) -> None:
        _validate_joint_fields(self)

    def as_dict(self) -> dict[str, list[float] | float]:
        """The gains as JSON-serialisable lists."""
        return _as_dict(self)


@dataclass(frozen=True)
class DstcGains:
    """Super-twisting sliding mode plus the disturbance observer (method.md §4).

    s = K1 z1 + z2 [rad/s]; ṡ = −K2 sig^{1/2}(s) − ω + (d − d̂), ω̇ = K3 sign(s).
    """

    ld: tuple[float, ...]
    """Ld per joint, the disturbance observer's gain [1/s]."""
    k1: tuple[float, ...]
    """K1 per joint, slope of the sliding surface s = K1 z1 + z2 [1/s]."""
    k2: tuple[float, ...]
    """K2 per joint, on sig^{1/2}(s) [rad^{1/2}·s^{−3/2}]."""
    k3: tuple[float, ...]
    """K3 per joint, the rate of the integral term, ω̇ = K3 sign(s) [rad/s³]."""

    def __post_init__(self) -> None:
        _validate_joint_fields(self)

    def as_dict(self) -> dict[str, list[float] | float]:
        """The gains as JSON-serialisable lists."""
        return _as_dict(self)


@dataclass(frozen=True)
class NscGains:
    """The non-smooth observer and controller (method.md §5).

    Units: the paper prints L1–L3, K1, K2 as plain numbers for angles in rad and time in
    s. With the non-integer exponents they strictly carry powers of rad: L_i
    rad^{−(i−1)σ}, K1 rad^{−2σ}, K2 rad^{−σ/(1+σ)}; ℓ carries the time scale [1/s].
    """

    l1: tuple[float, ...]
    """L1 per joint, observer gain on sig^{1+σ}(z1 − ẑ1) (times ℓ) [rad^{−σ}]."""
    l2: tuple[float, ...]
    """L2 per joint, observer gain on sig^{1+2σ}(z1 − ẑ1) (times ℓ²) [rad^{−2σ}]."""
    l3: tuple[float, ...]
    """L3 per joint, observer gain on sig^{1+3σ}(z1 − ẑ1) (times ℓ³) [rad^{−3σ}]."""
    ell: float
    """ℓ > 0, the observer's and controller's time scale [1/s]."""
    sigma: float
    """σ ∈ (−1/3, 0), the degree of homogeneity; exponents m_i = 1 + (i − 1)σ [1]."""
    k1: tuple[float, ...]
    """K1 per joint, controller gain on sig^{1+2σ}(ẑ1) [rad^{−2σ}]."""
    k2: tuple[float, ...]
    """K2 per joint, controller gain on sig^{(1+2σ)/(1+σ)}(ẑ2/ℓ) [rad^{−σ/(1+σ)}]."""
    observer_integration: str = "euler"
    """How the observer is integrated over a cycle: ``euler`` (one explicit step, the
    default), ``euler:N`` (N steps), ``rk4`` or ``rk4:N``
    (:mod:`controller.laws.observer_integration`)."""

    def __post_init__(self) -> None:
        _validate_joint_fields(self)
        object.__setattr__(
            self, "observer_integration", parse_integration(self.observer_integration).text
        )
        try:
            ell, sigma = float(self.ell), float(self.sigma)
        except (TypeError, ValueError):
            raise ConfigError(
                f"NscGains: expected numbers for ell and sigma, got {self.ell!r}, {self.sigma!r}"
            ) from None
        if not (math.isfinite(ell) and ell > 0):
            raise ConfigError(f"NscGains.ell: expected a finite value > 0 [1/s], got {ell}")
        if not -1.0 / 3.0 < sigma < 0.0:
            raise ConfigError(f"NscGains.sigma: expected a value in (−1/3, 0), got {sigma}")
        object.__setattr__(self, "ell", ell)
        object.__setattr__(self, "sigma", sigma)

    def as_dict(self) -> dict[str, list[float] | float]:
        """The gains as JSON-serialisable lists (ℓ and σ as numbers)."""
        return _as_dict(self)


Gains = IdcGains | RidcGains | DstcGains | NscGains
"""Any law's gains."""

_PAPER_KP = (1000.0, 1000.0, 1000.0, 10000.0, 10000.0, 10000.0)
_PAPER_KD = (40.0, 40.0, 40.0, 50.0, 50.0, 50.0)
_PAPER_LD = (35.0,) * JOINT_COUNT

IDC_PAPER = IdcGains(kp=_PAPER_KP, kd=_PAPER_KD)
"""IDC gains of Table I."""

RIDC_PAPER = RidcGains(kp=_PAPER_KP, kd=_PAPER_KD, ld=_PAPER_LD)
"""RIDC gains of Table I (Ld = 35·I)."""

DSTC_PAPER = DstcGains(
    ld=_PAPER_LD,
    k1=(50.0, 50.0, 50.0, 100.0, 100.0, 100.0),
    k2=(6.0, 6.0, 6.0, 15.0, 15.0, 15.0),
    k3=(25.0, 25.0, 25.0, 50.0, 50.0, 50.0),
)
"""DSTC gains of Table I (Ld = 35·I)."""

NSC_PAPER = NscGains(
    l1=(8.0, 8.0, 5.0, 5.0, 5.0, 5.0),
    l2=(50.0, 50.0, 40.0, 40.0, 40.0, 40.0),
    l3=(300.0, 300.0, 200.0, 200.0, 200.0, 200.0),
    ell=10.0,
    sigma=-0.1,
    k1=(5.0, 5.0, 5.0, 25.0, 25.0, 20.0),
    k2=(1.0, 1.0, 1.0, 15.0, 15.0, 15.0),
)
"""NSC gains of Table I as printed (every joint fails the observer check at 1 ms:
joints 1–2 by their limit cycle, joints 3–6 by Hurwitz)."""

NSC_STABLE = replace(NSC_PAPER, l1=(10.0, 10.0, 8.0, 8.0, 8.0, 8.0))
"""NSC with L1 raised from 8 to 10 on joints 1–2 and from 5 to 8 on joints 3–6 (the
module docstring says why)."""

_PRESETS: dict[str, dict[str, Gains]] = {
    "idc": {"paper": IDC_PAPER, "stable": IDC_PAPER},
    "ridc": {"paper": RIDC_PAPER, "stable": RIDC_PAPER},
    "dstc": {"paper": DSTC_PAPER, "stable": DSTC_PAPER},
    "nsc": {"paper": NSC_PAPER, "stable": NSC_STABLE},
}


ENCODER_COUNT_RAD: tuple[float, ...] = tuple(1.0 / joint.counts_per_rad for joint in JOINTS)
"""One encoder count per joint, 2π/(2¹⁷·gear ratio) [rad]: the level the observer's
discrete limit cycle must stay below to pass :func:`observer_check`."""


def _sci(value: float) -> str:
    """``value`` in two significant digits, exponent without padding: 1.9e-4."""
    mantissa, exponent = f"{value:.1e}".split("e")
    return f"{mantissa}e{int(exponent)}"


@dataclass(frozen=True)
class ObserverCheck:
    """The NSC observer's stability check, per joint (module docstring).

    A joint passes when it is Hurwitz (method.md §6) and its predicted discrete limit
    cycle is below one encoder count (the engineering criterion, beyond method.md).
    """

    l1_times_l2: tuple[float, ...]
    """L1·L2 per joint."""
    l3: tuple[float, ...]
    """L3 per joint."""
    margin_ratio: tuple[float, ...]
    """L1·L2 / L3 per joint: > 1 for a Hurwitz linear part."""
    hurwitz: tuple[bool, ...]
    """L1·L2 > L3 per joint (method.md §6's condition)."""
    headroom: tuple[float, ...]
    """Per joint, the largest factor by which ℓ may grow before the observer's integration
    (:attr:`integration`) at :attr:`cycle_s` makes its linear part unstable (0 when it is
    unstable already). Below 1 the discretised observer diverges even at large errors."""
    integration: str
    """The integration scheme judged, as named (:mod:`controller.laws.observer_integration`)."""
    limit_cycle_scale_rad: tuple[float, ...]
    """Per joint, headroom^(1/σ): about the error level at which the discretised
    non-smooth observer stops converging and chatters [rad] (inf when headroom ≤ 1)."""
    encoder_count_rad: tuple[float, ...]
    """Per joint, one encoder count, 1 / counts_per_rad [rad]."""
    cycle_s: float
    """Integration step the headroom refers to [s]."""
    ok: bool
    """Every joint passes (:attr:`passes`)."""

    @property
    def limit_cycle_below_count(self) -> tuple[bool, ...]:
        """Per joint: the predicted limit cycle is below one encoder count (False when
        the discretised observer diverges)."""
        return tuple(
            c < n for c, n in zip(self.limit_cycle_scale_rad, self.encoder_count_rad, strict=True)
        )

    @property
    def passes(self) -> tuple[bool, ...]:
        """Per joint: Hurwitz and with its limit cycle below one encoder count."""
        return tuple(
            h and b for h, b in zip(self.hurwitz, self.limit_cycle_below_count, strict=True)
        )

    @property
    def failing_joints(self) -> tuple[int, ...]:
        """Joints (1-based) that fail the check."""
        return tuple(i + 1 for i, passed in enumerate(self.passes) if not passed)

    def joint_summary(self, joint: int) -> str:
        """Both verdicts of ``joint`` (0-based), e.g. "J1 Hurwitz ok (400/300=1.33),
        limit cycle 1.9e-4 rad ≥ 1 count 5.9e-7 rad"."""
        product, l3 = self.l1_times_l2[joint], self.l3[joint]
        hurwitz = "Hurwitz ok" if self.hurwitz[joint] else "not Hurwitz"
        ratio = f"{product:g}/{l3:g}={self.margin_ratio[joint]:.2f}"
        cycle, count = self.limit_cycle_scale_rad[joint], self.encoder_count_rad[joint]
        if math.isfinite(cycle):
            relation = "<" if self.limit_cycle_below_count[joint] else "≥"
            limit = f"limit cycle {_sci(cycle)} rad {relation} 1 count {_sci(count)} rad"
        else:
            headroom = self.headroom[joint]
            scheme = parse_integration(self.integration)
            if self.hurwitz[joint] or scheme.method == "euler":
                limit = f"{scheme.name} diverges (headroom {headroom:.2f} ≤ 1)"
            else:
                # RK4 damps poles on the imaginary axis a little: the scheme's, not the
                # observer's, stability.
                limit = f"{scheme.name} not judged (a marginal observer is not a stable one)"
        return f"J{joint + 1} {hurwitz} ({ratio}), {limit}"

    def summary(self) -> str:
        """One line for a start-up log: the verdict and, per joint, which criterion holds."""
        joints = "; ".join(self.joint_summary(j) for j in range(len(self.hurwitz)))
        verdict = (
            "ok" if self.ok else f"FAILS on joints {', '.join(str(j) for j in self.failing_joints)}"
        )
        return (
            f"NSC observer check at T = {self.cycle_s * 1e3:g} ms, "
            f"{parse_integration(self.integration).name} "
            f"(Hurwitz L1·L2 > L3, and "
            f"limit cycle < 1 encoder count): {verdict}; {joints}"
        )

    def as_dict(self) -> dict[str, object]:
        """JSON-serialisable form (infinite limit cycles as None)."""
        return {
            "l1_times_l2": list(self.l1_times_l2),
            "l3": list(self.l3),
            "margin_ratio": list(self.margin_ratio),
            "hurwitz": list(self.hurwitz),
            "headroom": list(self.headroom),
            "integration": self.integration,
            "limit_cycle_scale_rad": [
                v if math.isfinite(v) else None for v in self.limit_cycle_scale_rad
            ],
            "encoder_count_rad": list(self.encoder_count_rad),
            "limit_cycle_below_count": list(self.limit_cycle_below_count),
            "passes": list(self.passes),
            "cycle_s": self.cycle_s,
            "ok": self.ok,
            "summary": self.summary(),
        }


def _headroom(
    l1: float, l2: float, l3: float, ell: float, cycle_s: float, integration: Integration
) -> float:
    # The poles of the scaled linear part are ℓ·p_i with p_i the roots of
    # s³ + L1 s² + L2 s + L3; the binding pole sets the factor.
    return integration.headroom(np.roots([1.0, l1, l2, l3]), ell, cycle_s)


def observer_check(gains: NscGains, cycle_s: float = NOMINAL_CYCLE_S) -> ObserverCheck:
    """Check the NSC observer gains per joint (method.md §6, module docstring)."""
    if not cycle_s > 0:
        raise ConfigError(f"observer check: expected a cycle > 0 s, got {cycle_s}")
    products = tuple(a * b for a, b in zip(gains.l1, gains.l2, strict=True))
    ratios = tuple(p / c for p, c in zip(products, gains.l3, strict=True))
    hurwitz = tuple(p > c for p, c in zip(products, gains.l3, strict=True))
    integration = parse_integration(gains.observer_integration)
    headroom = tuple(
        _headroom(a, b, c, gains.ell, cycle_s, integration)
        for a, b, c in zip(gains.l1, gains.l2, gains.l3, strict=True)
    )
    limit_cycle = tuple(h ** (1.0 / gains.sigma) if h > 1.0 else math.inf for h in headroom)
    ok = all(h and c < n for h, c, n in zip(hurwitz, limit_cycle, ENCODER_COUNT_RAD, strict=True))
    return ObserverCheck(
        l1_times_l2=products,
        l3=gains.l3,
        margin_ratio=ratios,
        hurwitz=hurwitz,
        headroom=headroom,
        integration=integration.text,
        limit_cycle_scale_rad=limit_cycle,
        encoder_count_rad=ENCODER_COUNT_RAD,
        cycle_s=cycle_s,
        ok=ok,
    )


def _per_joint_merge(paper: NscGains, stable: NscGains, use_stable: tuple[bool, ...]) -> NscGains:
    def pick(name: str) -> tuple[float, ...]:
        rows = zip(getattr(paper, name), getattr(stable, name), use_stable, strict=True)
        return tuple(s if flag else p for p, s, flag in rows)

    return replace(paper, l1=pick("l1"), l2=pick("l2"), l3=pick("l3"))


def resolve_preset(law_name: str, preset: str) -> Gains:
    """The gains of ``law_name`` ("idc", "ridc", "dstc", "nsc") for ``preset``.

    ``preset`` is "paper", "stable" or "default" (module docstring). For NSC,
    "default" takes L1, L2, L3 per joint from the paper where :func:`observer_check`
    passes and from :data:`NSC_STABLE` where it fails (ℓ, σ, K1, K2 are the same in both).
    """
    if law_name not in _PRESETS:
        raise ConfigError(f"gains: expected a law among {list(LAW_NAMES)}, got {law_name!r}")
    if preset not in PRESETS:
        raise ConfigError(f"gains: expected a preset among {list(PRESETS)}, got {preset!r}")
    named = _PRESETS[law_name]
    if preset != "default":
        return named[preset]
    paper = named["paper"]
    if not isinstance(paper, NscGains):
        return paper
    stable = named["stable"]
    assert isinstance(stable, NscGains)
    failing = tuple(not passed for passed in observer_check(paper).passes)
    return _per_joint_merge(paper, stable, failing)


def resolved_preset_name(law_name: str, preset: str) -> str:
    """The named preset ("paper" or "stable") ``preset`` amounts to for ``law_name``.

    "paper" when the resolved gains are the paper's (so every law without an observer
    condition reports "paper" for "default"), "stable" when they equal the stable
    variant, else "default" (a per-joint mix).
    """
    gains = resolve_preset(law_name, preset)
    for name in ("paper", "stable"):
        if gains == _PRESETS[law_name][name]:
            return name
    return "default"


def choose_gains(
    law_name: str, gains: Gains | None, preset: str, expected_type: type
) -> tuple[Gains, str]:
    """The gains a law runs with and the name to record for them.

    Explicit ``gains`` (of ``expected_type``) win and are recorded as "custom"; giving
    them together with a preset other than "default" is an error rather than a silent
    choice. Otherwise the preset is resolved (:func:`resolve_preset`) and recorded by
    the named preset it amounts to (:func:`resolved_preset_name`).
    """
    if gains is None:
        return resolve_preset(law_name, preset), resolved_preset_name(law_name, preset)
    if not isinstance(gains, expected_type):
        raise ConfigError(
            f"{law_name}: expected gains of type {expected_type.__name__}, "
            f"got {type(gains).__name__}"
        )
    if preset != "default":
        raise ConfigError(
            f"{law_name}: expected either explicit gains or a preset, got gains and {preset!r}"
        )
    return gains, "custom"
