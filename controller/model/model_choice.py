"""Which model the controller uses: ``--model auto|nominal|identified|FILE``."""

from __future__ import annotations

from pathlib import Path

from contract.errors import ConfigError
from controller.model.dynamics_model import DynamicsModel

DEFAULT_MODEL_PATH = Path("identified_model.json")
"""Where ``hil identify`` writes the identified model and ``--model auto`` looks for it
(relative to the working directory)."""

MODEL_CHOICES = ("auto", "nominal", "identified")
"""``--model``: the identified model if its file exists (auto), the nominal CAD model,
the identified model (an error if there is none), or else the path of a model file."""


def model_path(choice: str) -> Path:
    """The model file ``choice`` refers to (not for "nominal")."""
    return DEFAULT_MODEL_PATH if choice in ("auto", "identified") else Path(choice)


def load_model(choice: str) -> DynamicsModel:
    """The controller's model for ``--model`` (see :data:`MODEL_CHOICES`)."""
    if choice == "nominal" or (choice == "auto" and not DEFAULT_MODEL_PATH.exists()):
        return DynamicsModel()
    path = model_path(choice)
    if not path.exists():
        raise ConfigError(
            f"model file {path} does not exist (run 'hil identify --out {path}', or use "
            f"--model nominal)"
        )
    from controller.model.identified_model import IdentifiedModel  # pinocchio's regressor

    return IdentifiedModel.from_file(path)
