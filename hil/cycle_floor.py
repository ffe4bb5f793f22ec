"""The floors of one bus cycle: what its unavoidable C calls and messages cost.

A cycle of the rig cannot cost less than the calls into the C libraries it is made of,
whatever the Python around them does. Two floors, measured on the machine at hand
(``hil bench`` prints them beside the cycle as it is):

* the *work floor*: one cycle's PyBullet and pinocchio calls in a bare loop, with the
  arguments the rig passes them and nothing around them: per plant sub-step Bullet's
  C calls that set the torques, step and read the joints (one compiled call,
  :meth:`plant.bullet_world.BulletWorld.torque_step_read`, as the plant makes it) and,
  on an arm with rotor inertia, pinocchio's ABA (the armature correction); per cycle the
  master's model calls for computed torque (``crba`` and ``nonLinearEffects``);
* the *messaging floor*: one zenoh put and one receive per message end, times the
  message ends of a cycle in each layout (:data:`MESSAGE_ENDS`), from the messaging
  micro-benchmark's CPU per round trip (:mod:`hil.message_bench`: a round trip is two
  messages, four ends).
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio

from contract.arm import HOME_POSE_DEG, JOINT_COUNT
from contract.profile_file import load_profile
from controller.model.dynamics_model import DynamicsModel
from plant.arm import ArmPlant
from plant.layers import plant_layers
from plant.truth import build_true_robot

MESSAGE_ENDS = {
    # frame → host, input batch → master, command batch → plant, state → host: 4 messages
    "drive_host": 8,
    # frame → 6 drives (7 ends), 6 TxPDOs → master (12), 6 commands → plant (12),
    # state → 6 drives (7)
    "processes": 38,
}
"""Message ends (one put or one receive each) of one lockstep cycle, by layout."""


def work_floor_us(
    profile: str = "ideal", cycles: int = 3000, substeps: int = 4, repeats: int = 3
) -> dict[str, float]:
    """The C calls of one cycle in a bare loop [µs per cycle], the median of ``repeats``:
    ``plant`` (PyBullet and the armature's ABA), ``master`` (the model of computed
    torque) and their ``total``."""
    chosen = load_profile(profile)
    layers = plant_layers(chosen)
    arm = ArmPlant(
        build_true_robot(hard_stop_overtravel_rad=layers.hard_stop_overtravel_rad),
        substeps=substeps,
        **layers.arm_options(),
    )
    try:
        home = np.radians(HOME_POSE_DEG)
        arm.reset(home)
        world, body = arm._world, arm._body
        joints, dofs = arm._joint_indices, arm._joint_dofs
        model, data = arm._model, arm._data
        with_armature = arm._with_armature
        # The brakes open, as in a run: the links move under the torques below.
        world.velocity_motors(body, arm._joints, [0.0] * JOINT_COUNT)
        gravity = pinocchio.computeGeneralizedGravity(model, data, home)
        positions, velocities = np.zeros(JOINT_COUNT), np.zeros(JOINT_COUNT)
        zero = np.zeros(JOINT_COUNT)
        master = DynamicsModel()

        def plant_loop() -> float:
            start = time.perf_counter_ns()
            for _ in range(cycles):
                for _ in range(substeps):
                    if with_armature:
                        pinocchio.aba(model, data, home, zero, gravity)
                    world.torque_step_read(body, dofs, gravity, joints, positions, velocities)
            return (time.perf_counter_ns() - start) / cycles / 1e3

        def master_loop() -> float:
            start = time.perf_counter_ns()
            for _ in range(cycles):
                pinocchio.crba(master.model, master.data, home)
                pinocchio.nonLinearEffects(master.model, master.data, home, zero)
            return (time.perf_counter_ns() - start) / cycles / 1e3

        plant = sorted(plant_loop() for _ in range(repeats))[repeats // 2]
        model_us = sorted(master_loop() for _ in range(repeats))[repeats // 2]
    finally:
        arm.close()
    return {
        "plant_us": round(plant, 1),
        "master_us": round(model_us, 1),
        "total_us": round(plant + model_us, 1),
    }


def messaging_floor_us(round_trip_cpu_us: float) -> dict[str, float]:
    """Per layout, the CPU one cycle's messages cost at least [µs]: its message ends
    times a quarter of a round trip's CPU (both sides' together)."""
    per_end = round_trip_cpu_us / 4
    return {layout: round(ends * per_end, 1) for layout, ends in MESSAGE_ENDS.items()}
