"""Run one campaign run where it is called (a Dask worker, or this process).

:func:`execute_run` takes a run's configuration as plain JSON and returns its outcome
dict, never raising: a failed run is a row of the campaign, with its error and its logs
kept. A successful outcome is also written where the run ran, so that Dask running the
task again (its worker died after the run ended, before the result got back) finds it
instead of running the run twice: exactly once on a campaign directory every worker
sees (this machine, or a shared filesystem), at least once otherwise.

The in-process rig calls the same master, drive and plant code as the processes
(:mod:`hil.local_rig`); the processes rigs are a ``hil run`` in a subprocess on its own
free ports and prefix, so that runs on one machine never meet.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import traceback
import uuid
from pathlib import Path

from hil.campaigns.run_config import RunConfig, frozen_pairs, plain_table
from hil.campaigns.run_store import read_outcome, write_outcome

ATTEMPTS_FILE = "attempts.log"
"""A line per start and per end of the run, in its directory: a run a dead worker took
down shows a start without an end, then the start and end of its second attempt."""

GAIN_FILE = "gains.toml"
"""A run with gains of its own (not a preset) has them written here, in its directory."""

PROCESSES_TIMEOUT_S = 3600.0
"""Longest a processes run may take before it is killed and counted as failed [s]."""


def execute_run(config_json: dict, directory: str, run_files: bool = False) -> dict:
    """Run ``config_json`` (:meth:`RunConfig.as_json`); its files go to ``directory``
    (with ``run_files``, an in-process run's trace and figures too, as ``hil run``
    writes them; a processes run always has them).

    Returns ``{"ok": True, "result": …, "wall_s": …}`` or ``{"ok": False, "error": …,
    "wall_s": …}``.
    """
    started = time.monotonic()
    attempts = Path(directory) / ATTEMPTS_FILE
    try:
        config = config_from_json(config_json)
        Path(directory).mkdir(parents=True, exist_ok=True)
        # A worker that died after the run ended but before Dask heard of it has its task
        # run again: the outcome it left is the run's, not a reason to run it twice.
        earlier = read_outcome(Path(directory))
        if earlier is not None and earlier.get("ok"):
            with attempts.open("a") as log:
                log.write(f"reused in process {os.getpid()}\n")
            return earlier
        with attempts.open("a") as log:
            log.write(f"started in process {os.getpid()}\n")
        gains = _gains_argument(config, Path(directory))
        if config.rig == "inprocess":
            result = _inprocess(config, gains, Path(directory) if run_files else None)
        else:
            result = _processes(config, gains, Path(directory))
        outcome = {"ok": True, "result": result, "wall_s": time.monotonic() - started}
        write_outcome(Path(directory), outcome)
        with attempts.open("a") as log:
            log.write(f"finished in process {os.getpid()}\n")
        return outcome
    except Exception as error:  # a failed run is a finding, not a crash
        text = f"{type(error).__name__}: {error}"
        (Path(directory) / "failure.log").write_text(traceback.format_exc())
        return {"ok": False, "error": text, "wall_s": time.monotonic() - started}


def config_from_json(values: dict) -> RunConfig:
    """The inverse of :meth:`RunConfig.as_json`."""
    values = dict(values)
    values["layers"] = frozen_pairs(values["layers"])
    values["extra"] = tuple(values["extra"].items())
    if isinstance(values["gains"], dict):
        values["gains"] = frozen_pairs(values["gains"])
    values["faults"] = tuple(values["faults"])
    return RunConfig(**values)


def _gains_argument(config: RunConfig, directory: Path) -> str:
    """What ``--gains`` is told: the preset, or a gain file of the run's own gains
    written into its directory (so a processes run's master reads the same)."""
    if isinstance(config.gains, str):
        return config.gains
    from controller.laws.gain_file import gains_from_table, write_gain_file

    path = directory / GAIN_FILE
    gains = gains_from_table(config.law, dict(config.gains), "the run's gains")
    write_gain_file(path, config.law, gains, [f"the gains of campaign run {config.run_id()}"])
    return str(path.resolve())


def _inprocess(config: RunConfig, gains: str, out: Path | None) -> dict:
    """The run in this process, resolved as ``hil run`` resolves it."""
    from contract.fault_timeline import parse_timed_fault
    from contract.jitter import parse_jitter
    from contract.scenario import load_case, run_settings
    from controller.experiments.spec import ExperimentSpec
    from controller.master.bus_cycle import MasterConfig
    from hil.local_rig import local_experiment

    case = load_case(config.case) if config.case is not None else None
    settings = run_settings(
        case, config.seed, config.payload_kg, config.profile, plain_table(config.layers)
    )
    spec = ExperimentSpec(
        law=config.law,
        gains=gains,
        case=config.case,
        trajectory=config.trajectory,
        duration_s=config.duration_s,
        model=config.model,
        faults=tuple(parse_timed_fault(text) for text in config.faults),
    )
    result = local_experiment(
        MasterConfig(duration_s=config.duration_s, seed=settings.seed),
        spec,
        jitter=parse_jitter(config.jitter),
        payload_kg=settings.payload_kg,
        profile=settings.profile,
        layers=settings.layers or None,
        payload_offset_m=settings.payload_offset_m,
        out=out,
    )
    return json.loads(json.dumps(result, default=float))


def _processes(config: RunConfig, gains: str, directory: Path) -> dict:
    """The run as ``hil run`` in a subprocess, on free ports and a prefix of its own."""
    command = [sys.executable, "-m", "hil.cli", "run", "--out", str(directory)]
    command += ["--prefix", f"c{uuid.uuid4().hex[:12]}", "--law", config.law]
    command += ["--gains", gains, "--model", config.model, "--jitter", config.jitter]
    if config.seed is not None:
        command += ["--seed", str(config.seed)]
    if config.profile is not None:
        command += ["--profile", config.profile]
    if config.case is not None:
        command += ["--case", config.case]
    else:
        command += ["--trajectory", config.trajectory]
    if config.duration_s is not None:
        command += ["--duration", repr(config.duration_s)]
    if config.payload_kg is not None:
        command += ["--payload-kg", repr(config.payload_kg)]
    if config.layers:
        command += ["--layers", json.dumps(dict(config.layers))]
    for fault in config.faults:
        command += ["--fault", fault]
    if config.rig == "drive-host":
        command.append("--drive-host")
    from hil.launcher import die_with_parent

    with (directory / "run.log").open("w") as log:
        # A worker killed (or a campaign stopped) takes its run's rig down with it.
        completed = subprocess.run(
            command,
            stdout=log,
            stderr=subprocess.STDOUT,
            timeout=PROCESSES_TIMEOUT_S,
            preexec_fn=die_with_parent,
        )
    result_path = directory / "result.json"
    if not result_path.exists():
        raise RuntimeError(
            f"hil run exited {completed.returncode} without a result; see {directory}"
        )
    return json.loads(result_path.read_text())
