"""What every test run shares.

NumPy picks its SIMD kernels for the machine at import, and its AVX-512 kernels of
tanh, sin, exp and the like round some results differently from its AVX2 ones: the
rig's bits would then depend on the processor, and the fingerprint tests
(tests/hil/test_profiles.py) were recorded with the AVX2 kernels. The tests, and every
process they start (which inherit the environment), use at most those; a machine
without AVX2 is not covered by the recorded fingerprints.
"""

from __future__ import annotations

import os
import sys

if "numpy" in sys.modules:  # pragma: no cover - a plugin imported it before this file
    raise RuntimeError("numpy was imported before tests/conftest.py could choose its kernels")
os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", "X86_V4 AVX512_ICL AVX512_SPR")
