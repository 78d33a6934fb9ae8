"""``ftfc campaign``: the study of seed 000 in one command (the README's main job).

Stages (jobs run in parallel on local processes or a Dask cluster, ``ftfc.study.executor``):

1. the study flights: the validation scenario with the aileron hardover and without it, flown
   by the classical PI controller with the identifier's default settings (PI does not use the
   estimates, so these flights are the common data set of the monitor study);
2. the monitor study: forgetting factors x the three monitors, each re-identifying those same
   flights offline (``ftfc.study.monitor_study``); the best setting by the stated rule is
   selected;
3. every controller of the project (``ftfc.system.CONTROLLERS``) x {no failure, the failure}
   with the selected identifier setting; INDI's fixed control derivatives are the ANDI
   no-failure run's final estimates (seed 000), so the INDI runs start when that run has
   finished;
4. the coupling study: each controller on the failure scenario under Gauss-Seidel at 0.01 s and
   Jacobi and Gauss-Seidel at 0.005 s (the runs of stage 3 give Jacobi at 0.01 s);
5. optionally the failure in turbulence: every controller on the failure scenario in
   Dryden turbulence of the given intensities (Wind.fmu), over several seeds;
6. optionally a Monte Carlo sweep of the hardover offset, failure time and controller, each
   run scored controllable or not (``jobs.controllable``);
7. optionally the detection study (``ftfc.study.detection``): randomized nominal and failure
   flights by PI with the identifier setting the campaign selected, into DIR/detection (or an
   existing ``ftfc detection`` folder is included), for the report's "Failure detection";
8. the report (``ftfc.study.report``): DIR/index.html with figures, tables and metrics.csv/json.

Progress is printed as jobs finish; a failed job is reported and the others still complete.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ftfc_fmus.common.contract import CHANNELS
from ftfc_fmus.controller.indi import DERIVATIVES

from ..build import DEFAULT_OUT, build_project
from ..errors import FtfcError
from ..results import write_json
from ..scenario import load_scenario
from ..system import CONTROLLERS
from .executor import DaskExecutor, Executor, LocalExecutor, run_jobs
from .jobs import Job, MonteCarloJob, ReidentifyJob, RunJob, run_name
from .metrics import metric_signals
from .monitor_study import LAMBDAS, MONITORS, select

ROOT_SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
CASES = ("nominal", "failure")
"""The two runs of every controller: without the failure and with it."""
COUPLING_STUDY = (("gauss-seidel", 0.01), ("jacobi", 0.005), ("gauss-seidel", 0.005))
"""(coupling, step [s]) of the coupling study beside the Jacobi 0.01 s runs of stage 3."""
IDENTIFIED_BY = {"INDI": "ANDI"}
"""Laws whose fixed control derivatives are another law's final no-failure estimates."""


@dataclass(frozen=True)
class MonteCarloSettings:
    """The Monte Carlo sweep: hardover offsets [rad] x failure times [s] (None: the
    scenario's) x controllers."""

    offsets: tuple[float, ...] = (-0.35, -0.25, -0.15, -0.05, 0.05, 0.15, 0.25, 0.35)
    failure_times: tuple[float | None, ...] = (None,)
    controllers: tuple[str, ...] = tuple(CONTROLLERS)


@dataclass(frozen=True)
class TurbulenceSettings:
    """The failure in turbulence: intensities (light, moderate, severe) x seeds x controllers."""

    intensities: tuple[str, ...] = ("light", "moderate")
    seeds: tuple[int, ...] = (1, 2, 3)


@dataclass(frozen=True)
class DetectionSettings:
    """The detection stage: ``flights`` randomized nominal flights per wind condition
    (``turbulence``: None is still air) and ``per_case`` flights of each failure case of
    ``cases`` (default: every case of ``detection.FAILURE_CASES``), each ``duration`` s
    (``detection.study_specs``)."""

    flights: int = 20
    per_case: int = 3
    duration: float = 120.0
    seed: int = 0
    turbulence: tuple[str | None, ...] = (None,)
    cases: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if self.flights < 0 or self.per_case < 0 or self.flights + self.per_case == 0:
            raise FtfcError(f"detection stage: flights {self.flights}, per case {self.per_case}: "
                            "need at least one flight and no negative count")
        if not self.duration > 0.0:
            raise FtfcError(f"detection stage: duration {self.duration}: must be a positive time [s]")
        from .detection import FAILURE_CASES

        unknown = [c for c in self.cases or () if c not in FAILURE_CASES]
        if unknown:
            raise FtfcError(f"detection stage: unknown failure case {unknown[0]!r} ({', '.join(FAILURE_CASES)})")


@dataclass
class CampaignSettings:
    """What the campaign runs; defaults are the study of seed 000."""

    failure_scenario: Path = ROOT_SCENARIOS / "validation.toml"
    nominal_scenario: Path = ROOT_SCENARIOS / "validation-nofailure.toml"
    controllers: tuple[str, ...] = tuple(CONTROLLERS)
    lambdas: tuple[float, ...] = LAMBDAS
    monitors: tuple[int, ...] = tuple(MONITORS)
    coupling_study: bool = True
    monte_carlo: MonteCarloSettings | None = None
    turbulence: TurbulenceSettings | None = None
    detection: DetectionSettings | None = None
    """Fly the detection study too (off by default: it is long)."""
    detection_dir: Path | None = None
    """An existing ``ftfc detection`` results folder to show in the report instead."""
    stop_time: float | None = None
    fmu_dir: Path = DEFAULT_OUT


@dataclass
class RunRecord:
    """One run of stage 3: its summary, the identifier's final estimates, its folder and the
    columns the report draws (kept in memory only)."""

    summary: dict[str, Any]
    final_estimates: dict[str, float]
    out: str | None
    plot: dict[str, Any] | None = None


@dataclass
class FailedJob:
    """A job that failed, with its one-line error."""

    name: str
    error: str


@dataclass
class CampaignState:
    """Everything the report is made from (``campaign.json`` is its JSON form)."""

    scenarios: dict[str, str]
    failure_time: float
    reference_tau: float
    failure: dict[str, Any]
    """The failure scenario's actuators failure parameters (FMU names: failure_mode, ...)."""
    controllers: tuple[str, ...]
    runs: dict[str, RunRecord] = field(default_factory=dict)
    monitor_study: list[dict[str, Any]] = field(default_factory=list)
    selected: dict[str, Any] | None = None
    coupling: dict[str, dict[str, Any]] = field(default_factory=dict)
    monte_carlo: list[dict[str, Any]] = field(default_factory=list)
    turbulence: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Runs of stage 5 by name: controller, intensity, seed and metrics."""
    indi_derivatives: dict[str, float] = field(default_factory=dict)
    detection: str | None = None
    """The detection study's results folder the report shows (stage 7), if any."""
    failed: list[FailedJob] = field(default_factory=list)
    wall_time: float = 0.0
    workers: int = 1

    def to_json(self) -> dict[str, Any]:
        """The state as plain data, without the in-memory plot columns."""
        data = dataclasses.asdict(self)
        for run in data["runs"].values():
            run.pop("plot")
        return data


def load_state(path: Path | str) -> CampaignState:
    """A campaign's state read back from its ``campaign.json`` (the report's input; the
    figures then read the runs' results.csv files)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise FtfcError(f"{path}: no such file (not a campaign folder; make one with ftfc campaign)") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FtfcError(f"{path}: not a readable campaign.json ({exc})") from None
    names = {f.name for f in dataclasses.fields(CampaignState)}
    required = {f.name for f in dataclasses.fields(CampaignState)
                if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING}
    missing = sorted(required - set(data)) if isinstance(data, dict) else ["scenarios"]
    if missing:
        raise FtfcError(f"{path}: no {missing[0]!r} (not a campaign.json)")
    kw = {k: v for k, v in data.items() if k in names}
    kw["controllers"] = tuple(kw["controllers"])
    kw["runs"] = {n: RunRecord(**r) for n, r in kw.get("runs", {}).items()}
    kw["failed"] = [FailedJob(**f) for f in kw.get("failed", [])]
    return CampaignState(**kw)


def turbulence_run_name(controller: str, intensity: str, seed: int) -> str:
    """The name of a run of the turbulence stage."""
    return f"turbulence-{controller}-{intensity}-seed{seed}"


def identifier_parameters(monitor: int, lam: float) -> dict[str, Any]:
    """The identifier setting of a monitor-study row as run parameters."""
    params: dict[str, Any] = {"identifier.monitor": monitor}
    params.update({f"identifier.lambda_{c}": lam for c in CHANNELS})
    return params


def monte_carlo_jobs(mc: MonteCarloSettings, scenario: str, common: dict[str, Any],
                     identifier: dict[str, Any], indi: dict[str, Any]) -> list[MonteCarloJob]:
    """Jobs of the Monte Carlo sweep: offsets x failure times x controllers."""
    jobs = []
    for i, (offset, tf, ctrl) in enumerate(itertools.product(mc.offsets, mc.failure_times, mc.controllers)):
        params = {**identifier, "actuators.failure_offset": float(offset)}
        if tf is not None:
            params["actuators.failure_time"] = float(tf)
        if ctrl in IDENTIFIED_BY:
            params.update(indi)
        jobs.append(MonteCarloJob(name=f"mc-{i:03d}-{ctrl}", scenario=scenario, controller=ctrl,
                                  parameters=params, **common))
    return jobs


class Campaign:
    """One campaign: its settings, its executor and the state its jobs fill in."""

    def __init__(self, out: Path, settings: CampaignSettings, executor: Executor,
                 log: Callable[[str], None]) -> None:
        self.out = Path(out)
        self.settings = st = settings
        self.executor = executor
        self.log = log
        self.t_start = time.perf_counter()
        failure = load_scenario(st.failure_scenario)
        load_scenario(st.nominal_scenario)  # fail early on a bad file
        if failure.failure_time is None:
            raise FtfcError(f"{st.failure_scenario}: the campaign's failure scenario has no [failure] time")
        unknown = [c for c in st.controllers if c not in CONTROLLERS]
        if unknown:
            raise FtfcError(f"campaign controllers: unknown {unknown[0]!r} ({', '.join(CONTROLLERS)})")
        self.failure_parameters = {k.split(".", 1)[1]: v for k, v in failure.actuator_parameters().items()}
        self.scenario_identifier = {k.split(".", 1)[1]: v for k, v in failure.parameters.items()
                                    if k.startswith("identifier.")}
        self.scenarios = {"failure": str(st.failure_scenario), "nominal": str(st.nominal_scenario)}
        self.common: dict[str, Any] = {"fmu_dir": str(st.fmu_dir), "stop_time": st.stop_time}
        self.state = CampaignState(scenarios=self.scenarios, failure_time=failure.failure_time,
                                   reference_tau=failure.reference_tau, failure=self.failure_parameters,
                                   controllers=tuple(st.controllers), workers=executor.workers)
        self.identifier: dict[str, Any] = {}
        self.groups: dict[str, str] = {}
        self.jobs: dict[str, Job] = {}

    # ------------------------------------------------------------------ progress
    def _progress(self, res: dict[str, Any]) -> None:
        status = "ok" if res["ok"] else f"FAILED: {res['error']}"
        self.log(f"[{time.perf_counter() - self.t_start:6.1f} s] {res['name']}: {status} ({res['wall_time']:.1f} s)")
        if not res["ok"]:
            self.state.failed.append(FailedJob(res["name"], res["error"]))

    def _submit(self, group: str, jobs: list[Job]) -> list[Job]:
        for job in jobs:
            self.groups[job.name] = group
            self.jobs[job.name] = job
        return jobs

    # ------------------------------------------------------------------ stages
    def study_flights(self) -> dict[str, str]:
        """Stage 1: the PI flights with and without the failure; their results.csv paths."""
        paths = {}
        jobs = []
        for case in ("failure", "nominal"):
            name = f"study-PI-{'hardover' if case == 'failure' else 'nominal'}"
            folder = self.out / "runs" / name
            paths[case] = str(folder / "results.csv")
            jobs.append(RunJob(name=name, scenario=self.scenarios[case], controller="PI", out=str(folder),
                               **self.common))
        for res in run_jobs(self.executor, self._submit("study", jobs), on_result=self._progress):
            if not res["ok"]:
                raise FtfcError(f"the study flight {res['name']} failed: {res['error']}")
        return paths

    def monitor_study(self, flights: dict[str, str]) -> None:
        """Stage 2: every (forgetting factor, monitor) re-identifies the study flights."""
        st = self.settings
        jobs = []
        for lam, mon in itertools.product(st.lambdas, st.monitors):
            settings = {**self.scenario_identifier, "monitor": mon, **{f"lambda_{c}": lam for c in CHANNELS}}
            jobs.append(ReidentifyJob(name=f"monitor-{MONITORS[mon].replace(' ', '_')}-lambda{lam:g}",
                                      results=flights["failure"], nominal_results=flights["nominal"],
                                      failure_time=self.state.failure_time, settings=settings,
                                      failure=self.failure_parameters))
        rows = [r for r in run_jobs(self.executor, self._submit("monitor", jobs), on_result=self._progress)
                if r["ok"]]
        if not rows:
            raise FtfcError("every monitor-study job failed")
        for r in rows:
            r["monitor"] = r["settings"]["monitor"]
            r["lambda"] = r["settings"]["lambda_X"]
        best = select(rows)
        self.state.monitor_study = sorted(rows, key=lambda r: (r["monitor"], r["lambda"]))
        self.state.selected = {"monitor": best["monitor"], "lambda": best["lambda"]}
        self.identifier = identifier_parameters(best["monitor"], best["lambda"])
        self.log(f"selected identifier setting: monitor {MONITORS[best['monitor']]}, lambda {best['lambda']:g}")

    def _runs_of(self, ctrl: str, params: dict[str, Any]) -> list[Job]:
        """The runs of stage 3 and the coupling study of one controller."""
        from .report.figures import PLOT_STRIDE, plot_columns

        jobs: list[Job] = []
        for case in CASES:
            name = run_name(ctrl, case)
            jobs.append(RunJob(name=name, scenario=self.scenarios[case], controller=ctrl, parameters=dict(params),
                               out=str(self.out / "runs" / name), plot_columns=plot_columns(),
                               plot_stride=PLOT_STRIDE, **self.common))
        if self.settings.coupling_study:
            jobs += self._submit("coupling", [
                RunJob(name=f"coupling-{ctrl}-{c}-{h:g}", scenario=self.scenarios["failure"], controller=ctrl,
                       coupling=c, step_size=h, parameters=dict(params), record=metric_signals(), **self.common)
                for c, h in COUPLING_STUDY])
        turbulence = self.settings.turbulence
        if turbulence is not None:
            jobs += self._submit("turbulence", [
                RunJob(name=turbulence_run_name(ctrl, level, seed), scenario=self.scenarios["failure"],
                       controller=ctrl, parameters=dict(params), record=metric_signals(),
                       wind={"turbulence": level, "seed": seed}, **self.common)
                for level in turbulence.intensities for seed in turbulence.seeds])
        self._submit("run", jobs[:len(CASES)])
        return jobs

    def main_runs(self) -> None:
        """Stages 3-5; the laws identified by another law start when its no-failure run ends."""
        first = [job for ctrl in self.settings.controllers if ctrl not in IDENTIFIED_BY
                 for job in self._runs_of(ctrl, self.identifier)]
        if self.settings.monte_carlo is not None and not any(c in IDENTIFIED_BY for c in self.settings.controllers):
            first += self._monte_carlo({})
        run_jobs(self.executor, first, on_result=self._on_result)

    def detection_study(self) -> None:
        """Stage 7: the detection study into DIR/detection, flown by PI on the campaign's
        executor with the monitor and forgetting factor the campaign selected and otherwise
        the identifier's defaults (not the failure scenario's own identifier parameters: its
        arming time and the like are set for that flight's timeline); then its trade-off."""
        from .detection import FAILURE_CASES, run_detection_study, study_specs
        from .detection_cli import write_results

        ds = self.settings.detection
        identifier = {k.split(".", 1)[1]: v for k, v in self.identifier.items()}
        cases = ds.cases if ds.cases is not None else tuple(FAILURE_CASES)
        specs = study_specs(ds.flights, ds.per_case, ds.seed, ds.duration, cases, ds.turbulence)
        folder = self.out / "detection"
        summary = run_detection_study(folder, specs, "PI", self.settings.fmu_dir, identifier=identifier, store=True,
                                      executor=self.executor)
        for name, error in summary["errors"].items():
            self._progress({"name": name, "ok": False, "error": error, "wall_time": 0.0})
        records = json.loads((folder / "records.json").read_text())
        if not records:
            raise FtfcError("every flight of the detection stage failed")
        write_results(folder, summary, records, identifier, executor=self.executor)
        self.state.detection = str(folder.resolve())
        self.log(f"detection study: {len(records)} flights in {folder}")

    def _monte_carlo(self, indi: dict[str, Any]) -> list[Job]:
        return self._submit("montecarlo", monte_carlo_jobs(self.settings.monte_carlo, self.scenarios["failure"],
                                                           self.common, self.identifier, indi))

    def _on_result(self, res: dict[str, Any]) -> list[Job] | None:
        """Store a finished run; start what waited for it."""
        self._progress(res)
        group = self.groups.get(res["name"])
        if res["ok"]:
            if group == "coupling":
                self.state.coupling[res["name"]] = res["summary"].get("metrics", {})
            elif group == "turbulence":
                job = self.jobs[res["name"]]
                self.state.turbulence[res["name"]] = {
                    "controller": job.controller, "intensity": job.wind["turbulence"], "seed": job.wind["seed"],
                    "metrics": res["summary"].get("metrics", {})}
            elif group == "montecarlo":
                self.state.monte_carlo.append(res)
            else:
                self.state.runs[res["name"]] = RunRecord(res["summary"], res["final_estimates"], res["out"],
                                                         res.get("plot"))
        waiting = [c for c, source in IDENTIFIED_BY.items()
                   if c in self.settings.controllers and res["name"] == run_name(source, "nominal")]
        if not waiting:
            return None
        if not res["ok"]:
            raise FtfcError(f"the {res['name']} run failed: {', '.join(waiting)} has no control derivatives")
        self.state.indi_derivatives = {name: res["final_estimates"][name] for name in DERIVATIVES}
        indi = {f"controller.{k}": v for k, v in self.state.indi_derivatives.items()}
        more = [job for ctrl in waiting for job in self._runs_of(ctrl, {**self.identifier, **indi})]
        if self.settings.monte_carlo is not None:
            more += self._monte_carlo(indi)
        return more


def run_campaign(out: Path, workers: int | None = None, scheduler: str | None = None,
                 settings: CampaignSettings | None = None, executor: Executor | None = None,
                 log: Callable[[str], None] = print, report: bool = True) -> CampaignState:
    """Run the campaign into ``out``; return everything the report is made from."""
    st = settings or CampaignSettings()
    out = Path(out)
    if st.detection is not None and st.detection_dir is not None:
        raise FtfcError("campaign: fly a detection study or include an existing one, not both")
    if st.detection_dir is not None:
        from .report.detection import load_detection

        load_detection(st.detection_dir)     # fail before the runs on a bad folder
    (out / "runs").mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    build_project(st.fmu_dir, log=log)
    own = executor is None
    ex = executor or (DaskExecutor(scheduler) if scheduler else LocalExecutor(workers))
    try:
        campaign = Campaign(out, st, ex, log)
        campaign.t_start = t_start
        campaign.monitor_study(campaign.study_flights())
        campaign.main_runs()
        if st.detection is not None:
            campaign.detection_study()
    finally:
        if own:
            ex.close()
    state = campaign.state
    if st.detection_dir is not None:
        state.detection = str(Path(st.detection_dir).resolve())
    state.wall_time = time.perf_counter() - t_start
    write_json(state.to_json(), out / "campaign.json", indent=1)
    if report:
        from .report import write_report

        write_report(out, state)
        log(f"report: {out / 'index.html'}")
    log(f"campaign finished in {time.perf_counter() - t_start:.1f} s (runs {state.wall_time:.1f} s) with "
        f"{ex.workers} worker(s); {len(state.failed)} job(s) failed")
    return state
