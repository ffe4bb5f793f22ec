"""Offline signal processing for identification: zero-phase filtering and differentiation.

method.md §3: q comes from the encoders; q̇ and q̈ from zero-phase (forward-backward)
low-pass filtering and central differences, offline; τ is filtered the same way. Every
function here is pure and takes the sample period ``cycle_s`` [s] explicitly; signals are
arrays with time along axis 0 (shape (N,) or (N, joints)).

[choice] The derivatives are not filtered a second time. The zero-phase Butterworth filter
already removes what lies above the cut-off, so the differences of the filtered positions
are band-limited too; filtering q̇ and q̈ again would pass q, q̇ and q̈ through different
filters (q once, q̈ twice), so that q̈ would no longer be the derivative of q̇, nor consistent
with a torque filtered once. Filter the torque with :func:`zero_phase_lowpass` at the same
cut-off and order as the positions.

Choosing the cut-off: well above the excitation's highest harmonic (0.5 Hz for the default
excitation) so that its amplitude passes untouched (gain 1 / (1 + (f / f_c)^(2·order)) after
the forward-backward pass), and low enough to remove the encoder quantisation noise that
the differences amplify by (2π f)² in q̈: about 5–10 Hz at a 1 kHz cycle.
"""

from __future__ import annotations

import numpy as np
import scipy.signal

_PADDING_CUTOFF_PERIODS = 3.0


def _check_cycle(cycle_s: float) -> None:
    if not cycle_s > 0.0:
        raise ValueError(f"sample period must be > 0 s, got {cycle_s}")


def minimum_filter_length(order: int = 4) -> int:
    """Fewest samples :func:`zero_phase_lowpass` accepts for a filter of ``order``: one
    more than scipy's shortest extension, 3 · (2 · sections + 1 − [order odd])."""
    sections = (order + 1) // 2
    return 3 * (2 * sections + 1 - order % 2) + 1


def _padding_samples(length: int, cycle_s: float, cutoff_hz: float, order: int) -> int:
    """Samples of odd extension at each end: [choice] 3 periods of the cut-off (the filter
    has forgotten its initial state by then), where scipy's default (15 samples for order 4)
    leaves an edge transient as large as q̇ itself on a signal that ends moving."""
    settle = int(np.ceil(_PADDING_CUTOFF_PERIODS / (cutoff_hz * cycle_s)))
    return min(length - 1, max(minimum_filter_length(order) - 1, settle))


def zero_phase_lowpass(
    signal: np.ndarray, cycle_s: float, cutoff_hz: float, order: int = 4
) -> np.ndarray:
    """Butterworth low-pass of ``order`` at ``cutoff_hz`` [Hz], forward and backward along
    axis 0: no phase lag, gain 1 / (1 + (f / f_c)^(2·order)) (−6 dB at the cut-off).

    [choice] In second-order sections (``scipy.signal.sosfiltfilt``), the same
    forward-backward filtering as ``filtfilt`` on (b, a) but without its loss of precision
    at low normalised cut-offs (f_c / f_Nyquist = 0.01 at 5 Hz and 1 kHz). The ends are
    extended by odd reflection (value and slope continue, curvature flips) over 3 periods
    of the cut-off (or the whole signal, if shorter). A signal that starts and ends at rest
    (an excitation) has no edge transient to speak of; one that ends accelerating has one
    in q̈ that lasts about 5 / f_c (e.g. a 0.5 Hz sine of 1 rad: 5e-3 rad/s² after
    2.5 / f_c, 5e-5 after 5 / f_c): discard that much at each end.

    Raises ValueError for a cut-off not strictly between 0 and the Nyquist frequency
    1 / (2 ``cycle_s``), an order below 1, or a signal shorter than
    :func:`minimum_filter_length`.
    """
    _check_cycle(cycle_s)
    nyquist_hz = 0.5 / cycle_s
    if not 0.0 < cutoff_hz < nyquist_hz:
        raise ValueError(
            f"cut-off must be in (0, {nyquist_hz:g}) Hz (the Nyquist frequency for a "
            f"{cycle_s:g} s sample period), got {cutoff_hz:g} Hz"
        )
    if not (isinstance(order, int) and order >= 1):
        raise ValueError(f"filter order must be an integer ≥ 1, got {order}")
    values = np.asarray(signal, dtype=float)
    length = 0 if values.ndim == 0 else len(values)
    if length < minimum_filter_length(order):
        raise ValueError(
            f"signal too short to filter: {length} samples, an order-{order} zero-phase "
            f"filter needs at least {minimum_filter_length(order)}"
        )
    sections = scipy.signal.butter(order, cutoff_hz, btype="low", fs=1.0 / cycle_s, output="sos")
    padding = _padding_samples(len(values), cycle_s, cutoff_hz, order)
    return scipy.signal.sosfiltfilt(sections, values, axis=0, padtype="odd", padlen=padding)


def central_difference(signal: np.ndarray, cycle_s: float) -> np.ndarray:
    """d/dt along axis 0 [unit of ``signal`` / s]: (x[n+1] − x[n−1]) / (2 ``cycle_s``)
    inside, second-order one-sided differences at the two ends (``numpy.gradient`` with
    ``edge_order=2``). Exact for polynomials up to degree 2; at least 3 samples."""
    _check_cycle(cycle_s)
    values = np.asarray(signal, dtype=float)
    length = 0 if values.ndim == 0 else len(values)
    if length < 3:
        raise ValueError(f"need at least 3 samples to differentiate, got {length}")
    return np.gradient(values, cycle_s, axis=0, edge_order=2)


def velocity_and_acceleration(
    positions_rad: np.ndarray, cycle_s: float, cutoff_hz: float, order: int = 4
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q filtered [rad], q̇ [rad/s], q̈ [rad/s²]) from sampled positions (method.md §3).

    q is filtered by :func:`zero_phase_lowpass`, then differentiated twice by
    :func:`central_difference` (q̈ is the difference of q̇: a 5-point stencil over
    2 cycles whose error at frequency f is (2π f ``cycle_s``)² / 3 relative, 1e-6 at 0.5 Hz
    and 1 kHz). The derivatives are not filtered again (module docstring).
    """
    filtered = zero_phase_lowpass(positions_rad, cycle_s, cutoff_hz, order)
    velocity = central_difference(filtered, cycle_s)
    acceleration = central_difference(velocity, cycle_s)
    return filtered, velocity, acceleration


def decimation_indices(sample_count: int, step: int, edge_samples: int = 0) -> np.ndarray:
    """Indices of every ``step``-th sample, leaving out ``edge_samples`` at each end.

    For thinning filtered signals before least squares: after a low-pass at f_c, samples
    much closer than 1 / (2 f_c) carry little new information, and dropping the ends
    removes what remains of the filter's edge transients.
    """
    if sample_count < 0:
        raise ValueError(f"sample count must be ≥ 0, got {sample_count}")
    if step < 1:
        raise ValueError(f"step must be ≥ 1, got {step}")
    if edge_samples < 0:
        raise ValueError(f"edge samples must be ≥ 0, got {edge_samples}")
    return np.arange(edge_samples, sample_count - edge_samples, step)
