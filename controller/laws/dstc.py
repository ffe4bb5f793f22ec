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

import numpy as np

from controller.law import ControlInput
from controller.laws.delayed_torque import DelayedTorque
from controller.laws.disturbance_observer import DisturbanceObserver
from controller.laws.gains import DstcGains, choose_gains
from controller.laws.nonsmooth import sig
from controller.laws.velocity import BackwardDifference
from controller.model import DynamicsModel


class Dstc:
    """Super-twisting sliding mode with a disturbance observer and encoder-difference velocity."""

    name = "dstc"

    def __init__(
        self,
        gains: DstcGains | None = None,
        preset: str = "default",
        velocity_cutoff_hz: float | None = None,
    ) -> None:
        """``gains`` or a ``preset`` ("paper", "stable", "default": all the paper's);
        ``velocity_cutoff_hz`` low-pass filters the velocity (None: off)."""
        chosen, self.preset = choose_gains(self.name, gains, preset, DstcGains)
        assert isinstance(chosen, DstcGains)
        self.gains: DstcGains = chosen
        """The gains in use."""
        self.requested_preset = preset
        """The preset asked for ("default" unless given)."""
        self._k1 = np.asarray(chosen.k1)
        self._k2 = np.asarray(chosen.k2)
        self._k3 = np.asarray(chosen.k3)
        self._velocity = BackwardDifference(velocity_cutoff_hz)
        self._observer = DisturbanceObserver(np.asarray(chosen.ld))
        self._torque = DelayedTorque()
        self._model: DynamicsModel | None = None
        self._cycle_s = 0.0
        self._integral_rad_s2: np.ndarray | None = None
        self._latest: dict[str, np.ndarray] | None = None

    def reset(self, model: DynamicsModel, cycle_s: float, position_rad: np.ndarray) -> None:
        self._model = model
        self._cycle_s = cycle_s
        rest = np.zeros_like(np.asarray(position_rad, dtype=float))
        self._velocity.reset(position_rad, cycle_s)
        self._observer.reset(rest)
        self._torque.reset(model, position_rad)
        self._integral_rad_s2 = rest.copy()
        self._latest = {"velocity_rad_s": rest.copy(), "disturbance_rad_s2": rest.copy()}

    def compute(self, control_input: ControlInput) -> np.ndarray:
        if self._model is None or self._integral_rad_s2 is None:
            raise RuntimeError("Dstc.compute called before reset")
        q = control_input.measured_position_rad
        reference = control_input.reference
        velocity = self._velocity.update(q)
        mass = self._model.mass_matrix(q)
        drift = self._model.drift(q, velocity)
        disturbance = self._observer.update(
            velocity, self._torque.acting_nm, mass, drift, self._cycle_s
        )
        position_error = q - reference.position_rad
        velocity_error = velocity - reference.velocity_rad_s
        sliding = self._k1 * position_error + velocity_error
        acceleration = (
            -drift
            + reference.acceleration_rad_s2
            - self._k2 * sig(sliding, 0.5)
            - self._integral_rad_s2
            - self._k1 * velocity_error
            - disturbance
        )
        self._integral_rad_s2 = self._integral_rad_s2 + self._cycle_s * self._k3 * np.sign(sliding)
        self._latest = {"velocity_rad_s": velocity, "disturbance_rad_s2": disturbance}
        return self._torque.command(mass @ acceleration)

    def estimates(self) -> dict[str, np.ndarray]:
        """Velocity (backward difference) [rad/s] and d̂ [rad/s²] of the latest compute."""
        if self._latest is None:
            raise RuntimeError("Dstc.estimates called before reset")
        return {name: value.copy() for name, value in self._latest.items()}

    def describe(self) -> dict:
        """Configuration for results (JSON-serialisable)."""
        return {
            "law": self.name,
            "preset": self.preset,
            "requested_preset": self.requested_preset,
            "gains": self.gains.as_dict(),
            "velocity": self._velocity.describe(),
            "observer": "disturbance observer, explicit Euler per cycle, previous command",
            "sliding_integral": "explicit Euler per cycle, from 0",
        }
