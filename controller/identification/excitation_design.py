"""Designing an excitation: the Fourier coefficients that excite the base parameters best.

:func:`optimise_excitation` chooses the free coefficients that minimise the condition
number of the stacked base regressor sampled along one period (plus a small penalty on time
spent near zero velocity, :func:`design_excitation`), subject to, on a grid of the period,
the joint position, velocity and acceleration limits of :data:`contract.arm.JOINTS` with
margins, the torque the nominal model needs plus the published friction, the wrist
singularity (J5 kept on the side of its rest value, away from 0) and the floor (flange and
wrist centre above 5 cm): see :func:`excitation_limits`. :func:`validation_excitation` is a
second, different one for validation. :func:`condition_number`, :func:`limit_usage` and
:func:`slow_velocity_fraction` describe any excitation; the torque check of
:func:`controller.references.feasibility.check_feasible` takes it as it is.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from contract.arm import JOINT_COUNT
from contract.errors import ConfigError
from controller.identification.excitation_limits import (
    CHECK_STEP_S,
    ExcitationKinematics,
    ExcitationLimits,
    LimitUsage,
    check_rest_pose,
    excitation_limits,
    sampled_limit_usage,
    scale_into_limits,
)
from controller.identification.excitation_quality import (
    DEFAULT_SAMPLES,
    DEFAULT_SLOW_VELOCITY_RAD_S,
    SLOW_SAMPLES,
    BaseRegressor,
    check_regressor_layout,
    condition_number,
    extreme_eigenvectors,
    gram_log_condition,
)
from controller.model.dynamics_model import DynamicsModel
from controller.references.fourier_excitation import (
    DEFAULT_BASE_FREQUENCY_HZ,
    DEFAULT_HARMONICS,
    VALIDATION_BASE_FREQUENCY_HZ,
    FourierExcitation,
    default_rest_position_rad,
    fourier_bases,
    free_coefficient_map,
)

DEFAULT_CONSTRAINT_SAMPLES = 120
"""Instants per period at which the optimiser imposes the limits (83 ms at 0.1 Hz, 24 per
cycle of the 5th harmonic: a peak between two instants passes them by < 1 %). The result is
checked on a 10 ms grid and scaled back into the limits if needed. [choice] 120 rather than
200: the same condition numbers, in half the time (SLSQP's QP grows with the rows)."""


DEFAULT_MAX_ITERATIONS = 60
"""SLSQP iterations, over all restarts: what bounds the run time (about 5–15 s here)."""


DEFAULT_SLOW_VELOCITY_WEIGHT = 1.0
"""w of the slowness penalty (:func:`design_excitation`); 0 turns it off."""


_START_FILL = 0.9


_FEASIBILITY_TOLERANCE = 1e-6


_RESTARTS = 3


_FINITE_DIFFERENCE_STEP = 1e-6


def random_excitation(
    seed: int,
    rest_position_rad: Sequence[float] | None = None,
    base_frequency_hz: float = DEFAULT_BASE_FREQUENCY_HZ,
    harmonics: int = DEFAULT_HARMONICS,
    periods: int = 1,
    limits: ExcitationLimits | None = None,
    model: DynamicsModel | None = None,
    name: str = "random_excitation",
    fill: float = 1.0,
) -> FourierExcitation:
    """A feasible random Fourier excitation, deterministic for ``seed``.

    Random coefficients (standard normal, projected onto the rest conditions), each joint's
    scaled so that it just reaches ``fill`` of its own position, velocity or acceleration
    bound, then all together scaled back until the torque and heights fit too (worst usage
    ≤ ``fill``).
    """
    if not 0.0 < fill <= 1.0:
        raise ConfigError(f"fill must be in (0, 1], got {fill}")
    if harmonics < 2:
        raise ConfigError(f"need at least 2 harmonics, got {harmonics}")
    rest = default_rest_position_rad() if rest_position_rad is None else rest_position_rad
    limits = limits or excitation_limits(rest)
    kinematics = ExcitationKinematics(model or DynamicsModel())
    check_rest_pose(rest, limits, kinematics)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x4578]))
    sine = rng.standard_normal((JOINT_COUNT, harmonics))
    cosine = rng.standard_normal((JOINT_COUNT, harmonics))
    # Project onto the rest conditions (Σ a_l = 0, Σ l b_l = 0) rather than solving them for
    # a_1, b_1: that would put Σ l b_l, the largest term, on the first harmonic, whose
    # position amplitude b_1 / ω_f then uses up the position range at low speed.
    harmonic = np.arange(1, harmonics + 1)
    sine -= sine.mean(axis=1, keepdims=True)
    cosine -= np.outer(cosine @ harmonic / (harmonic @ harmonic), harmonic)
    free = np.concatenate([sine[:, 1:], cosine[:, 1:]], axis=1)
    unscaled = FourierExcitation.from_free_coefficients(rest, base_frequency_hz, free)
    usage = sampled_limit_usage(unscaled, limits, kinematics, CHECK_STEP_S)
    # Position, velocity and acceleration of joint j depend only on its own coefficients,
    # linearly: one division puts each joint at its most binding bound.
    linear = np.maximum.reduce([usage.position, usage.velocity, usage.acceleration])
    excitation = FourierExcitation.from_free_coefficients(
        rest, base_frequency_hz, fill * free / linear[:, None], periods, name
    )
    return scale_into_limits(excitation, limits, kinematics, fill)


class _Problem:
    """The optimisation over y, the free coefficients divided by each joint's velocity
    bound (so that all variables are O(1)), flattened joint by joint.

    Objective: log cond(W_b) (if there is a base regressor) + the slowness penalty.
    """

    def __init__(
        self,
        base_regressor: BaseRegressor | None,
        kinematics: ExcitationKinematics,
        limits: ExcitationLimits,
        rest: np.ndarray,
        base_frequency_hz: float,
        harmonics: int,
        samples: int,
        constraint_samples: int,
        slow_velocity_weight: float,
        slow_velocity_rad_s: float,
    ) -> None:
        self.base_regressor = base_regressor
        self.slow_velocity_weight = slow_velocity_weight
        self.slow_velocity_rad_s = slow_velocity_rad_s
        self.kinematics = kinematics
        self.rest = rest
        self.free_per_joint = 2 * (harmonics - 1)
        self.scale = np.asarray(limits.velocity_max_rad_s)
        mapping = free_coefficient_map(harmonics)
        period = 1.0 / base_frequency_hz
        objective_times = (np.arange(samples) + 0.5) * period / samples
        self.objective_bases = [
            basis @ mapping
            for basis in fourier_bases(objective_times, base_frequency_hz, harmonics)
        ]
        slow_times = (np.arange(SLOW_SAMPLES) + 0.5) * period / SLOW_SAMPLES
        self.slow_basis = fourier_bases(slow_times, base_frequency_hz, harmonics)[1] @ mapping
        constraint_times = np.arange(constraint_samples) * period / constraint_samples
        self.constraint_bases = [
            basis @ mapping
            for basis in fourier_bases(constraint_times, base_frequency_hz, harmonics)
        ]
        self.position_low = np.asarray(limits.position_min_rad)
        self.position_high = np.asarray(limits.position_max_rad)
        self.position_half_range = 0.5 * (self.position_high - self.position_low)
        self.velocity_max = np.asarray(limits.velocity_max_rad_s)
        self.acceleration_max = np.asarray(limits.acceleration_max_rad_s2)
        self.torque_max = np.asarray(limits.torque_max_nm)
        self.floor = limits.floor_height_m
        self.rest_heights = kinematics.heights(rest[None, :])[0]
        self.linear_offset, self.linear_matrix = self._linear_constraints()
        self._value_key: bytes | None = None
        self._value = None
        self.evaluations = 0
        self.gradient_evaluations = 0

    def coefficients(self, y: np.ndarray) -> np.ndarray:
        """Free coefficients [rad/s], shape (6, 2(L − 1))."""
        return y.reshape(JOINT_COUNT, self.free_per_joint) * self.scale[:, None]

    def _states(self, y: np.ndarray, bases) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        coefficients = self.coefficients(y).T
        position_basis, velocity_basis, acceleration_basis = bases
        return (
            self.rest + position_basis @ coefficients,
            velocity_basis @ coefficients,
            acceleration_basis @ coefficients,
        )

    def _evaluate(self, y: np.ndarray):
        """States, W_b, W_bᵀW_b and log cond, λ_min, λ_max at y (cached: SLSQP asks for the
        value and the gradient at the same point in separate calls)."""
        key = y.tobytes()
        if self._value_key != key:
            assert self.base_regressor is not None
            self.evaluations += 1
            states = self._states(y, self.objective_bases)
            stacked = np.asarray(self.base_regressor(*states))
            self._value_key = key
            gram = stacked.T @ stacked
            self._value = (states, stacked, gram, gram_log_condition(gram))
        return self._value

    def _slowness(self, y: np.ndarray) -> tuple[float, np.ndarray]:
        """w Σ_j mean_t exp(−½ (q̇_j / v_s)²) and its gradient: how long the joints dwell
        near zero velocity (0 for none, w per joint for a joint at rest)."""
        coefficients = self.coefficients(y)
        velocity = self.slow_basis @ coefficients.T
        bell = np.exp(-0.5 * (velocity / self.slow_velocity_rad_s) ** 2)
        value = self.slow_velocity_weight * float(np.sum(np.mean(bell, axis=0)))
        slope = -velocity / self.slow_velocity_rad_s**2 * bell / len(velocity)
        gradient = self.slow_velocity_weight * (slope.T @ self.slow_basis) * self.scale[:, None]
        return value, gradient.reshape(-1)

    def objective(self, y: np.ndarray) -> float:
        """log cond(W_b) + the slowness penalty."""
        value = self._slowness(y)[0]
        if self.base_regressor is not None:
            value += self._evaluate(y)[3][0]
        return value

    def gradient(self, y: np.ndarray) -> np.ndarray:
        """∂ objective / ∂y."""
        gradient = self._slowness(y)[1]
        if self.base_regressor is not None:
            gradient += self._condition_gradient(y)
        return gradient

    def _condition_gradient(self, y: np.ndarray) -> np.ndarray:
        """∂ log cond / ∂y.

        d log cond = ½ (dλ_max/λ_max − dλ_min/λ_min) with dλ = 2 (W u)ᵀ dW u. The regressor
        of sample n depends only on (q, q̇, q̈) of sample n, so one finite difference per
        joint and quantity (18 regressor evaluations, not 48) gives ∂W/∂(q_j, q̇_j, q̈_j) at
        every sample; the chain rule through the Fourier bases gives the rest.
        """
        assert self.base_regressor is not None
        states, stacked, gram, (_, smallest, largest) = self._evaluate(y)
        vector_min, vector_max = extreme_eigenvectors(gram)
        self.gradient_evaluations += 1
        velocity = states[1]
        count = len(velocity)
        image_max = (stacked @ vector_max).reshape(count, JOINT_COUNT)
        image_min = (stacked @ vector_min).reshape(count, JOINT_COUNT)
        gradient = np.zeros((JOINT_COUNT, self.free_per_joint))
        for kind in range(3):
            for joint in range(JOINT_COUNT):
                perturbed = [state.copy() for state in states]
                # Velocities step away from zero, so that sign(q̇) never flips.
                direction = np.where(velocity[:, joint] >= 0.0, 1.0, -1.0) if kind == 1 else 1.0
                step = _FINITE_DIFFERENCE_STEP * direction
                perturbed[kind][:, joint] += step
                difference = np.asarray(self.base_regressor(*perturbed)) - stacked
                change_max = (difference @ vector_max).reshape(count, JOINT_COUNT)
                change_min = (difference @ vector_min).reshape(count, JOINT_COUNT)
                per_sample = (
                    np.sum(image_max * change_max, axis=1) / largest
                    - np.sum(image_min * change_min, axis=1) / smallest
                ) / step
                gradient[joint] += per_sample @ self.objective_bases[kind]
        return (gradient * self.scale[:, None]).reshape(-1)

    def _linear_constraints(self) -> tuple[np.ndarray, np.ndarray]:
        """(offset, matrix) with g = offset + matrix · y ≥ 0: position, velocity and
        acceleration bounds, both sides, per instant and joint, relative to the bound.

        They are linear in the coefficients, so SLSQP keeps every iterate inside them.
        """
        offsets, rows = [], []
        rest_to_high = np.asarray(self.position_high) - self.rest
        rest_to_low = self.rest - np.asarray(self.position_low)
        for basis, above, below, unit in (
            (self.constraint_bases[0], rest_to_high, rest_to_low, self.position_half_range),
            (self.constraint_bases[1], self.velocity_max, self.velocity_max, self.velocity_max),
            (
                self.constraint_bases[2],
                self.acceleration_max,
                self.acceleration_max,
                self.acceleration_max,
            ),
        ):
            count = len(basis)
            for joint in range(JOINT_COUNT):
                block = np.zeros((count, JOINT_COUNT, self.free_per_joint))
                block[:, joint, :] = basis * self.scale[joint] / unit[joint]
                block = block.reshape(count, -1)
                offsets += [np.full(count, above[joint] / unit[joint])]
                rows += [-block]
                offsets += [np.full(count, below[joint] / unit[joint])]
                rows += [block]
        return np.concatenate(offsets), np.concatenate(rows, axis=0)

    def linear_constraints(self, y: np.ndarray) -> np.ndarray:
        return self.linear_offset + self.linear_matrix @ y

    def linear_constraint_jacobian(self, y: np.ndarray) -> np.ndarray:
        return self.linear_matrix

    def nonlinear_constraints(self, y: np.ndarray) -> np.ndarray:
        """All ≥ 0 when feasible: (bound ∓ τ) / bound per instant and joint, then the
        flange's and the wrist centre's height above the floor relative to their height at
        rest."""
        return self._nonlinear_constraints(y, jacobian=False)[0]

    def nonlinear_constraint_jacobian(self, y: np.ndarray) -> np.ndarray:
        return self._nonlinear_constraints(y, jacobian=True)[1]

    def is_feasible(self, y: np.ndarray) -> bool:
        """Whether y meets every constraint on the grid."""
        return bool(
            self.linear_constraints(y).min() >= -_FEASIBILITY_TOLERANCE
            and self.nonlinear_constraints(y).min() >= -_FEASIBILITY_TOLERANCE
        )

    def _nonlinear_constraints(self, y: np.ndarray, jacobian: bool):
        position, velocity, acceleration = self._states(y, self.constraint_bases)
        position_basis, velocity_basis, acceleration_basis = self.constraint_bases
        count = len(position)
        if jacobian:
            torque, by_position, by_velocity, by_acceleration = self.kinematics.torque_derivatives(
                position, velocity, acceleration
            )
            heights, height_gradient = self.kinematics.height_derivatives(position)
        else:
            torque = self.kinematics.torque(position, velocity, acceleration, smoothed=True)
            heights = self.kinematics.heights(position)
        ratio = (torque / self.torque_max).T.reshape(-1)
        height_ratio = ((heights - self.floor) / (self.rest_heights - self.floor)).T.reshape(-1)
        values = np.concatenate([1.0 - ratio, 1.0 + ratio, height_ratio])
        if not jacobian:
            return values, None
        # ∂τ_i(n)/∂c_jk = ∂τ_i/∂q_j B_q[n, k] + ∂τ_i/∂q̇_j B_v[n, k] + ∂τ_i/∂q̈_j B_a[n, k].
        torque_gradient = (
            np.einsum("nij,nk->nijk", by_position, position_basis)
            + np.einsum("nij,nk->nijk", by_velocity, velocity_basis)
            + np.einsum("nij,nk->nijk", by_acceleration, acceleration_basis)
        ) * self.scale[None, None, :, None]
        torque_rows = (
            (torque_gradient / self.torque_max[None, :, None, None])
            .transpose(1, 0, 2, 3)
            .reshape(JOINT_COUNT * count, -1)
        )
        height_rows = (
            (
                np.einsum("nhj,nk->nhjk", height_gradient, position_basis)
                * self.scale[None, None, :, None]
                / (self.rest_heights - self.floor)[None, :, None, None]
            )
            .transpose(1, 0, 2, 3)
            .reshape(2 * count, -1)
        )
        return values, np.concatenate([-torque_rows, torque_rows, height_rows], axis=0)


@dataclass(frozen=True, eq=False)
class ExcitationDesign:
    """An optimised excitation and how it was found."""

    excitation: FourierExcitation
    """The result (inside the limits, checked on a 10 ms grid)."""
    initial: FourierExcitation
    """The random starting point (:func:`random_excitation` of the seed, at 90 % fill)."""
    initial_condition_number: float | None
    """cond(W_b) of ``initial`` (:func:`condition_number`, same samples); None without a
    base regressor."""
    condition_number: float | None
    """cond(W_b) of ``excitation``; None without a base regressor."""
    iterations: int
    """SLSQP iterations, over all restarts."""
    objective_evaluations: int
    """Regressor stacks evaluated for the objective (not counting its gradients)."""
    gradient_evaluations: int
    """Gradients of the condition number evaluated (18 regressor stacks each)."""
    message: str
    """SLSQP's final message of each start ("; "-separated)."""
    scaled_back: bool
    """Whether the optimiser's result left the limits between grid instants and was scaled
    back into them."""
    elapsed_s: float
    """Wall-clock time of the whole design [s]."""
    usage: LimitUsage
    """Use of the limits by ``excitation``."""


def design_excitation(
    base_regressor: BaseRegressor | None,
    seed: int = 0,
    rest_position_rad: Sequence[float] | None = None,
    base_frequency_hz: float = DEFAULT_BASE_FREQUENCY_HZ,
    harmonics: int = DEFAULT_HARMONICS,
    periods: int = 1,
    samples: int = DEFAULT_SAMPLES,
    constraint_samples: int = DEFAULT_CONSTRAINT_SAMPLES,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    limits: ExcitationLimits | None = None,
    model: DynamicsModel | None = None,
    name: str = "fourier_excitation",
    slow_velocity_weight: float = DEFAULT_SLOW_VELOCITY_WEIGHT,
    slow_velocity_rad_s: float = DEFAULT_SLOW_VELOCITY_RAD_S,
) -> ExcitationDesign:
    """Minimise log cond(W_b) + the slowness penalty over the free coefficients, inside
    ``limits`` (module docstring); without ``base_regressor``, the slowness penalty alone.

    Starts from :func:`random_excitation` of ``seed`` and runs SLSQP: the position,
    velocity and acceleration bounds are linear constraints (every iterate meets them), the
    torque and heights nonlinear ones with analytic Jacobians, the condition number's
    gradient comes by the chain rule from 18 finite differences of ``base_regressor``.
    Deterministic for a seed; the iteration cap bounds the run time: with the defaults
    and the 58-parameter base regressor, 4–9 s on this 2-core machine when idle, about
    twice that when its cores are busy.

    [choice] The slowness penalty w Σ_j mean_t exp(−½ (q̇_j / 0.1 rad/s)²) (w = 1) keeps
    the joints from dwelling near zero velocity, where the plant's Coulomb friction is
    smoothed and sign(q̇) is a poor model: on the XB4 it brings the fraction of time with
    |q̇_j| < 0.05 rad/s from up to ~20 % to ≤ ~7 % per joint, at a few % of condition
    number (and often none: it also steers SLSQP away from poor local minima).
    """
    started = time.perf_counter()
    model = model or DynamicsModel()
    rest = tuple(default_rest_position_rad() if rest_position_rad is None else rest_position_rad)
    limits = limits or excitation_limits(rest)
    if max_iterations < 1:
        raise ConfigError(f"need at least 1 iteration, got {max_iterations}")
    kinematics = ExcitationKinematics(model)
    # [choice] Start strictly inside (90 % of the most used bound): SLSQP's first steps
    # then stay feasible more often than from a point on the boundary.
    initial = random_excitation(
        seed, rest, base_frequency_hz, harmonics, periods, limits, model, name, _START_FILL
    )
    problem = _Problem(
        base_regressor,
        kinematics,
        limits,
        np.asarray(rest),
        base_frequency_hz,
        harmonics,
        samples,
        constraint_samples,
        slow_velocity_weight,
        slow_velocity_rad_s,
    )

    def variables(excitation: FourierExcitation) -> np.ndarray:
        return (excitation.free_coefficients_rad_s / problem.scale[:, None]).reshape(-1)

    start = variables(initial)
    if base_regressor is not None:
        check_regressor_layout(base_regressor, *problem._states(start, problem.objective_bases))
    best = [problem.objective(start), start]

    def remember_best_feasible(candidate: np.ndarray) -> None:
        value = problem.objective(candidate)
        if value < best[0] and problem.is_feasible(candidate):
            best[:] = [value, candidate.copy()]

    # The objective is only piecewise smooth (sign(q̇) in the regressor flips as instants'
    # velocities change sign), so SLSQP's line search can stop early, and an iterate may
    # violate the nonlinear constraints. Keep the best feasible iterate and restart from
    # it while iterations remain and restarts still gain.
    iterations, messages = 0, []
    for _ in range(_RESTARTS):
        before = best[0]
        result = scipy.optimize.minimize(
            problem.objective,
            best[1],
            jac=problem.gradient,
            method="SLSQP",
            constraints=[
                {
                    "type": "ineq",
                    "fun": problem.linear_constraints,
                    "jac": problem.linear_constraint_jacobian,
                },
                {
                    "type": "ineq",
                    "fun": problem.nonlinear_constraints,
                    "jac": problem.nonlinear_constraint_jacobian,
                },
            ],
            callback=remember_best_feasible,
            options={"maxiter": max_iterations - iterations, "ftol": 1e-6},
        )
        remember_best_feasible(result.x)
        iterations += int(result.nit)
        messages.append(str(result.message))
        if result.success or iterations >= max_iterations or before - best[0] < 1e-3:
            break
    optimised = FourierExcitation.from_free_coefficients(
        rest, base_frequency_hz, problem.coefficients(best[1]), periods, name
    )
    usage = sampled_limit_usage(optimised, limits, kinematics, CHECK_STEP_S)
    # The grid of the constraints is coarser than the check's: a peak between two instants
    # may pass a bound by a fraction of a percent.
    scaled_back = usage.worst() > 1.0
    if scaled_back:
        optimised = scale_into_limits(optimised, limits, kinematics)
        usage = sampled_limit_usage(optimised, limits, kinematics, CHECK_STEP_S)
        if problem.objective(variables(optimised)) > problem.objective(start):
            optimised = initial
            usage = sampled_limit_usage(optimised, limits, kinematics, CHECK_STEP_S)
    initial_condition = final_condition = None
    if base_regressor is not None:
        initial_condition = condition_number(initial, base_regressor, samples)
        final_condition = condition_number(optimised, base_regressor, samples)
    return ExcitationDesign(
        excitation=optimised,
        initial=initial,
        initial_condition_number=initial_condition,
        condition_number=final_condition,
        iterations=iterations,
        objective_evaluations=problem.evaluations,
        gradient_evaluations=problem.gradient_evaluations,
        message="; ".join(messages),
        scaled_back=scaled_back,
        elapsed_s=time.perf_counter() - started,
        usage=usage,
    )


def optimise_excitation(
    base_regressor: BaseRegressor, seed: int = 0, **options
) -> FourierExcitation:
    """The identification excitation: :func:`design_excitation`'s result (same options)."""
    return design_excitation(base_regressor, seed, **options).excitation


def validation_excitation(
    seed: int = 1,
    base_regressor: BaseRegressor | None = None,
    base_frequency_hz: float = VALIDATION_BASE_FREQUENCY_HZ,
    name: str = "validation_excitation",
    **options,
) -> FourierExcitation:
    """A second excitation for validation, not for the fit: another base frequency
    (0.08 Hz, 12.5 s, so other harmonics than the fit's 0.1 Hz) and another seed.

    [choice] Without ``base_regressor`` (the default) it is optimised for the slowness
    penalty alone, within the same limits: a brisk motion of every joint that owes nothing
    to the fit's criterion. With one, it is optimised like the fit's (condition number).
    Options as :func:`design_excitation`.
    """
    return design_excitation(
        base_regressor, seed, base_frequency_hz=base_frequency_hz, name=name, **options
    ).excitation
