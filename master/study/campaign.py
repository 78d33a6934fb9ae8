"""``ftfc campaign``: the study of seed 000 in one command (the README's main job).

Stages (jobs run in parallel on local processes or a Dask cluster, ``ftfc.study.executor``):

1. the study flights: the validation scenario with the aileron hardover and without it, flown
   by the classical PI controller with the identifier's default settings (PI does not use the
   estimates, so these flights are the common data set of the monitor study);
2. the monitor study: forgetting factors x the three monitors, each re-identifying those same
   flights offline (``ftfc.study.monitor_study``); the best setting by the stated rule is selected;
3. the six runs {PI, ANDI, INDI} x {no failure, aileron hardover} with the selected identifier
   setting; INDI's fixed control derivatives are the ANDI no-failure run's final estimates
   (seed 000), so the INDI runs start when that run has finished;
4. the coupling study: each controller on the failure scenario under Gauss-Seidel at 0.01 s and
   Jacobi and Gauss-Seidel at 0.005 s (the six runs give Jacobi at 0.01 s);
5. optionally a Monte Carlo sweep of the hardover offset, failure time and controller, each
   run scored controllable or not (``campaign_jobs.controllable``);
6. the report (``ftfc.study.report``): DIR/index.html with figures, tables and metrics.csv/json.

Progress is printed as jobs finish; a failed job is reported and the others still complete.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from ftfc_fmus.common.contract import CHANNELS
from ftfc_fmus.controller.indi import DERIVATIVES

from ..build import DEFAULT_OUT, build_all
from ..errors import FtfcError
from ..results import write_json
from ..scenario import load_scenario
from .executor import DaskExecutor, Executor, LocalExecutor, run_jobs
from .metrics import metric_signals
from .monitor_study import LAMBDAS, MONITORS, select

ROOT_SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
CONTROLLERS = ("PI", "ANDI", "INDI")


@dataclass
class CampaignSettings:
    """What the campaign runs; defaults are the study of seed 000."""

    failure_scenario: Path = ROOT_SCENARIOS / "validation.toml"
    nominal_scenario: Path = ROOT_SCENARIOS / "validation-nofailure.toml"
    controllers: tuple[str, ...] = CONTROLLERS
    lambdas: tuple[float, ...] = LAMBDAS
    monitors: tuple[int, ...] = tuple(MONITORS)
    coupling_study: bool = True
    monte_carlo: dict[str, Any] | None = None
    stop_time: float | None = None
    fmu_dir: Path = DEFAULT_OUT
    extra: dict[str, Any] = field(default_factory=dict)


def _identifier_parameters(setting: dict[str, Any]) -> dict[str, Any]:
    params = {"identifier.monitor": setting["monitor"]}
    params.update({f"identifier.lambda_{c}": setting["lambda"] for c in CHANNELS})
    return params


def monte_carlo_jobs(spec: dict[str, Any], base: dict[str, Any], identifier: dict[str, Any],
                     indi: dict[str, Any]) -> list[dict[str, Any]]:
    """Jobs of the Monte Carlo sweep: offsets [rad] x failure times [s] x controllers."""
    offsets = spec.get("offsets", list(np.linspace(-0.35, 0.35, 8)))
    times = spec.get("failure_times", [None])
    controllers = spec.get("controllers", list(CONTROLLERS))
    jobs = []
    for i, (offset, tf, ctrl) in enumerate(itertools.product(offsets, times, controllers)):
        params = {**identifier, "actuators.failure_offset": float(offset)}
        if tf is not None:
            params["actuators.failure_time"] = float(tf)
        if ctrl == "INDI":
            params.update(indi)
        jobs.append({**base, "name": f"mc-{i:03d}-{ctrl}", "kind": "montecarlo", "controller": ctrl,
                     "parameters": params})
    return jobs


def run_campaign(out: Path, workers: int | None = None, scheduler: str | None = None,
                 settings: CampaignSettings | None = None, executor: Executor | None = None,
                 log: Callable[[str], None] = print, report: bool = True) -> dict[str, Any]:
    """Run the campaign into ``out``; return everything the report is made from."""
    st = settings or CampaignSettings()
    out = Path(out)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    build_all(st.fmu_dir, log=lambda m: None)
    failure = load_scenario(st.failure_scenario)
    load_scenario(st.nominal_scenario)  # fail early on a bad file
    if failure.failure_time is None:
        raise FtfcError(f"{st.failure_scenario}: the campaign's failure scenario has no [failure] time")
    base = {"fmu_dir": str(st.fmu_dir)}
    if st.stop_time is not None:
        base["stop_time"] = st.stop_time
    own = executor is None
    ex = executor or (DaskExecutor(scheduler) if scheduler else LocalExecutor(workers))
    state: dict[str, Any] = {"runs": {}, "monitor_study": [], "coupling": {}, "monte_carlo": [], "failed": []}
    n_done = [0]

    def progress(res: dict[str, Any]) -> None:
        n_done[0] += 1
        status = "ok" if res["ok"] else f"FAILED: {res['error']}"
        log(f"[{time.perf_counter() - t_start:6.1f} s] {res['name']}: {status} ({res['wall_time']:.1f} s)")
        if not res["ok"]:
            state["failed"].append({"name": res["name"], "error": res["error"]})

    try:
        # 1. the study flights: the failure flight and its no-failure twin (false alarms)
        study_out = out / "runs" / "study-PI-hardover"
        nominal_out = out / "runs" / "study-PI-nominal"
        studies = [{**base, "name": "study-PI-hardover", "kind": "run", "scenario": str(st.failure_scenario),
                    "controller": "PI", "out": str(study_out)},
                   {**base, "name": "study-PI-nominal", "kind": "run", "scenario": str(st.nominal_scenario),
                    "controller": "PI", "out": str(nominal_out)}]
        for res in run_jobs(ex, studies, on_result=progress):
            if not res["ok"]:
                raise FtfcError(f"the study flight {res['name']} failed: {res['error']}")
        # 2. the monitor study
        jobs = []
        # the scenario's own identifier settings (e.g. its calibration window) hold offline too
        scenario_ident = {k.split(".", 1)[1]: v for k, v in failure.parameters.items()
                          if k.startswith("identifier.")}
        for lam, mon in itertools.product(st.lambdas, st.monitors):
            jobs.append({**base, "name": f"monitor-{MONITORS[mon].replace(' ', '_')}-lambda{lam:g}",
                         "kind": "reidentify", "results": str(study_out / "results.csv"),
                         "nominal_results": str(nominal_out / "results.csv"),
                         "failure_time": failure.failure_time, "settings": {**scenario_ident, "monitor": mon, **{
                             f"lambda_{c}": lam for c in CHANNELS}}})
        rows = [r for r in run_jobs(ex, jobs, on_result=progress) if r["ok"]]
        for r in rows:
            r["monitor"] = r["settings"]["monitor"]
            r["lambda"] = r["settings"]["lambda_X"]
        if not rows:
            raise FtfcError("every monitor-study job failed")
        best = select(rows)
        state["monitor_study"] = sorted(rows, key=lambda r: (r["monitor"], r["lambda"]))
        state["selected"] = {"monitor": best["monitor"], "lambda": best["lambda"]}
        ident = _identifier_parameters(state["selected"])
        log(f"selected identifier setting: monitor {MONITORS[best['monitor']]}, lambda {best['lambda']:g}")
        # 3.-5. the six runs, the coupling study and the Monte Carlo sweep
        scen = {"failure": str(st.failure_scenario), "nominal": str(st.nominal_scenario)}
        from .report.page import PLOT_STRIDE, plot_columns

        plot = {"plot_columns": plot_columns(), "plot_stride": PLOT_STRIDE}
        first = []
        for ctrl in st.controllers:
            if ctrl == "INDI":
                continue
            for case, path in scen.items():
                name = f"{ctrl}-{case}"
                first.append({**base, **plot, "name": name, "kind": "run", "scenario": path, "controller": ctrl,
                              "parameters": dict(ident), "out": str(out / "runs" / name), "plots": False})
        indi_jobs: list[dict[str, Any]] = []

        def coupling_jobs(ctrl: str, params: dict[str, Any]) -> list[dict[str, Any]]:
            if not st.coupling_study:
                return []
            return [{**base, "name": f"coupling-{ctrl}-{c}-{h:g}", "kind": "run", "scenario": scen["failure"],
                     "controller": ctrl, "coupling": c, "step_size": h, "parameters": params,
                     "record": metric_signals()}
                    for c, h in (("gauss-seidel", 0.01), ("jacobi", 0.005), ("gauss-seidel", 0.005))]

        for ctrl in st.controllers:
            if ctrl != "INDI":
                first += coupling_jobs(ctrl, dict(ident))

        def after(res: dict[str, Any]) -> list[dict[str, Any]] | None:
            progress(res)
            if res["ok"]:
                _store(state, res)
            if res["name"] == "ANDI-nominal" and "INDI" in st.controllers:
                if not res["ok"]:
                    raise FtfcError("the ANDI no-failure run failed: INDI has no control derivatives")
                derivs = {name: res["final_estimates"][name] for name in DERIVATIVES}
                state["indi_derivatives"] = derivs
                indi = {f"controller.{k}": v for k, v in derivs.items()}
                more = []
                for case, path in scen.items():
                    name = f"INDI-{case}"
                    more.append({**base, **plot, "name": name, "kind": "run", "scenario": path, "controller": "INDI",
                                 "parameters": {**ident, **indi}, "out": str(out / "runs" / name), "plots": False})
                more += coupling_jobs("INDI", {**ident, **indi})
                if st.monte_carlo is not None:
                    more += monte_carlo_jobs(st.monte_carlo, {**base, "scenario": scen["failure"]}, ident, indi)
                indi_jobs.extend(more)
                return more
            return None

        run_jobs(ex, first, on_result=after)
    finally:
        if own:
            ex.close()
    state["wall_time"] = time.perf_counter() - t_start
    state["workers"] = ex.workers
    state["failure_time"] = failure.failure_time
    state["reference_tau"] = failure.reference_tau
    state["scenarios"] = {"failure": str(st.failure_scenario), "nominal": str(st.nominal_scenario)}
    saved = {**state, "runs": {n: {k: v for k, v in r.items() if k != "plot"} for n, r in state["runs"].items()}}
    write_json(saved, out / "campaign.json", indent=1)
    if report:
        from .report.page import write_report

        write_report(out, state)
        log(f"report: {out / 'index.html'}")
    log(f"campaign finished in {time.perf_counter() - t_start:.1f} s (runs {state['wall_time']:.1f} s) with "
        f"{ex.workers} worker(s); {len(state['failed'])} job(s) failed")
    return state


def _store(state: dict[str, Any], res: dict[str, Any]) -> None:
    name = res["name"]
    if name.startswith("coupling-"):
        state["coupling"][name] = res["summary"].get("metrics", {})
    elif name.startswith("mc-"):
        state["monte_carlo"].append(res)
    else:
        state["runs"][name] = {"summary": res["summary"], "final_estimates": res["final_estimates"],
                               "out": res["out"], "plot": res.get("plot")}
