"""A campaign file (TOML): the base run, the grids to sweep, the metrics, the rig.

.. code-block:: toml

    name = "jitter"                      # in messages and file names
    rig = "inprocess"                    # processes (default), drive-host or inprocess
    out = "jitter"                       # where the runs and tables go (--out wins)
    metrics = ["mrmse_joint_deg", "mrmse_cart_mm", "wkc_errors", "error"]

    [base]                               # what every run shares (RunConfig's keys)
    case = "1"
    duration_s = 6.0

    [[grid]]                             # one product of lists; several grids: their union
    law = ["idc", "nsc"]
    jitter_std_us = [0, 50, 100]         # a Gaussian Sync0 jitter [µs] (0: none)
    seed = {first = 0, count = 10}       # seeds 0..9

    [[grid]]
    law = ["idc", "nsc"]
    loss_percent = [1, 5]                # frame loss on every slave from t = 0 [%]

    [[draw]]                             # random draws (hil/campaigns/random_draws.py)
    count = 100
    payload_kg = {uniform = [0.0, 3.0]}

A grid's or a draw's keys are :class:`~hil.campaigns.run_config.RunConfig`'s fields
(``rig`` too: a run may choose its own), plus :data:`DERIVED_KEYS`, which become its
jitter model and fault timeline (and stay as columns of the table). Every key and value
is checked when the file is read; a run that would be the same as another (the same
identity) is kept once.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, fields
from pathlib import Path

from contract.errors import ConfigError
from contract.toml_file import read_toml
from hil.campaigns.random_draws import DRAW_KEYS, draw_settings
from hil.campaigns.run_config import (
    DEFAULT_BURST_AT_S,
    RIGS,
    RunConfig,
    frame_loss_burst_faults,
    frame_loss_faults,
    frozen_pairs,
    gaussian_jitter,
)

DEFAULT_METRICS = (
    "mrmse_joint_deg",
    "mrmse_cart_mm",
    "mrmse_cart_true_mm",
    "cycles",
    "wkc_errors",
    "missed_cycles",
    "error",
)
"""What a campaign collects from each run's result when its file names nothing."""

DERIVED_KEYS = ("jitter_std_us", "loss_percent", "burst_cycles", "burst_at_s")
"""Grid and draw keys that are not RunConfig fields but set some (and label the run):
a Gaussian Sync0 jitter [µs], frame loss on every slave from t = 0 [%], a burst of
lost frames on every slave [cycles] at ``burst_at_s`` (default 1 s; without a burst it
does nothing). A base may set them too."""

SETTING_KEYS = tuple(f.name for f in fields(RunConfig) if f.name != "extra")
"""What a base table or a grid may set."""

SHIPPED_DIRECTORY = Path(__file__).with_name("files")
"""The campaign files shipped with the project (``jitter``, ``reproduce``, ``seeds``)."""

TOP_KEYS = ("name", "rig", "out", "metrics", "run_files", "base", "grid", "draw")
"""What a campaign file holds."""

DEFAULT_RIG = "processes"
"""The rig of a run whose file and settings name none: the processes, which test
everything, the transport included; a sweep of the laws chooses ``inprocess``."""

MAX_RUNS = 100_000
"""Most runs one file may expand to: a typo in a grid should not start a week of work."""


@dataclass(frozen=True)
class CampaignFile:
    """A campaign, read and expanded."""

    name: str
    """What it is called."""
    runs: tuple[RunConfig, ...]
    """Every run, each once, in the file's order."""
    metrics: tuple[str, ...]
    """The result keys collected into the table."""
    source: str
    """Where it was read from."""
    run_files: bool = False
    """Whether an in-process run keeps its trace and figures (``trace.npz``,
    ``tracking.png``) as ``hil run`` does; a processes run always does."""
    out: str | None = None
    """Where its runs and tables go, relative to the working directory (None: the
    file's name without ``.toml``; ``--out`` wins)."""


def load_campaign(path: Path, rig: str | None = None) -> CampaignFile:
    """Read and expand ``path``; ``rig`` overrides the file's and every run's."""
    return campaign_from_table(read_campaign_table(path), str(path), rig)


def read_campaign_table(path: Path) -> dict:
    """A campaign file's TOML, not yet expanded (ConfigError when it cannot be read)."""
    return read_toml(path, "no such campaign file")


def shipped_campaign(name: str, base: dict, grid: dict, rig: str | None = None) -> CampaignFile:
    """A shipped campaign (``SHIPPED_DIRECTORY/name.toml``) with ``base`` keys set (None:
    the file's) and the values of ``grid`` keys replaced in every grid that has them."""
    path = SHIPPED_DIRECTORY / f"{name}.toml"
    table = read_campaign_table(path)
    table["base"] = {
        **table.get("base", {}),
        **{key: value for key, value in base.items() if value is not None},
    }
    for one in table.get("grid", []):
        one.update({key: values for key, values in grid.items() if key in one})
    return campaign_from_table(table, str(path), rig)


def campaign_from_table(table: dict, source: str, rig: str | None = None) -> CampaignFile:
    """A campaign from a parsed TOML table (messages name ``source``)."""
    unknown = sorted(set(table) - set(TOP_KEYS))
    if unknown:
        raise ConfigError(f"{source}: unknown key {unknown[0]!r} (expected {', '.join(TOP_KEYS)})")
    run_files = table.get("run_files", False)
    if not isinstance(run_files, bool):
        raise ConfigError(f"{source}: run_files: expected true or false, got {run_files!r}")
    name = table.get("name", Path(source).stem)
    if not isinstance(name, str) or not name:
        raise ConfigError(f"{source}: name: expected a non-empty string, got {name!r}")
    default_rig = table.get("rig", DEFAULT_RIG)
    for value, what in ((rig, "the rig given"), (default_rig, "rig")):
        if value is not None and value not in RIGS:
            raise ConfigError(f"{source}: {what}: expected one of {list(RIGS)}, got {value!r}")
    out = table.get("out")
    if out is not None and (not isinstance(out, str) or not out):
        raise ConfigError(f"{source}: out: expected a directory's path, got {out!r}")
    metrics = table.get("metrics", list(DEFAULT_METRICS))
    if not isinstance(metrics, list) or not metrics or not all(isinstance(m, str) for m in metrics):
        raise ConfigError(f"{source}: metrics: expected a list of result keys, got {metrics!r}")
    base = table.get("base", {})
    _check_settings(base, f"{source}: base", DERIVED_KEYS)
    grids = table.get("grid", [] if "draw" in table else [{}])
    if isinstance(grids, dict):
        grids = [grids]
    if not isinstance(grids, list) or not all(isinstance(g, dict) for g in grids):
        raise ConfigError(f"{source}: grid: expected [[grid]] tables, got {grids!r}")
    draws = table.get("draw", [])
    if isinstance(draws, dict):
        draws = [draws]
    if not isinstance(draws, list) or not all(isinstance(d, dict) for d in draws):
        raise ConfigError(f"{source}: draw: expected [[draw]] tables, got {draws!r}")
    runs: dict[str, RunConfig] = {}

    def add(where: str, count: int, combinations) -> None:
        if len(runs) + count > MAX_RUNS:
            raise ConfigError(f"{where}: more than {MAX_RUNS} runs in the campaign")
        for settings in combinations:
            _check_settings(settings, where, DERIVED_KEYS)
            merged = {"rig": default_rig, **base, **settings}
            if rig is not None:
                merged["rig"] = rig  # the command line's, for every run
            run = _run(merged, where, Path(source).parent)
            runs.setdefault(run.run_id(), run)

    for number, grid in enumerate(grids, start=1):
        where = f"{source}: grid {number}"
        axes = {key: _axis(value, f"{where}: {key}") for key, value in grid.items()}
        _check_settings(dict.fromkeys(axes), where, DERIVED_KEYS)
        combinations = (
            dict(zip(axes, values, strict=True)) for values in itertools.product(*axes.values())
        )
        add(where, math.prod(len(values) for values in axes.values()), combinations)
    for number, draw in enumerate(draws, start=1):
        where = f"{source}: draw {number}"
        _check_settings({k: v for k, v in draw.items() if k not in DRAW_KEYS}, where, DERIVED_KEYS)
        count = draw.get("count")
        if isinstance(count, int) and count > MAX_RUNS:
            raise ConfigError(f"{where}: more than {MAX_RUNS} runs in the campaign")
        add(where, 0, draw_settings(draw, where))
    campaign = CampaignFile(name, tuple(runs.values()), tuple(metrics), source, run_files, out)
    check_runs(campaign)
    return campaign


def check_runs(campaign: CampaignFile) -> None:
    """Everything a run will be built from, checked once per distinct value, so that a
    typo fails here and not in the thousandth run (ConfigError naming the file)."""
    from contract.fault_timeline import parse_timed_fault
    from contract.jitter import parse_jitter
    from contract.profile import with_overrides
    from contract.profile_file import load_profile
    from contract.scenario import load_case, run_settings
    from controller.experiments.spec import ExperimentSpec
    from controller.laws.gain_file import gains_from_table
    from controller.laws.registry import load_law

    def distinct(attribute: str) -> set:
        return {getattr(run, attribute) for run in campaign.runs}

    try:
        for law, gains in {(run.law, run.gains) for run in campaign.runs}:
            if isinstance(gains, str):
                load_law(law, gains)
            else:
                gains_from_table(law, dict(gains), "gains")
        cases = {case: load_case(case) for case in distinct("case") - {None}}
        for trajectory in distinct("trajectory"):
            ExperimentSpec(trajectory=trajectory)
        for jitter in distinct("jitter"):
            parse_jitter(jitter)
        for faults in distinct("faults"):
            for text in faults:
                parse_timed_fault(text)
        for case, payload_kg, profile, layers in {
            (run.case, run.payload_kg, run.profile, run.layers) for run in campaign.runs
        }:
            settings = run_settings(
                cases.get(case), None, payload_kg, profile, {k: v for k, v in layers}
            )
            with_overrides(load_profile(settings.profile), settings.layers)
    except ConfigError as error:
        raise ConfigError(f"{campaign.source}: {error}") from None


def _axis(value, where: str) -> list:
    """A grid key's values: a list, a ``{first, count}`` range of seeds, or one value (a
    table, such as ``layers``, is one value)."""
    if isinstance(value, dict) and {"first", "count"} & set(value):
        if set(value) != {"first", "count"} or not all(
            isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in value.values()
        ):
            raise ConfigError(f"{where}: expected {{first = N, count = M}}, got {value!r}")
        return list(range(value["first"], value["first"] + value["count"]))
    values = value if isinstance(value, list) else [value]
    if not values:
        raise ConfigError(f"{where}: expected at least one value")
    return values


def _check_settings(settings, where: str, also: tuple[str, ...] = ()) -> None:
    if not isinstance(settings, dict):
        raise ConfigError(f"{where}: expected a table, got {settings!r}")
    allowed = (*SETTING_KEYS, *also)
    for key in settings:
        if key not in allowed:
            raise ConfigError(f"{where}: unknown key {key!r} (expected one of {sorted(allowed)})")


def _run(settings: dict, where: str, directory: Path) -> RunConfig:
    """One run's configuration from merged settings (ConfigError naming ``where``); a
    gain file is read (relative to ``directory``, the campaign file's), so that the run's
    identity is its gains, not a path."""
    from controller.laws.gain_file import is_gain_file, read_gain_file

    values = dict(settings)
    extra = []
    faults = tuple(values.pop("faults", ()))
    try:
        gains = values.get("gains", "default")
        if isinstance(gains, str) and is_gain_file(gains):
            law, read = read_gain_file(directory / gains)
            if law != values.get("law", "idc"):
                raise ConfigError(
                    f"gain file {gains} holds {law}'s gains, not {values.get('law', 'idc')}'s"
                )
            values["gains"] = frozen_pairs(read.as_dict())
            extra.append(("gain_file", gains))
        if "jitter_std_us" in values:
            std = values.pop("jitter_std_us")
            values["jitter"] = gaussian_jitter(float(std))
            extra.append(("jitter_std_us", float(std)))
        if "loss_percent" in values:
            loss = values.pop("loss_percent")
            faults = (*faults, *frame_loss_faults(float(loss)))
            extra.append(("loss_percent", float(loss)))
        at_s = values.pop("burst_at_s", None)
        if "burst_cycles" in values:
            burst = values.pop("burst_cycles")
            at_s = DEFAULT_BURST_AT_S if at_s is None else float(at_s)
            faults = (*faults, *frame_loss_burst_faults(burst, at_s))
            extra += [("burst_cycles", burst), ("burst_at_s", at_s)]

        if "case" in values and values["case"] is not None:
            values["case"] = str(values["case"])
        if "model" in values:
            values["model"] = _model(values["model"], directory)
        if "duration_s" in values and values["duration_s"] is not None:
            values["duration_s"] = float(values["duration_s"])
        if "payload_kg" in values and values["payload_kg"] is not None:
            values["payload_kg"] = float(values["payload_kg"])
        layers = values.pop("layers", {})
        if not isinstance(layers, dict):
            raise ConfigError(f"layers: expected a table, got {layers!r}")
        return RunConfig(
            **values,
            faults=faults,
            layers=frozen_pairs(layers),
            extra=tuple(extra),
        )
    except (ConfigError, TypeError, ValueError) as error:
        raise ConfigError(f"{where}: {error}") from None


def _model(choice: object, directory: Path) -> str:
    """``nominal``, or the model file's absolute path: ``auto`` the working directory's
    identified model if there is one, ``identified`` it or an error, else a path
    relative to ``directory``."""
    from controller.model.model_choice import DEFAULT_MODEL_PATH, MODEL_CHOICES

    if not isinstance(choice, str) or not choice:
        raise ConfigError(f"model: expected {list(MODEL_CHOICES)} or a file, got {choice!r}")
    if choice == "nominal" or (choice == "auto" and not DEFAULT_MODEL_PATH.exists()):
        return "nominal"
    path = DEFAULT_MODEL_PATH if choice in ("auto", "identified") else directory / choice
    if not path.exists():
        raise ConfigError(f"model: no model file {path} (run hil identify, or use nominal)")
    return str(path.resolve())
