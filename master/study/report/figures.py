"""The campaign report's figures: one function per figure, each drawing from the runs'
recorded columns and writing one PNG (degrees at this edge, labelled).

Nothing here computes physics: the expected post-failure derivatives of graph 2 come in
from the actuators' failure model (``ftfc_fmus.actuators.model.expected_derivatives``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from ftfc_fmus.common.contract import CHANNELS
from ftfc_fmus.common.surfaces import SPLIT_SURFACES, SURFACES_OF
from ftfc_fmus.common.units import DEG

from ..jobs import run_name

RUN_COLUMNS = [
    "airframe.x_n", "airframe.y_e", "airframe.h", "airframe.phi", "airframe.theta",
    "airframe.p", "airframe.q", "airframe.beta",
    "pilot.p_ref", "pilot.q_ref", "pilot.beta_ref",
    "actuators.de", "actuators.da", "actuators.dr", "actuators.de_m", "actuators.da_m", "actuators.dr_m",
    "controller.de_cmd", "controller.da_cmd", "controller.dr_cmd",
    *(f"actuators.{s}" for s in SPLIT_SURFACES if s != "dr"),
]
DERIV_PLOT = ("Cl_da", "Cl_0", "Cn_da", "Cn_0", "CY_da", "CY_0", "Cl_p", "Cm_de", "Cn_dr", "Cm_q")
PLOT_STRIDE = 5
"""The figures draw every 5th recorded sample (20 Hz at the default 0.01 s record interval)."""
DPI = 80
Data = dict[str, dict[str, np.ndarray]]


def plot_columns() -> list[str]:
    """The recorded signals the report's figures draw."""
    return (RUN_COLUMNS
            + [f"identifier.{k}_{c}" for c in CHANNELS for k in ("metric", "threshold", "resets")]
            + [f"identifier.{n}" for n in DERIV_PLOT])


def _pyplot():
    # late: matplotlib takes seconds to import, and the campaign imports this module for plot_columns
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> str:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    _pyplot().close(fig)
    return path.name


def monitor_figure(out: Path, data: Data, failure_time: float) -> str | None:
    """Graph 1: the selected monitor metric, its threshold and the resets per channel, in the
    first failure run that has the identifier in the loop (ANDI, else PI, else INDI)."""
    run = next((n for n in (run_name(c, "failure") for c in ("ANDI", "PI", "INDI")) if n in data), None)
    if run is None:
        return None
    d = data[run]
    plt = _pyplot()
    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    for ax, c in zip(axes.T.ravel(), CHANNELS):
        m, thr, rs = (d.get(f"identifier.{k}_{c}") for k in ("metric", "threshold", "resets"))
        if m is None:
            continue
        ax.semilogy(d["time"], np.maximum(m, 1e-12), label=f"metric {c}")
        if thr is not None:
            ax.semilogy(d["time"], np.maximum(thr, 1e-12), "--", label="threshold")
        if rs is not None:
            for t_r in d["time"][np.flatnonzero(np.diff(rs) > 0) + 1]:
                ax.axvline(t_r, color="r", lw=0.8)
        ax.axvline(failure_time, color="k", ls=":", lw=1)
        ax.set_title(f"channel {c}" + (" (red: covariance resets)" if c == "X" else ""), fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(f"Monitor metric, thresholds and resets ({run}; failure at {failure_time:g} s, dotted)")
    return _save(fig, out / "fig_monitor.png")


def derivatives_figure(out: Path, data: Data, failure_time: float, truth: dict[str, float],
                       expected: dict[str, float]) -> str | None:
    """Graph 2: the identified derivatives of the ANDI runs against the truth and against
    ``expected``, what the failure leaves (drawn from the failure time on)."""
    fail, nominal = run_name("ANDI", "failure"), run_name("ANDI", "nominal")
    if fail not in data:
        return None
    plt = _pyplot()
    fig, axes = plt.subplots(5, 2, figsize=(11, 11), sharex=True)
    for ax, name in zip(axes.ravel(), DERIV_PLOT):
        for run, style in ((fail, "-"), (nominal, ":")):
            y = data.get(run, {}).get(f"identifier.{name}")
            if y is not None:
                ax.plot(data[run]["time"], y, style, label=run)
        ax.axhline(truth[name], color="g", lw=1, label="truth")
        if name in expected:
            ax.hlines(expected[name], failure_time, data[fail]["time"][-1], colors="r", lw=1,
                      label="after failure ([AE4311] eq. 1.4)")
        ax.axvline(failure_time, color="k", ls=":", lw=1)
        lo, hi = sorted((truth[name], expected.get(name, truth[name])))
        span = max(abs(hi - lo), abs(truth[name]), 0.02)
        ax.set_ylim(lo - span, hi + span)
        ax.set_title(name, fontsize=9)
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle("Convergence of identified derivatives (ANDI runs) against the airframe's truth")
    return _save(fig, out / "fig_derivatives.png")


def trajectories_figure(out: Path, data: Data, failure_time: float, controllers: tuple[str, ...]) -> str:
    """Graph 3: ground track, altitude and a 3-D view of every run."""
    plt = _pyplot()
    fig = plt.figure(figsize=(13, 9))
    ax_gt, ax_h = fig.add_subplot(2, 2, 1), fig.add_subplot(2, 2, 2)
    ax_3d = fig.add_subplot(2, 1, 2, projection="3d")
    for ctrl in controllers:
        for case, style in (("nominal", ":"), ("failure", "-")):
            label = run_name(ctrl, case)
            d = data.get(label)
            if d is None or "airframe.x_n" not in d:
                continue
            east, north, h = d["airframe.y_e"] / 1000, d["airframe.x_n"] / 1000, d["airframe.h"]
            ax_gt.plot(east, north, style, label=label)
            ax_h.plot(d["time"], h, style, label=label)
            ax_3d.plot(east, north, h, style, label=label)
    ax_gt.set(xlabel="east [km]", ylabel="north [km]", title="ground track")
    ax_gt.set_aspect("equal", adjustable="datalim")
    ax_gt.grid(True)
    if ax_gt.lines:     # an empty campaign has no runs to name
        ax_gt.legend(fontsize=7)
    ax_h.axvline(failure_time, color="k", ls=":", lw=1)
    ax_h.set(xlabel="time [s]", ylabel="altitude [m]", title="altitude")
    ax_h.grid(True)
    ax_3d.set(xlabel="east [km]", ylabel="north [km]", zlabel="altitude [m]", title="3-D view")
    return _save(fig, out / "fig_trajectories.png")


def surfaces_figure(out: Path, d: dict[str, np.ndarray], ctrl: str, failure_time: float) -> str:
    """Graph 4 of one controller's failure run: surfaces applied, measured and commanded
    (left) and the responses against the pilot's references (right)."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 2, figsize=(12, 8), sharex=True)
    rows = (("de", "q", "q_ref", "deg/s"), ("da", "p", "p_ref", "deg/s"), ("dr", "beta", "beta_ref", "deg"))
    for row, (s, sig, ref, unit) in enumerate(rows):
        ax = axes[row, 0]
        for name, style, label in ((f"actuators.{s}", "-", "applied"), (f"actuators.{s}_m", "--", "measured"),
                                   (f"controller.{s}_cmd", ":", "commanded"),
                                   *((f"actuators.{h}", "-", f"{h} applied") for h in SURFACES_OF[s] if h != s)):
            if name in d:
                half = name.endswith(("left", "right"))
                ax.plot(d["time"], d[name] / DEG, style, label=label, lw=0.8 if half else 1.5)
        ax.set_ylabel(f"{s} [deg]")
        ax = axes[row, 1]
        if f"pilot.{ref}" in d:
            ax.plot(d["time"], d[f"pilot.{ref}"] / DEG, ":", label=f"{ref} (pilot)")
        if f"airframe.{sig}" in d:
            ax.plot(d["time"], d[f"airframe.{sig}"] / DEG, "-", label=sig)
        ax.set_ylabel(f"{sig} [{unit}]")
        for ax in axes[row]:
            ax.axvline(failure_time, color="k", ls=":", lw=1)
            ax.grid(True)
            ax.legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(f"{ctrl} with the failure: surfaces (left) and responses vs pilot references (right)")
    return _save(fig, out / f"fig_surfaces_{ctrl}.png")


def tradeoff_figure(rows: list[dict[str, Any]], path: Path) -> str:
    """The detection study's trade-off curve: median detection delay [s] (left) and detection
    probability (right) against the measured false-alarm rate [1/h, all channels], one point
    per target rate ``false_alarms_per_hour`` (``detection.tradeoff`` rows)."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    fa = [np.nan if r["false_alarms_per_hour"] is None else r["false_alarms_per_hour"] for r in rows]
    panels = ((axes[0], "delay_median", 1.0, "median detection delay over the cases [s]"),
              (axes[1], "detection_probability", 100.0, "detection probability over the failure flights [%]"))
    for ax, key, scale, label in panels:
        y = [np.nan if r[key] is None else r[key] * scale for r in rows]
        ax.plot(fa, y, "o-")
        points: dict[tuple[float, float], list[str]] = {}
        for r, x, yy in zip(rows, fa, y):
            if np.isfinite(x) and np.isfinite(yy):
                points.setdefault((x, yy), []).append(f"{r['false_alarms_per_hour_target']:g}")
        for (x, yy), targets in points.items():     # coinciding points share one label
            ax.annotate(f"target {', '.join(targets)} /h", (x, yy), fontsize=7, textcoords="offset points",
                        xytext=(3, 3))
        ax.set_xlabel("measured false alarms per flight hour (all channels) [1/h]")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[1].set_ylim(-5.0, 105.0)
    fig.suptitle("Detection against false alarms as the target rate false_alarms_per_hour is varied")
    return _save(fig, path)


def draw_all(out: Path, data: Data, state: Any, truth: dict[str, float], expected: dict[str, float]) -> dict[str, str]:
    """Every figure of the report: key -> file name (missing runs leave their figure out)."""
    tf = state.failure_time
    figs = {"monitor": monitor_figure(out, data, tf),
            "derivatives": derivatives_figure(out, data, tf, truth, expected),
            "trajectories": trajectories_figure(out, data, tf, state.controllers)}
    for ctrl in state.controllers:
        d = data.get(run_name(ctrl, "failure"))
        if d is not None:
            figs[f"surfaces_{ctrl}"] = surfaces_figure(out, d, ctrl, tf)
    return {k: v for k, v in figs.items() if v is not None}
