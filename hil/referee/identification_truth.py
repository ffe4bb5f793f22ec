"""The true robot's standard parameters, for tests and reports of identification only.

The controller never reads the truth at run time; this module turns a
:class:`plant.truth.TrueRobot` into the 84-vector of :mod:`controller.model.regressor` so that
an identified model can be scored against what the plant simulates.

* Inertial terms: pinocchio's model of the true URDF text (``buildModelFromXML``). The
  payload link is a fixed child of the flange, itself a fixed child of link6, and
  pinocchio merges both into joint 6's body (checked in the tests: joint 6's mass is
  link6's plus the payload's);
* Ia: ``rotor_inertia_kg_m2`` (the plant adds it to the mass matrix diagonal);
* fv, fc: ``viscous_nm_s_rad``, ``coulomb_nm`` (the plant smooths Coulomb friction with
  tanh(q̇ / 0.02 rad/s), the model uses sign(q̇): equal away from rest);
* fo: 0 (the plant has no torque offset).
"""

from __future__ import annotations

import numpy as np
import pinocchio

from controller.model.regressor import standard_parameters
from plant.truth import TrueRobot


def true_pinocchio_model(true_robot: TrueRobot) -> pinocchio.Model:
    """Pinocchio model of the true robot's URDF, armature set to its rotor inertias."""
    model = pinocchio.buildModelFromXML(true_robot.urdf)
    model.armature = np.asarray(true_robot.rotor_inertia_kg_m2, dtype=float).copy()
    return model


def true_standard_parameters(true_robot: TrueRobot) -> np.ndarray:
    """The true robot's 84 standard parameters (layout of :mod:`controller.model.regressor`)."""
    return standard_parameters(
        true_pinocchio_model(true_robot),
        armature_kg_m2=true_robot.rotor_inertia_kg_m2,
        viscous_nm_s_rad=true_robot.viscous_nm_s_rad,
        coulomb_nm=true_robot.coulomb_nm,
        offset_nm=np.zeros(len(true_robot.coulomb_nm)),
    )
