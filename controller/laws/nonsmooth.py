"""The two element-wise nonlinearities of the paper's notation (method.md §2).

* ``sig(x, r)`` = sign(x) |x|^r, the signed power of the non-smooth observer and
  controller (and of the super-twisting law, r = 1/2);
* ``clip_symmetric(x, bound)`` = ⟨x⟩_N, x clipped to [−N, N].

Both are pure functions of arrays (or scalars) and return new float arrays.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def sig(x: ArrayLike, r: float) -> np.ndarray:
    """sign(x) |x|^r element-wise, r ≥ 0.

    sig(x, 1) = x and sig(x, 0) = sign(x) (with sign(0) = 0: 0⁰ = 1 in numpy, times
    sign(0) = 0), so the function is odd and continuous in x for every r > 0.
    """
    if not r >= 0.0:
        raise ValueError(f"sig: expected an exponent r ≥ 0, got {r}")
    values = np.asarray(x, dtype=float)
    return np.sign(values) * np.abs(values) ** r


def sigs(x: ArrayLike, exponents: tuple[float, ...]) -> list[np.ndarray]:
    """``[sig(x, r) for r in exponents]``, the sign and magnitude of ``x`` taken once
    (the same arithmetic, so the same bits); every r ≥ 0."""
    if not all(r >= 0.0 for r in exponents):
        raise ValueError(f"sig: expected exponents r ≥ 0, got {exponents}")
    values = np.asarray(x, dtype=float)
    sign, magnitude = np.sign(values), np.abs(values)
    return [sign * magnitude**r for r in exponents]


def clip_symmetric(x: ArrayLike, bound: ArrayLike) -> np.ndarray:
    """⟨x⟩_N: x clipped to [−bound, bound] element-wise (bound ≥ 0, broadcast against x)."""
    limits = np.asarray(bound, dtype=float)
    if np.any(~(limits >= 0.0)):
        raise ValueError(f"clip_symmetric: expected bounds ≥ 0, got {limits}")
    return np.clip(np.asarray(x, dtype=float), -limits, limits)
