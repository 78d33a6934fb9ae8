"""The detection study (issue 14): false alarms and detection of the identifier's monitors.

Randomized flights, each one scenario built from a seed (:func:`flight_raw`): trim at a
random altitude and airspeed of the envelope, then a random pilot program of
``ftfc.pilot`` segments (turns at 15-45 deg of bank held 10-30 s, climbs and descents,
airspeed changes of up to +-15 m/s flown with the airspeed loop, doublets and 3211s on p, q
or beta), flown with the airspeed loop or with thrust held (no airspeed assigned: then no
climbs, descents or airspeed changes and banks up to 30 deg only, since with the trim thrust
a 200 m climb or a long 45 deg turn bleeds the airspeed down towards the stall); sensor
noise on; still air or light turbulence. Each record keeps the lowest airspeed flown. A failure flight adds one case of
:data:`FAILURE_CASES` at a random time.

- **False alarms**: every covariance reset of a nominal flight, and every reset before the
  failure of a failure flight, per channel, divided by the flight hours flown.
- **Detection**: a failure is detected when a channel resets within ``detect_window`` s
  after it; the delay is that of the first reset; per case the probability, the median and
  95th percentile of the delay and how often each channel fired.

:func:`run_detection_study` runs the flights on local processes or a Dask cluster
(``ftfc.study.executor``) and writes every flight's record to ``records.json``;
:func:`summarize` computes both tables from the records (so the study's numbers can be
recomputed from what it stored); :func:`tradeoff` re-identifies the stored flights offline
for each target false-alarm rate (the trade-off curve), on the same executors.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from ftfc_fmus.common.atmosphere import G0
from ftfc_fmus.common.contract import CHANNELS, CONNECTIONS, IDENTIFIER_INPUTS
from ftfc_fmus.common.units import DEG

FAILURE_CASES: dict[str, dict[str, Any]] = {
    "hardover-aileron": {"mode": "hardover", "surface": "aileron", "offset": 0.28, "share": 0.5},
    "hardover-elevator": {"mode": "hardover", "surface": "elevator", "offset": -0.05, "share": 0.5},
    "hardover-rudder": {"mode": "hardover", "surface": "rudder", "offset": 0.1, "share": 0.5},
    "lock-aileron": {"mode": "lock", "surface": "aileron"},
    "loss-aileron": {"mode": "loss", "surface": "aileron", "factor": 0.5},
    "loss-elevator": {"mode": "loss", "surface": "elevator", "factor": 0.5},
    "loss-rudder": {"mode": "loss", "surface": "rudder", "factor": 0.5},
    "floating-aileron": {"mode": "floating", "surface": "aileron", "float_share": 0.5},
    "runaway-aileron": {"mode": "runaway", "surface": "aileron", "runaway_rate": 0.05},
}
"""The failure cases of the study (seed 000's hardover first); the actuators FMU's modes."""

SENSOR_NOISE = {"airframe.noise_rate": 0.001, "airframe.noise_angular_accel": 0.005,
                "airframe.noise_accel": 0.001, "airframe.noise_angle": 0.001,
                "airframe.noise_airspeed": 0.1, "airframe.noise_altitude": 1.0}
"""Sensor noise standard deviations of every study flight [rad/s, rad/s2, g, rad, m/s, m]."""


@dataclass(frozen=True)
class FlightSpec:
    """One study flight: its seed, duration [s], failure case (None: nominal) and wind."""

    seed: int
    duration: float = 120.0
    case: str | None = None
    turbulence: str | None = None


def _event(rng: np.random.Generator, t: float, heading: float, h: float, V: float,
           airspeed_loop: bool) -> tuple[list[dict[str, Any]], float, float, float, float]:
    """One random pilot event starting at t: its segments, the time it ends and the heading
    [deg], altitude and airspeed it leaves."""
    kind = rng.choice(["turn", "altitude" if airspeed_loop else "turn", "airspeed" if airspeed_loop else "3211",
                       "doublet", "3211"])
    if kind == "turn":
        bank = float(rng.uniform(15.0, 45.0 if airspeed_loop else 30.0))
        hold = float(rng.uniform(10.0, 30.0))
        rate = G0 * math.tan(bank * DEG) / V / DEG           # deg/s in the held bank
        sign = 1.0 if rng.random() < 0.5 else -1.0
        heading = (heading + sign * (rate * hold + 0.5 * rate * 4.0)) % 360.0
        seg = {"type": "turn", "start": t, "heading_deg": heading, "bank_deg": bank,
               "direction": "right" if sign > 0 else "left"}
        return [seg], t + hold + 12.0, heading, h, V
    if kind == "altitude":
        h = float(np.clip(h + rng.choice([-1.0, 1.0]) * rng.uniform(100.0, 300.0), 800.0, 5000.0))
        return [{"type": "wings_level", "start": t, "altitude": h, "airspeed": V}], t + 30.0, heading, h, V
    if kind == "airspeed":
        V = float(np.clip(V + rng.uniform(-15.0, 15.0), 75.0, 120.0))
        return [{"type": "wings_level", "start": t, "airspeed": V}], t + 30.0, heading, h, V
    axis = str(rng.choice(["p", "q", "beta"]))
    amplitude = {"p": 5.0, "q": 2.0, "beta": 2.0}[axis] * float(rng.uniform(0.5, 1.5))
    width = float(rng.uniform(0.5, 1.0))
    seg = {"type": kind, "start": t, "axis": axis, "amplitude_deg": amplitude, "width": width,
           "base": "wings_level"}
    return [seg, {"type": "wings_level", "start": t + 8.0 * width}], t + 8.0 * width + 4.0, heading, h, V


def flight_raw(spec: FlightSpec) -> dict[str, Any]:
    """The scenario (as the parsed TOML) of one study flight."""
    rng = np.random.default_rng(spec.seed)
    h0 = h = float(rng.uniform(1000.0, 4000.0))
    V0 = V = float(rng.uniform(80.0, 110.0))
    airspeed_loop = bool(rng.random() < 0.5)
    first: dict[str, Any] = {"type": "wings_level", "start": 0.0, "altitude": h}
    if airspeed_loop:
        first["airspeed"] = V
    segments, t, heading = [first], 5.0 + float(rng.uniform(0.0, 5.0)), 0.0
    while t < spec.duration - 10.0:
        segs, t, heading, h, V = _event(rng, t, heading, h, V, airspeed_loop)
        segments += segs
    raw: dict[str, Any] = {
        "name": f"detection-{spec.seed}", "stop_time": spec.duration, "step_size": 0.01,
        "parameters": {"airframe.h0": h0, "airframe.V0": V0, "airframe.noise_seed": spec.seed, **SENSOR_NOISE},
        "pilot": {"segments": segments}, "record": {"interval": 0.01}}
    if spec.case is not None:
        raw["failure"] = {**FAILURE_CASES[spec.case], "time": failure_time(spec)}
    if spec.turbulence is not None:
        raw["wind"] = {"turbulence": spec.turbulence, "seed": spec.seed}
    return raw


def failure_time(spec: FlightSpec) -> float:
    """The failure time of a failure flight: uniform in [30 s, duration - 30 s] (own stream)."""
    rng = np.random.default_rng([spec.seed, 1])
    return round(float(rng.uniform(30.0, max(spec.duration - 30.0, 30.0))), 2)


@dataclass
class DetectionJob:
    """One study flight as an executor job: its record (reset times per channel)."""

    name: str
    spec: FlightSpec
    controller: str
    fmu_dir: str
    identifier: dict[str, Any] = field(default_factory=dict)
    store: str | None = None

    def execute(self) -> dict[str, Any]:
        """Run the flight; return the record of :func:`flight_record`. With ``store`` (a
        folder) the identifier's inputs are also written there as ``<name>.npz`` (time and
        one array per ``IDENTIFIER_INPUTS`` name), for :func:`reidentify_flight`."""
        from ..run import run_scenario
        from ..scenario import scenario_from_dict

        raw = flight_raw(self.spec)
        raw["parameters"].update({f"identifier.{k}": v for k, v in self.identifier.items()})
        sc = scenario_from_dict(raw, source=raw["name"])
        columns = identifier_input_columns()
        record = sorted({f"identifier.resets_{c}" for c in CHANNELS} | {"airframe.V"} | set(columns.values()))
        run = run_scenario(sc, controller=self.controller, out=None, fmu_dir=self.fmu_dir, build=False,
                           plots=False, record=record)
        res = run.results
        if self.store is not None:
            Path(self.store).mkdir(parents=True, exist_ok=True)
            np.savez_compressed(Path(self.store) / f"{self.name}.npz", time=np.asarray(res.time),
                                **{n: np.asarray(res[c]) for n, c in columns.items()})
        rec = flight_record(self.spec, res.time, {c: res[f"identifier.resets_{c}"] for c in CHANNELS})
        return {"record": {**rec, "V_min": float(np.min(res["airframe.V"]))}}


def identifier_input_columns() -> dict[str, str]:
    """Results column (``instance.variable``) feeding each identifier input in the system."""
    from ftfc_fmus.identifier.offline import input_columns

    names = [f"{src}.{var}" for src, var, dst, _ in CONNECTIONS if dst == "identifier"]
    return input_columns(names)


def reidentify_flight(path: Path | str, record: dict[str, Any], **settings: Any) -> dict[str, Any]:
    """The record of a stored flight (``<name>.npz``, :class:`DetectionJob` ``store``)
    re-identified offline with identifier ``settings``: the same flight, other monitors.
    (Offline the controller does not see the new resets; the flight is the one flown.)"""
    from ftfc_fmus.identifier.offline import identify

    data = np.load(path)
    out = identify(data["time"], {n: data[n] for n in IDENTIFIER_INPUTS}, **settings)
    spec = FlightSpec(record["seed"], record["duration"], record["case"], record["turbulence"])
    rec = flight_record(spec, out["time"], {c: out[f"resets_{c}"] for c in CHANNELS})
    return {**rec, "duration": record["duration"], "V_min": record.get("V_min")}


def flight_record(spec: FlightSpec, time: np.ndarray, resets: dict[str, np.ndarray]) -> dict[str, Any]:
    """What the study keeps of a flight: spec, hours flown, failure time, reset times per channel."""
    times = {c: [round(float(time[i]), 4) for i in np.flatnonzero(np.diff(r)) + 1] for c, r in resets.items()}
    return {"seed": spec.seed, "case": spec.case, "turbulence": spec.turbulence,
            "duration": float(time[-1] - time[0]),
            "failure_time": failure_time(spec) if spec.case else None, "resets": times}


def summarize(records: list[dict[str, Any]], detect_window: float = 10.0) -> dict[str, Any]:
    """Both tables from the flight records: false alarms per channel per flight hour (by wind
    condition) and, per failure case, detection probability, delay median / 95th percentile
    [s] and the fraction of detections in which each channel fired."""
    alarms: dict[str, dict[str, Any]] = {}
    cases: dict[str, dict[str, Any]] = {}
    for rec in records:
        tf = rec["failure_time"]
        wind = rec["turbulence"] or "still"
        a = alarms.setdefault(wind, {"hours": 0.0, "flights": 0, "seeds": [], "counts": dict.fromkeys(CHANNELS, 0)})
        a["hours"] += (rec["duration"] if tf is None else tf) / 3600.0
        a["flights"] += 1
        a["seeds"].append(rec["seed"])
        for c, ts in rec["resets"].items():
            a["counts"][c] += sum(1 for t in ts if tf is None or t <= tf)
        if tf is None:
            continue
        d = cases.setdefault(rec["case"], {"flights": 0, "delays": [], "fired": dict.fromkeys(CHANNELS, 0)})
        d["flights"] += 1
        after = {c: [t - tf for t in ts if tf < t <= tf + detect_window] for c, ts in rec["resets"].items()}
        fired = [c for c, ds in after.items() if ds]
        if fired:
            d["delays"].append(min(after[c][0] for c in fired))
            for c in fired:
                d["fired"][c] += 1
    for a in alarms.values():
        a["seeds"].sort()
        a["per_hour"] = {c: n / a["hours"] if a["hours"] else None for c, n in a["counts"].items()}
        a["total_per_hour"] = sum(a["counts"].values()) / a["hours"] if a["hours"] else None
    for d in cases.values():
        n = len(d["delays"])
        d["probability"] = n / d["flights"]
        d["delay_median"] = float(np.median(d["delays"])) if n else None
        d["delay_p95"] = float(np.percentile(d["delays"], 95)) if n else None
        d["fired"] = {c: k / n for c, k in d["fired"].items()} if n else {}
    lowest = [rec["V_min"] for rec in records if rec.get("V_min") is not None]
    return {"false_alarms": alarms, "detection": cases, "detect_window": detect_window,
            "V_min": min(lowest) if lowest else None}


def study_specs(n_nominal: int, n_per_case: int, seed: int = 0, duration: float = 120.0,
                cases: tuple[str, ...] = tuple(FAILURE_CASES), turbulence: tuple[str | None, ...] = (None,)
                ) -> list[FlightSpec]:
    """The flights of a study: n_nominal nominal flights per wind condition and n_per_case
    flights of each failure case (still air), seeds counted up from ``seed``."""
    specs = [FlightSpec(seed + i + 1000 * k, duration, None, w)
             for k, w in enumerate(turbulence) for i in range(n_nominal)]
    base = seed + 100_000
    specs += [FlightSpec(base + 1000 * j + i, duration, case) for j, case in enumerate(cases)
              for i in range(n_per_case)]
    return specs


def study_executor(workers: int | None = 1, scheduler: str | None = None):
    """The executor of a study: a Dask cluster at ``scheduler`` (``tcp://host:8786``), else
    ``workers`` local processes (``ftfc.study.executor``)."""
    from .executor import DaskExecutor, LocalExecutor

    return DaskExecutor(scheduler) if scheduler else LocalExecutor(workers)


def job_name(spec: FlightSpec) -> str:
    """The name of a study flight's job (and of its stored ``<name>.npz``)."""
    return f"flight-{spec.seed}-{spec.case or 'nominal'}-{spec.turbulence or 'still'}"


def run_detection_study(out: Path | str, specs: list[FlightSpec], controller: str = "PI",
                        fmu_dir: Path | str = "build/fmus", workers: int | None = 1,
                        identifier: dict[str, Any] | None = None, store: bool = False,
                        scheduler: str | None = None, executor: Any = None) -> dict[str, Any]:
    """Fly ``specs``; write records.json and summary.json into ``out``; return the summary
    (with the failed jobs' messages, if any). The flights run on ``executor`` when given (an
    ``ftfc.study.executor.Executor``, left open), else on the Dask cluster at ``scheduler``,
    else on ``workers`` local processes. ``store``: keep each flight's identifier inputs in
    ``out/flights/<job name>.npz`` (records name them; on Dask ``out`` must be a folder every
    worker can write to)."""
    from .executor import run_jobs

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [DetectionJob(job_name(s), s, controller, str(fmu_dir), dict(identifier or {}),
                         str((out / "flights").resolve()) if store else None) for s in specs]
    ex = executor or study_executor(workers, scheduler)
    try:
        results = run_jobs(ex, jobs)
    finally:
        if executor is None:
            ex.close()
    records = sorted(({**r["record"], "name": r["name"]} for r in results if r.get("ok")), key=lambda r: r["name"])
    errors = {r["name"]: r["error"] for r in results if not r.get("ok")}
    (out / "records.json").write_text(json.dumps(records, indent=1))
    summary = {**summarize(records), "errors": errors, "controller": controller,
               "identifier": identifier or {}, "workers": ex.workers}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary


TRADEOFF_RATES = (1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0)
"""Target false-alarm rates [per channel per hour] of the trade-off curve."""


@dataclass
class ReidentifyFlightJob:
    """One stored study flight re-identified offline with identifier ``settings`` (an
    executor job of the trade-off curve)."""

    name: str
    path: str
    record: dict[str, Any]
    settings: dict[str, Any]

    def execute(self) -> dict[str, Any]:
        """The flight's record under ``settings`` (:func:`reidentify_flight`)."""
        return {"record": reidentify_flight(self.path, self.record, **self.settings)}


def tradeoff_row(rate: float, records: list[dict[str, Any]]) -> dict[str, Any]:
    """One point of the trade-off curve from the flights re-identified at target ``rate``:
    false alarms per hour (all channels, all winds), detection probability over the failure
    flights, the median of the cases' median delays [s] and each case's numbers."""
    s = summarize(records)
    hours = sum(a["hours"] for a in s["false_alarms"].values())
    alarms = sum(sum(a["counts"].values()) for a in s["false_alarms"].values())
    delays = [d["delay_median"] for d in s["detection"].values() if d["delay_median"] is not None]
    flights = sum(d["flights"] for d in s["detection"].values())
    detected = sum(d["probability"] * d["flights"] for d in s["detection"].values())
    return {"false_alarms_per_hour_target": rate, "false_alarms_per_hour": alarms / hours if hours else None,
            "detection_probability": detected / flights if flights else None,
            "delay_median": float(np.median(delays)) if delays else None,
            "detection": {c: {k: d[k] for k in ("probability", "delay_median", "delay_p95")}
                          for c, d in s["detection"].items()}}


def reidentify_records(out: Path | str, records: list[dict[str, Any]], settings: list[dict[str, Any]],
                       executor: Any = None) -> list[list[dict[str, Any]]]:
    """The stored flights of ``records`` (``out/flights``) re-identified offline once per entry
    of ``settings``, all as one batch of :class:`ReidentifyFlightJob` on ``executor`` when
    given, else in this process; per entry, the new records in the order of ``records``.
    Raises FtfcError naming the first flight that failed."""
    from ..errors import FtfcError
    from .executor import execute_job, run_jobs

    flights = Path(out).resolve() / "flights"
    jobs = [ReidentifyFlightJob(f"{r['name']}@{k}", str(flights / f"{r['name']}.npz"), r, s)
            for k, s in enumerate(settings) for r in records]
    results = run_jobs(executor, jobs) if executor is not None else [execute_job(j) for j in jobs]
    failed = [r for r in results if not r["ok"]]
    if failed:
        raise FtfcError(f"re-identifying {failed[0]['name']} failed: {failed[0]['error']}")
    by_name = {r["name"]: r["record"] for r in results}
    return [[by_name[f"{r['name']}@{k}"] for r in records] for k in range(len(settings))]


def tradeoff(out: Path | str, records: list[dict[str, Any]], identifier: dict[str, Any],
             rates: tuple[float, ...] = TRADEOFF_RATES, executor: Any = None) -> list[dict[str, Any]]:
    """Per target rate ``false_alarms_per_hour``: the stored flights (``out/flights``)
    re-identified offline (:func:`reidentify_records`), one :func:`tradeoff_row` each.
    Offline the controller does not see the new resets: the flights are the ones flown."""
    from ..errors import FtfcError

    try:
        per_rate = reidentify_records(out, records, [{**identifier, "false_alarms_per_hour": r} for r in rates],
                                      executor)
    except FtfcError as exc:
        raise FtfcError(f"trade-off: {exc}") from None
    return [tradeoff_row(rate, recs) for rate, recs in zip(rates, per_rate)]
