"""Make the figures of docs/scenarios.md from a real run of the validation scenario.

    python docs/make_figures.py [--controller PI] [--out docs]

Writes docs/validation-ground-track.png: the ground track with the pilot segments and the
failure marked (left), bank angle, heading and altitude against time with the segments
shaded (right). Degrees at this edge only.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from ftfc_fmus.common.units import DEG

ROOT = Path(__file__).resolve().parent.parent
COLOURS = {"wings_level": "#ffffff", "3211": "#fde0c5", "doublet": "#fde0c5", "turn": "#d6e9f8",
           "hands_off": "#e4f2dc", "stick": "#eeeeee"}


def ground_track_figure(scenario: Path, controller: str, out: Path) -> Path:
    """Run ``scenario`` with ``controller`` and write the ground-track figure into ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from ftfc.run import run_scenario

    run = run_scenario(scenario, controller=controller, out=None, plots=False)
    r, sc = run.results, run.scenario
    t = r.time
    segs = sc.pilot["p_ref"].source.segments
    ends = [s.start for s in segs[1:]] + [float(t[-1])]
    east, north = r["airframe.y_e"] / 1000.0, r["airframe.x_n"] / 1000.0

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5.2), gridspec_kw={"width_ratios": [1, 1.35]})
    ax.plot(east, north, color="k", lw=1.2)
    for seg in segs:
        i = int(np.searchsorted(t, seg.start - 1e-9))
        if seg.kind in ("turn", "hands_off") or seg is segs[0]:
            ax.plot(east[i], north[i], "o", ms=4, color="tab:blue")
            label = {"turn": f"{'R' if (seg.direction == 'right' or (seg.heading_change or 0) > 0) else 'L'} turn",
                     "hands_off": "hands off"}.get(seg.kind, "start")
            ax.annotate(f"{label} {seg.start:g} s", (east[i], north[i]), textcoords="offset points",
                        xytext=(6, -10), fontsize=8, color="tab:blue")
    if sc.failure_time is not None and sc.failure.get("mode", 0) != 0:
        i = int(np.searchsorted(t, sc.failure_time - 1e-9))
        ax.plot(east[i], north[i], "X", ms=10, color="tab:red")
        ax.annotate(f"aileron hardover {sc.failure_time:g} s", (east[i], north[i]), textcoords="offset points",
                    xytext=(-10, 8), ha="right", fontsize=8, color="tab:red")
    ax.set_xlabel("east [km]")
    ax.set_ylabel("north [km]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, lw=0.4)
    ax.set_title(f"ground track ({controller}, start heading north)")

    for seg, end in zip(segs, ends):
        bx.axvspan(seg.start, end, color=COLOURS[seg.kind], lw=0)
    bx.plot(t, r["airframe.phi"] / DEG, label="bank phi [deg]", color="tab:blue")
    bx.plot(t, np.unwrap(r["airframe.psi"]) / DEG / 10.0, label="heading psi [10 deg]", color="tab:green")
    bx.plot(t, r["airframe.h"] - 2000.0, label="altitude h - 2000 [m]", color="tab:purple")
    if sc.failure_time is not None and sc.failure.get("mode", 0) != 0:
        bx.axvline(sc.failure_time, color="tab:red", ls="--", lw=1, label="failure")
    for kind, colour in (("3211", COLOURS["3211"]), ("turn", COLOURS["turn"]), ("hands_off", COLOURS["hands_off"])):
        bx.axvspan(0, 0, color=colour, label=f"segment: {kind}")
    bx.set_xlabel("time [s]")
    bx.set_xlim(t[0], t[-1])
    bx.grid(True, lw=0.4)
    bx.legend(loc="lower left", fontsize=7, ncol=2)
    bx.set_title("pilot timeline (white: wings level)")
    fig.suptitle(f"{sc.name}: {sc.description}", fontsize=9)
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    path = out / "validation-ground-track.png"
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def main() -> None:
    """Command line: write the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "validation.toml"))
    ap.add_argument("--controller", default="PI")
    ap.add_argument("--out", default=str(ROOT / "docs"))
    args = ap.parse_args()
    path = ground_track_figure(Path(args.scenario), args.controller, Path(args.out))
    print(f"{path}: {path.stat().st_size / 1000:.0f} kB")


if __name__ == "__main__":
    main()
