"""Fly Airframe.fmu alone in ecos (the ``ecospy`` package; no ftfc code).

    pip install ecospy                    # Linux also needs TBB: apt-get install libtbb12
    python examples/importing/ecos_airframe.py build/fmus/Airframe.fmu --V0 100 --h0 1500

Hands-off: nothing sets the airframe's inputs, so elevator and thrust keep their start
values, the trim the FMU computes at initialization for the given V0 and h0 (set here in
initialization mode, as ecos sets every value). A trimmed start stays trimmed: the
program prints the largest change of V, h and alpha over the run.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from ecospy import EcosSimulation, EcosSimulationStructure
from pythonfmu_exit import release_pythonfmu_state

WATCHED = ("V", "h", "alpha")


def fly(fmu: str, stop_time: float, step_size: float, V0: float, h0: float) -> dict[str, tuple[float, float]]:
    """Run the airframe hands-off; {signal: (start value, largest |change| from it)}."""
    with EcosSimulationStructure() as structure:
        structure.add_model("airframe", fmu)
        with EcosSimulation(structure=structure, step_size=step_size) as sim:
            sim.set_real("airframe::V0", V0)
            sim.set_real("airframe::h0", h0)
            if not sim.init():
                raise RuntimeError(f"{fmu}: ecos could not initialize the airframe")
            start = {s: sim.get_real(f"airframe::{s}") for s in WATCHED}
            change = dict.fromkeys(WATCHED, 0.0)
            for _ in range(int(round(stop_time / step_size))):
                sim.step()
                for s in WATCHED:
                    change[s] = max(change[s], abs(sim.get_real(f"airframe::{s}") - start[s]))
            sim.terminate()
    release_pythonfmu_state()   # pythonfmu's exit-time double release, avoided (pythonfmu_exit.py)
    return {s: (start[s], change[s]) for s in WATCHED}


def main(argv: Sequence[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("fmu", nargs="?", default="build/fmus/Airframe.fmu", help="Airframe.fmu (ftfc build writes it)")
    ap.add_argument("--stop-time", type=float, default=20.0, help="[s] end of the run (default 20)")
    ap.add_argument("--step-size", type=float, default=0.01, help="[s] communication step (default 0.01)")
    ap.add_argument("--V0", type=float, default=90.0, help="[m/s] trim airspeed (default 90)")
    ap.add_argument("--h0", type=float, default=2000.0, help="[m] trim altitude (default 2000)")
    args = ap.parse_args(argv)
    out = fly(args.fmu, args.stop_time, args.step_size, args.V0, args.h0)
    print(f"ecos airframe: t = {args.stop_time:g} s hands-off; "
          + ", ".join(f"{s} start {v0:.12g}, largest change {d:.3g}" for s, (v0, d) in out.items()))


if __name__ == "__main__":
    main()
