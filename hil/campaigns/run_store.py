"""Where a campaign keeps its runs: one directory per run identity, so nothing is run twice.

``OUT/runs/<run id>/`` holds ``config.json`` and, once the run has ended, ``outcome.json``
(``ok``, the result or the error, the wall time) and whatever the run wrote (a processes
rig's logs and figures; ``failure.log`` when it failed). A campaign started again runs
only the runs without a successful outcome. The outcome is written whole or not at all.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from hil.campaigns.run_config import RunConfig

OUTCOME_FILE = "outcome.json"
"""A run's outcome, in its directory."""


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
        """The run's outcome, if it has ended (None: never run, or cut off mid-run)."""
        path = self.directory(run) / OUTCOME_FILE
        try:
            return json.loads(path.read_text())
        except (FileNotFoundError, json.JSONDecodeError):
            return None

    def done(self, run: RunConfig) -> bool:
        """Whether the run has a successful outcome."""
        outcome = self.outcome(run)
        return bool(outcome and outcome.get("ok"))

    def record(self, run: RunConfig, outcome: dict) -> None:
        """Keep ``outcome`` (atomically: a reader never sees half of it)."""
        directory = self.directory(run)
        directory.mkdir(parents=True, exist_ok=True)
        (directory / "config.json").write_text(json.dumps(run.as_json(), indent=2) + "\n")
        partial = directory / (OUTCOME_FILE + ".partial")
        partial.write_text(json.dumps(outcome, indent=2, default=float) + "\n")
        os.replace(partial, directory / OUTCOME_FILE)
