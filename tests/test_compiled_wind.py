"""The wind's compiled kernel (fmus/wind/wind_kernel.c) against the pure-Python model it
restates, bit for bit, and its fallback to Python."""

from __future__ import annotations

import copy
import math
import random
import struct
from pathlib import Path

import pytest
from fmu_helpers import Slave
from ftfc.build import bundled_kernels
from ftfc_fmus.common import kernels
from ftfc_fmus.common.contract import WIND_OUTPUTS
from ftfc_fmus.wind import compiled
from ftfc_fmus.wind.model import BLOCK, WindModel, WindSettings

ROOT = Path(__file__).resolve().parent.parent
STEPS = 4000


@pytest.fixture(scope="module")
def wind_kernel(compiled_kernel):
    """The wind's kernel compiled from fmus/wind/wind_kernel.c."""
    return compiled_kernel(ROOT / "fmus" / "wind" / "wind_kernel.c")


SETTINGS = {
    "moderate turbulence, default tolerances": WindSettings(turbulence=2, seed=3),
    "severe, coefficients every step, mean wind with profile": WindSettings(
        turbulence=3, coefficient_tolerance=0.0, airspeed_tolerance=0.0, wind_speed=8.0, wind_from=2.0,
        wind_profile=1, h_ground=120.0),
    "light, W20 set, channels off, gust, log gust, microburst": WindSettings(
        turbulence=1, turbulence_W20=12.0, turbulence_v=False, turbulence_q=False, gust_amplitude=4.0,
        gust_length=60.0, gust_start=3.0, gust_axis=1, log_gust=True, log_gust_noise_variance=2.0,
        microburst=True, airspeed_tolerance=0.2),
    "no turbulence: held lateral gust, log gust": WindSettings(
        gust_amplitude=-3.0, gust_axis=2, gust_hold=True, gust_start=1.0, log_gust=True, seed=9),
    "vertical gust, microburst, mean wind (no random channel)": WindSettings(
        gust_amplitude=2.5, gust_length=40.0, microburst=True, microburst_h_shear=50.0, wind_speed=6.0),
}


def bits(values) -> bytes:
    """The bytes of the doubles ``values`` (a bit-for-bit comparison: -0.0 is not 0.0)."""
    values = list(values)
    return struct.pack(f"{len(values)}d", *values)


def state(model: WindModel) -> bytes:
    """Every number of the wind's state and outputs."""
    x = model.dryden.x if model.dryden is not None else []
    return bits([*model.output, *model.turbulent, *x, model.x_log_gust, model.gust_distance, model.time])


def inputs(rng: random.Random, k: int) -> tuple[float, float, float, float, float]:
    """t, dt, h, V, psi of step k: a descent from 800 m to below the ground with airspeed and
    step-size changes (so the coefficients are recomputed), V below airspeed_min at times."""
    dt = 0.01 if k < STEPS // 2 else 0.02
    h = 800.0 - 0.21 * k + rng.uniform(-2.0, 2.0)
    V = 75.0 + 15.0 * math.sin(0.002 * k) + rng.uniform(-1.0, 1.0) if k % 500 < 480 else rng.uniform(0.0, 12.0)
    return 0.01 * k, dt, h, V, rng.uniform(-math.pi, math.pi)


def fly(python: WindModel, fast, steps: int, seed: int) -> int:
    """Step both with the same inputs, checking every state; the coefficient recomputations."""
    rng = random.Random(seed)
    recomputed, last = 0, None
    for k in range(steps):
        step_inputs = inputs(rng, k)
        out_python = python.step(*step_inputs)
        out_fast = fast.step(*step_inputs)
        assert bits(out_fast) == bits(out_python), f"step {k}"
        assert state(fast.python) == state(python), f"step {k}"
        cache = compiled.cache_of(python.dryden)
        assert fast.cache == cache, f"step {k}: coefficients"
        recomputed += cache != last
        last = cache
    return recomputed


def pair(settings: WindSettings, kernel) -> tuple[WindModel, compiled.CompiledWindModel]:
    python, twin = WindModel(settings), WindModel(settings)
    python.start(0.0, 800.0, 80.0, 0.4)
    twin.start(0.0, 800.0, 80.0, 0.4)
    assert compiled.unsupported_reason(twin) is None
    return python, compiled.CompiledWindModel(twin, kernel.step)


@pytest.mark.parametrize("name", SETTINGS)
def test_wind_kernel_is_the_python_model_bit_for_bit(wind_kernel, name):
    settings = SETTINGS[name]
    python, fast = pair(settings, wind_kernel)
    recomputed = fly(python, fast, STEPS, seed=len(name))
    if settings.turbulence:
        assert recomputed >= (STEPS if settings.coefficient_tolerance == 0.0 else 50)
        assert max(abs(v) for v in python.turbulent[:3]) > 0.0
    if settings.gust_amplitude:
        assert python.gust_distance > 2.0 * settings.gust_length     # the gust passed (or held)


def test_a_copy_of_the_compiled_model_goes_on_as_the_python_model(wind_kernel):
    # an FMU state save/restore (deep copy) before a refill of the random blocks
    settings = SETTINGS["light, W20 set, channels off, gust, log gust, microburst"]
    python, fast = pair(settings, wind_kernel)
    fly(python, fast, BLOCK - 20, seed=5)
    python_copy, fast_copy = copy.deepcopy(python), copy.deepcopy(fast)
    assert fast_copy.cache == fast.cache and fast_copy.cache is not fast.cache
    fly(python, fast, 300, seed=6)
    fly(python_copy, fast_copy, 300, seed=6)
    assert state(fast_copy.python) == state(python)
    assert state(fast.python) == state(python)


def test_the_verified_python_source_is_todays():
    assert compiled.python_source_fingerprint() == compiled.VERIFIED_SOURCE, (
        "fmus/wind/model.py, turbulence.py or profiles.py changed: restate any change in wind_kernel.c, run "
        f"this file, then set compiled.VERIFIED_SOURCE to {compiled.python_source_fingerprint()}")


def test_wind_kernel_bad_input(wind_kernel):
    python, fast = pair(SETTINGS["moderate turbulence, default tolerances"], wind_kernel)
    assert wind_kernel.parameter_count() * 8 == len(compiled.kernel_parameters(python))
    assert wind_kernel.cache_count() == compiled.CACHE_COUNT
    with pytest.raises(ValueError, match="wind_kernel: the parameter block must be 70 doubles"):
        wind_kernel.step(b"", python, python.dryden.x, fast.cache, (0.0,) * 5, 0.0, 0.01, 100.0, 80.0, 0.0)
    with pytest.raises(ValueError, match="n: 4 values, expected 5"):
        wind_kernel.step(fast._params, python, python.dryden.x, fast.cache, (0.0,) * 4, 0.0, 0.01, 100.0, 80.0, 0.0)
    with pytest.raises(TypeError, match="cache a bytearray of 29 doubles"):
        wind_kernel.step(fast._params, python, python.dryden.x, b"", (0.0,) * 5, 0.0, 0.01, 100.0, 80.0, 0.0)


def test_models_the_kernel_does_not_implement_run_in_python(wind_kernel, monkeypatch):
    model = WindModel(SETTINGS["moderate turbulence, default tolerances"])
    model.dryden.von_karman = True        # a feature the kernel does not know
    assert "von_karman" in compiled.unsupported_reason(model)
    model = WindModel(WindSettings())
    model.veer = 0.1
    assert "model attributes veer" in compiled.unsupported_reason(model)
    monkeypatch.setattr(compiled, "KERNEL", wind_kernel)
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "auto")      # this test chooses the path itself
    assert type(compiled.wind_model(WindModel(WindSettings(turbulence=1)))) is compiled.CompiledWindModel
    assert type(compiled.wind_model(WindModel(WindSettings(turbulence=1)), enabled=False)) is WindModel
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "python")
    assert type(compiled.wind_model(WindModel(WindSettings(turbulence=1)))) is WindModel
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "auto")
    monkeypatch.setattr(compiled, "VERIFIED_SOURCE", "0" * 64)
    assert type(compiled.wind_model(WindModel(WindSettings(turbulence=1)))) is WindModel   # fingerprint
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "compiled")
    with pytest.raises(kernels.KernelUnavailable, match="wind: the compiled kernel does not implement"):
        compiled.wind_model(WindModel(WindSettings(turbulence=1)))


def _fly_fmu(path: Path, parameters: dict, steps: int, seed: int) -> tuple[list, list]:
    """Outputs of Wind.fmu over ``steps`` with changing inputs, then again after restoring the
    FMU state saved at step 100."""
    s = Slave(path, instance="wind", parameters=parameters)
    rng = random.Random(seed)
    draws = [inputs(rng, k) for k in range(steps)]
    saved, first = None, []
    for k, (_, _, h, V, psi) in enumerate(draws):
        if k == 100:
            saved = s.fmu.getFMUstate()
        s.set({"h": h, "V": V, "psi": psi})
        s.step(0.01)
        first.append([s.get(n) for n in WIND_OUTPUTS])
    s.fmu.setFMUstate(saved)
    s.time = 1.0
    again = []
    for _, _, h, V, psi in draws[100:]:
        s.set({"h": h, "V": V, "psi": psi})
        s.step(0.01)
        again.append([s.get(n) for n in WIND_OUTPUTS])
    s.fmu.freeFMUstate(saved)
    s.close()
    return first, again


def test_the_wind_fmu_flies_the_same_outputs_both_ways(fmu_dir, monkeypatch):
    if "wind_kernel" not in bundled_kernels(fmu_dir / "Wind.fmu"):
        pytest.skip("Wind.fmu was built without wind_kernel (no compiler at build time)")
    parameters = {"turbulence": 3, "seed": 2, "wind_speed": 5.0, "wind_profile": 1, "gust_amplitude": 3.0,
                  "log_gust": True, "microburst": True, "h_ground": 50.0}
    runs = {}
    for mode in ("python", "compiled"):
        monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, mode)     # compiled: an error if unavailable
        runs[mode] = _fly_fmu(fmu_dir / "Wind.fmu", parameters, 1200, seed=8)
    (python, python_again), (fast, fast_again) = runs["python"], runs["compiled"]
    assert fast == python
    assert fast_again == fast[100:] and python_again == python[100:]      # the FMU state round-trips
    assert max(abs(row[2]) for row in python) > 0.5       # the wind really blew
