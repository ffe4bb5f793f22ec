"""What the built-in laws share around their equations, written once.

Each of the paper's four laws (:mod:`.computed_torque`, :mod:`.ridc`, :mod:`.dstc`,
:mod:`.nsc`) picks its gains the same way (:func:`~controller.laws.gains.choose_gains`),
remembers the preset it was asked for, keeps the model and the cycle from
:meth:`~controller.laws.law.ControlLaw.reset`, keeps the estimates of its latest compute for
``estimates()`` and starts ``describe()`` with the same keys. :class:`PresetLaw` holds that,
so that a law module keeps only what is its own: its gains' meaning, its state and its
equations.

RIDC and DSTC also share their front end: the backward-difference velocity
(:class:`~controller.laws.velocity.BackwardDifference`), the disturbance observer
(:class:`~controller.laws.disturbance_observer.DisturbanceObserver`) fed the previous
command (:class:`~controller.laws.delayed_torque.DelayedTorque`), and the bookkeeping of
one cycle around their control terms. :class:`ObservedBaseline` holds that.

Nothing here computes a torque: the arithmetic of every law stays in its own module, in
the order it always had, so the torques are bit for bit those of the laws written out in
full.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar, Generic, NamedTuple, TypeVar

import numpy as np

from controller.laws.delayed_torque import DelayedTorque
from controller.laws.disturbance_observer import DisturbanceObserver
from controller.laws.gains import DstcGains, Gains, RidcGains, choose_gains
from controller.laws.law import ControlInput
from controller.laws.velocity import BackwardDifference
from controller.model.dynamics_model import DynamicsModel

GainsT = TypeVar("GainsT", bound=Gains)
"""The gains type of one law (:class:`~controller.laws.gains.IdcGains`, …)."""

ObservedGainsT = TypeVar("ObservedGainsT", RidcGains, DstcGains)
"""The gains of a law with the disturbance observer: both carry its gain ``ld``."""


class PresetLaw(ABC, Generic[GainsT]):
    """A control law with gains from a preset or given, and estimates of its latest cycle.

    A law sets :attr:`name`, passes its gains type to the constructor, extends
    :meth:`reset` with its own state, implements :meth:`compute` (storing what its
    observers estimated in ``self._latest``) and adds its own ``describe()`` keys in
    :meth:`_describe_law`.
    """

    name: str
    """Short name for results and for the gain presets, e.g. "idc" (set by each law)."""

    estimate_names: ClassVar[tuple[str, ...]] = ("velocity_rad_s", "disturbance_rad_s2")
    """The estimates the law reports (:meth:`estimates`); all zeros right after a reset."""

    def __init__(self, gains: GainsT | None, preset: str, gains_type: type[GainsT]) -> None:
        """``gains`` of ``gains_type``, or a ``preset`` (:func:`~.gains.choose_gains`)."""
        chosen, preset_name = choose_gains(self.name, gains, preset, gains_type)
        # choose_gains checked explicit gains against gains_type, and a law's presets are
        # of its own type; the assert tells the type checker so.
        assert isinstance(chosen, gains_type)
        self.preset: str = preset_name
        """The preset the gains amount to ("paper", "stable"), or "custom" if given."""
        self.gains: GainsT = chosen
        """The gains in use."""
        self.requested_preset = preset
        """The preset asked for ("default" unless given)."""
        self._model: DynamicsModel | None = None
        self._cycle_s = 0.0
        self._latest: dict[str, np.ndarray] | None = None

    def reset(self, model: DynamicsModel, cycle_s: float, position_rad: np.ndarray) -> None:
        """Keep ``model`` and ``cycle_s`` [s]; the estimates start at zero (at rest).

        A law with more state extends this (calling it first).
        """
        self._model = model
        self._cycle_s = cycle_s
        rest = np.zeros_like(np.asarray(position_rad, dtype=float))
        self._latest = {name: rest.copy() for name in self.estimate_names}

    @abstractmethod
    def compute(self, control_input: ControlInput) -> np.ndarray:
        """Joint torques to apply from the next Sync0 on [N·m]."""

    def _model_for_compute(self) -> DynamicsModel:
        """The model from :meth:`reset`; computing without one is a usage error."""
        if self._model is None:
            raise RuntimeError(f"{type(self).__name__}.compute called before reset")
        return self._model

    def estimates(self) -> dict[str, np.ndarray]:
        """The estimates of the latest :meth:`compute`, by name (each law's doc says which).

        Copies, so that a caller keeping them is not affected by the next cycle.
        """
        if self._latest is None:
            raise RuntimeError(f"{type(self).__name__}.estimates called before reset")
        return {name: value.copy() for name, value in self._latest.items()}

    def describe(self) -> dict[str, Any]:
        """Configuration for results (JSON-serialisable): law, presets, gains, then the law's
        own keys (:meth:`_describe_law`)."""
        return {
            "law": self.name,
            "preset": self.preset,
            "requested_preset": self.requested_preset,
            "gains": self.gains.as_dict(),
            **self._describe_law(),
        }

    def _describe_law(self) -> dict[str, Any]:
        """The keys of :meth:`describe` particular to the law (JSON-serialisable)."""
        return {}


class ObservedCycle(NamedTuple):
    """What RIDC and DSTC know at one cycle before their control terms."""

    velocity_rad_s: np.ndarray
    """x2, the backward difference of the encoder positions [rad/s]."""
    mass_matrix: np.ndarray
    """M(x1) [kg·m²]."""
    drift_rad_s2: np.ndarray
    """f(x1, x2) [rad/s²]."""
    disturbance_rad_s2: np.ndarray
    """d̂_k, read out before the observer's step [rad/s²]."""


class ObservedBaseline(PresetLaw[ObservedGainsT]):
    """The front end RIDC and DSTC share: velocity, observer and delayed torque.

    Each cycle a law calls :meth:`_observe` for x2, M, f and d̂_k (this also steps the
    observer with the previous command), forms M times its acceleration, and returns it
    through :meth:`_command`, which records the estimates and remembers the torque as
    the one acting over the next cycle.
    """

    def __init__(
        self,
        gains: ObservedGainsT | None,
        preset: str,
        gains_type: type[ObservedGainsT],
        velocity_cutoff_hz: float | None,
    ) -> None:
        """As :class:`PresetLaw`; ``velocity_cutoff_hz`` low-pass filters the velocity
        (None: off); the observer's gain is the gains' ``ld``."""
        super().__init__(gains, preset, gains_type)
        self._velocity = BackwardDifference(velocity_cutoff_hz)
        self._observer = DisturbanceObserver(np.asarray(self.gains.ld))
        self._torque = DelayedTorque()

    def reset(self, model: DynamicsModel, cycle_s: float, position_rad: np.ndarray) -> None:
        """Start at rest at ``position_rad`` [rad]: no velocity, d̂ = 0, holding torque."""
        super().reset(model, cycle_s, position_rad)
        rest = np.zeros_like(np.asarray(position_rad, dtype=float))
        self._velocity.reset(position_rad, cycle_s)
        self._observer.reset(rest)
        self._torque.reset(model, position_rad)

    def _observe(self, position_rad: np.ndarray) -> ObservedCycle:
        """This cycle's x2, M(x1), f(x1, x2) and d̂_k; steps the velocity and the observer."""
        model = self._model_for_compute()
        velocity = self._velocity.update(position_rad)
        mass = model.mass_matrix(position_rad)
        drift = model.drift(position_rad, velocity)
        disturbance = self._observer.update(
            velocity, self._torque.acting_nm, mass, drift, self._cycle_s
        )
        return ObservedCycle(velocity, mass, drift, disturbance)

    def _command(self, observed: ObservedCycle, torque_nm: np.ndarray) -> np.ndarray:
        """Record ``observed`` for :meth:`estimates` and return ``torque_nm`` [N·m], which
        the observer is fed as the torque acting over the next cycle."""
        self._latest = {
            "velocity_rad_s": observed.velocity_rad_s,
            "disturbance_rad_s2": observed.disturbance_rad_s2,
        }
        return self._torque.command(torque_nm)

    def _describe_law(self) -> dict[str, Any]:
        """How the velocity and d̂ are obtained."""
        return {
            "velocity": self._velocity.describe(),
            "observer": "disturbance observer, explicit Euler per cycle, previous command",
        }
