"""Issue 14's checks as one detection study: flight hours, the hardover set, other settings.

    python benchmarks/detection_checks.py [--hours 10] [--light-hours 5] [--hardovers 40]
        [--per-case 8] [--workers 2] [--out out/detection-checks]
        [--offline process_noise=30,P0=1e6 ...]

Flies, with PI and the identifier's defaults (sensor noise on, 120 s flights):
``--hours`` of randomized nominal flight in still air (seeds 2000...), ``--light-hours`` in
light turbulence (seeds 3000...), ``--hardovers`` aileron hardovers of seed 000's values
(seeds 102000...) and ``--per-case`` flights of every other failure case (seeds 152000...),
stores every flight (``ftfc detection``'s folder: records.json, summary.json, flights/,
tables.md, trade-off, index.html), then re-identifies the stored flights offline for each
``--offline`` setting (comma-separated NAME=VALUE; the flights are the ones flown, the
controller does not see the new resets) and prints, per setting, the false alarms per
channel and wind, the flights with an alarm and the detection table. 2026-12-17 on 2 cores:
554 flights in 1243 s, the trade-off's 2770 re-identifications in 1414 s, 255 s per offline
setting.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from ftfc.build import DEFAULT_OUT, build_all
from ftfc.errors import FtfcError
from ftfc.study.detection import FAILURE_CASES, reidentify_records, run_detection_study, study_specs, summarize
from ftfc.study.detection_cli import identifier_settings, tables_markdown, write_results
from ftfc.study.executor import LocalExecutor


def check_specs(hours: float, light_hours: float, hardovers: int, per_case: int, duration: float = 120.0):
    """The flights of the checks (seeds as documented in docs/identifier.md)."""
    n_still, n_light = (math.ceil(h * 3600.0 / duration) for h in (hours, light_hours))
    specs = study_specs(n_still, 0, seed=2000, duration=duration)
    specs += study_specs(n_light, 0, seed=2000, duration=duration, turbulence=(None, "light"))[n_light:]
    specs += study_specs(0, hardovers, seed=2000, duration=duration, cases=("hardover-aileron",))
    others = tuple(c for c in FAILURE_CASES if c != "hardover-aileron")
    return specs + study_specs(0, per_case, seed=52000, duration=duration, cases=others)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=10.0)
    ap.add_argument("--light-hours", type=float, default=5.0, dest="light_hours")
    ap.add_argument("--hardovers", type=int, default=40)
    ap.add_argument("--per-case", type=int, default=8, dest="per_case")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="out/detection-checks")
    ap.add_argument("--offline", action="append", default=[], metavar="NAME=VALUE,...")
    args = ap.parse_args()
    build_all(DEFAULT_OUT, log=lambda m: None)
    out, specs = Path(args.out), check_specs(args.hours, args.light_hours, args.hardovers, args.per_case)
    settings = [identifier_settings(s.split(",")) for s in args.offline]
    print(f"{len(specs)} flights into {out}", flush=True)
    with LocalExecutor(args.workers) as ex:
        summary = run_detection_study(out, specs, "PI", DEFAULT_OUT, store=True, executor=ex)
        records = json.loads((out / "records.json").read_text())
        write_results(out, summary, records, {}, executor=ex)
        print("defaults, flown; failed flights:", summary["errors"] or "none")
        print(tables_markdown(summary))
        try:
            offline = reidentify_records(out, records, settings, ex)
        except FtfcError as exc:
            raise SystemExit(str(exc)) from None
        for s, recs in zip(settings, offline):
            print(f"offline {s}:")
            print(tables_markdown(summarize(recs)))


if __name__ == "__main__":
    main()
