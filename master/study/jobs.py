"""The kinds of campaign job a worker executes (see ftfc.study.executor)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from ftfc_fmus.common.contract import ESTIMATES

from ..results import read_csv
from .metrics import metric_signals
from .monitor_study import cruise_window, score


def run_job(job: dict[str, Any]) -> dict[str, Any]:
    """One scenario run; writes results into job["out"] when given; returns the summary and
    the identifier's final estimates."""
    from ..run import run_scenario

    run = run_scenario(job["scenario"], controller=job.get("controller"), out=job.get("out"),
                       coupling=job.get("coupling"), step_size=job.get("step_size"),
                       stop_time=job.get("stop_time"), record=job.get("record"),
                       parameters=job.get("parameters"), fmu_dir=job["fmu_dir"], build=False,
                       plots=job.get("plots", False))
    final = {name: float(run.results[f"identifier.{name}"][-1]) for name in ESTIMATES
             if f"identifier.{name}" in run.results}
    out = {"summary": run.summary, "final_estimates": final, "out": job.get("out")}
    if job.get("plot_columns"):
        # what the report draws, every plot_stride-th recorded sample (the whole file is on disk)
        stride = int(job.get("plot_stride", 1))
        res = run.results
        out["plot"] = {name: res[name][::stride].copy() for name in ["time", *job["plot_columns"]] if name in res}
    return out


def reidentify_job(job: dict[str, Any]) -> dict[str, Any]:
    """Offline re-identification of a recorded failure run (and its no-failure twin) with
    other identifier settings, scored by ``monitor_study.score``."""
    from ftfc_fmus.identifier.model import PARAMETERS
    from ftfc_fmus.identifier.offline import identify, input_columns

    def run(path: str) -> tuple[Any, dict[str, np.ndarray]]:
        res = read_csv(Path(path))
        cols = input_columns(list(res.names))
        return res, identify(res.time, {k: res[c] for k, c in cols.items()}, **job["settings"])

    res, ident = run(job["results"])
    nominal = run(job["nominal_results"])[1] if job.get("nominal_results") else None
    cruise = cruise_window(res.time, res["pilot.p_ref"], res["pilot.q_ref"], res["pilot.beta_ref"],
                           after=job["failure_time"])
    calibration_end = job["settings"].get("calibration_end", PARAMETERS["calibration_end"][1])
    s = score(ident, job["failure_time"], cruise, calibration_end, nominal)
    return {"settings": job["settings"], "score": s, "cruise": cruise}


def monte_carlo_job(job: dict[str, Any]) -> dict[str, Any]:
    """One Monte Carlo run: metrics only, scored controllable or not (see campaign.py)."""
    out = run_job({**job, "out": None, "record": metric_signals()})
    m = out["summary"].get("metrics", {})
    return {"summary": {"metrics": m, "wall_time": out["summary"]["wall_time"]}, "controllable":
            controllable(m), "parameters": job.get("parameters"), "controller": job.get("controller")}


def controllable(metrics: dict[str, Any]) -> bool:
    """Controllable: after the failure the bank stays within 60 deg, the altitude loss is below
    300 m and the aircraft recovers (bank and rates back in the band, see ftfc.study.metrics)."""
    peak_bank = metrics.get("peak_bank_after", metrics.get("peak_bank"))
    loss = metrics.get("altitude_loss")
    recovered = metrics.get("time_to_recover")
    ok = (peak_bank is not None and peak_bank < math.radians(60.0)
          and loss is not None and loss < 300.0 and recovered is not None and np.isfinite(recovered))
    return bool(ok)


JOB_KINDS = {"run": run_job, "reidentify": reidentify_job, "montecarlo": monte_carlo_job}
