"""The drive's layers a profile turns on (:mod:`contract.profile`), built from its numbers.

An option given on the drive's command line overrides the profile's value (None: the
profile's)."""

from __future__ import annotations

from contract.profile import Profile
from drive_emulator.current_loop import CurrentLoopConfig
from drive_emulator.encoder import EncoderConfig


def current_loop_for(
    profile: Profile,
    slave: int,
    bandwidth_hz: float | None = None,
    ripple_fraction: float | None = None,
    torque_constant_error: float | None = None,
) -> CurrentLoopConfig:
    """Slave ``slave``'s current loop and motor under ``profile``."""
    return CurrentLoopConfig(
        bandwidth_hz=profile.current_loop_hz if bandwidth_hz is None else bandwidth_hz,
        torque_constant_error=(
            profile.torque_constant_error[slave - 1]
            if torque_constant_error is None
            else torque_constant_error
        ),
        ripple_fraction=(
            profile.torque_ripple_fraction if ripple_fraction is None else ripple_fraction
        ),
    )


def encoder_for(
    profile: Profile, noise_counts: float | None = None, latency_s: float | None = None
) -> EncoderConfig:
    """The encoders under ``profile``."""
    return EncoderConfig(
        noise_counts=profile.encoder_noise_counts if noise_counts is None else noise_counts,
        latency_s=profile.encoder_latency_s if latency_s is None else latency_s,
    )
