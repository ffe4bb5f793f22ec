"""A profile checked as the processes will build it, before any of them starts: the
plant's layers and its springs against the sub-steps, and every drive's layers."""

from __future__ import annotations

import numpy as np

from contract.arm import HOME_POSE_DEG, JOINT_COUNT
from contract.errors import ConfigError
from contract.profile import Profile
from drive_emulator.layers import current_loop_for, encoder_for
from plant.layers import check_springs, plant_layers
from plant.truth import build_true_robot

PLANT_SUBSTEPS = 4
"""The plant process's sub-steps a cycle (its ``--substeps`` default)."""


def check_profile(
    profile: Profile,
    where: str,
    seed: int = 0,
    payload_kg: float = 0.0,
    cycle_s: float = 1e-3,
    warm_k: float | None = None,
) -> None:
    """Build every layer of ``profile`` (ConfigError with ``where`` in front when one
    refuses its values; a reducer whose mode the sub-steps cannot follow at the home pose
    with ``payload_kg`` and the true robot of ``seed`` is refused too)."""
    try:
        layers = plant_layers(profile, warm_k=warm_k)
        robot = build_true_robot(
            seed=seed,
            payload_kg=payload_kg,
            hard_stop_overtravel_rad=layers.hard_stop_overtravel_rad,
        )
        check_springs(layers, robot, np.radians(HOME_POSE_DEG), cycle_s / PLANT_SUBSTEPS)
        for slave in range(1, JOINT_COUNT + 1):
            current_loop_for(profile, slave)
        encoder_for(profile)
    except ConfigError as error:
        raise ConfigError(f"{where}: {error}") from None
