"""How an observer's equations are integrated over one bus cycle: explicit Euler (the
default), Euler in sub-steps, or the classical fourth-order Runge–Kutta.

The paper's controllers were generated from Simulink into TwinCAT, where a fixed-step
solver of higher order than Euler is a usual setting; which one the paper's rig used is
not printed. Over the cycle the inputs are held (the measured position, the reference
and the acting torque: all that is known at t_k), as on a controller whose solver runs
at the task's period; only the observer's own state moves between the stages.

Holding the measurement has a cost: within a step the estimate moves on while y_k stays,
so a finer scheme carries a lag of about half a step of the error's own rate. On a
double integrator whose motion stays small (tests/controller/laws/
test_nonsmooth_observer.py) the paper's joints 1–2 settle at 7.6·10⁻⁶ rad with four
Euler steps and 1.0·10⁻⁵ with RK4, against the 1.6·10⁻⁴ rad limit cycle of one Euler
step; RK4 also holds the paper's marginal joints 3–6 (its region covers a stretch of
the imaginary axis), where Euler in any number of steps grows.

Named as text wherever gains are (``euler``, ``euler:4``, ``rk4``, ``rk4:2``: the method
and its sub-steps per cycle). Each scheme's stability region sets how far the observer's
effective gain may grow before the discretisation makes its linear part unstable
(:meth:`Integration.headroom`), which is what the NSC observer check judges.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from contract.errors import ConfigError

METHODS = ("euler", "rk4")
"""The integration methods."""

MAX_SUBSTEPS = 100
"""Most sub-steps per cycle accepted."""

State = tuple[np.ndarray, ...]
Rates = Callable[[State], State]


@dataclass(frozen=True)
class Integration:
    """A fixed-step scheme: ``method`` in ``substeps`` equal steps per cycle."""

    method: str = "euler"
    """One of :data:`METHODS`."""
    substeps: int = 1
    """Steps per bus cycle."""

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ConfigError(
                f"observer integration: expected one of {list(METHODS)}, got {self.method!r}"
            )
        if not (isinstance(self.substeps, int) and 1 <= self.substeps <= MAX_SUBSTEPS):
            raise ConfigError(
                f"observer integration: expected 1..{MAX_SUBSTEPS} sub-steps, got {self.substeps!r}"
            )

    @property
    def text(self) -> str:
        """The scheme as it is named (:func:`parse_integration`)."""
        return self.method if self.substeps == 1 else f"{self.method}:{self.substeps}"

    @property
    def name(self) -> str:
        """The scheme for a reader: "Euler", "RK4", "Euler in 4 steps"."""
        method = "Euler" if self.method == "euler" else "RK4"
        return method if self.substeps == 1 else f"{method} in {self.substeps} steps"

    @property
    def is_euler(self) -> bool:
        """One explicit Euler step per cycle (the default, and the old bits)."""
        return self.method == "euler" and self.substeps == 1

    def step(self, rates: Rates, state: State, dt_s: float) -> State:
        """``state`` advanced by ``dt_s`` [s] under ``rates`` (the time derivative of each
        array of the state, from the state)."""
        h = dt_s / self.substeps
        for _ in range(self.substeps):
            if self.method == "euler":
                state = _add(state, h, rates(state))
            else:
                k1 = rates(state)
                k2 = rates(_add(state, 0.5 * h, k1))
                k3 = rates(_add(state, 0.5 * h, k2))
                k4 = rates(_add(state, h, k3))
                state = tuple(
                    value + h / 6.0 * (a + 2.0 * b + 2.0 * c + d)
                    for value, a, b, c, d in zip(state, k1, k2, k3, k4, strict=True)
                )
        return state

    def headroom(self, roots: Sequence[complex], scale_per_s: float, dt_s: float) -> float:
        """The largest factor by which the poles ``scale_per_s``·``roots`` [1/s] may grow
        before this scheme at ``dt_s`` [s] leaves one of them outside its stability
        region (0 when a root is not in the open left half-plane: a marginal system is
        not a stable one, whatever the scheme's own damping)."""
        roots = np.asarray(roots, dtype=complex)
        if np.any(roots.real >= -1e-12):
            return 0.0
        h = dt_s / self.substeps
        if self.method == "euler":
            # |1 + a·p·h| < 1 exactly when a < −2 Re(p) / (|p|² h).
            return float(np.min(-2.0 * roots.real / np.abs(roots) ** 2) / (scale_per_s * h))
        return float(min(_rk4_reach(root * scale_per_s * h) for root in roots))


def parse_integration(text: object) -> Integration:
    """``euler``, ``rk4``, or either with ``:N`` sub-steps per cycle (ConfigError else)."""
    if not isinstance(text, str):
        raise ConfigError(f"observer integration: expected text such as 'rk4', got {text!r}")
    method, _, count = text.strip().partition(":")
    if count:
        if not count.isdigit():
            raise ConfigError(
                f"observer integration: expected METHOD or METHOD:SUBSTEPS, got {text!r}"
            )
        return Integration(method, int(count))
    return Integration(method)


def _add(state: State, h: float, rates: State) -> State:
    return tuple(value + h * rate for value, rate in zip(state, rates, strict=True))


def _rk4_amplification(z: complex) -> float:
    return abs(1.0 + z + z * z / 2.0 + z**3 / 6.0 + z**4 / 24.0)


def _rk4_reach(z: complex) -> float:
    """The largest a with |R(a·z)| ≤ 1 on the ray from 0 (RK4's region is connected to
    the origin along every ray into the left half-plane): bracketed, then bisected."""
    low, high = 0.0, 0.125
    while _rk4_amplification(high * z) <= 1.0:
        low, high = high, 2.0 * high
    for _ in range(60):
        middle = 0.5 * (low + high)
        if _rk4_amplification(middle * z) <= 1.0:
            low = middle
        else:
            high = middle
    return low
