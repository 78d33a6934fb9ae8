"""The jobs a campaign worker runs, as small dataclasses (see ``ftfc.study.executor``).

Every job has a ``name`` and an ``execute()`` that returns a plain dict (picklable, so Dask
and local processes move it alike). A :class:`RunJob` is one scenario run; a
:class:`MonteCarloJob` a run scored controllable or not; a :class:`ReidentifyJob` the offline
re-identification of recorded flights with other identifier settings (the monitor study).

For workers that share no folder with the client (``ftfc.study.executor.DaskExecutor``) a job
also has ``moved(move)``: the job with every path it reads mapped through ``move`` (to a
transfer token on the client, to the worker's local copy there) and its scenario by value;
a job that writes a folder has ``detached()`` (the job returning that output instead) and
``write_returned(result)`` (the client writing it, with the same writer as a local run).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from ftfc_fmus.common.contract import ESTIMATES
from ftfc_fmus.common.units import DEG
from ftfc_fmus.identifier.offline import identify, input_columns
from ftfc_fmus.identifier.settings import PARAMETERS

from ..results import DEFAULT_FORMAT, find_results, read_results
from ..run import output_folder, run_scenario, write_run
from ..scenario import Scenario, load_scenario
from .metrics import metric_signals
from .monitor_study import cruise_window, score

Move = Callable[[str], str]
"""A path in, a path out (``moved``): to a transfer token on the client, back on a worker."""


def is_fmu_path(name: str) -> bool:
    """Whether a controller is given as an FMU file (not a project controller's name)."""
    return isinstance(name, str) and name.lower().endswith(".fmu")


def moved_scenario(scenario: str | Scenario, move: Move) -> Scenario:
    """A scenario by value (read here if it is a path) with the files it names (an SSP
    system, a controller FMU) mapped through ``move``."""
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    changes = {}
    if sc.system != "default":
        changes["system"] = move(sc.system)
    if is_fmu_path(sc.controller):
        changes["controller"] = move(sc.controller)
    return dataclasses.replace(sc, **changes) if changes else sc


def run_name(controller: str, case: str) -> str:
    """The name of a campaign run: controller and case (``PI-failure``, ``ANDI-nominal``)."""
    return f"{controller}-{case}"


@dataclass
class RunJob:
    """One scenario run; writes its results into ``out`` when given (or, ``returns_results``,
    hands them back for the client to write)."""

    name: str
    scenario: str | Scenario
    controller: str
    fmu_dir: str
    out: str | None = None
    coupling: str | None = None
    step_size: float | None = None
    stop_time: float | None = None
    record: list[str] | None = None
    parameters: dict[str, Any] = field(default_factory=dict)
    plots: bool = False
    plot_columns: list[str] | None = None
    """Signals to hand back for the report's figures (every ``plot_stride``-th sample)."""
    plot_stride: int = 1
    wind: dict[str, Any] | None = None
    """``[wind]`` keys put on top of the scenario's wind (a wind instance if it has none)."""
    format: str | None = None
    """The results file's format (``ftfc.result_formats``; None: the scenario's)."""
    store: list[str] | None = None
    """The recorded signals written to the results file (None: all)."""
    returns_results: bool = False
    """Hand the recorded results back (``results``) instead of writing them (``detached``)."""

    def execute(self) -> dict[str, Any]:
        """The run's summary, the identifier's final estimates, the plot columns (and with
        ``returns_results`` the recorded results)."""
        run = run_scenario(self.scenario, controller=self.controller, out=self.out, coupling=self.coupling,
                           step_size=self.step_size, stop_time=self.stop_time, record=self.record,
                           parameters=self.parameters, fmu_dir=self.fmu_dir, build=False, plots=self.plots,
                           wind=self.wind, format=self.format, store=self.store)
        final = {name: float(run.results[f"identifier.{name}"][-1]) for name in ESTIMATES
                 if f"identifier.{name}" in run.results}
        out: dict[str, Any] = {"summary": run.summary, "final_estimates": final, "out": self.out}
        if self.plot_columns:
            res = run.results
            out["plot"] = {name: res[name][::self.plot_stride].copy() for name in ["time", *self.plot_columns]
                           if name in res}
        if self.returns_results:
            out["results"] = run.results
        return out

    def moved(self, move: Move) -> RunJob:
        """This job with its scenario by value and the FMU folder and files it reads moved."""
        controller = move(self.controller) if is_fmu_path(self.controller) else self.controller
        return dataclasses.replace(self, scenario=moved_scenario(self.scenario, move), fmu_dir=move(self.fmu_dir),
                                   controller=controller)

    def detached(self) -> RunJob | None:
        """This job handing its results back instead of writing ``out`` (None: it writes nothing)."""
        return None if self.out is None else dataclasses.replace(self, out=None, returns_results=True)

    def write_returned(self, result: dict[str, Any]) -> None:
        """On the client: the results a :meth:`detached` copy returned written into ``out``
        (``ftfc.run.write_run``, the writer of a local run), then dropped from ``result``."""
        write_run(result.pop("results"), result["summary"], output_folder(self.out), result["summary"]["scenario"],
                  self.plots, self.format or DEFAULT_FORMAT, self.store)
        result["out"] = self.out


@dataclass
class MonteCarloJob(RunJob):
    """One Monte Carlo run: metrics only, scored by :func:`controllable`."""

    def execute(self) -> dict[str, Any]:
        """Metrics, wall time, the verdict and the varied parameters."""
        job = RunJob(**{**self.__dict__, "out": None, "record": metric_signals(), "plot_columns": None})
        summary = job.execute()["summary"]
        m = summary.get("metrics", {})
        return {"summary": {"metrics": m, "wall_time": summary["wall_time"]}, "controllable": controllable(m),
                "parameters": self.parameters, "controller": self.controller}


@dataclass
class ReidentifyJob:
    """Offline re-identification of a recorded failure flight (and its no-failure twin) with
    identifier ``settings``, scored by ``monitor_study.score``; ``failure`` holds the
    actuators' failure parameters of the flight (what the estimates should become).
    ``results``, ``nominal_results``: the flights' run folders or results files (any format)."""

    name: str
    results: str
    failure_time: float
    settings: dict[str, Any]
    failure: dict[str, Any]
    nominal_results: str | None = None

    def execute(self) -> dict[str, Any]:
        """The settings, their score and the cruise window used."""
        res, ident = self._identify(self.results)
        nominal = self._identify(self.nominal_results)[1] if self.nominal_results else None
        cruise = cruise_window(res.time, res["pilot.p_ref"], res["pilot.q_ref"], res["pilot.beta_ref"],
                               after=self.failure_time)
        calibration_end = self.settings.get("calibration_end", PARAMETERS["calibration_end"].default)
        s = score(ident, self.failure_time, cruise, calibration_end, self.failure, nominal)
        return {"settings": self.settings, "score": s, "cruise": cruise}

    def moved(self, move: Move) -> ReidentifyJob:
        """This job with the results files it reads moved."""
        nominal = move(self.nominal_results) if self.nominal_results else None
        return dataclasses.replace(self, results=move(self.results), nominal_results=nominal)

    def _identify(self, path: str) -> tuple[Any, dict[str, np.ndarray]]:
        res = recorded_flight(Path(path))
        cols = input_columns(list(res.names))
        return res, identify(res.time, {k: res[c] for k, c in cols.items()}, **self.settings)


@functools.lru_cache(maxsize=2)
def _read_once(path: Path, signature: tuple[int, int]) -> Any:
    """``read_results(path)``, kept per process for the file's ``signature``."""
    return read_results(path)


def recorded_flight(path: Path) -> Any:
    """The results of a recorded flight (``read_results``), read once per worker process while
    the file is unchanged: the monitor study re-identifies the same two flights (the failure
    flight and its no-failure twin) with every setting, and reading a 300 s results.csv (1.8 s)
    took eight times as long as identifying it in the compiled kernel. Read-only: the arrays
    are shared by the jobs of the process."""
    given = Path(path).resolve()
    target = find_results(given) if given.is_dir() else given
    if target is None or not target.is_file():
        return read_results(given)      # its one-line error
    stat = target.stat()
    return _read_once(target, (stat.st_mtime_ns, stat.st_size))


def controllable(metrics: dict[str, Any]) -> bool:
    """Controllable: after the failure the bank stays within 60 deg, the altitude loss is below
    300 m and the aircraft recovers (bank and rates back in the band, see ftfc.study.metrics)."""
    peak_bank = metrics.get("peak_bank_after", metrics.get("peak_bank"))
    loss = metrics.get("altitude_loss")
    recovered = metrics.get("time_to_recover")
    ok = (peak_bank is not None and peak_bank < 60.0 * DEG
          and loss is not None and loss < 300.0 and recovered is not None and np.isfinite(recovered))
    return bool(ok)


Job = RunJob | MonteCarloJob | ReidentifyJob
