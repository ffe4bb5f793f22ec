"""sig and ⟨·⟩_N of method.md §2."""

from __future__ import annotations

import numpy as np
import pytest

from controller.laws.nonsmooth import clip_symmetric, sig


def test_sig_values() -> None:
    np.testing.assert_allclose(sig([-4.0, 0.0, 9.0], 0.5), [-2.0, 0.0, 3.0])
    np.testing.assert_allclose(sig([-8.0, 8.0], 1.0 / 3.0), [-2.0, 2.0])


def test_sig_of_exponent_one_is_identity_and_zero_is_sign() -> None:
    x = np.array([-2.5, -1e-9, 0.0, 1e-9, 3.0])
    np.testing.assert_array_equal(sig(x, 1.0), x)
    np.testing.assert_array_equal(sig(x, 0.0), np.sign(x))
    assert sig(0.0, 0.0) == 0.0


def test_sig_is_odd_and_keeps_shape() -> None:
    x = np.random.default_rng(0).normal(size=(3, 6))
    for r in (0.0, 0.7, 0.8 / 0.9, 1.0, 2.0):
        np.testing.assert_allclose(sig(-x, r), -sig(x, r))
        assert sig(x, r).shape == x.shape


def test_sig_rejects_negative_exponent() -> None:
    with pytest.raises(ValueError, match="r ≥ 0"):
        sig([1.0], -0.1)


def test_clip_symmetric_per_component() -> None:
    clipped = clip_symmetric([-5.0, 0.5, 5.0, -0.1], [1.0, 1.0, 2.0, 0.0])
    np.testing.assert_array_equal(clipped, [-1.0, 0.5, 2.0, 0.0])
    np.testing.assert_array_equal(clip_symmetric([3.0, -3.0], 2.0), [2.0, -2.0])


def test_clip_symmetric_rejects_negative_bound() -> None:
    with pytest.raises(ValueError, match="bounds ≥ 0"):
        clip_symmetric([1.0], [-1.0])
