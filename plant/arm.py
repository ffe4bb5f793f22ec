"""The arm in PyBullet behind a small interface: reset, step one bus cycle, close.

The plant integrates one bus cycle [k·T, (k+1)·T) in ``substeps`` equal steps. Each
joint's new torque takes effect at its own offset inside the cycle (the drive's Sync0
instant); a sub-step that straddles the switch gets the time-weighted mean of the old
and new torque, so the impulse delivered over the cycle is exact whatever the offset.
Friction (:mod:`plant.friction`) is applied explicitly each sub-step. A joint whose
brake is engaged is held by a PyBullet motor capped at the brake's holding torque,
which is implicit and so stable: it stops a moving joint as a real brake would, then holds
it where it stopped (see :meth:`ArmPlant._set_brakes`).

PyBullet has no rotor inertia (armature). The plant adds it exactly: each sub-step it
solves (M(q) + diag(Ia)) q̈ = τ − τ_f − h(q, q̇) with pinocchio's ABA on the true robot's
URDF (the two engines agree on it to machine precision, see the tests) and hands
PyBullet τ − τ_f − Ia·q̈, the torque under which PyBullet's rigid arm accelerates as
the arm with rotors would. Braked joints skip the correction: the brake holds them.

External joint torques (a push, :meth:`ArmPlant.step`'s ``external_torques_nm``) act
like the motors' from the cycle's start: through the armature correction, against a
closed brake up to its holding torque, but not in the applied motor torques reported.

A payload change at run time (:meth:`ArmPlant.set_payload`) changes mass, inertia and
centre of mass alike. PyBullet's ``changeDynamics`` can set a link's mass and principal
inertia but not its centre of mass, so the arm is reloaded from the new URDF in the
same joint state (positions, velocities, brakes and their hold points), and
pinocchio's model, which the armature correction uses, is rebuilt from it too.

The non-ideal layers (:mod:`contract.profile`; all off by default, when a step runs the
ideal arithmetic, and so the ideal bits, exactly as before) sit around that core: the
brakes' delays (:mod:`plant.spring_brake`) on the commands; friction's Stribeck bump, ripple and
thermal drift (:mod:`plant.friction`); and flexible joints
(:mod:`plant.joint_flexibility`), whose motor side is integrated here beside PyBullet's
links: a flexible joint's link gets the spring's torque instead of the motor's, its
rotor inertia, friction and brake act on the motor, and what the encoders see
(:attr:`CycleResult.motor_positions_rad`) is the motor, not the link.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio
import pybullet

from contract.arm import JOINT_COUNT, JOINT_NAMES, JOINTS
from contract.errors import ConfigError
from plant.bullet_world import BulletWorld
from plant.command import JointCommand
from plant.friction import (
    DEFAULT_SMOOTHING_RAD_S,
    FrictionLayers,
    drift_factors,
    warmed,
)
from plant.joint_flexibility import FlexibleJoints, JointFlexibility
from plant.layered_substep import LayeredSubstep, ramped_torques
from plant.spring_brake import BrakeTiming, SpringBrakes
from plant.truth import PAYLOAD_LINK, TrueRobot, with_payload

GRAVITY_M_S2 = 9.81
"""Standard gravity, along −z of the base frame [m/s²]."""

BRAKE_SLIP_RAD_S = 0.01
"""Above this joint speed a closed brake slips (decelerates); below it, it sticks."""


@dataclass(frozen=True)
class CycleResult:
    """The plant at the end of a cycle."""

    positions_rad: np.ndarray
    """True joint positions [rad]."""
    velocities_rad_s: np.ndarray
    """True joint velocities [rad/s]."""
    applied_torques_nm: np.ndarray
    """Motor torque applied over the cycle, time-averaged [N·m]."""
    motor_positions_rad: np.ndarray
    """Motor angles divided by the gear ratios, what the encoders see [rad at the joint]:
    the link's for a rigid joint, the link's plus the reducer's twist for a flexible one."""
    motor_velocities_rad_s: np.ndarray
    """Motor speeds divided by the gear ratios [rad/s at the joint]."""


class ArmPlant:
    """PyBullet simulation of the true robot, one bus cycle per :meth:`step`."""

    def __init__(
        self,
        robot: TrueRobot,
        cycle_s: float = 1e-3,
        substeps: int = 4,
        brake_torque_nm: Sequence[float] | None = None,
        friction_smoothing_rad_s: float = DEFAULT_SMOOTHING_RAD_S,
        brake_timing: BrakeTiming | None = None,
        flexibility: JointFlexibility | None = None,
        friction_layers: FrictionLayers | None = None,
    ) -> None:
        if not 1e-4 <= cycle_s <= 0.1:
            raise ConfigError(f"cycle must be in [0.1, 100] ms, got {cycle_s * 1e3} ms")
        if not isinstance(substeps, int) or not 1 <= substeps <= 100:
            raise ConfigError(f"substeps must be a whole number in [1, 100], got {substeps}")
        if not friction_smoothing_rad_s > 0:
            raise ConfigError(f"friction smoothing must be > 0, got {friction_smoothing_rad_s}")
        self.robot = robot
        self.cycle_s = cycle_s
        self.substeps = substeps
        self.substep_s = cycle_s / substeps
        self.friction_smoothing_rad_s = friction_smoothing_rad_s
        self.brake_torque_nm = np.asarray(
            brake_torque_nm if brake_torque_nm is not None else [j.max_torque_nm for j in JOINTS],
            dtype=float,
        )
        self._world: BulletWorld | None = BulletWorld()
        self._world.set_gravity(0.0, 0.0, -GRAVITY_M_S2)
        self._world.set_time_step(self.substep_s, sub_steps=0)
        self._positions = np.zeros(JOINT_COUNT)
        self._velocities = np.zeros(JOINT_COUNT)
        self._load_body(robot.urdf)
        self._torques = np.zeros(JOINT_COUNT)
        self._brakes = np.ones(JOINT_COUNT, dtype=bool)
        self._brakes_commanded = True
        """Whether a brake was commanded closed in the last cycle (``_brakes.any()``)."""
        self._no_brakes = np.zeros((substeps, JOINT_COUNT), dtype=bool)
        """No brake in any sub-step (read only)."""
        self._no_joint_brakes = np.zeros(JOINT_COUNT, dtype=bool)
        """No brake commanded (read only)."""
        self._no_substep_braked = [False] * substeps
        self._brakes_closed = np.zeros(JOINT_COUNT, dtype=bool)
        self._any_closed = False
        self._hold = np.zeros(JOINT_COUNT)
        self._friction_loss_j = np.zeros(JOINT_COUNT)
        self._gear_ratios = np.array([j.gear_ratio for j in JOINTS])
        self._take_layers(flexibility, friction_layers, brake_timing)
        self._substep_ends = np.arange(1, substeps + 1) * self.substep_s
        """End of each sub-step in the cycle [s]."""
        self._ramped = np.zeros((substeps, JOINT_COUNT))
        """Each sub-step's mean torque of each joint [N·m] (this cycle's, rewritten each
        cycle)."""
        self._shares = np.zeros((substeps, JOINT_COUNT))
        """Each sub-step's part after each joint's switch instant (this cycle's)."""
        self._state_fresh = False
        """Whether :attr:`_positions` and :attr:`_velocities` are the joint state as
        PyBullet last gave it and nothing has moved the arm since (the end of a cycle is
        the start of the next: one query saved per cycle)."""
        self._build_model(robot.urdf)
        self.reset(np.zeros(JOINT_COUNT))
        # Load the compiled ramp now, not in the first cycle (it writes only its outputs).
        ramped_torques(
            self._torques,
            self._torques,
            self._torques,
            self._substep_ends,
            self.substep_s,
            self._shares,
            self._ramped,
            np.empty(JOINT_COUNT),
        )

    def _take_layers(
        self,
        flexibility: JointFlexibility | None,
        friction_layers: FrictionLayers | None,
        brake_timing: BrakeTiming | None,
    ) -> None:
        """Set up the non-ideal layers (each None: off) for :attr:`robot`."""
        self.spring_brakes = SpringBrakes(brake_timing or BrakeTiming(), self.cycle_s, JOINT_COUNT)
        """The brakes' own delays between a drive's command and the joint
        (:mod:`plant.spring_brake`; none by default)."""
        self.flexibility = flexibility or JointFlexibility()
        """The reducers' twist and lost motion (:mod:`plant.joint_flexibility`; rigid by
        default)."""
        self.friction_layers = friction_layers or FrictionLayers()
        """Stribeck, ripple and thermal drift of friction (:mod:`plant.friction`; off by
        default)."""
        self._flexible: FlexibleJoints | None = None
        if not self.flexibility.ideal:
            self._flexible = FlexibleJoints(self.flexibility, self.robot.rotor_inertia_kg_m2)
        # The ideal arm too: without layers the compiled sub-step is the ideal arm's
        # friction, fc·tanh(q̇/v_ε) + fv·q̇ off the motor torque, in the same operations.
        self._layered_substep = LayeredSubstep(
            self._flexible,
            self.friction_layers,
            self.brake_torque_nm,
            self._gear_ratios,
            self.substep_s,
            self.friction_smoothing_rad_s,
        )
        self.temperature_rise_k = np.full(JOINT_COUNT, self.friction_layers.initial_rise_k)
        """Each joint's temperature above ambient [K] (moves only with thermal drift on)."""
        # A flexible joint's rotor is on the motor side of its spring, not the link's.
        rotors = np.asarray(self.robot.rotor_inertia_kg_m2, dtype=float)
        self._armature = (
            rotors if self._flexible is None else np.where(self._flexible.mask, 0.0, rotors)
        )
        self._with_armature = bool(self._armature.any())
        self._free_link_friction = (
            np.zeros(JOINT_COUNT) if self._flexible is None else self._flexible.output_friction
        )
        """What holds a free link in PyBullet [N·m]: a flexible joint's output bearing."""

    def set_layers(
        self,
        robot: TrueRobot,
        flexibility: JointFlexibility | None,
        friction_layers: FrictionLayers | None,
        brake_timing: BrakeTiming | None,
    ) -> None:
        """Another set of layers (a profile switched between runs), on ``robot`` (the same
        arm, its hard stops where the new layers have them): the arm is reset where it
        stands, at rest, its brakes closed, its joints cold."""
        positions, _ = self.joint_state()
        self._reload(robot)
        self._take_layers(flexibility, friction_layers, brake_timing)
        self._build_model(robot.urdf)
        self.reset(positions)

    def _reload(self, robot: TrueRobot) -> None:
        """Load ``robot`` in place of the arm, in the same joint state."""
        positions, velocities = self.joint_state()
        self._world.remove_body(self._body)
        self._load_body(robot.urdf)
        for joint, q, v in zip(self._joints, positions, velocities, strict=True):
            self._world.reset_joint(self._body, joint, q, v)
        self._state_fresh = False
        # A fresh body has PyBullet's default velocity motors on every joint.
        self._command_brake_motors(self._brakes_closed)
        self.robot = robot

    def _load_body(self, urdf: str) -> None:
        """Load the arm into PyBullet from URDF text, undamped."""
        handle, path = tempfile.mkstemp(suffix=".urdf", prefix="xb4-true-")
        try:
            with os.fdopen(handle, "w") as file:
                file.write(urdf)
            self._body = self._world.load_urdf(
                path, fixed_base=True, flags=pybullet.URDF_USE_INERTIA_FROM_FILE
            )
        finally:
            os.unlink(path)
        names = {}
        for index, (joint_name, link_name) in enumerate(self._world.joint_names(self._body)):
            names[joint_name] = index
            names[link_name] = index  # child link name → its index
            # PyBullet damps every link by default; the true robot's losses are its friction.
            self._world.remove_damping(self._body, index)
        self._joints = [names[name] for name in JOINT_NAMES]
        self._joint_indices = np.array(self._joints, dtype=np.int32)
        self._joint_dofs = self._world.velocity_dofs(self._body, self._joints)
        self._payload_link = names[PAYLOAD_LINK]

    def _build_model(self, urdf: str) -> None:
        """Pinocchio's model of the arm with rotors, for the armature correction."""
        self._model = pinocchio.buildModelFromXML(urdf)
        self._model.armature = self._armature.copy()  # ABA then solves (M + diag(Ia)) q̈ = τ − h
        self._data = self._model.createData()

    # ------------------------------------------------------------------ interface

    def reset(self, positions_rad: Sequence[float], velocities_rad_s=None) -> None:
        """Put the arm at rest (or at ``velocities_rad_s``), brakes closed, no torque."""
        positions = np.asarray(positions_rad, dtype=float)
        velocities = (
            np.zeros(JOINT_COUNT) if velocities_rad_s is None else np.asarray(velocities_rad_s)
        )
        if positions.shape != (JOINT_COUNT,) or velocities.shape != (JOINT_COUNT,):
            raise ConfigError(f"reset needs {JOINT_COUNT} positions and velocities")
        for joint, spec, q, v in zip(self._joints, JOINTS, positions, velocities, strict=True):
            if not spec.position_min_rad <= q <= spec.position_max_rad:
                raise ConfigError(
                    f"{spec.name}: start position {q:.4f} rad outside "
                    f"[{spec.position_min_rad:.4f}, {spec.position_max_rad:.4f}]"
                )
            self._world.reset_joint(self._body, joint, q, v)
        self._state_fresh = False
        self._torques[:] = 0.0
        self._brakes = np.ones(JOINT_COUNT, dtype=bool)
        self._brakes_commanded = True
        self.spring_brakes.reset()
        self._brakes_closed[:] = False  # close them all afresh at the new pose
        self._any_closed = False
        self._set_brakes(self._link_brakes(self._brakes), positions, velocities)
        self.temperature_rise_k[:] = self.friction_layers.initial_rise_k
        self._warm_friction()
        if self._flexible is not None:
            self._reset_flexible(positions, velocities)

    def _reset_flexible(self, positions: np.ndarray, velocities: np.ndarray) -> None:
        """Wind the springs up to hold the arm's weight at ``positions``, and check that
        the sub-step follows every spring's mode there."""
        # PyBullet's default velocity motors would hold the links the brakes leave free.
        self._command_brake_motors(self._brakes_closed)
        gravity = pinocchio.computeGeneralizedGravity(self._model, self._data, positions)
        self._flexible.reset(positions, velocities, gravity)
        mass = pinocchio.crba(self._model, self._data, positions)
        mass = np.triu(mass) + np.triu(mass, 1).T
        link_inertia = 1.0 / np.diag(np.linalg.inv(mass))
        self._flexible.check_integrable(link_inertia, self.substep_s)

    def _link_brakes(self, brakes: np.ndarray) -> np.ndarray:
        """The brakes PyBullet applies to the links: a flexible joint's brake holds its
        motor (:class:`~plant.joint_flexibility.FlexibleJoints`), not the link."""
        return brakes if self._flexible is None else brakes & ~self._flexible.mask

    def step(
        self,
        commands: Sequence[JointCommand],
        external_torques_nm: Sequence[float] | None = None,
    ) -> CycleResult:
        """Integrate one bus cycle under ``commands`` (one per joint).

        ``external_torques_nm`` [N·m], one per joint, act over the whole cycle on top of
        the motors' (a push); they are not part of the applied torques returned.
        """
        if len(commands) != JOINT_COUNT:
            raise ConfigError(f"step needs {JOINT_COUNT} commands, got {len(commands)}")
        if not self.spring_brakes.timing.ideal:
            commands = self.spring_brakes.apply(commands)
        external = None
        if external_torques_nm is not None:
            # Contiguous, as the compiled sub-step was compiled for (another layout would
            # compile it again, for half a second, in the middle of a run).
            external = np.ascontiguousarray(external_torques_nm, dtype=float)
            if external.shape != (JOINT_COUNT,) or not np.all(np.isfinite(external)):
                raise ConfigError(
                    f"step needs {JOINT_COUNT} finite external torques, got {external_torques_nm}"
                )
            if not external.any():
                external = None
        new_torques = np.array([c.torque_nm for c in commands])
        braking = [c.brake_engaged for c in commands]
        cycle_s = self.cycle_s
        offsets = np.array([min(max(c.offset_s, 0.0), cycle_s) for c in commands])
        # Per sub-step (rows) and joint (columns): the mean torque, the switch inside
        # the cycle weighted by time; and the cycle's mean (one compiled call).
        ramped, applied = self._ramped, np.empty(JOINT_COUNT)
        ramped_torques(
            self._torques,
            new_torques,
            offsets,
            self._substep_ends,
            self.substep_s,
            self._shares,
            ramped,
            applied,
        )
        if self._brakes_commanded or any(braking):
            # The brake state of each sub-step: the new one from its middle on.
            new_brakes = np.array(braking)
            motor_brakes = np.where(self._shares >= 0.5, new_brakes, self._brakes)
            torques = np.where(motor_brakes, 0.0, ramped)
            brakes = self._link_brakes(motor_brakes)
            # Which sub-steps have a brake closed, all brakes closed: once, not per
            # sub-step (a numpy reduction of six values costs more than the arithmetic).
            some_braked = brakes.any(axis=1).tolist()
            all_braked = brakes.all(axis=1).tolist()
            applied = np.add.reduce(torques, axis=0) / self.substeps
        else:  # no brake before or now, the common case of a running arm
            new_brakes, motor_brakes = self._no_joint_brakes, self._no_brakes
            brakes = motor_brakes
            torques = ramped
            some_braked = all_braked = self._no_substep_braked
        world, body = self._world, self._body
        joints, dofs = self._joint_indices, self._joint_dofs
        positions, velocities = self._joint_state_now()
        for row in range(self.substeps):
            brake = brakes[row]
            self._set_brakes(brake, positions, velocities, some_braked[row])
            # A closed brake holds against a push too (up to its torque): only the motor
            # torque is zeroed under a brake.
            net = self._layered_substep(
                positions,
                velocities,
                torques[row],
                external,
                motor_brakes[row],
                self._friction_loss_j,
            )
            accelerations = None
            if self._with_armature and not all_braked[row]:
                accelerations = (
                    self._free_accelerations(positions, velocities, net, brake)
                    if some_braked[row]
                    else pinocchio.aba(self._model, self._data, positions, velocities, net)
                )
            # net − Ia·q̈ (the rotors), one step and the new joint state: one compiled
            # call, the new state in the plant's own arrays.
            world.torque_step_read(
                body, dofs, net, joints, positions, velocities, self._armature, accelerations
            )
        self._torques = new_torques
        self._brakes = new_brakes
        self._brakes_commanded = any(braking)
        positions, velocities = self._joint_state_now()
        if self.friction_layers.thermal:
            loss_w = self._friction_loss_j / self.cycle_s
            self.temperature_rise_k = warmed(
                self.temperature_rise_k, loss_w, self.cycle_s, self.friction_layers
            )
            self._friction_loss_j[:] = 0.0
            self._warm_friction()
        motor_positions, motor_velocities = self.encoder_state()
        return CycleResult(
            positions.copy(), velocities.copy(), applied, motor_positions, motor_velocities
        )

    def _warm_friction(self) -> None:
        """Friction coefficients at the joints' present temperatures (once a cycle: the
        temperature moves in minutes)."""
        self._coulomb_now, self._viscous_now = self.robot.coulomb_nm, self.robot.viscous_nm_s_rad
        if self._flexible is not None and self._flexible.output_friction.any():
            # The output bearing's share acts on the link (PyBullet's motors), not here.
            self._coulomb_now = np.maximum(0.0, self._coulomb_now - self._flexible.output_friction)
        if self.friction_layers.thermal or self.friction_layers.initial_rise_k:
            coulomb, viscous = drift_factors(self.friction_layers, self.temperature_rise_k)
            self._coulomb_now = self._coulomb_now * coulomb
            self._viscous_now = self._viscous_now * viscous
        self._layered_substep.set_friction(self._coulomb_now, self._viscous_now)

    def encoder_state(self) -> tuple[np.ndarray, np.ndarray]:
        """What the encoders see now: motor angles [rad] and speeds [rad/s], both divided
        by the gear ratios (the joint state itself on rigid joints)."""
        positions, velocities = self._joint_state_now()
        if self._flexible is None:
            return positions.copy(), velocities.copy()
        self._flexible.follow_rigid(positions, velocities)
        return self._flexible.positions.copy(), self._flexible.velocities.copy()

    def _joint_state_now(self) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`joint_state`, from the last query if the arm has not moved since (the
        arrays are the plant's own, overwritten by the next sub-step: read them, do not
        change them)."""
        if not self._state_fresh:
            self._world.read_joints(
                self._body, self._joint_indices, self._positions, self._velocities
            )
            self._state_fresh = True
        return self._positions, self._velocities

    def _free_accelerations(self, positions, velocities, net, brake) -> np.ndarray:
        """q̈ of the arm with rotors when the braked joints are held (q̈ = 0 there)."""
        if not brake.any():
            return pinocchio.aba(self._model, self._data, positions, velocities, net)
        free = ~brake
        mass = pinocchio.crba(self._model, self._data, positions)  # armature included
        mass = np.triu(mass) + np.triu(mass, 1).T
        bias = pinocchio.nonLinearEffects(self._model, self._data, positions, velocities)
        accelerations = np.zeros(JOINT_COUNT)
        accelerations[free] = np.linalg.solve(mass[np.ix_(free, free)], (net - bias)[free])
        return accelerations

    def _set_brakes(
        self, brakes: np.ndarray, positions, velocities, any_brake: bool | None = None
    ) -> None:
        """Close or open the brakes where they change; a slipping brake follows the joint.

        A closed brake sticks: PyBullet's position motor holds the joint where it
        stopped, with at most the brake's torque. While the joint still moves faster
        than :data:`BRAKE_SLIP_RAD_S` the brake slips: its hold point follows the joint,
        so it only decelerates it, as friction does. (A velocity motor alone let a
        braked arm creep under gravity by about 0.7 mrad/s.)
        """
        if any_brake is False and not self._any_closed:
            return  # nothing closed, nothing closing: the common case of a running arm
        engaging = brakes & ~self._brakes_closed
        slipping = brakes & (np.abs(velocities) > BRAKE_SLIP_RAD_S)
        if not (engaging.any() or slipping.any() or (self._brakes_closed & ~brakes).any()):
            return
        update = engaging | slipping
        self._hold[update] = positions[update]
        self._brakes_closed = brakes.copy()
        self._any_closed = bool(brakes.any())
        self._command_brake_motors(brakes)

    def _command_brake_motors(self, brakes: np.ndarray) -> None:
        """Closed brakes: position motors at their hold points; open: no motor at all."""
        joints = np.asarray(self._joints)
        if brakes.any():
            self._world.position_motors(
                self._body,
                joints[brakes].tolist(),
                self._hold[brakes].tolist(),
                self.brake_torque_nm[brakes].tolist(),
            )
        if (~brakes).any():
            self._world.velocity_motors(
                self._body, joints[~brakes].tolist(), self._free_link_friction[~brakes].tolist()
            )

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """True joint positions [rad] and velocities [rad/s]."""
        positions, velocities = np.zeros(JOINT_COUNT), np.zeros(JOINT_COUNT)
        self._world.read_joints(self._body, self._joint_indices, positions, velocities)
        return positions, velocities

    def set_payload(self, mass_kg: float, offset_m: Sequence[float]) -> None:
        """Change the payload at run time: mass [kg], centre of mass in the flange frame [m].

        The arm goes on from the state it is in; :attr:`robot` becomes the robot with
        that payload (see the module docstring for how).
        """
        robot = with_payload(self.robot, mass_kg, offset_m)  # checks the bounds
        self._reload(robot)
        self._build_model(robot.urdf)

    def set_payload_mass(self, mass_kg: float) -> None:
        """Change the payload's mass at run time [kg] (its offset stays)."""
        self.set_payload(mass_kg, self.robot.payload_offset_m)

    def close(self) -> None:
        """Release the PyBullet world (idempotent)."""
        if self._world is not None:
            self._world.close()
            self._world = None

    def __enter__(self) -> ArmPlant:
        return self

    def __exit__(self, *_exc) -> None:
        self.close()
