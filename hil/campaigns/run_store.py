"""Where a campaign keeps its runs: one directory per run identity, so nothing is run twice.

``OUT/runs/<run id>/`` holds ``config.json`` and, once the run has ended, ``outcome.json``
(``ok``, the result or the error, the wall time) and whatever the run wrote (a processes
rig's logs and figures; ``failure.log`` when it failed). A campaign started again runs
only the runs without a successful outcome. The outcome is written whole or not at all.
"""

from __future__ import annotations

import json
from pathlib import Path

from controller.experiments.run_record import write_json
from hil.campaigns.run_config import RunConfig

OUTCOME_FILE = "outcome.json"
"""A run's outcome, in its directory."""


def read_outcome(directory: Path) -> dict | None:
    """The outcome a run's directory holds (None: never run, or cut off mid-run)."""
    try:
        return json.loads((Path(directory) / OUTCOME_FILE).read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def write_outcome(directory: Path, outcome: dict) -> None:
    """Keep ``outcome`` in a run's directory, whole or not at all."""
    Path(directory).mkdir(parents=True, exist_ok=True)
    write_json(Path(directory) / OUTCOME_FILE, outcome)


class RunStore:
    """The runs of the campaigns written under one directory."""

    def __init__(self, directory: Path) -> None:
        self.root = Path(directory)
        """The campaign's output directory."""
        (self.root / "runs").mkdir(parents=True, exist_ok=True)

    def directory(self, run: RunConfig) -> Path:
        """The run's own directory."""
        return self.root / "runs" / run.run_id()

    def outcome(self, run: RunConfig) -> dict | None:
        """The run's outcome, if it has ended."""
        return read_outcome(self.directory(run))

    def result(self, run: RunConfig) -> dict | None:
        """The run's result (None: not run yet, or it failed)."""
        outcome = self.outcome(run)
        return outcome["result"] if outcome and outcome.get("ok") else None

    def done(self, run: RunConfig) -> bool:
        """Whether the run has a successful outcome."""
        return self.result(run) is not None

    def link(self, run: RunConfig, name: str) -> Path | None:
        """``OUT/name``, a link to the run's directory (a command's own name for it);
        None when a directory of that name is there already (an older command's run,
        left as it is)."""
        link = self.root / name
        if link.exists() and not link.is_symlink():
            return None
        link.unlink(missing_ok=True)
        link.symlink_to(Path("runs") / run.run_id(), target_is_directory=True)
        return link

    def record(self, run: RunConfig, outcome: dict) -> None:
        """Keep ``outcome`` and the run's configuration beside it."""
        directory = self.directory(run)
        write_outcome(directory, outcome)
        write_json(directory / "config.json", run.as_json())
