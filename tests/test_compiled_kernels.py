"""The compiled kernels against the pure-Python models they restate, and the switch between them.

Each kernel is compiled here from its C source into a temporary folder (skipped, with the
reason, where the machine has no C compiler or no Python headers) and must give the Python
model's results bit for bit; the FMU-level tests fly the built FMUs both ways.
"""

from __future__ import annotations

import math
import random
from pathlib import Path

import pytest
from ftfc.build import bundled_kernels
from ftfc_fmus.airframe import compiled
from ftfc_fmus.airframe.damage import Damage, damaged_aircraft
from ftfc_fmus.airframe.ground_effect import GroundEffect
from ftfc_fmus.airframe.model import AirframeModel, Switches
from ftfc_fmus.common import kernels
from ftfc_fmus.common.aircraft import citation

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def airframe_kernel(compiled_kernel):
    """The airframe kernel compiled from fmus/airframe/airframe_kernel.c."""
    return compiled_kernel(ROOT / "fmus" / "airframe" / "airframe_kernel.c")


def _compiled(model: AirframeModel, kernel) -> compiled.CompiledAirframeModel:
    assert compiled.unsupported_reason(model) is None
    return compiled.CompiledAirframeModel(model, kernel.step, kernel.output_values)


def _random_point(rng: random.Random) -> tuple:
    x = [rng.uniform(40.0, 150.0), rng.uniform(-10.0, 10.0), rng.uniform(-10.0, 20.0),
         *(rng.uniform(-1.0, 1.0) for _ in range(3)), rng.uniform(-1.5, 1.5), rng.uniform(-1.2, 1.2),
         rng.uniform(-3.0, 3.0), rng.uniform(-1e4, 1e4), rng.uniform(-1e4, 1e4), -rng.uniform(0.0, 14000.0)]
    inputs = (rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(0.0, 2e4))
    wind = tuple(rng.uniform(-15.0, 15.0) for _ in range(3)) + tuple(rng.uniform(-0.1, 0.1) for _ in range(3))
    asym = (rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(0.0, 0.05))
    return x, inputs, wind, asym


MODELS = {
    "citation": lambda: AirframeModel(),
    "split-surface effects": lambda: AirframeModel(cross={k: citation().estimates[k].value
                                                          for k in compiled.CROSS_EFFECTS}),
    "damaged, lighter": lambda: AirframeModel(damaged_aircraft(citation(), Damage(vertical_tail=0.6, htail_left=0.4)),
                                              mass=5500.0),
    "no aero, no gravity": lambda: AirframeModel(switches=Switches(aero=False, gravity=False)),
    "no thrust": lambda: AirframeModel(switches=Switches(thrust=False)),
    "ground effect": lambda: AirframeModel(ground=GroundEffect(elevation=0.0)),
}


def test_airframe_kernel_in_ground_effect_is_the_python_model_bit_for_bit(airframe_kernel):
    # heights from below the ground (clamped) to several spans over a runway at 300 m
    python = AirframeModel(ground=GroundEffect(elevation=300.0))
    fast = _compiled(python, airframe_kernel)
    rng = random.Random(7)
    for n in range(400):
        x, (de, da, dr, thrust), wind, asym = _random_point(rng)
        x[11] = -300.0 - rng.uniform(-1.0, 60.0)
        assert fast.step(x, de, da, dr, thrust, 0.01, 1 + n % 3, wind, asym) == \
            python.step(x, de, da, dr, thrust, 0.01, 1 + n % 3, wind, asym)
        assert fast.output_values(x, de, da, dr, thrust, wind, asym) == \
            python.output_values(x, de, da, dr, thrust, wind, asym)


@pytest.mark.parametrize("name", MODELS)
def test_airframe_kernel_is_the_python_model_bit_for_bit(airframe_kernel, name):
    python = MODELS[name]()
    fast = _compiled(python, airframe_kernel)
    rng = random.Random(hash(name) % 1000)
    for n in range(400):
        x, (de, da, dr, thrust), wind, asym = _random_point(rng)
        substeps = 1 + n % 3
        assert fast.step(x, de, da, dr, thrust, 0.01, substeps, wind, asym) == \
            python.step(x, de, da, dr, thrust, 0.01, substeps, wind, asym)
        assert fast.output_values(x, de, da, dr, thrust, wind, asym) == \
            python.output_values(x, de, da, dr, thrust, wind, asym)


def test_airframe_kernel_flies_the_python_trajectory(airframe_kernel):
    # 60 s of a rolling, pitching flight in a gusting wind: the states stay equal bit for bit
    python = AirframeModel()
    fast = _compiled(python, airframe_kernel)
    x_py = x_c = [90.0 * math.cos(0.05), 0.0, 90.0 * math.sin(0.05), 0.0, 0.0, 0.0, 0.0, 0.05, 0.0, 0.0, 0.0, -2000.0]
    roll = 0.0
    for k in range(6000):
        t = 0.01 * k
        wind = (3.0 * math.sin(0.3 * t), 2.0, 0.5 * math.cos(t), 0.01 * math.sin(2 * t), 0.0, 0.0)
        de, da, dr = -0.02 + 0.01 * math.sin(0.5 * t), 0.02 * math.sin(0.2 * t), 0.005 * math.cos(0.7 * t)
        x_py = python.step(x_py, de, da, dr, 3200.0, 0.01, 1, wind)
        x_c = fast.step(x_c, de, da, dr, 3200.0, 0.01, 1, wind)
        assert x_c == x_py, f"step {k}"
        roll = max(roll, abs(x_py[6]))
    assert roll > 0.05      # the flight really manoeuvred


def test_airframe_kernel_at_rest_and_bad_input(airframe_kernel):
    python = AirframeModel()
    fast = _compiled(python, airframe_kernel)
    x = [0.0] * 11 + [-1000.0]      # V = 0: no aerodynamics, alpha = beta = 0
    assert fast.output_values(x, 0.0, 0.0, 0.0, 100.0) == python.output_values(x, 0.0, 0.0, 0.0, 100.0)
    with pytest.raises(ValueError, match="x: 3 values, expected 12"):
        fast.step([1.0, 2.0, 3.0], 0.0, 0.0, 0.0, 0.0, 0.01)
    with pytest.raises(ValueError, match="substeps"):
        fast.step(x, 0.0, 0.0, 0.0, 0.0, 0.01, 0)


def test_the_verified_python_source_is_todays():
    assert compiled.python_source_fingerprint() == compiled.VERIFIED_SOURCE, (
        "fmus/airframe/model.py or common/atmosphere.py changed: restate any change of the equations in "
        "airframe_kernel.c, run this file, then set compiled.VERIFIED_SOURCE to "
        f"{compiled.python_source_fingerprint()}")


def test_models_the_kernel_does_not_implement_run_in_python(airframe_kernel, monkeypatch):
    model = AirframeModel()
    model.ground_effect = True       # a feature the kernel does not know
    assert "ground_effect" in compiled.unsupported_reason(model)
    monkeypatch.setattr(compiled, "VERIFIED_SOURCE", "0" * 64)
    assert "changed" in compiled.unsupported_reason(AirframeModel())
    monkeypatch.setattr(compiled, "KERNEL", airframe_kernel)
    assert compiled.airframe_model(AirframeModel()).__class__ is AirframeModel     # fingerprint: Python
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "compiled")
    with pytest.raises(kernels.KernelUnavailable, match="airframe: the compiled kernel does not implement"):
        compiled.airframe_model(AirframeModel())


def test_the_kernel_switch(monkeypatch):
    present, missing = kernels.import_kernel("json", "decoder"), kernels.import_kernel("json", "no_such_kernel")
    assert missing == "json.no_such_kernel: compiled kernel not available (No module named 'json.no_such_kernel')"
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "python")
    assert kernels.select_kernel(present) is None
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "auto")
    assert kernels.select_kernel(present) is present
    assert kernels.select_kernel(present, enabled=False) is None
    assert kernels.select_kernel(missing) is None              # fallback
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "compiled")
    with pytest.raises(kernels.KernelUnavailable, match="json.no_such_kernel"):
        kernels.select_kernel(missing)
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "fast")
    with pytest.raises(ValueError, match="FTFC_KERNELS=fast: must be one of auto, python, compiled"):
        kernels.mode()


def test_the_fmus_fly_the_same_flight_both_ways(fmu_dir, monkeypatch):
    from ftfc.run import run_scenario

    if "airframe_kernel" not in bundled_kernels(fmu_dir / "Airframe.fmu"):
        pytest.skip("Airframe.fmu was built without its kernel (no compiler at build time)")
    runs = {}
    for mode in ("python", "compiled"):
        monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, mode)     # compiled: an error if unavailable
        runs[mode] = run_scenario(ROOT / "scenarios" / "smoke.toml", controller="ANDI", out=None, fmu_dir=fmu_dir,
                                  build=False, plots=False, stop_time=8.0,
                                  parameters={"identifier.compiled": False})   # to a bound: test_compiled_identifier.py
    python, fast = runs["python"].results, runs["compiled"].results
    assert python.names == fast.names
    for name in python.names:
        assert list(python[name]) == list(fast[name]), name
    assert max(abs(v) for v in python["airframe.p"]) > 0.01      # the pilot's roll pulses flew


_FLY_ONE_SECOND = """
import sys, fmpy
messages = []
try:
    res = fmpy.simulate_fmu(sys.argv[1], stop_time=1.0, step_size=0.01, output=["h"], debug_logging=True,
                            logger=lambda *args: messages.append(args[-1].decode()))
    print("h", res["h"][-1])
except Exception:
    print("failed:", " | ".join(m for m in messages if "Kernel" in m))
"""


def _fly_in_a_new_process(fmu: Path, mode: str) -> str:
    """One second of ``fmu`` flown by fmpy in a fresh interpreter (pythonfmu runs the first
    loaded FMU's modules for every later one of the same name in a process)."""
    import os
    import subprocess
    import sys

    env = {**os.environ, kernels.ENVIRONMENT_VARIABLE: mode}
    done = subprocess.run([sys.executable, "-c", _FLY_ONE_SECOND, str(fmu)], env=env, capture_output=True,
                          text=True, timeout=300)
    return done.stdout.strip()


def test_without_a_compiler_the_fmu_is_built_without_its_kernel_and_flies_in_python(tmp_path, monkeypatch):
    from ftfc.build import build_fmu
    from ftfc.system import FMUS

    spec = next(s for s in FMUS if s.identifier == "Airframe")
    missing = tmp_path / "no-such-compiler"
    monkeypatch.setenv("CC", str(missing))
    said: list[str] = []
    fmu = build_fmu(spec, tmp_path, log=said.append)
    assert bundled_kernels(fmu) == []
    assert said == [f"airframe_kernel.c: compiler {missing} not found ([Errno 2] No such file or directory: "
                    f"'{missing}'): the FMU runs the pure-Python model"]
    flown = _fly_in_a_new_process(fmu, "auto")
    assert flown.startswith("h ") and abs(float(flown.split()[1]) - 2000.0) < 1.0    # trimmed, level
    refused = _fly_in_a_new_process(fmu, "compiled")
    assert refused.startswith("failed:") and "KernelUnavailable" in refused
    assert "ftfcfmu_airframe.airframe.airframe_kernel: compiled kernel not available" in refused
