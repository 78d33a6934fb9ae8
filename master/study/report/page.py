"""The campaign report: DIR/index.html (static, no network), PNG figures, metrics.csv/json.

Every number and figure comes from the campaign's own runs: the figures read the runs'
results.csv files, the tables the metrics the runs computed from their recorded signals
(``ftfc.study.metrics``; a test recomputes them from results.csv). The written reading of the
results is generated from those numbers.
"""

from __future__ import annotations

import csv
import html
import math
from pathlib import Path
from typing import Any

import numpy as np
from ftfc_fmus.common.aircraft import citation
from ftfc_fmus.common.contract import CHANNELS

from ...results import write_json
from ..metrics import AFTER_WINDOW, EXCURSION_WINDOW
from ..monitor_study import ASYMMETRIC, MONITORS, SETTLE_BAND

DEG = 180.0 / math.pi
CONTROLLERS = ("PI", "ANDI", "INDI")
CASES = ("nominal", "failure")
RUN_COLUMNS = [
    "airframe.x_n",
    "airframe.y_e",
    "airframe.h",
    "airframe.phi",
    "airframe.theta",
    "airframe.p",
    "airframe.q",
    "airframe.beta",
    "pilot.p_ref",
    "pilot.q_ref",
    "pilot.beta_ref",
    "actuators.de",
    "actuators.da",
    "actuators.dr",
    "actuators.de_m",
    "actuators.da_m",
    "actuators.dr_m",
    "controller.de_cmd",
    "controller.da_cmd",
    "controller.dr_cmd",
]
DERIV_PLOT = ("Cl_da", "Cl_0", "Cn_da", "Cn_0", "CY_da", "CY_0", "Cl_p", "Cm_de", "Cn_dr", "Cm_q")
PLOT_STRIDE = 5
"""The figures draw every 5th recorded sample (20 Hz at the default 0.01 s record interval)."""


def plot_columns() -> list[str]:
    """The recorded signals the report's figures draw."""
    return (
        RUN_COLUMNS
        + [f"identifier.{k}_{c}" for c in CHANNELS for k in ("metric", "threshold", "resets")]
        + [f"identifier.{n}" for n in DERIV_PLOT]
    )


def read_columns(path: Path, wanted: list[str]) -> dict[str, np.ndarray]:
    """The ``time`` column and the wanted columns present in a results.csv."""
    with open(path) as f:
        header = f.readline().strip().split(",")
    cols = ["time"] + [w for w in wanted if w in header]
    idx = [header.index(c) for c in cols]
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=idx, ndmin=2)
    return {c: data[:, i] for i, c in enumerate(cols)}


def _fmt(x: Any, scale: float = 1.0, digits: int = 2) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x * scale:.{digits}f}"


def _table(headers: list[str], rows: list[list[str]]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _run_name(ctrl: str, case: str) -> str:
    return f"{ctrl}-{case}"


# ---------------------------------------------------------------------------- figures
def _figures(out: Path, state: dict[str, Any], data: dict[str, dict[str, np.ndarray]]) -> dict[str, str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs: dict[str, str] = {}
    tf = state["failure_time"]
    aero = citation().aero
    offset = float(state.get("failure_offset", 0.28))
    share = float(state.get("failure_share", 0.5))
    # graph 1: monitor metric time histories (the ANDI failure run: the identifier in the loop)
    mon_run = next((n for n in ("ANDI-failure", "PI-failure", "INDI-failure") if n in data), None)
    if mon_run is not None:
        d = data[mon_run]
        fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
        for ax, c in zip(axes.T.ravel(), CHANNELS):
            m, thr, rs = (
                d.get(f"identifier.metric_{c}"),
                d.get(f"identifier.threshold_{c}"),
                d.get(f"identifier.resets_{c}"),
            )
            if m is None:
                continue
            ax.semilogy(d["time"], np.maximum(m, 1e-12), label=f"metric {c}")
            if thr is not None:
                ax.semilogy(d["time"], np.maximum(thr, 1e-12), "--", label="threshold")
            if rs is not None:
                for t_r in d["time"][np.flatnonzero(np.diff(rs) > 0) + 1]:
                    ax.axvline(t_r, color="r", lw=0.8)
            ax.axvline(tf, color="k", ls=":", lw=1)
            ax.set_title(f"channel {c}" + (" (red: covariance resets)" if c == "X" else ""), fontsize=9)
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7, loc="upper left")
        for ax in axes[-1]:
            ax.set_xlabel("time [s]")
        fig.suptitle(f"Monitor metric, thresholds and resets ({mon_run}; failure at {tf:g} s, dotted)")
        fig.tight_layout()
        figs["monitor"] = "fig_monitor.png"
        fig.savefig(out / figs["monitor"], dpi=80)
        plt.close(fig)
    # graph 2: derivative convergence with the truth values drawn in
    if "ANDI-failure" in data:
        predicted = {
            "Cl_da": share * aero["Cl_da"],
            "Cn_da": share * aero["Cn_da"],
            "CY_da": share * aero["CY_da"],
            "Cl_0": aero["Cl_0"] + aero["Cl_da"] * offset,
            "Cn_0": aero["Cn_0"] + aero["Cn_da"] * offset,
            "CY_0": aero["CY_0"] + aero["CY_da"] * offset,
        }
        fig, axes = plt.subplots(5, 2, figsize=(11, 11), sharex=True)
        for ax, name in zip(axes.ravel(), DERIV_PLOT):
            for run, style in (("ANDI-failure", "-"), ("ANDI-nominal", ":")):
                y = data.get(run, {}).get(f"identifier.{name}")
                if y is not None:
                    ax.plot(data[run]["time"], y, style, label=run)
            ax.axhline(aero[name], color="g", lw=1, label="truth")
            if name in predicted:
                ax.hlines(
                    predicted[name],
                    tf,
                    data["ANDI-failure"]["time"][-1],
                    colors="r",
                    lw=1,
                    label="after failure (eq. 1.4)",
                )
            ax.axvline(tf, color="k", ls=":", lw=1)
            lo, hi = sorted((aero[name], predicted.get(name, aero[name])))
            span = max(abs(hi - lo), abs(aero[name]), 0.02)
            ax.set_ylim(lo - span, hi + span)
            ax.set_title(name, fontsize=9)
            ax.grid(True, alpha=0.3)
        axes[0, 0].legend(fontsize=7)
        for ax in axes[-1]:
            ax.set_xlabel("time [s]")
        fig.suptitle("Convergence of identified derivatives (ANDI runs) against the airframe's truth")
        fig.tight_layout()
        figs["derivatives"] = "fig_derivatives.png"
        fig.savefig(out / figs["derivatives"], dpi=80)
        plt.close(fig)
    # graph 3: trajectories: ground track, altitude, 3-D view
    fig = plt.figure(figsize=(13, 9))
    ax_gt = fig.add_subplot(2, 2, 1)
    ax_h = fig.add_subplot(2, 2, 2)
    ax_3d = fig.add_subplot(2, 1, 2, projection="3d")
    for ctrl in CONTROLLERS:
        for case, style in (("nominal", ":"), ("failure", "-")):
            d = data.get(_run_name(ctrl, case))
            if d is None or "airframe.x_n" not in d:
                continue
            label = _run_name(ctrl, case)
            ax_gt.plot(d["airframe.y_e"] / 1000, d["airframe.x_n"] / 1000, style, label=label)
            ax_h.plot(d["time"], d["airframe.h"], style, label=label)
            ax_3d.plot(d["airframe.y_e"] / 1000, d["airframe.x_n"] / 1000, d["airframe.h"], style, label=label)
    ax_gt.set_xlabel("east [km]")
    ax_gt.set_ylabel("north [km]")
    ax_gt.set_aspect("equal", adjustable="datalim")
    ax_gt.grid(True)
    ax_gt.legend(fontsize=7)
    ax_gt.set_title("ground track")
    ax_h.axvline(tf, color="k", ls=":", lw=1)
    ax_h.set_xlabel("time [s]")
    ax_h.set_ylabel("altitude [m]")
    ax_h.grid(True)
    ax_h.set_title("altitude")
    ax_3d.set_xlabel("east [km]")
    ax_3d.set_ylabel("north [km]")
    ax_3d.set_zlabel("altitude [m]")
    ax_3d.set_title("3-D view")
    fig.tight_layout()
    figs["trajectories"] = "fig_trajectories.png"
    fig.savefig(out / figs["trajectories"], dpi=80)
    plt.close(fig)
    # graph 4: surface deflections against commands and reference signals, per controller (failure run)
    for ctrl in CONTROLLERS:
        d = data.get(_run_name(ctrl, "failure"))
        if d is None:
            continue
        fig, axes = plt.subplots(3, 2, figsize=(12, 8), sharex=True)
        for row, (s, sig, ref, unit) in enumerate(
            (("de", "q", "q_ref", "deg/s"), ("da", "p", "p_ref", "deg/s"), ("dr", "beta", "beta_ref", "deg"))
        ):
            ax = axes[row, 0]
            for name, style, label in (
                (f"actuators.{s}", "-", "applied"),
                (f"actuators.{s}_m", "--", "measured"),
                (f"controller.{s}_cmd", ":", "commanded"),
            ):
                if name in d:
                    ax.plot(d["time"], d[name] * DEG, style, label=label)
            ax.set_ylabel(f"{s} [deg]")
            ax.axvline(tf, color="k", ls=":", lw=1)
            ax.grid(True)
            ax.legend(fontsize=7)
            ax = axes[row, 1]
            if f"pilot.{ref}" in d:
                ax.plot(d["time"], d[f"pilot.{ref}"] * DEG, ":", label=f"{ref} (pilot)")
            if f"airframe.{sig}" in d:
                ax.plot(d["time"], d[f"airframe.{sig}"] * DEG, "-", label=sig)
            ax.set_ylabel(f"{sig} [{unit}]")
            ax.axvline(tf, color="k", ls=":", lw=1)
            ax.grid(True)
            ax.legend(fontsize=7)
        for ax in axes[-1]:
            ax.set_xlabel("time [s]")
        fig.suptitle(f"{ctrl} with aileron hardover: surfaces (left) and responses vs pilot references (right)")
        fig.tight_layout()
        figs[f"surfaces_{ctrl}"] = f"fig_surfaces_{ctrl}.png"
        fig.savefig(out / figs[f"surfaces_{ctrl}"], dpi=80)
        plt.close(fig)
    return figs


# ---------------------------------------------------------------------------- tables
def flat_metrics(metrics: dict[str, Any]) -> dict[str, Any]:
    """One level: nested dicts become key.subkey."""
    flat: dict[str, Any] = {}
    for k, v in metrics.items():
        if isinstance(v, dict):
            for k2, v2 in flat_metrics(v).items():
                flat[f"{k}.{k2}"] = v2
        else:
            flat[k] = v
    return flat


def _handling_table(state: dict[str, Any]) -> str:
    headers = [
        "run",
        "RMS p err before [deg/s]",
        "RMS p err after",
        "RMS q err before",
        "RMS q err after",
        "RMS beta err before [deg]",
        "RMS beta err after",
        "E_std p after [deg/s]",
        "E_Cstd p after [-]",
        "bank excursion at failure [deg]",
        "peak bank [deg]",
        "peak pitch [deg]",
        "altitude loss [m]",
        "time to recover [s]",
        "detection delay L/N/Y [s]",
    ]
    rows = []
    for case in CASES:
        for ctrl in CONTROLLERS:
            run = state["runs"].get(_run_name(ctrl, case))
            if run is None:
                continue
            m = run["summary"].get("metrics", {})
            dd = m.get("detection_delay", {}) or {}
            failed = case == "failure"
            rows.append(
                [
                    _run_name(ctrl, case),
                    _fmt(m.get("rms_p_error_before"), DEG),
                    _fmt(m.get("rms_p_error_after"), DEG),
                    _fmt(m.get("rms_q_error_before"), DEG),
                    _fmt(m.get("rms_q_error_after"), DEG),
                    _fmt(m.get("rms_beta_error_before"), DEG),
                    _fmt(m.get("rms_beta_error_after"), DEG),
                    _fmt((m.get("e_std_after") or {}).get("p"), DEG),
                    _fmt((m.get("e_cstd_after") or {}).get("p"), 1.0, 3),
                    _fmt(m.get("bank_excursion"), DEG, 1) if failed else "-",
                    _fmt(m.get("peak_bank_all"), DEG, 1),
                    _fmt(m.get("peak_pitch_all"), DEG, 1),
                    _fmt(m.get("altitude_loss"), 1.0, 1) if failed else "-",
                    _fmt(m.get("time_to_recover"), 1.0, 2) if failed else "-",
                    " / ".join(_fmt(dd.get(c), 1.0, 2) for c in ASYMMETRIC) if failed else "-",
                ]
            )
    return _table(headers, rows)


def _monitor_table(state: dict[str, Any]) -> str:
    sel = state.get("selected", {})
    rows = []
    for r in state.get("monitor_study", []):
        s = r["score"]
        mark = "selected" if (r["monitor"], r["lambda"]) == (sel.get("monitor"), sel.get("lambda")) else ""
        rows.append(
            [MONITORS[r["monitor"]], f"{r['lambda']:g}"]
            + [_fmt(s["delays"].get(c), 1.0, 2) for c in ("L", "N", "Y", "X", "Z", "M")]
            + [str(s["false_alarms"]), _fmt(s.get("cl_da_settle"), 1.0, 2), _fmt(s["cl_da_error"], 100.0, 1), mark]
        )
    return _table(
        [
            "monitor",
            "lambda",
            "delay L [s]",
            "delay N [s]",
            "delay Y [s]",
            "delay X [s]",
            "delay Z [s]",
            "delay M [s]",
            "false alarms",
            f"Cl_da within {SETTLE_BAND * 100:g} % after [s]",
            "Cl_da error at the end [%]",
            "selected",
        ],
        rows,
    )


def _coupling_table(state: dict[str, Any]) -> tuple[str, dict[str, dict[str, float | None]]]:
    cols = [("jacobi", 0.01), ("gauss-seidel", 0.01), ("jacobi", 0.005), ("gauss-seidel", 0.005)]
    values: dict[str, dict[str, float | None]] = {}
    rows = []
    for ctrl in CONTROLLERS:
        vals = {}
        for c, h in cols:
            if (c, h) == ("jacobi", 0.01):
                m = state["runs"].get(_run_name(ctrl, "failure"), {}).get("summary", {}).get("metrics", {})
            else:
                m = state["coupling"].get(f"coupling-{ctrl}-{c}-{h:g}", {})
            vals[f"{c} {h:g} s"] = m.get("rms_p_error_after") if m else None
        values[ctrl] = vals
        rows.append([ctrl] + [_fmt(v, DEG) for v in vals.values()])
    return _table(["controller"] + [f"RMS p err after failure, {c} {h:g} s [deg/s]" for c, h in cols], rows), values


# ---------------------------------------------------------------------------- reading
def _after_window(state: dict[str, Any]) -> str:
    """How long the "after" window of the failure runs is, as text: AFTER_WINDOW, or what is
    left of a shorter run (e.g. ``--stop-time``), from the runs' own metric windows."""
    lengths = {round(w[1] - w[0], 6) for c in CONTROLLERS
               for w in [state["runs"].get(_run_name(c, "failure"), {}).get("summary", {})
                         .get("metrics", {}).get("windows", {}).get("after")] if w}
    if not lengths:
        return f"the {AFTER_WINDOW:g} s"
    shortest = min(lengths)
    if shortest >= AFTER_WINDOW - 1e-6:
        return f"the {AFTER_WINDOW:g} s"
    return f"the {shortest:g} s (the run ends {shortest:g} s after the failure, short of {AFTER_WINDOW:g} s)"


def reading(state: dict[str, Any]) -> list[str]:
    """Sentences generated from the numbers (no hand-typed result)."""
    out = []
    after = {
        c: state["runs"].get(_run_name(c, "failure"), {}).get("summary", {}).get("metrics", {}) for c in CONTROLLERS
    }
    rms = {c: m.get("rms_p_error_after") for c, m in after.items() if m.get("rms_p_error_after") is not None}
    if rms:
        best = min(rms, key=rms.get)
        text = (
            f"After the aileron hardover, {best} tracks the roll-rate reference best: RMS roll-rate error "
            f"{rms[best] * DEG:.2f} deg/s over {_after_window(state)} after the failure"
        )
        if "PI" in rms and best != "PI":
            text += f", {rms['PI'] / rms[best]:.1f} times less than the classical PI ({rms['PI'] * DEG:.2f} deg/s)"
        out.append(text + ".")
        for c in ("ANDI", "INDI"):
            if c in rms and "PI" in rms:
                half = rms[c] <= 0.5 * rms["PI"]
                one = rms[c] <= math.radians(1.0)
                beta = after[c].get("rms_beta_error_after")
                bank = after[c].get("bank_excursion")
                out.append(
                    f"{c}: RMS roll-rate error {rms[c] * DEG:.2f} deg/s after the failure, "
                    f"{rms[c] / rms['PI']:.2f} of PI's ({'within' if half else 'above'} the half-of-PI target, "
                    f"{'within' if one else 'above'} the 1.0 deg/s target); RMS sideslip error "
                    f"{_fmt(beta, DEG)} deg; bank excursion at the failure {_fmt(bank, DEG, 1)} deg."
                )
    nominal = {
        c: state["runs"].get(_run_name(c, "nominal"), {}).get("summary", {}).get("metrics", {}) for c in CONTROLLERS
    }
    nom = {c: m.get("rms_p_error_all") for c, m in nominal.items() if m.get("rms_p_error_all") is not None}
    if nom:
        best = min(nom, key=nom.get)
        out.append(
            "Without failure, "
            + ", ".join(f"{c} {v * DEG:.2f} deg/s" for c, v in nom.items())
            + f" RMS roll-rate error over the flight; {best} is the closest to the reference model."
        )
    sel = state.get("selected")
    if sel:
        row = next(
            (r for r in state["monitor_study"] if (r["monitor"], r["lambda"]) == (sel["monitor"], sel["lambda"])), None
        )
        if row:
            s = row["score"]
            out.append(
                f"The monitor study selects the {MONITORS[sel['monitor']]} monitor with forgetting factor "
                f"{sel['lambda']:g}: it detects the failure in channels {', '.join(s['detected']) or 'none'} "
                f"(L after {_fmt(s['delays'].get('L'), 1.0, 2)} s) with {s['false_alarms']} false alarm(s)"
                + (f"; its Cl_da estimate is within {SETTLE_BAND * 100:g} % of the failed aileron's "
                   f"{s['cl_da_settle']:.2f} s after the failure." if s.get("cl_da_settle") is not None else
                   f"; its Cl_da estimate is not within {SETTLE_BAND * 100:g} % of the failed aileron's at the end "
                   "of the run.")
            )
    if state.get("coupling"):
        _, values = _coupling_table(state)
        for ctrl in CONTROLLERS:
            v = values.get(ctrl, {})
            j, g = v.get("jacobi 0.01 s"), v.get("gauss-seidel 0.01 s")
            if j and g:
                out.append(
                    f"{ctrl}: Gauss-Seidel coupling changes the RMS roll-rate error after the failure from "
                    f"{j * DEG:.2f} to {g * DEG:.2f} deg/s at 0.01 s ({(g - j) / j * 100:+.0f} %)."
                )
    if state.get("failed"):
        out.append(
            f"{len(state['failed'])} job(s) failed: " + "; ".join(f"{f['name']}: {f['error']}" for f in state["failed"])
        )
    return out


# ---------------------------------------------------------------------------- writing
CSS = """body{font-family:sans-serif;max-width:1300px;margin:2em auto;color:#222}
table{border-collapse:collapse;margin:1em 0;font-size:13px}td,th{border:1px solid #bbb;padding:3px 7px;text-align:right}
th{background:#eee}td:first-child{text-align:left}img{max-width:100%;border:1px solid #ddd;margin:0.5em 0}
h2{border-bottom:1px solid #ccc;margin-top:2em}.note{color:#555;font-size:13px}"""


def write_report(out: Path, state: dict[str, Any]) -> Path:
    """Write index.html, the figures and metrics.csv/json into ``out``."""
    out = Path(out)
    data = {}
    for name, run in state["runs"].items():
        if run.get("plot"):
            data[name] = run["plot"]
        elif run.get("out") and (Path(run["out"]) / "results.csv").is_file():
            data[name] = read_columns(Path(run["out"]) / "results.csv", plot_columns())
    failure = state.get("failure_parameters", {})
    state.setdefault("failure_offset", failure.get("offset", 0.28))
    figs = _figures(out, state, data)
    metrics = {name: run["summary"].get("metrics", {}) for name, run in state["runs"].items()}
    write_json(metrics, out / "metrics.json", indent=1)
    flat = {name: flat_metrics(m) for name, m in metrics.items()}
    keys = sorted({k for m in flat.values() for k in m})
    with open(out / "metrics.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run"] + keys)
        for name, m in flat.items():
            w.writerow([name] + [m.get(k) for k in keys])
    coupling_html, _ = _coupling_table(state)
    derivs = state.get("indi_derivatives", {})
    parts = [
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>ftfc campaign</title><style>{CSS}</style>"
        "</head><body><h1>Fault-tolerant flight control of the Citation 500: campaign report</h1>",
        f"<p class='note'>{len(state['runs'])} runs, {len(state.get('monitor_study', []))} monitor-study "
        f"settings, {len(state.get('coupling', {}))} coupling-study runs, "
        f"{len(state.get('monte_carlo', []))} Monte Carlo runs; {state.get('workers')} worker(s), "
        f"{_fmt(state.get('wall_time'), 1.0, 1)} s wall time. Failure scenario "
        f"{html.escape(str(state['scenarios']['failure']))}: aileron hardover at {state['failure_time']:g} s. "
        f"Tracking errors against the pilot command through a first-order reference model, "
        f"tau = {state.get('reference_tau', 0):g} s (the same for every law).</p>",
        "<h2>Reading</h2><ul>" + "".join(f"<li>{html.escape(s)}</li>" for s in reading(state)) + "</ul>",
        "<h2>Handling qualities</h2>",
        _handling_table(state),
        f"<p class='note'>before: from the start to the failure time; after: {_after_window(state)} after it "
        f"(nominal runs: the same clock times). Bank excursion: largest bank change in the {EXCURSION_WINDOW:g} s "
        "after the failure; peak bank and pitch over the whole flight include the scenario's turns. E_std and "
        "E_Cstd as in seed 001 eqs. 71-72 (docs/metrics.md).</p>",
        "<h2>Monitor study</h2>",
        _monitor_table(state),
        "<p class='note'>Each setting re-identifies the same PI flights offline, with and without the failure. "
        "Rule: among settings with no false alarm (resets before the failure, in the no-input cruise, in X, Z, M "
        "after it, or any after calibration in the no-failure flight) that "
        "detect L, N and Y, the smallest sum of L, N, Y detection delays; ties by the Cl_da error, then the "
        "lower monitor number and the larger lambda. Cl_da is scored against half its truth value (eq. 1.4): "
        f"the time after the failure from which it stays within {SETTLE_BAND * 100:g} %, and its error at the end of "
        "the run.</p>",
        "<h2>INDI control derivatives (from the ANDI no-failure run's final estimates)</h2>"
        + _table(
            ["derivative", "value [1/rad]", "truth [1/rad]"],
            [[k, f"{v:.4f}", f"{citation().aero[k]:.4f}"] for k, v in derivs.items()],
        ),
        "<h2>Jacobi vs Gauss-Seidel coupling</h2>",
        coupling_html,
    ]
    if state.get("monte_carlo"):
        rows = []
        for r in sorted(
            state["monte_carlo"], key=lambda r: (r["controller"], r["parameters"]["actuators.failure_offset"])
        ):
            p = r["parameters"]
            rows.append(
                [
                    r["controller"],
                    f"{p['actuators.failure_offset']:.3f}",
                    _fmt(p.get("actuators.failure_time"), 1.0, 1),
                    "yes" if r["controllable"] else "no",
                    _fmt(r["summary"]["metrics"].get("peak_bank_after"), DEG, 1),
                ]
            )
        parts += [
            "<h2>Monte Carlo</h2>",
            _table(
                ["controller", "hardover offset [rad]", "failure time [s]", "controllable", "peak bank after [deg]"],
                rows,
            ),
        ]
    titles = {
        "monitor": "Monitor metric time histories (graph 1)",
        "derivatives": "Derivative convergence (graph 2)",
        "trajectories": "Trajectories (graph 3)",
    }
    for key, fname in figs.items():
        title = (
            titles[key]
            if key in titles
            else f"Control surfaces vs commands and references: {key.split('_', 1)[1]} (graph 4)"
        )
        parts.append(f"<h2>{html.escape(title)}</h2><img src='{fname}' alt='{html.escape(title)}'>")
    parts.append(
        "<p class='note'>Files: metrics.csv, metrics.json, campaign.json, runs/*/results.csv, summary.json."
        "</p></body></html>"
    )
    path = out / "index.html"
    path.write_text("\n".join(parts))
    return path
