"""Cost of the wind: Wind step against airframe step, in one run.

    python benchmarks/wind_cost.py [--steps 20000]

Prints, per communication step, the model-level cost of WindModel.step (moderate
turbulence, descending at 4 m/s through 600 m with the airspeed jittering as in turbulence:
default tolerances; and with both tolerances 0, coefficients recomputed every step), in Python
and on the compiled kernel (fmus/wind/wind_kernel.c, compiled here), and of
AirframeModel.step + output_values, and the same through fmpy (doStep + batched get/set of
each FMU; Wind.fmu with its parameter ``compiled`` false and true). With --system, also the
wall time of 60 s of the default system (airframe, actuators, identifier, PI controller)
through the master without and with a wind instance (contract.WIND_CONNECTIONS added; the
lead's scenario integration will do the same).
Wall-clock ratios from one run on a shared machine.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from ftfc.build import DEFAULT_OUT, build_all, compile_kernel
from ftfc_fmus.airframe.model import AirframeModel
from ftfc_fmus.airframe.trim import trim
from ftfc_fmus.common.kernels import load_module
from ftfc_fmus.wind.compiled import CompiledWindModel
from ftfc_fmus.wind.model import WindModel, WindSettings

WIND_KERNEL = Path(__file__).resolve().parents[1] / "fmus" / "wind" / "wind_kernel.c"


def wind_kernel_step():
    """The ``step`` of the wind kernel compiled from its source into a temporary folder."""
    module = load_module("wind_kernel", compile_kernel(WIND_KERNEL, Path(tempfile.mkdtemp(prefix="wind_cost_"))))
    if isinstance(module, str):
        raise ImportError(module)
    return module.step


def per_step(fn, steps: int) -> float:
    """Best of three: seconds per call of fn(k)."""
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        for k in range(steps):
            fn(k)
        best = min(best, (time.perf_counter() - t0) / steps)
    return best


def model_costs(steps: int) -> dict[str, float]:
    model = AirframeModel()
    t = trim(model, 2000.0, 90.0)
    x = t.state()
    wind = (1.0, 2.0, 0.5, 0.01, 0.01, 0.01)

    def airframe(k):
        model.output_values(model.step(x, t.de, 0.0, 0.0, t.thrust, 0.01, 1, wind), t.de, 0.0, 0.0, t.thrust, wind)

    costs = {"airframe model step + outputs": per_step(airframe, steps)}
    kernel_step = wind_kernel_step()
    for label, exact in (("wind model step (default tolerances)", False), ("wind model step (exact every step)", True)):
        tolerances = {"coefficient_tolerance": 0.0, "airspeed_tolerance": 0.0} if exact else {}
        for path in ("python", "compiled"):
            w = WindModel(WindSettings(turbulence=2, **tolerances))
            w.start(0.0, 600.0, 80.0, 0.0)
            w = CompiledWindModel(w, kernel_step) if path == "compiled" else w

            def wind_step(k, w=w):
                V = 80.0 + 2.0 * math.sin(0.003 * k) + 0.1 * (k % 7 - 3)
                w.step(0.01 * k, 0.01, 600.0 - 0.04 * (k % 5000), V, 0.0)

            costs[f"{label}, {path}"] = per_step(wind_step, steps)
    return costs


def fmu_cost(path, inputs: list[str], outputs: list[str], params: dict, steps: int) -> float:
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="bench")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    for name, value in params.items():
        if isinstance(value, bool):
            fmu.setBoolean([vr[name]], [value])
        else:
            fmu.setInteger([vr[name]], [value])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    ins, outs = [vr[n] for n in inputs], [vr[n] for n in outputs]
    values = [fmu.getReal([vr[n]])[0] for n in inputs]

    def one(k):
        fmu.setReal(ins, values)
        fmu.doStep(0.01 * k, 0.01)
        fmu.getReal(outs)

    cost = per_step(one, steps)
    fmu.terminate()
    fmu.freeInstance()
    return cost


def system_wall_time(wind: dict | None, stop_time: float = 60.0) -> float:
    """Seconds of ``run`` of the default system, with a wind instance of parameters ``wind``."""
    from ftfc.cosim import CoSimulation
    from ftfc.system import Component, default_system, prune_connections
    from ftfc_fmus.common.contract import WIND_CONNECTIONS

    system = default_system(DEFAULT_OUT)
    if wind is not None:
        system.components["wind"] = Component("wind", DEFAULT_OUT / "Wind.fmu", wind)
        system.connections = list(system.connections) + list(WIND_CONNECTIONS)
    prune_connections(system)
    cosim = CoSimulation(system)
    try:
        cosim.initialize()
        t0 = time.perf_counter()
        cosim.run(stop_time, record=["airframe.alpha", "airframe.V", "airframe.h"])
        return time.perf_counter() - t0
    finally:
        cosim.close()


def system_costs() -> None:
    """Print the default system's wall time without and with the wind, three times."""
    for _ in range(3):
        still = system_wall_time(None)
        turbulent = system_wall_time({"turbulence": 2, "seed": 3, "wind_speed": 10.0})
        mean = system_wall_time({"wind_speed": 10.0})
        print(f"60 s of the default system: still air {still:.3f} s; with Wind.fmu, moderate turbulence and "
              f"mean wind {turbulent:.3f} s (x{turbulent / still:.3f}); mean wind only {mean:.3f} s "
              f"(x{mean / still:.3f})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--system", action="store_true", help="also time the default system with and without wind")
    args = ap.parse_args()
    steps = args.steps
    costs = model_costs(steps)
    build_all(DEFAULT_OUT, log=lambda m: None)
    from ftfc_fmus.common.contract import AIRFRAME_INPUTS, AIRFRAME_OUTPUTS, WIND_INPUTS, WIND_OUTPUTS
    costs["Airframe.fmu doStep + get/set (fmpy)"] = fmu_cost(DEFAULT_OUT / "Airframe.fmu", list(AIRFRAME_INPUTS),
                                                             list(AIRFRAME_OUTPUTS), {}, steps // 4)
    for compiled in (False, True):
        costs[f"Wind.fmu doStep + get/set (fmpy), compiled {str(compiled).lower()}"] = fmu_cost(
            DEFAULT_OUT / "Wind.fmu", list(WIND_INPUTS), list(WIND_OUTPUTS), {"turbulence": 2, "compiled": compiled},
            steps // 4)
    base = costs["airframe model step + outputs"]
    for label, c in costs.items():
        print(f"{label:45s} {c * 1e6:8.2f} us   {c / base:5.2f} x airframe model")
    ratio = costs["Wind.fmu doStep + get/set (fmpy), compiled true"] / costs["Airframe.fmu doStep + get/set (fmpy)"]
    print(f"Wind.fmu / Airframe.fmu per step through fmpy: {ratio:.2f}")
    if args.system:
        system_costs()


if __name__ == "__main__":
    main()
