"""The identified model: file round trip and checks, and dynamics equal to the truth's."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio
import pytest

from contract.arm import JOINTS, URDF_PATH
from contract.errors import ConfigError
from controller.model.base_parameters import BaseParameters, random_joint_states
from controller.model.dynamics_model import DynamicsModel
from controller.model.identified_model import (
    FORMAT,
    IdentifiedModel,
    IdentifiedParameters,
    load_identified,
    physically_consistent,
    save_identified,
)
from controller.model.regressor import stacked_regressor, standard_parameters
from hil.referee.identification_truth import true_pinocchio_model, true_standard_parameters
from plant.friction import friction_torque
from plant.truth import TrueRobot, build_true_robot


@pytest.fixture(scope="module")
def base() -> BaseParameters:
    return BaseParameters.from_random_samples(pinocchio.buildModelFromUrdf(str(URDF_PATH)))


@pytest.fixture(scope="module")
def truth() -> TrueRobot:
    return build_true_robot(0, payload_kg=0.0)


@pytest.fixture(scope="module")
def identified(base: BaseParameters, truth: TrueRobot) -> IdentifiedParameters:
    values = base.base_values(true_standard_parameters(truth))
    return IdentifiedParameters.from_base(base, values, metadata={"seed": 0, "source": "truth"})


@pytest.fixture(scope="module")
def model(identified: IdentifiedParameters) -> IdentifiedModel:
    return IdentifiedModel(identified)


def _symmetric(mass: np.ndarray) -> np.ndarray:
    return np.triu(mass) + np.triu(mass, 1).T


def _moving_states(count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random states with every |q̇_j| ≥ 0.5 rad/s, where tanh(q̇/0.02) = sign(q̇) to 1e-21."""
    position, velocity, acceleration = random_joint_states(count, seed)
    velocity = np.sign(velocity) * (0.5 + np.abs(velocity))
    return position, velocity, acceleration


def test_pinocchio_merges_the_payload_into_joint_6() -> None:
    robot = build_true_robot(0, payload_kg=1.0)
    merged = true_pinocchio_model(robot).inertias[6]
    link6 = next(link for link in robot.links if link.name == "link6")
    assert merged.mass == pytest.approx(link6.mass_kg + 1.0, rel=1e-12)


def test_is_a_dynamics_model_named_identified(model: IdentifiedModel) -> None:
    assert isinstance(model, DynamicsModel)
    assert model.name == "identified"
    q = random_joint_states(1, seed=4)[0][0]
    np.testing.assert_array_equal(model.flange_position(q), DynamicsModel().flange_position(q))


def test_reproduces_the_true_inverse_dynamics_and_friction(
    model: IdentifiedModel, truth: TrueRobot
) -> None:
    true_model = true_pinocchio_model(truth)
    data = true_model.createData()
    for q, v, a in zip(*_moving_states(30, seed=21), strict=True):
        expected = pinocchio.rnea(true_model, data, q, v, a) + friction_torque(
            v, truth.coulomb_nm, truth.viscous_nm_s_rad
        )
        torque = model.inverse_dynamics(q, v, a) + model.friction(v)
        assert np.linalg.norm(torque - expected) <= 1e-8 * np.linalg.norm(expected)
        gravity = pinocchio.computeGeneralizedGravity(true_model, data, q)
        assert np.linalg.norm(model.gravity(q) - gravity) <= 1e-8 * np.linalg.norm(gravity)
        bias = pinocchio.nonLinearEffects(true_model, data, q, v)
        assert np.linalg.norm(model.bias(q, v) - bias) <= 1e-8 * np.linalg.norm(bias)


def test_mass_matrix_is_the_true_one_with_armature(model: IdentifiedModel, truth) -> None:
    # M(q) is fixed by the base parameters because the regressor has the q̈ columns:
    # M(q) q̈ = W_b(q, 0, q̈) π_b − g(q), whatever standard set π_s is chosen.
    true_model = true_pinocchio_model(truth)
    data = true_model.createData()
    for q in random_joint_states(30, seed=22)[0]:
        expected = _symmetric(pinocchio.crba(true_model, data, q))
        mass = model.mass_matrix(q)
        assert np.linalg.norm(mass - expected) <= 1e-8 * np.linalg.norm(expected)
        assert np.linalg.eigvalsh(mass)[0] > 0.0


def test_mass_matrix_positive_definite_with_a_noisy_fit(base, truth) -> None:
    pinocchio_model = pinocchio.buildModelFromUrdf(str(URDF_PATH))
    states = random_joint_states(300, seed=23)
    stacked = stacked_regressor(pinocchio_model, *states)
    noise = np.random.default_rng(0).normal(0.0, 1.0, stacked.shape[0])  # 1 N·m RMS
    torque = stacked @ true_standard_parameters(truth) + noise
    estimate = np.linalg.lstsq(base.base_regressor(stacked), torque, rcond=None)[0]
    noisy = IdentifiedModel(IdentifiedParameters.from_base(base, estimate))
    for q in random_joint_states(100, seed=24)[0]:
        assert np.linalg.eigvalsh(noisy.mass_matrix(q))[0] > 0.0


def test_works_with_a_physically_inconsistent_body(model: IdentifiedModel) -> None:
    # J2.Iyy and J2.Ia share one base parameter; the correction splits the rotor's
    # difference between them and leaves link 2 with too small an Iyy to be a body.
    assert model.physically_consistent_bodies() == (True, False, True, True, True, True)
    negative = np.array([-1.0, 0.1, 0.0, 0.0, -1.0, 0.0, 0.1, 0.0, 0.0, 0.1])
    assert not physically_consistent(negative)
    inertia = pinocchio.Inertia.FromDynamicParameters(negative)
    np.testing.assert_allclose(inertia.toDynamicParameters(), negative, atol=1e-15)


def test_nominal_base_values_give_the_nominal_model(base: BaseParameters) -> None:
    nominal = DynamicsModel()
    cad = standard_parameters(
        nominal.model, [joint.rotor_inertia_kg_m2 for joint in JOINTS], *np.zeros((3, 6))
    )
    model = IdentifiedModel(IdentifiedParameters.from_base(base, base.base_values(cad)))
    np.testing.assert_array_equal(model.cad_parameters, cad)
    np.testing.assert_allclose(model.standard_parameters, cad, rtol=1e-12, atol=1e-14)
    for q, v, a in zip(*random_joint_states(5, seed=25), strict=True):
        np.testing.assert_allclose(model.mass_matrix(q), nominal.mass_matrix(q), atol=1e-12)
        np.testing.assert_allclose(model.bias(q, v), nominal.bias(q, v), atol=1e-10)
        np.testing.assert_allclose(
            model.inverse_dynamics(q, v, a), nominal.inverse_dynamics(q, v, a), atol=1e-10
        )
        np.testing.assert_array_equal(model.friction(v), np.zeros(6))


def test_friction_is_viscous_coulomb_and_offset(base: BaseParameters, model) -> None:
    values = np.array(model.parameters.values)
    offsets = np.array([1.0, -2.0, 0.5, 0.0, 0.25, -0.1])
    for joint, offset in enumerate(offsets):
        values[base.independent.index(14 * joint + 13)] = offset
    with_offset = IdentifiedModel(IdentifiedParameters.from_base(base, values))
    velocity = np.array([0.0, 0.3, -0.2, 0.0, 2.0, -1.0])
    smoothing = with_offset.coulomb_smoothing_rad_s
    expected = (
        with_offset.viscous_nm_s_rad * velocity
        + with_offset.coulomb_nm * np.tanh(velocity / smoothing)
        + offsets
    )
    np.testing.assert_allclose(with_offset.friction(velocity), expected, rtol=1e-12)
    assert with_offset.friction(np.zeros(6)).tolist() == pytest.approx(offsets.tolist())
    # Well above the smoothing band the Coulomb term is fc·sign(q̇), as identified.
    fast = np.array([1.0, -1.0, 2.0, -2.0, 1.5, -3.0])
    sign = with_offset.viscous_nm_s_rad * fast + with_offset.coulomb_nm * np.sign(fast) + offsets
    np.testing.assert_allclose(with_offset.friction(fast), sign, rtol=1e-7)


def test_the_coulomb_smoothing_must_be_positive(base: BaseParameters, model) -> None:
    with pytest.raises(ConfigError, match="smoothing"):
        IdentifiedModel(model.parameters, coulomb_smoothing_rad_s=0.0)


def test_save_load_round_trip(tmp_path: Path, identified: IdentifiedParameters) -> None:
    path = tmp_path / "identified.json"
    save_identified(path, identified)
    document = json.loads(path.read_text(encoding="utf-8"))
    assert document["format"] == FORMAT and document["version"] == 1
    assert document["nominal_urdf"]["file"] == "xb4.urdf"
    loaded = load_identified(path)
    assert loaded.base.independent == identified.base.independent
    assert loaded.base.names == identified.base.names
    np.testing.assert_array_equal(loaded.base.regrouping, identified.base.regrouping)
    np.testing.assert_array_equal(loaded.values, identified.values)
    assert loaded.metadata == {"seed": 0, "source": "truth"}
    assert loaded.nominal_urdf_sha256 == identified.nominal_urdf_sha256
    q = random_joint_states(1, seed=26)[0][0]
    np.testing.assert_array_equal(
        IdentifiedModel.from_file(path).mass_matrix(q), IdentifiedModel(identified).mass_matrix(q)
    )


def _corrupt(document: dict, change: str) -> dict | list | str:
    base = document["base_parameters"]
    if change == "format":
        document["format"] = "something else"
    elif change == "version":
        document["version"] = 2
    elif change == "missing values":
        del base["values"]
    elif change == "short values":
        base["values"] = base["values"][:-1]
    elif change == "NaN value":
        base["values"][3] = float("nan")
    elif change == "infinite regrouping":
        document["regrouping"][0][5] = float("inf")
    elif change == "regrouping shape":
        document["regrouping"] = [row[:83] for row in document["regrouping"]]
    elif change == "standard layout":
        document["standard_parameters"]["names"][7] = "J1.Izz"
    elif change == "names misordered":
        base["names"][0], base["names"][1] = base["names"][1], base["names"][0]
    elif change == "not identity":
        document["regrouping"][0][base["independent"][0]] = 2.0
    elif change == "text values":
        base["values"][0] = "0.5"
    elif change == "null value":
        document["regrouping"][2][0] = None
    elif change == "ragged regrouping":
        document["regrouping"][2] = document["regrouping"][2][:10]
    elif change == "not an object":
        return [document]
    return document


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ("format", "expected format 'xb4-hil identified model', got 'something else'"),
        ("version", "expected version 1, got 2"),
        ("missing values", "expected key 'base_parameters.values', missing"),
        ("short values", "base_parameters.values: expected shape (58,), got (57,)"),
        ("NaN value", "base_parameters.values: expected finite numbers, got nan at index [3]"),
        ("infinite regrouping", "regrouping: expected finite numbers, got inf"),
        ("regrouping shape", "regrouping: expected shape (58, 84), got (58, 83)"),
        ("standard layout", "standard_parameters.names: expected the 84"),
        ("names misordered", "expected a name leading with 'J1.Izz'"),
        ("not identity", "expected the identity in the independent columns"),
        ("text values", "base_parameters.values: expected numbers, got '0.5'"),
        ("null value", "regrouping: expected numbers, got None"),
        ("ragged regrouping", "regrouping: expected a regular array of shape (58, 84)"),
        ("not an object", "expected a JSON object, got list"),
    ],
)
def test_corrupted_files_are_rejected(
    tmp_path: Path, identified: IdentifiedParameters, change: str, message: str
) -> None:
    path = tmp_path / "identified.json"
    save_identified(path, identified)
    document = _corrupt(json.loads(path.read_text(encoding="utf-8")), change)
    # json.dumps writes NaN and Infinity as the bare words Python's json reads back.
    path.write_text(json.dumps(document), encoding="utf-8")
    with pytest.raises(ConfigError) as raised:
        load_identified(path)
    assert str(raised.value).startswith(str(path))
    assert message in str(raised.value)


def test_unreadable_files_are_rejected(tmp_path: Path) -> None:
    missing = tmp_path / "missing.json"
    with pytest.raises(ConfigError, match="cannot read"):
        load_identified(missing)
    broken = tmp_path / "broken.json"
    broken.write_text('{"format": ', encoding="utf-8")
    with pytest.raises(ConfigError, match="expected JSON"):
        load_identified(broken)


def test_non_finite_values_are_not_written(tmp_path: Path, identified) -> None:
    values = np.array(identified.values)
    values[0] = np.nan
    bad = IdentifiedParameters.from_base(identified.base, values)
    with pytest.raises(ConfigError, match="non-finite"):
        save_identified(tmp_path / "bad.json", bad)


def test_a_regrouping_for_other_kinematics_is_rejected(tmp_path: Path, truth) -> None:
    root = ET.fromstring(URDF_PATH.read_text())
    joint3 = next(joint for joint in root.iter("joint") if joint.get("name") == "joint3")
    joint3.find("origin").set("xyz", "0 0.0973 0.32")  # a longer upper arm
    other = BaseParameters.from_random_samples(
        pinocchio.buildModelFromXML(ET.tostring(root, encoding="unicode"))
    )
    values = other.base_values(true_standard_parameters(truth))
    with pytest.raises(ConfigError, match="does not fit the kinematics"):
        IdentifiedModel(IdentifiedParameters.from_base(other, values))
