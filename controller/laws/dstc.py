"""DSTC: model-based super-twisting sliding mode plus the disturbance observer (method.md §4).

Sliding variable s = K1 z1 + z2 and, **[choice of method.md §4]** with the paper's typo
fixed (its printed law has K2 twice and K3 never), the standard super-twisting form

    τ = M(x1) (−f(x1, x2) + ẍ_r − K2 sig^{1/2}(s) − ω − K1 z2 − d̂)
    ω̇ = K3 sign(s)

so that ṡ = −K2 sig^{1/2}(s) − ω + (d − d̂). x2 is the backward difference of the
encoder positions; d̂ comes from the same observer as RIDC's
(:class:`~controller.laws.disturbance_observer.DisturbanceObserver`, fed the previous
cycle's command). ω starts at 0 and is integrated by explicit Euler at the bus cycle:
the law uses ω_k, then sets ω_{k+1} = ω_k + T K3 sign(s_k). Default gains: Table I
(:data:`~controller.laws.gains.DSTC_PAPER`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from controller.laws.gains import DstcGains
from controller.laws.law import ControlInput
from controller.laws.nonsmooth import sig
from controller.laws.preset_law import ObservedBaseline
from controller.model.dynamics_model import DynamicsModel


class Dstc(ObservedBaseline[DstcGains]):
    """Super-twisting sliding mode with a disturbance observer and encoder-difference velocity.

    :meth:`estimates` gives the velocity (backward difference) [rad/s] and d̂ [rad/s²] of
    the latest compute.
    """

    name = "dstc"

    def __init__(
        self,
        gains: DstcGains | None = None,
        preset: str = "default",
        velocity_cutoff_hz: float | None = None,
    ) -> None:
        """``gains`` or a ``preset`` ("paper", "stable", "default": all the paper's);
        ``velocity_cutoff_hz`` low-pass filters the velocity (None: off)."""
        super().__init__(gains, preset, DstcGains, velocity_cutoff_hz)
        self._k1 = np.asarray(self.gains.k1)
        self._k2 = np.asarray(self.gains.k2)
        self._k3 = np.asarray(self.gains.k3)
        self._integral_rad_s2: np.ndarray | None = None

    def reset(self, model: DynamicsModel, cycle_s: float, position_rad: np.ndarray) -> None:
        """As every observed baseline, and ω starts at 0."""
        super().reset(model, cycle_s, position_rad)
        self._integral_rad_s2 = np.zeros_like(np.asarray(position_rad, dtype=float))

    def compute(self, control_input: ControlInput) -> np.ndarray:
        if self._integral_rad_s2 is None:  # ω exists from reset on, as does the model
            raise RuntimeError("Dstc.compute called before reset")
        q = control_input.measured_position_rad
        reference = control_input.reference
        observed = self._observe(q)
        position_error = q - reference.position_rad
        velocity_error = observed.velocity_rad_s - reference.velocity_rad_s
        sliding = self._k1 * position_error + velocity_error
        acceleration = (
            -observed.drift_rad_s2
            + reference.acceleration_rad_s2
            - self._k2 * sig(sliding, 0.5)
            - self._integral_rad_s2
            - self._k1 * velocity_error
            - observed.disturbance_rad_s2
        )
        self._integral_rad_s2 = self._integral_rad_s2 + self._cycle_s * self._k3 * np.sign(sliding)
        return self._command(observed, observed.mass_matrix @ acceleration)

    def _describe_law(self) -> dict[str, Any]:
        """The observed baseline's keys and how ω is integrated."""
        return {**super()._describe_law(), "sliding_integral": "explicit Euler per cycle, from 0"}
