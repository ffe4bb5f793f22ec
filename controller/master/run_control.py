"""The master's command queryable: what runs, and the results of the runs so far.

Requests are JSON objects on ``{prefix}/master/cmd`` with an ``op``:

- ``status``: phase, cycle, law, model, case, counters, and the finished runs' results;
- ``stop``: end the current run (the drives are disabled, brakes on);
- ``start`` (serving only): run an experiment: optional ``law``, ``gains``, ``case``,
  ``trajectory``, ``duration_s``, ``model``, as on the command line, and ``profile``
  (switch the plant and drives to it first, :mod:`contract.profile`);
- ``enable`` (serving only): fault reset and re-enable: bring the drives up again and
  hold the pose the arm is in, until stopped.

Every reply is ``{"ok": true, ...}`` or ``{"ok": false, "error": why}``; a refused
request changes nothing. A master started without ``--serve`` runs one experiment and
exits, and refuses ``start`` and ``enable``. A serving master idles between runs: no
cyclic frames, drives disabled, the phase IDLE.

:meth:`RunControl.handle` runs on a zenoh thread; the main loop takes the accepted runs
with :meth:`RunControl.wait_for_start`. A start request is prepared (law built, reference
checked for feasibility) before the reply, so that a refusal says why, synchronously.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

from contract.errors import ConfigError, HilError
from contract.stop_signal import LinkedStop, StopSignal
from contract.wire import MasterPhase
from controller.experiments.spec import ExperimentSpec, Prepared
from controller.master.bus_cycle import Master

RESULTS_KEPT = 100
"""Finished runs whose results the master keeps for ``status`` (the oldest go first)."""

START_FIELDS = {
    "law": str,
    "gains": str,
    "case": str,
    "trajectory": str,
    "duration_s": (int, float),
    "model": str,
    "profile": str,
}
"""What a start request may say, and the JSON types each takes."""

SUMMARY_KEYS = (
    "law",
    "trajectory",
    "case",
    "model",
    "cycles",
    "duration_s",
    "mrmse_joint_deg",
    "mrmse_cart_mm",
    "wkc_errors",
    "missed_cycles",
    "error",
)
"""What a finished run's row in ``status`` holds, from its result."""


@dataclass(frozen=True)
class RunRequest:
    """A run accepted by :meth:`RunControl.handle`, for the main loop."""

    spec: ExperimentSpec
    """What was asked for."""
    prepared: Prepared
    """The law, model and reference, built."""


class RunControl:
    """Commands to the master and the state they need, shared by two threads.

    ``defaults`` fills in what a start request leaves out (the process's options);
    ``prepare(spec)`` builds a run (:func:`controller.experiments.spec.prepare` with the cycle
    time); ``process_stop`` ends the process (Ctrl-C) and with it any run.
    """

    def __init__(
        self,
        serving: bool,
        defaults: ExperimentSpec,
        prepare: Callable[[ExperimentSpec], Prepared],
        process_stop: StopSignal,
        mode: str,
        cycle_s: float,
        paced: bool = False,
    ) -> None:
        self.serving = serving
        self.paced = paced
        """Lockstep paced to the wall clock (:attr:`MasterConfig.paced`)."""
        self.defaults = defaults
        self._prepare = prepare
        self.process_stop = process_stop
        self.mode = mode
        self.cycle_s = cycle_s
        self._lock = threading.Condition()
        self._master: Master | None = None
        self._extras: dict = {}
        self._run_stop = LinkedStop(process_stop)
        self._pending: RunRequest | None = None
        self._results: list[dict] = []
        self._runs = 0
        self._idle = False

    # ------------------------------------------------------------ main loop side

    def begin(self, master: Master, prepared: Prepared) -> None:
        """A run starts with ``master`` (whose stop signal is :meth:`run_stop`)."""
        with self._lock:
            self._master = master
            self._extras = prepared.extras
            self._idle = False

    def run_stop(self) -> LinkedStop:
        """A fresh stop signal for the next run: set by ``stop`` or by the process's."""
        with self._lock:
            self._run_stop = LinkedStop(self.process_stop)
            return self._run_stop

    def finish(self, result: dict) -> dict:
        """The run is over: keep its summary row (returned) and go idle."""
        with self._lock:
            self._runs += 1
            row = {"run": self._runs, **{key: result.get(key) for key in SUMMARY_KEYS}}
            self._results.append(row)
            del self._results[:-RESULTS_KEPT]
            self._idle = True
            return row

    def wait_for_start(self, timeout_s: float) -> RunRequest | None:
        """The next accepted run, or None if none came within ``timeout_s``."""
        with self._lock:
            if self._pending is None:
                self._lock.wait(timeout_s)
            request, self._pending = self._pending, None
            return request

    # -------------------------------------------------------------- zenoh side

    def handle(self, request: object) -> dict:
        """Answer one decoded request; never raises."""
        if not isinstance(request, dict):
            return _refuse(f"a request is a JSON object, got {type(request).__name__}")
        operation = request.get("op")
        if operation == "status":
            return self._status()
        if operation == "stop":
            return self._stop()
        if operation in ("start", "enable"):
            return self._start(request, hold=operation == "enable")
        return _refuse(f"op must be 'status', 'stop', 'start' or 'enable', got {operation!r}")

    def _busy(self) -> str | None:
        """Why no run can start now (None: one can)."""
        if self._pending is not None:
            return "a run is about to start"
        if self._master is not None and not self._idle:
            return f"a run is in progress (phase {self._master.phase.name}); stop it first"
        return None

    def _status(self) -> dict:
        with self._lock:
            master = self._master
            reply: dict = {
                "ok": True,
                "serving": self.serving,
                "mode": self.mode,
                "paced": self.paced,
                "cycle_s": self.cycle_s,
                "runs": self._runs,
                "results": list(self._results),
            }
            if master is None:
                reply.update(phase=MasterPhase.IDLE.name, cycle=0, error=None)
                return reply
            phase = MasterPhase.IDLE if self._idle else master.phase
            reply.update(
                phase=phase.name,
                cycle=master.stats.cycles,
                law=master.law.name,
                model=master.model.name,
                case=self._extras.get("case"),
                trajectory=master.config.trajectory,
                wkc_errors=master.stats.wkc_errors,
                slave_wkc_errors=list(master.stats.slave_wkc_errors),
                missed_cycles=master.stats.missed_cycles,
                error=master.error,
                following_error_window=(
                    master.config.following_error.describe()
                    if master.config.following_error is not None
                    else "off"
                ),
                following_error=master.following_error_trip,
            )
            return reply

    def _stop(self) -> dict:
        with self._lock:
            if self._master is None or self._idle:
                return _refuse("no run in progress")
            if not self.serving:
                # One experiment per process: stopping it ends the process.
                self.process_stop.set("stop command")
            self._run_stop.set("stop command")
            return {"ok": True}

    def _start(self, request: dict, hold: bool) -> dict:
        if not self.serving:
            return _refuse("this master runs one experiment and exits (started without --serve)")
        with self._lock:
            busy = self._busy()
        if busy:
            return _refuse(busy)
        try:
            spec = self._spec(request, hold)
            prepared = self._prepare(spec)
        except HilError as error:
            return _refuse(str(error))
        with self._lock:
            busy = self._busy()  # another start may have come meanwhile
            if busy:
                return _refuse(busy)
            self._pending = RunRequest(spec, prepared)
            self._lock.notify_all()
        return {"ok": True, "law": prepared.law.name, "trajectory": prepared.name}

    def _spec(self, request: dict, hold: bool) -> ExperimentSpec:
        fields = {key: value for key, value in request.items() if key != "op"}
        if hold and fields:
            raise ConfigError(f"enable takes no arguments, got {sorted(fields)}")
        unknown = sorted(set(fields) - set(START_FIELDS))
        if unknown:
            raise ConfigError(f"start takes {sorted(START_FIELDS)}, got unknown {unknown}")
        for key, value in fields.items():
            kinds = START_FIELDS[key]
            if value is not None and (isinstance(value, bool) or not isinstance(value, kinds)):
                raise ConfigError(f"start: {key} has the wrong type ({value!r})")
        defaults = self.defaults
        if hold:
            return ExperimentSpec(
                law=defaults.law, gains=defaults.gains, trajectory="hold", model=defaults.model
            )
        case = fields.get("case")
        trajectory = fields.get("trajectory") or defaults.trajectory
        if case is None and "trajectory" not in fields:
            case = defaults.case
        return ExperimentSpec(
            law=fields.get("law") or defaults.law,
            gains=fields.get("gains") or defaults.gains,
            case=case,
            trajectory=trajectory,
            duration_s=fields.get("duration_s"),
            model=fields.get("model") or defaults.model,
            profile=fields.get("profile"),
        )


def _refuse(why: str) -> dict:
    return {"ok": False, "error": why}
