"""``ftfc detection``: the detection study (``ftfc.study.detection``) as a results folder.

Writes into ``--out``: ``records.json`` (one record per flight, reset times per channel),
``summary.json`` (both tables, recomputable from the records by ``summarize``),
``flights/<name>.npz`` (each flight's identifier inputs), ``tables.md``, ``tradeoff.json``
and ``tradeoff.png`` (false alarms per flight hour and detection delay as the target rate
``false_alarms_per_hour`` is varied, the SAME stored flights re-identified offline for each
rate: the controller does not see the new resets, the flights are the ones flown) and a
small ``index.html``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from ftfc_fmus.common.contract import CHANNELS

from ..errors import FtfcError
from .detection import FAILURE_CASES, reidentify_flight, run_detection_study, study_specs, summarize

TRADEOFF_RATES = (1e-3, 1e-2, 1e-1, 1.0, 10.0)
"""Target false-alarm rates [per channel per hour] of the trade-off curve."""


def tables_markdown(summary: dict[str, Any]) -> str:
    """Both tables of a study summary as Markdown."""
    lines = ["| wind | hours | flights | " + " | ".join(CHANNELS) + " | all |",
             "|---|---|---|" + "---|" * (len(CHANNELS) + 1)]
    for wind, a in summary["false_alarms"].items():
        rates = " | ".join(f"{a['per_hour'][c]:.2f}" for c in CHANNELS)
        lines.append(f"| {wind} | {a['hours']:.2f} | {a['flights']} | {rates} | {a['total_per_hour']:.2f} |")
    lines += ["", f"Detection within {summary['detect_window']:g} s:", "",
              "| case | flights | probability | delay median [s] | delay p95 [s] | channels fired |",
              "|---|---|---|---|---|---|"]
    for case, d in summary["detection"].items():
        med = "-" if d["delay_median"] is None else f"{d['delay_median']:.2f}"
        p95 = "-" if d["delay_p95"] is None else f"{d['delay_p95']:.2f}"
        fired = " ".join(f"{c} {f:.0%}" for c, f in d["fired"].items() if f)
        lines.append(f"| {case} | {d['flights']} | {d['probability']:.0%} | {med} | {p95} | {fired} |")
    return "\n".join(lines) + "\n"


def tradeoff(out: Path, records: list[dict[str, Any]], identifier: dict[str, Any],
             rates: tuple[float, ...] = TRADEOFF_RATES) -> list[dict[str, Any]]:
    """Per target rate: the stored flights re-identified offline; false alarms per hour (all
    channels, all winds) and detection probability / median delay over the failure flights."""
    rows = []
    for rate in rates:
        recs = [reidentify_flight(out / "flights" / f"{r['name']}.npz", r,
                                  **{**identifier, "false_alarms_per_hour": rate}) for r in records]
        s = summarize(recs)
        hours = sum(a["hours"] for a in s["false_alarms"].values())
        alarms = sum(sum(a["counts"].values()) for a in s["false_alarms"].values())
        delays = [d["delay_median"] for d in s["detection"].values() if d["delay_median"] is not None]
        flights = sum(d["flights"] for d in s["detection"].values())
        detected = sum(d["probability"] * d["flights"] for d in s["detection"].values())
        rows.append({"false_alarms_per_hour_target": rate, "false_alarms_per_hour": alarms / hours if hours else None,
                     "detection_probability": detected / flights if flights else None,
                     "delay_median": float(np.median(delays)) if delays else None,
                     "detection": {c: {k: d[k] for k in ("probability", "delay_median", "delay_p95")}
                                   for c, d in s["detection"].items()}})
    return rows


def tradeoff_figure(rows: list[dict[str, Any]], path: Path) -> None:
    """Detection delay (median over the cases) and measured false alarms against the target rate."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    fa = [r["false_alarms_per_hour"] or 0.0 for r in rows]
    delay = [r["delay_median"] if r["delay_median"] is not None else math.nan for r in rows]
    ax.plot(fa, delay, "o-")
    for r, x, y in zip(rows, fa, delay):
        ax.annotate(f"target {r['false_alarms_per_hour_target']:g}/h", (x, y), fontsize=7)
    ax.set_xlabel("measured false alarms per flight hour (all channels)")
    ax.set_ylabel("median detection delay over the cases [s]")
    ax.set_title("Detection delay against false-alarm rate")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_results(out: Path, summary: dict[str, Any], records: list[dict[str, Any]],
                  identifier: dict[str, Any]) -> list[dict[str, Any]]:
    """tables.md, tradeoff.json, tradeoff.png and index.html of a flown study in ``out``."""
    (out / "tables.md").write_text(tables_markdown(summary))
    rows = tradeoff(out, records, identifier)
    (out / "tradeoff.json").write_text(json.dumps(rows, indent=1))
    tradeoff_figure(rows, out / "tradeoff.png")
    (out / "index.html").write_text(
        "<!doctype html><html><head><meta charset='utf-8'><title>ftfc detection study</title></head><body>"
        "<h1>Detection study</h1><pre>" + tables_markdown(summary) + "</pre>"
        "<img src='tradeoff.png' alt='trade-off'><p>records.json, summary.json, tradeoff.json</p></body></html>")
    return rows


def identifier_settings(pairs: list[str]) -> dict[str, Any]:
    """``NAME=VALUE`` identifier settings (``--set``), values read as ``ftfc run --set`` reads
    them, typed by the identifier's parameter table and checked by its ``settings``."""
    from ftfc_fmus.identifier.model import PARAMETERS, settings

    from ..cli import set_value
    from ..scenario import parameter_value

    out: dict[str, Any] = {}
    for pair in pairs:
        name, sep, text = pair.partition("=")
        if not sep or name not in PARAMETERS:
            raise FtfcError(f"--set {pair!r}: expected NAME=VALUE with NAME an identifier parameter")
        out[name] = parameter_value(PARAMETERS[name].kind, set_value(pair, text), f"--set {name}")
    try:
        settings(**out)
    except ValueError as exc:
        raise FtfcError(f"--set: {exc}") from None
    return out


def _cmd_detection(args) -> int:
    from ..build import build_project

    build_project(Path(args.fmu_dir), log=lambda m: None)
    n = args.flights if args.hours is None else max(1, math.ceil(args.hours * 3600.0 / args.duration))
    winds = (None, args.turbulence) if args.turbulence else (None,)
    specs = study_specs(n, args.per_case, args.seed, args.duration, tuple(FAILURE_CASES), winds)
    out = Path(args.out)
    identifier = identifier_settings(args.set)
    summary = run_detection_study(out, specs, args.controller, args.fmu_dir, args.workers, identifier, store=True)
    records = json.loads((out / "records.json").read_text())
    write_results(out, summary, records, identifier)
    print(tables_markdown(summary), end="")
    print(f"errors: {summary['errors'] or 'none'}; results in {out}/index.html")
    return 0 if not summary["errors"] else 1


def add_parser(sub) -> None:
    """Add ``detection`` to the ``ftfc`` subcommands."""
    from ..build import DEFAULT_OUT

    p = sub.add_parser("detection", help="detection study: randomized flights, false alarms, detection, trade-off")
    p.add_argument("--out", default="out/detection", help="results folder (default out/detection)")
    p.add_argument("--flights", type=int, default=20, help="nominal flights per wind condition (default 20)")
    p.add_argument("--hours", type=float, help="nominal flight hours per wind condition (overrides --flights)")
    p.add_argument("--per-case", type=int, default=3, dest="per_case", help="flights per failure case (default 3)")
    p.add_argument("--duration", type=float, default=120.0, help="length of each flight [s] (default 120)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--turbulence", choices=("light",), help="also fly the nominal flights in this turbulence")
    p.add_argument("--controller", default="PI")
    p.add_argument("--fmu-dir", default=str(DEFAULT_OUT), dest="fmu_dir")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="identifier parameter for every flight (e.g. P0=1e12); repeatable")
    p.set_defaults(func=_cmd_detection)
