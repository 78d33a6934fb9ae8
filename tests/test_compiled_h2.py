"""The H2 landing law's compiled kernel (fmus/controller/h2_kernel.c: H2Law.step) against the
pure-Python law it restates, in lockstep over the law's reference flights: every state, the
thrust and the mode bit for bit, the surface commands to ``h2_compiled.SURFACE_BOUND`` (numpy's
BLAS K @ x_a against the kernel's left-to-right sums); and its fallback."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from ftfc.build import bundled_kernels
from ftfc_fmus.common import kernels
from ftfc_fmus.controller import compiled, h2_compiled
from ftfc_fmus.controller.fmu_h2 import INPUTS
from ftfc_fmus.controller.h2 import GO_AROUND, H2Config, H2Law

ROOT = Path(__file__).resolve().parent.parent
LANDING = ROOT / "scenarios" / "landing"
SOURCES = {name: f"{fmu}.{name}" for fmu, names in (
    ("airframe", ("p", "q", "r", "V", "alpha", "beta", "phi", "theta", "u", "v", "w", "psi", "thrust_applied",
                  "thrust_trim")),
    ("actuators", tuple(n for n in INPUTS if n.endswith("_m"))),
    ("runway", ("x_runway", "d_lat", "h_runway", "h_ref", "hdot_ref", "heading_runway"))) for name in names}
"""Where each input of the law is recorded in a flight's results (the signal that feeds it)."""
FLIGHTS = {
    "still air": ("still-air.toml", {}),
    "da_left stuck at its travel": ("stuck-da-left-max.toml", {}),
    "microburst, go-around": ("microburst.toml", {"go_around": True}),
}
"""The law's reference flights (and the configuration flown), whose inputs feed the lockstep."""


@pytest.fixture(scope="module")
def h2_kernel(compiled_kernel):
    """The H2 law's kernel compiled from fmus/controller/h2_kernel.c."""
    return compiled_kernel(ROOT / "fmus" / "controller" / "h2_kernel.c")


@pytest.fixture(scope="module")
def flight_inputs(fmu_dir):
    """``inputs(name)``: the law's inputs at each step of flight ``name`` of ``FLIGHTS``
    (flown once by the Python law, FTFC_KERNELS=python), with the step's time."""
    from ftfc.run import run_scenario

    flown: dict = {}

    def inputs(name: str) -> list[tuple[float, SimpleNamespace]]:
        if name not in flown:
            scenario, config = FLIGHTS[name]
            with pytest.MonkeyPatch.context() as mp:
                mp.setenv(kernels.ENVIRONMENT_VARIABLE, "python")
                run = run_scenario(LANDING / scenario, controller="H2", out=None, fmu_dir=fmu_dir, build=False,
                                   plots=False, record=sorted(set(SOURCES.values())),
                                   parameters={f"controller.{k}": v for k, v in config.items()} or None)
            r = run.results
            columns = {n: list(r[SOURCES[n]]) for n in INPUTS}
            flown[name] = [(float(t), SimpleNamespace(**{n: float(columns[n][k]) for n in INPUTS}))
                           for k, t in enumerate(list(r.time)[:-1])]
        return flown[name]

    return inputs


def _state(law: H2Law) -> dict:
    """The law's state but its surface commands (the bound's), arrays as lists."""
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in vars(law).items()
            if k not in ("step", "surfaces", "config", "aircraft", "gains", "lo", "hi")}


def _surface_scale(law: H2Law, x_before: np.ndarray, fade_before: np.ndarray) -> np.ndarray:
    """|u_trim| + sum_j |K_ij x_j| + |u_fade| of each surface at the command of the step just
    taken (x_a then: this step's x_p and e_h, the integrators before their update)."""
    x = law.x_a.copy()
    x[[0, 1, 2, 4]] = x_before[[0, 1, 2, 4]]
    g = law.gains
    return np.abs(g.surfaces) + np.abs(g.K * x).sum(axis=1) + np.abs(fade_before)


def _lockstep(python: H2Law, fast: H2Law, inputs, h: float = 0.01) -> float:
    """Step both laws on the same inputs; assert every state, the thrust and the mode equal and
    the surfaces within the bound; the largest relative surface difference."""
    worst = 0.0
    for k, (t, s) in enumerate(inputs):
        x_before, fade_before = python.x_a.copy(), python.u_fade.copy()
        surfaces, thrust = python.step(s, t, h)
        fast_surfaces, fast_thrust = fast.step(s, t, h)
        assert fast_thrust == thrust and fast.mode == python.mode, f"step {k}"
        assert _state(fast) == _state(python), f"step {k}"
        assert type(fast_surfaces) is np.ndarray and fast_surfaces is fast.surfaces
        relative = np.abs(fast_surfaces - surfaces) / _surface_scale(python, x_before, fade_before)
        worst = max(worst, float(relative.max()))
        assert worst <= h2_compiled.SURFACE_BOUND, f"step {k}: {relative}"
    return worst


@pytest.mark.parametrize("name", FLIGHTS)
def test_h2_kernel_is_the_python_law_to_the_bound_in_lockstep(h2_kernel, flight_inputs, name, monkeypatch):
    monkeypatch.setattr(h2_compiled, "KERNEL", h2_kernel)
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "auto")      # this test chooses the path itself
    config = FLIGHTS[name][1]
    python, fast = H2Law(H2Config(**config)), compiled.compiled_law(H2Law(H2Config(**config)))
    assert compiled.runs_compiled(fast) and not compiled.runs_compiled(python)
    inputs = flight_inputs(name)
    _lockstep(python, fast, inputs)
    assert len(inputs) > 15000 and python.started
    assert (python.go_around_start is not None) == (python.mode == GO_AROUND) == bool(config.get("go_around"))


@pytest.mark.parametrize("flight, config", [
    ("still air", {"law": 1, "scaled_side_velocity": False, "tau_path": 0.0, "tau_engage": 0.0}),
    ("microburst, go-around", {"law": 2, "h_flare": 30.0, "go_around": True, "go_around_dV": 0.0,
                               "go_around_climb": 3.0, "go_around_height": 700.0}),
])
def test_h2_kernel_other_options_in_lockstep(h2_kernel, flight_inputs, flight, config, monkeypatch):
    monkeypatch.setattr(h2_compiled, "KERNEL", h2_kernel)
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "auto")
    python, fast = H2Law(H2Config(**config)), compiled.compiled_law(H2Law(H2Config(**config)))
    assert compiled.runs_compiled(fast)
    _lockstep(python, fast, flight_inputs(flight))
    assert (python.go_around_start is not None) == config.get("go_around", False)


def test_a_copy_of_the_compiled_h2_law_goes_on_as_the_python_law(h2_kernel, flight_inputs, monkeypatch):
    monkeypatch.setattr(h2_compiled, "KERNEL", h2_kernel)
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "auto")
    inputs = flight_inputs("still air")
    python, fast = H2Law(), compiled.compiled_law(H2Law())
    _lockstep(python, fast, inputs[:1500])
    python_copy, fast_copy = copy.deepcopy(python), copy.deepcopy(fast)
    assert compiled.runs_compiled(fast_copy) and fast_copy.step.args[1] is fast_copy
    _lockstep(python, fast, inputs[1500:3000])
    _lockstep(python_copy, fast_copy, inputs[1500:3000])
    assert _state(fast_copy) == _state(python)


def test_the_verified_h2_source_is_todays():
    assert h2_compiled.python_source_fingerprint() == h2_compiled.VERIFIED_SOURCE, (
        "fmus/controller/h2.py changed: restate any change in h2_kernel.c, run this file, then set "
        f"h2_compiled.VERIFIED_SOURCE to {h2_compiled.python_source_fingerprint()}")


def test_h2_laws_the_kernel_does_not_implement_run_in_python(h2_kernel, monkeypatch):
    assert h2_compiled.unsupported_reason(H2Law()) is None
    assert compiled.unsupported_reason(H2Law()) is None
    law = H2Law()
    law.notch = 1.0
    assert compiled.unsupported_reason(law) == "law attributes notch"
    law = H2Law()
    law.x_a = law.x_a.astype(np.float32)
    assert compiled.unsupported_reason(law) == "x_a not a float64 array of 15"
    law = H2Law()
    law.gains = type(law.gains)(**{**vars(law.gains), "K": law.gains.K[:, :14]})
    assert compiled.unsupported_reason(law) == "gain matrix of shape (5, 14)"
    monkeypatch.setattr(h2_compiled, "KERNEL", h2_kernel)
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "auto")
    assert not compiled.runs_compiled(compiled.compiled_law(H2Law(), enabled=False))
    assert compiled.runs_compiled(compiled.compiled_law(H2Law()))
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "python")
    assert not compiled.runs_compiled(compiled.compiled_law(H2Law()))                 # FTFC_KERNELS=python
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "auto")
    monkeypatch.setattr(h2_compiled, "VERIFIED_SOURCE", "0" * 64)
    assert not compiled.runs_compiled(compiled.compiled_law(H2Law()))       # fingerprint: Python
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "compiled")
    with pytest.raises(kernels.KernelUnavailable, match="controller H2: the compiled kernel does not implement"):
        compiled.compiled_law(H2Law())


def test_h2_kernel_bad_input(h2_kernel):
    law = H2Law()
    with pytest.raises(ValueError, match="h2_kernel: the parameter block must be"):
        h2_kernel.step(b"", law, SimpleNamespace(), 0.0, 0.01)
    params = h2_compiled.kernel_parameters(law)
    assert len(params) == 8 * h2_kernel.parameter_count()
    law.started = True
    with pytest.raises(AttributeError, match="'u'"):
        h2_kernel.step(params, law, object(), 0.0, 0.01)
    s = SimpleNamespace(**{n: 0.0 for n in INPUTS})
    s.psi = math.inf
    with pytest.raises(ValueError, match="math domain error"):       # as math.remainder in the Python law
        h2_kernel.step(params, law, s, 0.0, 0.01)
    law.x_a = [0.0] * 15
    with pytest.raises(TypeError):
        h2_kernel.step(params, law, SimpleNamespace(**{n: 0.0 for n in INPUTS}), 0.0, 0.01)


def test_the_h2_fmu_flies_python_and_compiled(fmu_dir, monkeypatch):
    """ControllerH2.fmu bundles the kernel; FTFC_KERNELS=python flies the Python law (the flight
    of ``controller.compiled = false`` to the bit), compiled the kernel (an error if it could
    not): the same landing to the bound's effect on the closed loop."""
    from ftfc.run import run_scenario

    if "h2_kernel" not in bundled_kernels(fmu_dir / "ControllerH2.fmu"):
        pytest.skip("ControllerH2.fmu was built without h2_kernel (no compiler at build time)")
    runs = {}
    for mode, parameters in (("python", None), ("auto", {"controller.compiled": False}), ("compiled", None)):
        monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, mode)
        runs[mode] = run_scenario(LANDING / "still-air.toml", controller="H2", out=None, fmu_dir=fmu_dir,
                                  build=False, plots=False, stop_time=30.0, parameters=parameters,
                                  record=["controller.da_left_cmd", "controller.de_left_cmd", "controller.thrust_cmd",
                                          "runway.d_lon"])
    python, off, fast = (runs[m].results for m in ("python", "auto", "compiled"))
    for name in python.names:
        assert list(python[name]) == list(off[name]), name
        scale = max(1.0, float(np.abs(python[name]).max()))
        assert np.abs(np.asarray(fast[name]) - np.asarray(python[name])).max() <= 1e-9 * scale, name
    assert np.abs(np.asarray(python["controller.de_left_cmd"])).max() > 0.001      # the law really commanded
