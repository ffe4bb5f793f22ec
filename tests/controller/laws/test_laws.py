"""What every built-in law promises: the ControlLaw interface, presets, estimates, describe,
repeatability after reset, and the model's holding torque at rest."""

from __future__ import annotations

import json
import logging

import numpy as np
import pytest

from contract.arm import HOME_POSE_DEG
from controller.laws import LAWS, ComputedTorque, Dstc, Nsc, Ridc
from controller.laws.gains import IDC_PAPER, NSC_PAPER, NSC_STABLE
from controller.laws.law import ControlInput, ControlLaw, Reference
from controller.model.dynamics_model import DynamicsModel

HOME = np.radians(HOME_POSE_DEG)


@pytest.fixture(scope="module")
def model() -> DynamicsModel:
    return DynamicsModel()


def _inputs(cycles: int) -> list[ControlInput]:
    """A wobbly reference and measurements near it, the same every call."""
    rng = np.random.default_rng(7)
    inputs = []
    for k in range(cycles):
        t = k * 1e-3
        phase = 2 * np.pi * 0.5 * t * np.ones(6)
        reference = Reference(
            HOME + 0.1 * np.sin(phase), 0.1 * np.pi * np.cos(phase), -0.1 * np.pi**2 * np.sin(phase)
        )
        measured = reference.position_rad + rng.normal(0.0, 1e-4, 6)
        inputs.append(ControlInput(t, reference, measured))
    return inputs


def test_registry() -> None:
    assert {"idc": ComputedTorque, "ridc": Ridc, "dstc": Dstc, "nsc": Nsc} == LAWS
    for name, law_class in LAWS.items():
        law = law_class()
        assert isinstance(law, ControlLaw)
        assert law.name == name


@pytest.mark.parametrize("name", sorted(LAWS))
def test_outputs_repeat_after_reset(name: str, model: DynamicsModel) -> None:
    law = LAWS[name]()
    inputs = _inputs(300)
    runs = []
    for _ in range(2):
        law.reset(model, 1e-3, inputs[0].measured_position_rad)
        runs.append(np.array([law.compute(control_input) for control_input in inputs]))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert np.all(np.isfinite(runs[0]))


@pytest.mark.parametrize("name", sorted(LAWS))
def test_compute_before_reset_is_an_error(name: str) -> None:
    with pytest.raises(RuntimeError, match="before reset"):
        LAWS[name]().compute(_inputs(1)[0])


@pytest.mark.parametrize("name", sorted(LAWS))
def test_at_rest_on_the_reference_every_law_holds_the_arm(name: str, model: DynamicsModel) -> None:
    law = LAWS[name]()
    law.reset(model, 1e-3, HOME)
    zero = np.zeros(6)
    torque = law.compute(ControlInput(0.0, Reference(HOME, zero, zero), HOME))
    np.testing.assert_allclose(torque, model.gravity(HOME), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", sorted(LAWS))
def test_estimates_are_those_of_the_latest_compute(name: str, model: DynamicsModel) -> None:
    law = LAWS[name]()
    inputs = _inputs(20)
    law.reset(model, 1e-3, inputs[0].measured_position_rad)
    for control_input in inputs:
        law.compute(control_input)
    estimates = law.estimates()
    expected = {"velocity_rad_s"} if name == "idc" else {"velocity_rad_s", "disturbance_rad_s2"}
    assert set(estimates) == expected
    assert all(value.shape == (6,) for value in estimates.values())
    if name != "nsc":  # the baselines report the backward difference they used
        difference = (inputs[-1].measured_position_rad - inputs[-2].measured_position_rad) / 1e-3
        np.testing.assert_allclose(estimates["velocity_rad_s"], difference)


@pytest.mark.parametrize("name", sorted(LAWS))
def test_describe_is_json(name: str) -> None:
    description = json.loads(json.dumps(LAWS[name]().describe()))
    assert description["law"] == name
    assert description["preset"] in ("paper", "stable")
    assert description["requested_preset"] == "default"
    assert isinstance(description["gains"], dict)


def test_presets_are_recorded() -> None:
    assert ComputedTorque().preset == "paper"
    assert Ridc(preset="stable").preset == "paper"
    assert Nsc().preset == "stable" and Nsc().gains == NSC_STABLE
    assert Nsc(preset="paper").preset == "paper" and Nsc(preset="paper").gains == NSC_PAPER
    assert Nsc(gains=NSC_PAPER).preset == "custom"
    assert ComputedTorque(gains=IDC_PAPER).preset == "custom"
    check = Nsc(preset="paper").describe()["observer_check"]
    assert check["ok"] is False and check["hurwitz"] == [True, True, False, False, False, False]
    assert check["limit_cycle_below_count"] == [False] * 6 and check["passes"] == [False] * 6
    default = Nsc().describe()["observer_check"]
    assert default["ok"] is True and default["passes"] == [True] * 6


def test_nsc_warns_at_reset_when_its_gains_fail_the_check(
    model: DynamicsModel, caplog: pytest.LogCaptureFixture
) -> None:
    with caplog.at_level(logging.INFO, logger="controller.laws.nsc"):
        Nsc(preset="paper").reset(model, 1e-3, HOME)
        Nsc().reset(model, 1e-3, HOME)
    levels = [
        (record.levelno, "FAILS on joints 1, 2, 3, 4, 5, 6" in record.message)
        for record in caplog.records
    ]
    assert levels == [(logging.WARNING, True), (logging.INFO, False)]
    paper, default = (record.getMessage() for record in caplog.records)
    assert "J2 Hurwitz ok (400/300=1.33), limit cycle 1.9e-4 rad ≥ 1 count" in paper
    assert "J3 not Hurwitz" in paper and paper.endswith("(preset paper)")
    assert ": ok; " in default and default.endswith("(preset stable)")


def test_idc_is_computed_torque_with_the_backward_difference(model: DynamicsModel) -> None:
    # The formula of the module before the refactor, bit for bit (nominal model: no friction).
    law = ComputedTorque()
    inputs = _inputs(50)
    law.reset(model, 1e-3, inputs[0].measured_position_rad)
    previous = inputs[0].measured_position_rad
    kp, kd = np.asarray(IDC_PAPER.kp), np.asarray(IDC_PAPER.kd)
    for control_input in inputs:
        q, reference = control_input.measured_position_rad, control_input.reference
        velocity = (q - previous) / 1e-3
        previous = q
        acceleration = (
            reference.acceleration_rad_s2
            - kp * (q - reference.position_rad)
            - kd * (velocity - reference.velocity_rad_s)
        )
        expected = model.mass_matrix(q) @ acceleration + model.bias(q, velocity)
        assert law.compute(control_input).tobytes() == expected.tobytes()


def test_nsc_mass_at_reference_differs_only_through_m(model: DynamicsModel) -> None:
    inputs = _inputs(100)
    outputs = []
    for mass_at_reference in (False, True):
        law = Nsc(mass_at_reference=mass_at_reference)
        law.reset(model, 1e-3, inputs[0].measured_position_rad)
        outputs.append(np.array([law.compute(control_input) for control_input in inputs]))
    assert not np.array_equal(outputs[0], outputs[1])
    np.testing.assert_allclose(outputs[0], outputs[1], rtol=0.05, atol=0.5)
