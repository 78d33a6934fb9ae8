"""[Liao2005] Table 1 for the Citation: designed and achieved H2 norms of the three laws at
every vertex (achieved: scipy's Lyapunov equation, ``h2_lmi.h2_norm``), as Markdown."""

from __future__ import annotations

import math

from .h2 import Design, airspeed_growth_rates

PAPER_TABLE_1 = {
    "normal": ("12.0", "11.3", "10.8", "10.8", "16.1", "11.9"),
    "da_left down": ("<12.9", "12.0", "", "unstable", "16.1", "12.5"),
    "da_left up": ("<12.9", "11.7", "", "11.0", "16.1", "12.1"),
    "da_right down": ("<12.9", "12.0", "", "unstable", "16.1", "12.5"),
    "da_right up": ("<12.9", "11.9", "", "unstable", "16.1", "12.4"),
    "de_left 0": ("<12.9", "12.4", "", "14.9", "16.1", "12.9"),
    "de_right 0": ("<12.9", "12.4", "", "14.8", "16.1", "12.9"),
}
"""[Liao2005] Table 1 (F-16 class fighter, +-20 deg ailerons, the stabilators for the elevator
halves), row by row in the order of ``h2.vertex_faults``: reliable designed, achieved; standard
designed, achieved; common designed, achieved."""

LAWS = ("reliable", "standard", "common")


def _cell(x: float | None) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return ""
    return "unstable" if x == math.inf else f"{x:.3f}"


def table_rows(d: Design) -> list[tuple[str, ...]]:
    """One row per vertex: name, then designed and achieved of each law of ``LAWS``."""
    rows = []
    names = list(PAPER_TABLE_1) + [f"normal at {V:g} m/s" for V in d.airspeeds[len(PAPER_TABLE_1):]]
    for k, name in enumerate(names):
        cells = [name]
        for law in LAWS:
            r = d.laws[law]
            bound = r.designed[k]
            cells += [("<" if law == "reliable" and k > 0 else "") + _cell(bound), _cell(r.achieved[k])]
        rows.append(tuple(cells))
    return rows


def table_text(d: Design) -> str:
    """Table 1 as Markdown, the paper's numbers beside the Citation's, then the stability
    check at the random interior points."""
    head = ("| vertex | reliable designed | reliable achieved | standard designed | standard achieved "
            "| common designed | common achieved | [Liao2005] (same columns) |\n|" + "---|" * 8 + "\n")
    body = "".join("| " + " | ".join(row) + " | " + " / ".join(c or "-" for c in PAPER_TABLE_1.get(row[0], ()))
                   + " |\n" for row in table_rows(d))
    interior = ", ".join(f"{law} {d.interior_max_real[law]:.4f}" for law in LAWS)
    return (head + body + f"\nLargest closed-loop eigenvalue real part [rad/s] over {d.settings.interior_points} "
            f"random interior points of the polytope: {interior}.\n\n" + growth_text(d))


def growth_text(d: Design) -> str:
    """The normal aircraft's growth rate [1/s] per airspeed under each law, in still air and in
    the design's updraft, with the master's delay and the servos (``h2.airspeed_growth_rates``),
    with the side velocity as designed and scaled by the design airspeed over the airspeed,
    as Markdown."""
    speeds = d.settings.robustness_airspeeds
    head = "| airspeed [m/s] | " + " | ".join(f"{V:g}" for V in speeds) + " |\n|" + "---|" * (len(speeds) + 1) + "\n"
    rows = ""
    for scaled in (None, d.airspeed):
        v = "v as designed" if scaled is None else "v scaled (the law's default)"
        for updraft in (0.0, d.settings.updraft):
            rows += "".join(f"| {law}, {v}, updraft {updraft:g} m/s, growth rate [1/s] | " + " | ".join(
                f"{g:+.3f}" for g in airspeed_growth_rates(d.settings, d.laws[law].K, None, -updraft, scaled).values())
                + " |\n" for law in LAWS)
    return head + rows
