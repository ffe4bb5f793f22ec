"""controller.model.mass_solve: numpy.linalg.solve's bits without its wrapper."""

import numpy as np
import pytest

from controller.model.dynamics_model import DynamicsModel
from controller.model.mass_solve import solve


def test_same_bits_as_numpy_on_the_arms_mass_matrices() -> None:
    model = DynamicsModel()
    generator = np.random.default_rng(5)
    for _ in range(200):
        mass = model.mass_matrix(generator.uniform(-2.5, 2.5, 6))
        torque = generator.normal(0.0, 30.0, 6)
        assert np.array_equal(solve(mass, torque), np.linalg.solve(mass, torque))


def test_a_singular_matrix_gives_a_non_finite_solution_and_a_warning() -> None:
    with pytest.warns(RuntimeWarning, match="invalid value"):
        solution = solve(np.zeros((6, 6)), np.ones(6))
    assert not np.isfinite(solution).any()
