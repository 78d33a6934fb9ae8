"""The report's written reading: sentences generated from the campaign's numbers (no result
is typed by hand)."""

from __future__ import annotations

from typing import Any

from ftfc_fmus.common.units import DEG

from ..metrics import AFTER_WINDOW
from ..monitor_study import MONITORS, SETTLE_BAND
from .tables import coupling_values, fmt, run_metrics


def after_window(state: Any) -> str:
    """How long the "after" window of the failure runs is, as text: AFTER_WINDOW, or what is
    left of a shorter run (e.g. ``--stop-time``), from the runs' own metric windows."""
    lengths = {round(w[1] - w[0], 6) for c in state.controllers
               for w in [run_metrics(state, c, "failure").get("windows", {}).get("after")] if w}
    if not lengths:
        return f"the {AFTER_WINDOW:g} s"
    shortest = min(lengths)
    if shortest >= AFTER_WINDOW - 1e-6:
        return f"the {AFTER_WINDOW:g} s"
    return f"the {shortest:g} s (the run ends {shortest:g} s after the failure, short of {AFTER_WINDOW:g} s)"


def _failure_sentences(state: Any) -> list[str]:
    after = {c: run_metrics(state, c, "failure") for c in state.controllers}
    rms = {c: m["rms_p_error_after"] for c, m in after.items() if m.get("rms_p_error_after") is not None}
    if not rms:
        return []
    best = min(rms, key=rms.get)
    text = (f"After the failure, {best} tracks the roll-rate reference best: RMS roll-rate error "
            f"{rms[best] / DEG:.2f} deg/s over {after_window(state)} after the failure")
    if "PI" in rms and best != "PI":
        text += f", {rms['PI'] / rms[best]:.1f} times less than the classical PI ({rms['PI'] / DEG:.2f} deg/s)"
    out = [text + "."]
    for c in rms:
        if c == "PI" or "PI" not in rms:
            continue
        half = rms[c] <= 0.5 * rms["PI"]
        out.append(f"{c}: RMS roll-rate error {rms[c] / DEG:.2f} deg/s after the failure, {rms[c] / rms['PI']:.2f} "
                   f"of PI's ({'within' if half else 'above'} the half-of-PI target); RMS sideslip error "
                   f"{fmt(_deg(after[c].get('rms_beta_error_after')))} deg; bank excursion at the failure "
                   f"{fmt(_deg(after[c].get('bank_excursion')), 1.0, 1)} deg.")
    return out


def _deg(x: float | None) -> float | None:
    return None if x is None else x / DEG


def _nominal_sentence(state: Any) -> list[str]:
    nom = {c: run_metrics(state, c, "nominal").get("rms_p_error_all") for c in state.controllers}
    nom = {c: v for c, v in nom.items() if v is not None}
    if not nom:
        return []
    best = min(nom, key=nom.get)
    return ["Without failure, " + ", ".join(f"{c} {v / DEG:.2f} deg/s" for c, v in nom.items())
            + f" RMS roll-rate error over the flight; {best} is the closest to the reference model."]


def _monitor_sentence(state: Any) -> list[str]:
    sel = state.selected
    row = sel and next((r for r in state.monitor_study
                        if (r["monitor"], r["lambda"]) == (sel["monitor"], sel["lambda"])), None)
    if not row:
        return []
    s = row["score"]
    text = (f"The monitor study selects the {MONITORS[sel['monitor']]} monitor with forgetting factor "
            f"{sel['lambda']:g}: it detects the failure in channels {', '.join(s['detected']) or 'none'} "
            f"(L after {fmt(s['delays'].get('L'), 1.0, 2)} s) with {s['false_alarms']} false alarm(s)")
    if s.get("cl_da_settle") is not None:
        text += (f"; its Cl_da estimate is within {SETTLE_BAND * 100:g} % of the failed aileron's "
                 f"{s['cl_da_settle']:.2f} s after the failure.")
    else:
        text += (f"; its Cl_da estimate is not within {SETTLE_BAND * 100:g} % of the failed aileron's at the end "
                 "of the run.")
    return [text]


def _coupling_sentences(state: Any) -> list[str]:
    if not state.coupling:
        return []
    out = []
    for ctrl, v in coupling_values(state).items():
        j, g = v.get("jacobi 0.01 s"), v.get("gauss-seidel 0.01 s")
        if j and g:
            out.append(f"{ctrl}: Gauss-Seidel coupling changes the RMS roll-rate error after the failure from "
                       f"{j / DEG:.2f} to {g / DEG:.2f} deg/s at 0.01 s ({(g - j) / j * 100:+.0f} %).")
    return out


def reading(state: Any) -> list[str]:
    """Sentences generated from the numbers, in the order the report shows them."""
    out = _failure_sentences(state) + _nominal_sentence(state) + _monitor_sentence(state) + _coupling_sentences(state)
    if state.failed:
        out.append(f"{len(state.failed)} job(s) failed: " + "; ".join(f"{f.name}: {f.error}" for f in state.failed))
    return out
