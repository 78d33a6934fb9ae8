"""The restructurable law's cases ([OchiKanai1991] section IV) on the Citation: fly them,
print the numbers the checks ask for and draw the paper's kind of figures.

    python benchmarks/rfcs_cases.py --out out/rfcs            # fly every case (a few minutes)
    python benchmarks/rfcs_cases.py --out out/rfcs --reuse    # only the figures and numbers
    python benchmarks/rfcs_cases.py --out out/rfcs --reuse --speed   # + the laws' step cost
    python benchmarks/rfcs_cases.py --out out/rfcs --shifted         # case b, failure times shifted

``--speed``: the per-step cost of the law in-process (no FMI): case a's recorded inputs
(pilot, states, accelerations, measured surfaces, failure flags) replayed open-loop into
RFCSLaw.step and, for comparison, the other laws' step; thread CPU time per step, best of 3.

Cases (scenarios/surfaces/, failure at 60 s, after window 60-120 s): no failure
(pattern.toml), case a and case b with restructure, without restructure (parameters frozen)
and with the allocator option; case b also with restructure but without
``limit_handling`` (the paper's law with this identification; frozen, the law has none).
Then the allocator against the fixed P on cases a and b (``COMPARED``).
Per case a PNG with the outputs against their references (alpha, theta, v, phi), the
surfaces left and right, M_r and J (eq. 25, 39), and epsilon (eq. 18, x 50 as in the
paper's Fig. 6; of the yaw-rate channel, through which v is controlled) and y of the side
velocity.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from ftfc.results import read_csv  # noqa: E402
from ftfc.run import run_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SURFACES = ROOT / "scenarios" / "surfaces"
CASES: dict[str, tuple[str, dict[str, object]]] = {
    "nominal": ("pattern.toml", {}),
    "a": ("ochi-kanai-a.toml", {}),
    "a-frozen": ("ochi-kanai-a.toml", {"controller.restructure": False}),
    "a-allocator": ("ochi-kanai-a.toml", {"controller.allocator": 1}),
    "b": ("ochi-kanai-b.toml", {}),
    "b-frozen": ("ochi-kanai-b.toml", {"controller.restructure": False}),
    "b-allocator": ("ochi-kanai-b.toml", {"controller.allocator": 1}),
    "b-paper": ("ochi-kanai-b.toml", {"controller.limit_handling": False}),
}
"""Case name: (scenario in scenarios/surfaces/, RFCS parameters)."""
WINDOWS = ((60.0, 65.0), (65.0, 90.0), (90.0, 120.0), (120.0, 130.0))
"""[s] windows of the error table (failure at 60 s)."""
TRACKED = ("alpha", "theta", "v", "phi")


def fly(out: Path, reuse: bool) -> dict[str, Path]:
    """Each case's results.csv (flown unless ``reuse`` and present)."""
    paths = {}
    for name, (scenario, params) in CASES.items():
        folder = out / name
        if not (reuse and (folder / "results.csv").is_file()):
            run_scenario(SURFACES / scenario, controller="RFCS", out=folder, plots=False, parameters=params)
        paths[name] = folder / "results.csv"
    return paths


def column(r, name: str) -> np.ndarray:
    """A recorded signal as an array."""
    return np.asarray(r[name], dtype=float)


def measured(r, name: str) -> np.ndarray:
    """The measured output of a tracked name (v = V sin(beta))."""
    if name == "v":
        return column(r, "airframe.V") * np.sin(column(r, "airframe.beta"))
    return column(r, f"airframe.{name}")


def figure(r, title: str, path: Path) -> None:
    """The paper's kind of figure for one run (module text); from the first step on (at t = 0
    the law's outputs hold their start values)."""
    t = np.asarray(r.time)[1:]

    def sig(name: str) -> np.ndarray:
        return column(r, name)[1:]
    fig, axes = plt.subplots(4, 2, figsize=(11, 11), sharex=True)
    for ax, name in zip(axes[:2].ravel(), TRACKED):
        ax.plot(t, measured(r, name)[1:], label=name)
        ax.plot(t, sig(f"controller.ref_{name}"), "--", label=f"{name}* (reference)")
        ax.set_ylabel(name)
        ax.legend(fontsize=7)
    for ax, pair in ((axes[2, 0], ("de_left", "de_right")), (axes[2, 1], ("da_left", "da_right"))):
        for s in pair:
            ax.plot(t, sig(f"actuators.{s}"), label=s)
        ax.set_ylabel("surface [rad]")
        ax.legend(fontsize=7)
    axes[3, 0].plot(t, sig("controller.M_r"), label="M_r")
    axes[3, 0].plot(t, sig("controller.J"), label="J")
    axes[3, 0].plot(t, sig("actuators.dr"), label="rudder [rad]")
    axes[3, 0].set_yscale("symlog", linthresh=1.0)
    axes[3, 0].legend(fontsize=7)
    axes[3, 1].plot(t, 50.0 * sig("controller.eps_r"), label="50 epsilon (r, the v loop's rate)")
    axes[3, 1].plot(t, sig("controller.y_v"), label="y (v) [m/s]")
    axes[3, 1].legend(fontsize=7)
    for ax in axes[3]:
        ax.set_xlabel("time [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def error_rows(r) -> list[str]:
    """RMS of y and epsilon per output in the WINDOWS, and the largest M_r."""
    t = np.asarray(r.time)
    rows = []
    for kind, names in (("y", TRACKED), ("eps", ("alpha", "q", "r", "p"))):
        for name in names:
            x = column(r, f"controller.{kind}_{name}")
            cells = [np.sqrt(np.mean(x[(t >= a) & (t < b)] ** 2)) for a, b in WINDOWS]
            rows.append(f"{kind}_{name}: " + "  ".join(f"{c:.3g}" for c in cells))
    after = t >= 60.0
    h, V, phi = column(r, "airframe.h")[after], column(r, "airframe.V")[after], column(r, "airframe.phi")[after]
    rows.append(f"max M_r after 60 s: {np.max(column(r, 'controller.M_r')[after]):.3g}; "
                f"height after 60 s: lowest {h.min() - h[0]:+.0f} m, highest {h.max() - h[0]:+.0f} m, "
                f"at the end {h[-1] - h[0]:+.0f} m; V {V.min():.1f}-{V.max():.1f} m/s; "
                f"largest |phi| {np.abs(phi).max():.2f} rad")
    return rows


COMPARED = ("p", "q", "beta") + tuple(f"y_{name}" for name in TRACKED)
"""The allocator's comparison with the fixed P: the master's RMS p, q, beta errors against the
common reference model over its after-failure window (60-120 s, summary.json) and the RMS of
the law's tracking errors y over the whole flight after the failure (60-130 s)."""


def compared_errors(folder: Path) -> dict[str, float]:
    """The COMPARED errors of one flown case."""
    import json

    metrics = json.loads((folder / "summary.json").read_text())["metrics"]
    out = {name: float(metrics[f"rms_{name}_error_after"]) for name in ("p", "q", "beta")}
    r = read_csv(folder / "results.csv")
    after = np.asarray(r.time) >= 60.0
    for name in TRACKED:
        out[f"y_{name}"] = float(np.sqrt(np.mean(column(r, f"controller.y_{name}")[after] ** 2)))
    return out


def allocator_table(paths: dict[str, Path]) -> list[str]:
    """Rows fixed P against the allocator on cases a and b (COMPARED), with their ratio and
    whether the allocator is worse."""
    rows = ["case  error     fixed P  allocator  ratio"]
    roll = []
    for case in ("a", "b"):
        fixed, allocated = (compared_errors(paths[name].parent) for name in (case, f"{case}-allocator"))
        roll.append((fixed["p"], allocated["p"]))
        for name in COMPARED:
            ratio = allocated[name] / fixed[name]
            rows.append(f"{case:5s} {name:8s} {fixed[name]:8.4g} {allocated[name]:9.4g}  {ratio:5.3f}"
                        + ("  worse" if allocated[name] > fixed[name] else ""))
    met = all(a <= f for f, a in roll) and any(a < f for f, a in roll)
    rows.append("the check (RMS roll-rate error after the failure no worse on a and b, better on one): "
                + ("met" if met else "NOT met"))
    return rows


def replayed_inputs(r) -> list:
    """One ControllerInputs per recorded row of a results file (the law's inputs)."""
    from ftfc_fmus.common.contract import CONTROLLER_INPUTS
    from ftfc_fmus.controller.common import ControllerInputs

    sources = {}
    for name in CONTROLLER_INPUTS:
        for instance in ("pilot", "airframe", "actuators", "identifier"):
            if f"{instance}.{name}" in r:
                sources[name] = column(r, f"{instance}.{name}")
                break
    rows = []
    for k in range(len(r.time)):
        s = ControllerInputs()
        for name, values in sources.items():
            setattr(s, name, bool(values[k]) if name.endswith("_failed") else float(values[k]))
        rows.append(s)
    return rows


def step_cost(make_law, rows: list, h: float, repeats: int = 3) -> float:
    """[us] Thread CPU time per ``step`` of a fresh law over ``rows``, best of ``repeats``."""
    import time

    best = float("inf")
    for _ in range(repeats):
        law = make_law()
        start = time.thread_time()
        for k, s in enumerate(rows):
            law.step(s, k * h, h)
        best = min(best, (time.thread_time() - start) / len(rows) * 1e6)
    return best


SHIFTS = (0.0, 0.01, 0.03, 0.05, 0.1, 0.2)
"""[s] the failure-time shifts of ``--shifted``."""


def shifted(out: Path) -> None:
    """Case b with its failures shifted by ``SHIFTS``, fixed P and allocator: whether the
    allocator's differences on y_theta and y_v are systematic or noise of the flight."""
    text = (SURFACES / CASES["b"][0]).read_text().replace('extends = "pattern.toml"',
                                                         f'extends = "{(SURFACES / "pattern.toml").as_posix()}"')
    print("shift [s]  y_theta fixed / allocator (ratio)   y_v fixed / allocator (ratio)")
    for shift in SHIFTS:
        scenario = out / f"b-shift-{shift}.toml"
        scenario.parent.mkdir(parents=True, exist_ok=True)
        scenario.write_text(text.replace("time = 60.0", f"time = {60.0 + shift}"))
        errors = []
        for name, params in (("fixed", {}), ("allocator", {"controller.allocator": 1})):
            folder = out / f"b-shift-{shift}-{name}"
            run_scenario(scenario, controller="RFCS", out=folder, plots=False, parameters=params)
            errors.append(compared_errors(folder))
        f, a = errors
        print(f"{shift:9.2f}  {f['y_theta']:.5f} / {a['y_theta']:.5f} ({a['y_theta'] / f['y_theta']:.4f})"
              f"   {f['y_v']:.3f} / {a['y_v']:.3f} ({a['y_v'] / f['y_v']:.4f})", flush=True)


def speed(path: Path) -> None:
    """Print the laws' per-step cost on the inputs recorded in ``path`` (module text)."""
    from ftfc_fmus.controller.andi import ANDILaw
    from ftfc_fmus.controller.ansc import ANSCLaw
    from ftfc_fmus.controller.indi import INDILaw
    from ftfc_fmus.controller.pi import PILaw
    from ftfc_fmus.controller.rfcs import RFCSConfig, RFCSLaw
    from ftfc_fmus.controller.sami import SAMILaw

    r = read_csv(path)
    rows = replayed_inputs(r)
    h = float(r.time[1] - r.time[0])
    laws = {"RFCS": RFCSLaw, "RFCS allocator": lambda: RFCSLaw(config=RFCSConfig(allocator=1)),
            "PI": PILaw, "ANDI": ANDILaw, "INDI": INDILaw, "SAMI": SAMILaw, "ANSC": ANSCLaw}
    for name, make in laws.items():
        print(f"{name}: {step_cost(make, rows, h):.1f} us per step ({len(rows)} steps)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/rfcs"))
    parser.add_argument("--reuse", action="store_true", help="use the results already in --out")
    parser.add_argument("--speed", action="store_true", help="also time the laws' step on case a's inputs")
    parser.add_argument("--speed-only", action="store_true", help="only time the laws' step (case a flown or reused)")
    parser.add_argument("--shifted", action="store_true",
                        help="only case b with the failure times shifted (SHIFTS), fixed P against the allocator")
    args = parser.parse_args()
    if args.shifted:
        shifted(args.out)
        return
    if args.speed_only:
        folder = args.out / "a"
        if not (args.reuse and (folder / "results.csv").is_file()):
            run_scenario(SURFACES / CASES["a"][0], controller="RFCS", out=folder, plots=False)
        speed(folder / "results.csv")
        return
    paths = fly(args.out, args.reuse)
    print("windows", WINDOWS)
    for name, path in paths.items():
        r = read_csv(path)
        figure(r, f"RFCS, case {name}", args.out / f"rfcs-{name}.png")
        print(f"--- {name}")
        print("\n".join(error_rows(r)))
    print("--- allocator against the fixed P")
    print("\n".join(allocator_table(paths)))
    if args.speed:
        speed(paths["a"])


if __name__ == "__main__":
    main()
