"""The profiles (contract/profile.py): names, the ideal one all off, the realistic one
within every layer's own bounds."""

from __future__ import annotations

import dataclasses

import pytest

from contract.errors import ConfigError
from contract.profile import ARC_MINUTE_RAD, IDEAL, PROFILE_NAMES, REALISTIC, Profile, profile_named
from drive_emulator.layers import current_loop_for, encoder_for
from plant.layers import plant_layers


def test_profiles_are_found_by_name_and_a_wrong_name_is_refused_with_the_names() -> None:
    assert [profile_named(name).name for name in PROFILE_NAMES] == ["ideal", "realistic"]
    with pytest.raises(ConfigError, match=r"expected one of \['ideal', 'realistic'\], got 'x'"):
        profile_named("x")
    with pytest.raises(ConfigError, match="needs 6 values"):
        Profile(name="ideal", lost_motion_rad=(0.0,))


def test_the_ideal_profile_turns_every_layer_off() -> None:
    layers = plant_layers(IDEAL)
    assert layers.flexibility.ideal and layers.friction_layers.ideal
    assert layers.brake_timing.ideal and layers.hard_stop_overtravel_rad == 0.0
    for slave in range(1, 7):
        assert current_loop_for(IDEAL, slave).ideal
    assert encoder_for(IDEAL).noise_counts == encoder_for(IDEAL).latency_s == 0.0


def test_the_realistic_profile_turns_every_layer_on_within_its_bounds() -> None:
    layers = plant_layers(REALISTIC)  # each layer checks its own values
    flexibility = layers.flexibility
    # Strain-wave gears on J1–J5: stiffening, with hysteresis and no backlash; J6 one
    # stiffness (its catalogue curve rings beyond what the sub-steps follow).
    assert flexibility.flexible.all()
    assert flexibility.stiffness_k2_nm_rad[5] == flexibility.hysteresis_loss_rad[5] == 0.0
    for joint in range(5):
        assert 0 < flexibility.stiffness_nm_rad[joint] < flexibility.stiffness_k2_nm_rad[joint]
        assert flexibility.stiffness_k2_nm_rad[joint] < flexibility.stiffness_k3_nm_rad[joint]
        assert 0 < flexibility.torque_t1_nm[joint] < flexibility.torque_t2_nm[joint]
        assert 0 < flexibility.hysteresis_loss_rad[joint] <= ARC_MINUTE_RAD
    assert not any(flexibility.lost_motion_rad)
    assert not layers.friction_layers.ideal and layers.friction_layers.thermal
    assert 0.010 <= layers.brake_timing.engage_delay_s <= 0.050
    assert layers.hard_stop_overtravel_rad > 0
    for slave in range(1, 7):
        loop = current_loop_for(REALISTIC, slave)
        assert 1000 <= loop.bandwidth_hz <= 4000 and loop.ripple_fraction > 0
        assert abs(loop.torque_constant_error) <= 0.05
    assert 1 <= encoder_for(REALISTIC).noise_counts <= 2


def test_a_single_layers_option_overrides_the_profile() -> None:
    layers = plant_layers(REALISTIC, brake_engage_s=0.0, warm_k=12.0)
    assert layers.brake_timing.engage_delay_s == 0.0
    assert layers.brake_timing.release_delay_s == REALISTIC.brake_release_s
    assert layers.friction_layers.initial_rise_k == 12.0
    assert current_loop_for(REALISTIC, 1, bandwidth_hz=3000.0).bandwidth_hz == 3000.0
    assert encoder_for(REALISTIC, latency_s=0.0).latency_s == 0.0
    assert dataclasses.replace(REALISTIC).name == "realistic"


def test_overrides_replace_values_by_name_and_refuse_what_is_not_a_value() -> None:
    from contract.profile import with_overrides

    changed = with_overrides(REALISTIC, {"brake_engage_s": 0.02, "lost_motion_rad": [0] * 6})
    assert changed.brake_engage_s == 0.02 and changed.lost_motion_rad == (0,) * 6
    assert changed.joint_stiffness_nm_rad == REALISTIC.joint_stiffness_nm_rad
    assert with_overrides(REALISTIC, {"current_loop_hz": None}).current_loop_hz is None
    for bad, message in (
        ({"brake": 0.1}, "unknown key 'brake'"),
        ({"lost_motion_rad": [0.0]}, "6 values, one per joint"),
        ({"stribeck_ratio": "high"}, "expected numbers"),
        ({"stribeck_ratio": None}, "expected numbers"),
        ({"name": "ideal"}, "unknown key 'name'"),
        ([1, 2], "expected a table"),
    ):
        with pytest.raises(ConfigError, match=message):
            with_overrides(REALISTIC, bad)
