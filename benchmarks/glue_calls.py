"""The FMI calls of one communication step through pythonfmu, one by one (prints measured figures).

    python benchmarks/glue_calls.py [--controller PI] [--scenario scenarios/validation.toml]

Loads the scenario's system as ``ftfc run`` does, initializes it, and times every batched
call of a recording step's plan (each fmi2Set*/fmi2Get* of each FMU) repeated in place,
best of 5, in the thread's CPU time:

- through FMI: the call as the stepping loop makes it (ctypes, pythonfmu's native glue, the
  slave's ``set_*``/``get_*``);
- the slave's Python side alone: the same ``set_*``/``get_*`` called directly on the
  adapter instance.

Their difference is pythonfmu's native glue and ctypes: per call a list of the value
references built from C (and one of the values for a set), a method call looked up by name,
the log buffer cleared; it grows with the number of values. Repeating a get or a set of the
same values does not change an FMU, so the figures are those of the calls of a step.
"""

from __future__ import annotations

import argparse
import gc
import sys
import time
from pathlib import Path

from ftfc.pilot import Pilot
from ftfc.run import cosimulation, make_system
from ftfc.scenario import load_scenario

CLOCK = time.thread_time_ns


def per_call_us(fn, *args, n: int = 20000, repeats: int = 5) -> float:
    """Best of ``repeats`` of the mean CPU time of ``fn(*args)`` over ``n`` calls [us]."""
    best = float("inf")
    for _ in range(repeats):
        t0 = CLOCK()
        for _ in range(n):
            fn(*args)
        best = min(best, (CLOCK() - t0) / n / 1000.0)
    return best


def slaves_by_instance() -> dict[str, object]:
    """The live adapter instances (ComponentSlave subclasses) by instance name."""
    return {o.instance_name: o for o in gc.get_objects()
            if hasattr(o, "_get_requests") and hasattr(o, "instance_name")}


def python_side(slave, kind: str, getting: bool, vrs: list[int], values: list) -> tuple:
    """The adapter's own method serving the call and its arguments."""
    method = getattr(slave, f"{'get' if getting else 'set'}_{kind.lower()}")
    if getting:
        return method, (vrs,)
    cast = float if kind == "Real" else int if kind == "Integer" else bool
    return method, (vrs, [cast(v) for v in values])


def kind_of(unit, fn, getting: bool) -> str:
    """The FMI type whose fmi2Get (``getting``) or fmi2Set ``fn`` is."""
    return next(k for k, f in (unit.get if getting else unit.set).items() if f is fn)


def measure(scenario: str, controller: str | None) -> list[tuple[str, str, str, int, float, float]]:
    """(instance, set/get, kind, values, us through FMI, us of the Python side) per call."""
    sc = load_scenario(scenario)
    system = make_system(sc, Path("build/fmus"), controller)
    sim = cosimulation(system, step_size=sc.step_size, coupling=sc.coupling, order=sc.order,
                       multirate=sc.multirate, parameters=sc.parameter_values(), pilot=Pilot(sc.pilot),
                       record=sc.record_signals)
    rows = []
    with sim:
        sim.initialize()
        slaves = slaves_by_instance()
        for stage in sim.plans()[0].recording:
            calls = [(p.set_fn, p, False) for p in stage.pushes] + [(p.get_fn, p, True) for p in stage.pulls]
            for fn, call, getting in calls:
                kind = kind_of(call.unit, fn, getting)
                n = call.n.value
                fmi = per_call_us(fn, call.c, call.vr, call.n, call.buf)
                method, args = python_side(slaves[call.unit.name], kind, getting, list(call.vr)[:n],
                                           list(call.buf)[:n])
                rows.append((call.unit.name, "get" if getting else "set", kind, n, fmi, per_call_us(method, *args)))
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="scenarios/validation.toml")
    ap.add_argument("--controller", default=None)
    args = ap.parse_args()
    rows = measure(args.scenario, args.controller)
    print(f"{'instance':<11} {'call':<12} {'values':>6} {'through FMI [us]':>17} {'Python side [us]':>17}")
    for name, what, kind, n, fmi, py in rows:
        print(f"{name:<11} {what + ' ' + kind:<12} {n:>6} {fmi:>17.2f} {py:>17.2f}")
    fmi, py = sum(r[4] for r in rows), sum(r[5] for r in rows)
    print(f"{len(rows)} calls per recording step: {fmi:.1f} us through FMI, of which {py:.1f} us the slaves' "
          f"Python and {fmi - py:.1f} us pythonfmu's native glue and ctypes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
