"""What the coupling costs: RMS tracking errors of each controller on the validation flight
under Jacobi and Gauss-Seidel coupling at 0.01 s and 0.005 s communication steps (and
any others given with --steps).

    python benchmarks/coupling_table.py [--workers N] [--steps 0.01 0.005 ...] [--out docs/coupling.md]

12 runs by default (PI, ANDI, INDI x jacobi, gauss-seidel x 0.01, 0.005 s), in parallel processes. Every
run records the signals the metrics need at EVERY communication step (so the reference
model is exact at both step sizes) and is scored by ``ftfc.study.metrics.compute_metrics`` with the
scenario's reference_tau and failure time. Writes the Markdown table (deg/s, deg) and the
sentence on INDI into docs/coupling.md and prints the table.
"""

from __future__ import annotations

import argparse
import os
import time
from multiprocessing import Pool
from pathlib import Path
from typing import Any

from ftfc.cosim import COUPLINGS
from ftfc_fmus.common.units import DEG

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "validation.toml"
CONTROLLERS = ("PI", "ANDI", "INDI")
STEPS = (0.01, 0.005)
RECORD = ["pilot.p_ref", "pilot.q_ref", "pilot.beta_ref", "airframe.p", "airframe.q", "airframe.beta",
          "airframe.phi", "airframe.theta", "airframe.h"]


def one_run(job: tuple[str, str, float]) -> dict[str, Any]:
    """Run the validation scenario for (controller, coupling, step); metrics or the error."""
    from ftfc.errors import FtfcError
    from ftfc.run import run_scenario
    from ftfc.scenario import load_scenario
    from ftfc.study.metrics import compute_metrics

    controller, coupling, h = job
    sc = load_scenario(SCENARIO)
    sc.record_interval = None
    sc.record_signals = list(RECORD)
    t0 = time.perf_counter()
    try:
        run = run_scenario(sc, controller=controller, coupling=coupling, step_size=h, out=None, plots=False,
                           build=False)
    except FtfcError as exc:
        return {"job": job, "error": str(exc)}
    m = compute_metrics(run.results, sc.reference_tau, sc.failure_time)
    return {"job": job, "metrics": m, "wall": time.perf_counter() - t0}


KEYS = [(f"rms_{a}_error_{w}", a) for a in ("p", "q", "beta") for w in ("before", "after")]


def _cell(value: float | None) -> str:
    return "-" if value is None else f"{value / DEG:.3f}"


def table(results: list[dict[str, Any]]) -> str:
    """The Markdown table of the RMS errors (deg/s; sideslip deg)."""
    head = ("| controller | coupling | step [s] | e_p before [deg/s] | e_p after [deg/s] | e_q before [deg/s] "
            "| e_q after [deg/s] | e_beta before [deg] | e_beta after [deg] |")
    rows = [head, "|" + "---|" * 9]
    for r in results:
        c, cp, h = r["job"]
        if "error" in r:
            rows.append(f"| {c} | {cp} | {h:g} | run failed: {r['error']} |" + " |" * 5)
            continue
        m = r["metrics"]
        rows.append(f"| {c} | {cp} | {h:g} | " + " | ".join(_cell(m.get(k)) for k, _ in KEYS) + " |")
    return "\n".join(rows)


def _get(results, controller, coupling, h, key):
    for r in results:
        if r["job"] == (controller, coupling, h) and "metrics" in r:
            return r["metrics"].get(key)
    return None


def _ranking(results, coupling, h, key="rms_p_error_after") -> list[str] | None:
    vals = {c: _get(results, c, coupling, h, key) for c in CONTROLLERS}
    if any(v is None for v in vals.values()):
        return None
    return sorted(vals, key=vals.get)


def indi_sentence(results: list[dict[str, Any]], steps: tuple[float, ...] = STEPS) -> str:
    """The reading for INDI, written from the numbers (the runs at 0.01 and 0.005 s; the
    ranking over every step in ``steps``)."""
    key = "rms_p_error_after"
    j1, g1 = _get(results, "INDI", "jacobi", 0.01, key), _get(results, "INDI", "gauss-seidel", 0.01, key)
    j2 = _get(results, "INDI", "jacobi", 0.005, key)
    if None in (j1, g1, j2):
        return "INDI: not all INDI runs completed, so no reading (see the table)."
    change = (g1 - j1) / j1 * 100.0
    half = (j2 - j1) / j1 * 100.0
    text = (f"For INDI the RMS roll-rate error after the failure goes from {j1 / DEG:.3f} deg/s (Jacobi, 0.01 s) "
            f"to {g1 / DEG:.3f} deg/s with Gauss-Seidel coupling ({change:+.0f} %) and to {j2 / DEG:.3f} deg/s "
            f"with Jacobi at 0.005 s ({half:+.0f} %)")
    text += (". Gauss-Seidel keeps the 0.01 s step and only removes the delay on the forward path, so its "
             f"{abs(change):.0f} % is the price INDI pays for one communication step between the angular "
             "acceleration and surface positions it measures and the increment it commands")
    if abs(change - half) <= 2.0:
        text += "; halving the step (half that delay) gains about the same"
    others = []
    for c in ("PI", "ANDI"):
        a, b = _get(results, c, "jacobi", 0.01, key), _get(results, c, "gauss-seidel", 0.01, key)
        if a is not None and b is not None:
            others.append(f"{c} {(b - a) / a * 100.0:+.0f} %")
    if others:
        text += f" (the same switch to Gauss-Seidel: {', '.join(others)})"
    ranks = {(cp, h): _ranking(results, cp, h) for cp in COUPLINGS for h in steps}
    if all(r is not None for r in ranks.values()):
        first = next(iter(ranks.values()))
        if all(r == first for r in ranks.values()):
            text += (f". The ranking after the failure ({' < '.join(first)}) is the same under both couplings "
                     "and every step: the delayed coupling shifts INDI's numbers by a few per cent but does "
                     "not change the comparison of the laws; quote INDI (and ANDI) results with the coupling "
                     "and step they were made with.")
        else:
            text += (". The ranking after the failure changes with the coupling or step ("
                     + "; ".join(f"{cp} {h:g} s: {' < '.join(r)}" for (cp, h), r in ranks.items())
                     + "): the comparison of the laws depends on the coupling.")
    else:
        text += "."
    return text


def main() -> None:
    """Command line: run the cases and write docs/coupling.md."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--steps", type=float, nargs="+", default=list(STEPS),
                    help="communication steps [s]; must include 0.01 and 0.005 for the INDI reading")
    ap.add_argument("--out", default=str(ROOT / "docs" / "coupling.md"))
    args = ap.parse_args()
    from ftfc.build import DEFAULT_OUT, build_all

    build_all(DEFAULT_OUT, log=lambda m: None)
    steps = tuple(args.steps)
    jobs = [(c, cp, h) for c in CONTROLLERS for cp in COUPLINGS for h in steps]
    t0 = time.perf_counter()
    with Pool(args.workers) as pool:
        results = pool.map(one_run, jobs)
    wall = time.perf_counter() - t0
    tab = table(results)
    cmd = "" if steps == STEPS else " --steps " + " ".join(f"{h:g}" for h in steps)
    sentence = indi_sentence(results, steps)
    text = f"""# What the coupling costs

RMS tracking errors on the validation flight (`scenarios/validation.toml`: aileron hardover
at 70 s; "before" is [0, 70) s, "after" the 60 s from the failure on) for each controller
under delayed (Jacobi) and ordered (Gauss-Seidel) coupling at {", ".join(f"{h:g}" for h in steps)} s
communication steps. Roll and pitch rate errors are measured against the pilot command
through the scenario's first-order reference model (tau = 0.5 s, the same for every law),
sideslip against the command; definitions in [metrics.md](metrics.md). Each run records the
needed signals at every communication step. Made with `python benchmarks/coupling_table.py{cmd}`
({len(jobs)} runs, {args.workers} processes, {wall:.0f} s wall time).

{tab}

{sentence}
"""
    Path(args.out).write_text(text)
    print(tab)
    print()
    print(sentence)


if __name__ == "__main__":
    main()
