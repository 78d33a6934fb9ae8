"""Run the whole system, build/citation.ssp, in ecos (the ``ecospy`` package; no ftfc code).

    pip install ecospy                    # Linux also needs TBB: apt-get install libtbb12
    python examples/importing/ecos_ssp.py build/citation.ssp
    python examples/importing/ecos_ssp.py build/citation.ssp --hardover-at 5 --csv ecos.csv

No pilot: the inputs nothing feeds keep their start values (trim thrust, zero pilot
commands), so the PI controller flies trimmed and hands-off. ``--hardover-at T`` sets the
actuators' parameters for an aileron hardover at T s. ecos couples the FMUs like ftfc's
Jacobi master: every FMU steps t -> t + h on the inputs of time t, then the outputs are
passed on. The airframe's signals are read after every step; ``--csv`` writes them.

Two work-arounds (docs/importing.md): ecos leaves the unpacked SSP (3 MB) in the temporary
folder, so the SSP is loaded with TMPDIR pointing at a folder of our own that is removed
afterwards; and pythonfmu's exit-time double release is avoided by calling
``finalizePythonInterpreter`` after the simulation is freed (pythonfmu_exit.py).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np
from ecospy import EcosSimulation
from pythonfmu_exit import release_pythonfmu_state

SIGNALS = ("phi", "theta", "psi", "h", "V", "alpha", "beta", "p", "q", "r")
"""Airframe outputs recorded (recorded as ``airframe.<name>``; ecos calls them ``airframe::<name>``)."""

HARDOVER = 1   # actuators.failure_mode: hardover (docs/actuators.md)
AILERON = 1    # actuators.failure_surface: 0 elevator, 1 aileron, 2 rudder


@contextlib.contextmanager
def _private_tmpdir() -> Iterator[None]:
    """TMPDIR set to a fresh folder, removed (with what ecos unpacked into it) at the end."""
    old = os.environ.get("TMPDIR")
    with tempfile.TemporaryDirectory(prefix="ecos-") as tmp:
        os.environ["TMPDIR"] = tmp
        try:
            yield
        finally:
            if old is None:
                del os.environ["TMPDIR"]
            else:
                os.environ["TMPDIR"] = old


def simulate(ssp: str | Path, stop_time: float, step_size: float, hardover_at: float | None) -> np.ndarray:
    """Fly the SSP in ecos; a structured array with ``time`` and ``airframe.<signal>`` columns,
    one row at the start and one after every step (ecos's own time: it adds h every step)."""
    names = [f"airframe::{s}" for s in SIGNALS]
    rows = []
    with _private_tmpdir(), EcosSimulation(ssp_path=str(ssp), step_size=step_size) as sim:
        if hardover_at is not None:
            sim.set_integer("actuators::failure_mode", HARDOVER)
            sim.set_integer("actuators::failure_surface", AILERON)
            sim.set_real("actuators::failure_time", hardover_at)
        if not sim.init():
            raise RuntimeError(f"{ssp}: ecos could not initialize the system")
        rows.append((sim.get_time(), *(sim.get_real(n) for n in names)))
        for _ in range(int(round(stop_time / step_size))):
            sim.step()
            rows.append((sim.get_time(), *(sim.get_real(n) for n in names)))
        sim.terminate()
    release_pythonfmu_state()           # the instances are freed: now, not at exit
    return np.array(rows, dtype=[("time", float)] + [(f"airframe.{s}", float) for s in SIGNALS])


def write_csv(res: np.ndarray, path: str | Path) -> None:
    """The recorded signals as CSV, full precision, header ``time,airframe.phi,...``."""
    np.savetxt(path, res.view((float, len(res.dtype.names))), delimiter=",", fmt="%.17g",
               header=",".join(res.dtype.names), comments="")


def main(argv: Sequence[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("ssp", nargs="?", default="build/citation.ssp", help="the SSP archive (ftfc build writes it)")
    ap.add_argument("--stop-time", type=float, default=20.0, help="[s] end of the run (default 20)")
    ap.add_argument("--step-size", type=float, default=0.01, help="[s] communication step (default 0.01)")
    ap.add_argument("--hardover-at", type=float, default=None, metavar="T",
                    help="[s] aileron hardover at T (default: none, hands-off trimmed flight)")
    ap.add_argument("--csv", default=None, help="write the airframe's signals to this CSV file")
    args = ap.parse_args(argv)
    res = simulate(args.ssp, args.stop_time, args.step_size, args.hardover_at)
    if args.csv:
        write_csv(res, args.csv)
    dev = {s: np.max(np.abs(res[f"airframe.{s}"] - res[f"airframe.{s}"][0])) for s in ("V", "h", "alpha")}
    print(f"ecos: {len(res) - 1} steps to t = {res['time'][-1]:.6f} s, peak bank "
          f"{math.degrees(np.max(np.abs(res['airframe.phi']))):.3f} deg, final h {res['airframe.h'][-1]:.3f} m, "
          f"largest change from the start: V {dev['V']:.3g} m/s, h {dev['h']:.3g} m, alpha {dev['alpha']:.3g} rad")


if __name__ == "__main__":
    main()
