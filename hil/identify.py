"""``hil identify``: learn the arm's dynamics through the rig, as a real rig would.

1. The base parameters of the nominal URDF's kinematics (:mod:`controller.model.base_parameters`).
2. An excitation optimised for the condition number of the base regressor, and a
   second one for validation (:mod:`controller.identification.excitation_design`), written as files.
3. Both run through the full rig in lockstep, followed by computed-torque control on
   the nominal model; the master records encoder positions and the drives' torque
   values (never the plant's truth).
4. Offline: zero-phase filtering, central differences, least squares
   (:mod:`controller.identification.least_squares`), validation on the second record.
5. The model file (:mod:`controller.model.identified_model`), a JSON report beside it, and a
   figure of measured against predicted torques.

The report's ``base_param_rel_err`` compares with the true base parameters of the
plant's robot (same seed, same regrouping): a score for tests and reports, which the
identified model never sees.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

from contract.errors import ConfigError, HilError
from contract.following_error import resolve_window

IDENTIFICATION_WINDOW_DEG = 45.0
"""The following-error window of the identification's runs [deg]
(:mod:`contract.following_error`), unless ``--following-error`` says otherwise. The
excitations are followed by computed-torque control on the nominal model, which knows
no friction: J1 lags its reference by up to 7.5° on the fit excitation and 23.5° on the
validation one (24.4° on the realistic arm; seed 0, measured 2026-12-24), past the ±10°
every other run gets. Not quite twice the worst still stops an arm that has lost its
path."""

REPORT_SUFFIX = ".report.json"
"""The report is written beside the model file, with this suffix instead of ``.json``."""


class IdentificationError(HilError):
    """A run of the identification did not produce the data it needs."""


def _step(index: int, total: int, what: str, started: float) -> None:
    print(
        f"hil identify: [{index}/{total}] {what} (elapsed {time.monotonic() - started:.0f} s)",
        file=sys.stderr,
        flush=True,
    )


def _record(run_directory: Path) -> tuple[np.ndarray, np.ndarray, float]:
    """Encoder positions and effective torques of a finished run, and its cycle [s]."""
    result_path = run_directory / "result.json"
    if not result_path.exists():
        raise IdentificationError(f"the run in {run_directory} wrote no result")
    result = json.loads(result_path.read_text())
    if result["error"]:
        raise IdentificationError(f"the run in {run_directory} failed: {result['error']}")
    trace = np.load(run_directory / "trace.npz")
    positions = trace["measured_rad"]
    torque_actual = trace["torque_actual_nm"]
    # Reply k holds q at Sync0 k and the torque acting from Sync0 k on; a central
    # difference at k spans the torques of intervals k−1 and k, so average those.
    torques = np.vstack([torque_actual[:1], 0.5 * (torque_actual[1:] + torque_actual[:-1])])
    return positions, torques, float(result["cycle_s"])


def _torque_figure(path: Path, validation, joint_names) -> None:
    from hil.figures import _pyplot

    pyplot = _pyplot()
    figure, axes = pyplot.subplots(3, 2, figsize=(11, 8), sharex=True)
    for j, axis in enumerate(axes.T.ravel()):
        axis.plot(validation.time_s, validation.measured_nm[:, j], linewidth=0.9, label="measured")
        axis.plot(
            validation.time_s,
            validation.predicted_nm[:, j],
            "--",
            linewidth=0.9,
            label="predicted",
        )
        axis.set_title(
            f"{joint_names[j]}: RMS error {validation.torque_rms_rel[j] * 100:.2f} %",
            fontsize="medium",
        )
        axis.set_ylabel("torque [N·m]")
        axis.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize="small")
    for axis in axes[-1]:
        axis.set_xlabel("time [s]")
    figure.suptitle("Validation: measured against predicted joint torques")
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    pyplot.close(figure)


def identify(
    args: argparse.Namespace,
    run_experiment: Callable[[argparse.Namespace], int],
) -> dict:
    """Run the whole identification; return the report (also written beside the model).

    ``run_experiment(args)`` runs one experiment through the rig into ``args.out``.
    """
    import pinocchio

    from contract.arm import JOINT_NAMES, URDF_PATH
    from contract.process import profile_from_arguments
    from controller.identification.excitation_design import (
        optimise_excitation,
        validation_excitation,
    )
    from controller.identification.excitation_quality import (
        condition_number,
        slow_velocity_fraction,
    )
    from controller.identification.least_squares import (
        fit_base_parameters,
        identification_system,
        relative_errors,
        validate,
    )
    from controller.model.base_parameters import BaseParameters
    from controller.model.identified_model import IdentifiedParameters, save_identified
    from controller.references.excitation_file import save_excitation
    from hil.referee.identification_truth import true_standard_parameters
    from plant.layers import plant_layers, rigid_equivalent
    from plant.truth import build_true_robot

    model_path = Path(args.out)
    if model_path.suffix != ".json":
        raise ConfigError(f"the model file must end in .json, got {model_path}")
    work = model_path.with_name(model_path.stem + "_identification")
    work.mkdir(parents=True, exist_ok=True)
    started = time.monotonic()
    total = 5
    _step(1, total, "base parameters of the nominal kinematics", started)
    model = pinocchio.buildModelFromUrdf(str(URDF_PATH))
    base = BaseParameters.from_random_samples(model, seed=args.seed)
    base_regressor = partial(base.stacked_base_regressor, model)

    _step(2, total, f"optimising the excitation ({base.count} base parameters)", started)
    fit_excitation = optimise_excitation(base_regressor, seed=args.seed)
    check_excitation = validation_excitation(seed=args.seed + 1)
    files = {"fit": work / "excitation_fit.json", "validation": work / "excitation_check.json"}
    save_excitation(files["fit"], fit_excitation)
    save_excitation(files["validation"], check_excitation)

    window = args.following_error
    if window is None:
        window = f"{IDENTIFICATION_WINDOW_DEG:g}"
    supervision = resolve_window(window, args.following_error_time_ms)
    print(
        "hil identify: each run supervised by a following-error window of "
        + (supervision.describe() if supervision is not None else "none (off)")
        + (
            " (computed-torque control on the nominal model lags the excitations by up to "
            "24°; --following-error to change it)"
            if args.following_error is None
            else ""
        ),
        file=sys.stderr,
    )
    records = {}
    for index, (name, excitation) in enumerate(
        (("fit", fit_excitation), ("validation", check_excitation)), start=3
    ):
        _step(index, total, f"{name} run through the rig ({excitation.duration_s:.0f} s)", started)
        run_args = argparse.Namespace(
            **{
                **vars(args),
                "out": work / name,
                "excitation": str(files[name]),
                "law": "idc",
                "gains": None,
                "model": "nominal",
                "following_error": window,
            }
        )
        status = run_experiment(run_args)
        if status != 0:
            raise IdentificationError(f"the {name} run failed; see {work / name / 'logs'}")
        records[name] = _record(work / name)

    _step(5, total, "filtering, least squares, validation", started)
    fit = fit_base_parameters(identification_system(base, model, *records["fit"]))
    validation = validate(fit.values, identification_system(base, model, *records["validation"]))
    # The truth a rigid model can be held to: the profile's motor inertias and friction at
    # the joints' starting temperature (plant.layers.rigid_equivalent).
    layers = plant_layers(profile_from_arguments(args), warm_k=getattr(args, "warm_k", None))
    truth = rigid_equivalent(build_true_robot(seed=args.seed, payload_kg=0.0), layers)
    true_base = base.base_values(true_standard_parameters(truth))
    report = {
        "model_file": str(model_path),
        "seed": args.seed,
        "profile": args.profile,
        "layers": getattr(args, "layer_values", None) or None,
        "warm_k": getattr(args, "warm_k", None),
        "following_error_window": supervision.as_dict() if supervision is not None else "off",
        "base_parameter_count": base.count,
        "condition_number": fit.condition_number,
        "design_condition_number": condition_number(fit_excitation, base_regressor),
        "rows_used": fit.rows,
        "validation_torque_rms_rel": validation.torque_rms_rel.tolist(),
        # A true value of 0 (the torque offsets) has no relative error: null, and the
        # absolute errors beside it.
        "base_param_rel_err": [
            None if abs(true) < 1e-12 else float(error)
            for true, error in zip(true_base, relative_errors(fit.values, true_base), strict=True)
        ],
        "base_param_abs_err": np.abs(fit.values - true_base).tolist(),
        "base_param_true": true_base.tolist(),
        "base_param_identified": fit.values.tolist(),
        "base_param_names": list(base.names),
        "slow_velocity_fraction": slow_velocity_fraction(fit_excitation).tolist(),
        "elapsed_s": time.monotonic() - started,
    }
    metadata = {
        key: report[key]
        for key in ("seed", "condition_number", "validation_torque_rms_rel", "rows_used")
    }
    metadata["date"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    model_path.parent.mkdir(parents=True, exist_ok=True)
    save_identified(model_path, IdentifiedParameters.from_base(base, fit.values, metadata))
    report_path = model_path.with_name(model_path.stem + REPORT_SUFFIX)
    report_path.write_text(json.dumps(report, indent=2) + "\n")
    _torque_figure(model_path.with_name(model_path.stem + "_torques.png"), validation, JOINT_NAMES)
    return report
