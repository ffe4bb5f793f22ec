"""x = A⁻¹ b for one small square system, as :func:`numpy.linalg.solve` computes it.

The control laws solve M(q) x = b two or three times a cycle with 6×6 matrices, where
``numpy.linalg.solve``'s own wrapper (array conversion, type promotion, an error-state
context) costs twice its LAPACK call. :func:`solve` makes that same call (LAPACK's
``gesv`` through NumPy's ``solve1`` kernel), so its bits are ``numpy.linalg.solve``'s, for
float64 arrays only.

A singular matrix does not raise here: NumPy warns ("invalid value encountered in
solve1"), the solution comes out non-finite, and a law's non-finite torques stop the run
with the law named (``controller.master``). A mass matrix with armature is positive
definite, so a control law never meets one.
"""

from __future__ import annotations

import numpy as np
from numpy.linalg import _umath_linalg

_SOLVE_ONE = _umath_linalg.solve1


def solve(matrix: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """x with ``matrix`` @ x = ``vector``: a float64 (n, n) matrix and (n,) vector."""
    return _SOLVE_ONE(matrix, vector, signature="dd->d")
