"""The restructurable law's compiled kernel (fmus/controller/rfcs_kernel.c: RFCSLaw.step with the
fixed distributor) against the pure-Python law it restates, bit for bit, and its fallback."""

from __future__ import annotations

import copy
import math
import random
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from ftfc.build import bundled_kernels
from ftfc_fmus.common import kernels
from ftfc_fmus.controller import compiled, rfcs_compiled
from ftfc_fmus.controller.common import CommonConfig, ControllerInputs
from ftfc_fmus.controller.rfcs import FAILED, MEASURED, RFCSConfig, RFCSGains, RFCSLaw

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def rfcs_kernel(compiled_kernel):
    """The restructurable law's kernel compiled from fmus/controller/rfcs_kernel.c."""
    return compiled_kernel(ROOT / "fmus" / "controller" / "rfcs_kernel.c")


@pytest.fixture
def with_kernel(rfcs_kernel, monkeypatch):
    """The compiled path on, whatever FTFC_KERNELS says (each test chooses the path itself)."""
    monkeypatch.setattr(rfcs_compiled, "KERNEL", rfcs_kernel)
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "auto")
    return rfcs_kernel


LAWS = {
    "RFCS": lambda: RFCSLaw(),
    "RFCS without restructure (parameters frozen)": lambda: RFCSLaw(config=RFCSConfig(restructure=False)),
    "RFCS, the paper's law (no limit handling), model rates, no delay": lambda: RFCSLaw(config=RFCSConfig(
        limit_handling=False, measured_rates=False, input_delay=0)),
    "RFCS, differential elevator, other gains and filters, no command filters": lambda: RFCSLaw(
        RFCSGains(g1_q=-20.0, g2_p=-9.0, w_ref_rate=6.0, g_v=-2.0),
        RFCSConfig(p_ed=0.05, update_interval=0.02, svf_lambda=12.0, forgetting=0.98, input_delay=3, s_max=0.4,
                   attitude_band=0.05), CommonConfig(tau_cmd=0.0, tau_beta=0.0)),
}


class Walk:
    """Random-walk inputs of the law (commands, states, accelerations, measured surfaces) with
    pulses, low airspeed, the stratosphere and failure flags that rise and stay."""

    def __init__(self, seed: int) -> None:
        self.rng = random.Random(seed)
        self.s = ControllerInputs(alpha=0.05, theta=0.05, de_trim=-0.02)
        for name in MEASURED:
            setattr(self.s, name, 0.0)

    def next(self, k: int) -> ControllerInputs:
        rng, s = self.rng, self.s
        pulse = 1.0 if (k // 40) % 4 == 1 else -1.0 if (k // 40) % 4 == 3 else 0.0
        s.p_ref, s.q_ref, s.beta_ref = 0.2 * pulse, 0.08 * pulse, rng.uniform(-0.03, 0.03)
        for name, step, bound in (("p", 0.02, 0.6), ("q", 0.01, 0.3), ("r", 0.01, 0.3), ("alpha", 0.003, 0.3),
                                  ("beta", 0.002, 0.1), ("phi", 0.01, 1.2), ("theta", 0.005, 0.4)):
            setattr(s, name, max(-bound, min(bound, getattr(s, name) + rng.uniform(-step, step))))
        s.V = 15.0 if k % 97 == 50 else 90.0 + 30.0 * math.sin(k / 80.0)
        s.h = 12000.0 if (k // 150) % 3 == 2 else 2000.0
        s.pdot, s.qdot, s.rdot = (rng.uniform(-1.0, 1.0) for _ in range(3))
        for name in MEASURED:
            setattr(s, name, rng.uniform(-0.3, 0.3))
        for i, name in enumerate(FAILED):
            setattr(s, name, k > 100 + 60 * i)
        return s


def _numbers(value):
    """``value`` with arrays as bytes (NaN == NaN, -0.0 != 0.0) and floats by their bits."""
    if isinstance(value, np.ndarray):
        return value.dtype.str, value.shape, value.tobytes()
    if isinstance(value, float):
        return float.hex(value)
    if isinstance(value, (list, tuple)):
        return type(value).__name__, [_numbers(v) for v in value]
    return value


def _state(law: RFCSLaw) -> dict:
    """Everything the law holds after a step (its parts' state included), comparable with ==."""
    skip = ("step", "gains", "cfg", "common", "dist", "model", "refs", "identifier", "follow", "allocator", "eta0",
            "_p0_scale", "_history")
    state = {k: _numbers(v) for k, v in vars(law).items() if k not in skip}
    state["refs"] = {k: _numbers(v) for k, v in vars(law.refs).items() if k != "filters"}
    state["filters"] = _numbers((law.refs.filters.y, law.refs.filters.yd, law.refs.filters.ydd))
    state["history"] = _numbers(list(law._history)) if law.started else None
    ident = law.identifier
    if ident is not None:
        f = ident.filter
        state["identifier"] = _numbers((ident.count, ident.updates, ident.epsilon, ident.rows, f.x, f.last, f._h,
                                        f._a, f._b, ident.rls.eta, ident.rls.P))
    return state


def _fly(python: RFCSLaw, fast: RFCSLaw, walk: Walk, steps: int, start: int = 0, h: float = 0.01) -> int:
    """Both laws stepped on the same inputs, outputs and state compared at every step; the
    steps the limit handling was on."""
    on_limit = 0
    for k in range(start, start + steps):
        s = walk.next(k)
        expected, got = python.step(s, k * h, h), fast.step(s, k * h, h)
        assert _numbers(got) == _numbers(expected), f"step {k}"
        assert _state(fast) == _state(python), f"step {k}"
        on_limit += python.on_limit
    return on_limit


@pytest.mark.parametrize("name", LAWS)
def test_rfcs_kernel_is_the_python_law_bit_for_bit(with_kernel, name):
    python, fast = LAWS[name](), compiled.compiled_law(LAWS[name]())
    assert compiled.runs_compiled(fast) and not compiled.runs_compiled(python)
    on_limit = _fly(python, fast, Walk(len(name)), 600)
    # what the flight went through: the updates, the five failures, the limit handling where it is on
    ident = python.identifier
    assert ident.count == 600 and ident.updates == (ident.count // ident.every if python.cfg.restructure else 0)
    assert python._failed == (True,) * 5
    assert (on_limit > 0) == python._limit_handling


def test_the_compiled_law_follows_a_change_of_step_size(with_kernel):
    python, fast = RFCSLaw(), compiled.compiled_law(RFCSLaw())
    walk, start = Walk(7), 0
    for h in (0.01, 0.02, 0.005, 0.01):     # the filters' and lags' coefficients recomputed each time
        _fly(python, fast, walk, 80, start, h)
        start += 80
        assert fast._lag[0] == h and fast.identifier.filter._h == h and fast._command_gains[0] == h


def test_a_copy_of_the_compiled_law_goes_on_as_the_python_law(with_kernel):
    python, fast = RFCSLaw(), compiled.compiled_law(RFCSLaw())
    walk = Walk(3)
    _fly(python, fast, walk, 250)
    python_copy, fast_copy = copy.deepcopy(python), copy.deepcopy(fast)
    assert compiled.runs_compiled(fast_copy) and fast_copy.step.args[1] is fast_copy
    assert fast_copy.identifier.filter.x is not fast.identifier.filter.x       # the kernel writes the copy's arrays
    walk_copy = copy.deepcopy(walk)
    _fly(python, fast, walk, 100, 250)
    _fly(python_copy, fast_copy, walk_copy, 100, 250)
    assert _state(fast_copy) == _state(python)
    del fast_copy.step                                       # the copy without the kernel: the Python law
    _fly(python_copy, fast_copy, copy.deepcopy(walk), 50, 350)


def test_the_verified_python_source_is_todays():
    assert rfcs_compiled.python_source_fingerprint() == rfcs_compiled.VERIFIED_SOURCE, (
        "a restructurable-law source file (rfcs, rfcs_reference, rfcs_model, rfcs_identification, "
        "rfcs_distributor, common, atmosphere) changed: restate any change in rfcs_kernel.c, run this file, then "
        f"set rfcs_compiled.VERIFIED_SOURCE to {rfcs_compiled.python_source_fingerprint()}")


def test_what_the_kernel_does_not_implement_runs_in_python(with_kernel, monkeypatch):
    reason = rfcs_compiled.unsupported_reason
    assert reason(RFCSLaw()) is None
    assert reason(RFCSLaw(config=RFCSConfig(allocator=1))) == "allocator 1 (the bounded allocation runs in Python)"
    law = RFCSLaw()
    law.notch = 1.0
    assert reason(law) == "law attributes notch"
    law = RFCSLaw()
    law.refs.extra = 1.0
    assert reason(law) == "references attributes extra"
    law = RFCSLaw()
    law.model = SimpleNamespace()
    assert reason(law) == "part SimpleNamespace"
    monkeypatch.setattr(kernels, "sys", SimpleNamespace(version_info=(3, 12, 0)))
    assert reason(RFCSLaw()).startswith("Python 3.12 or later (sum() of floats is compensated")
    monkeypatch.undo()
    monkeypatch.setattr(rfcs_compiled, "KERNEL", with_kernel)
    assert not compiled.runs_compiled(compiled.compiled_law(RFCSLaw(), enabled=False))
    assert not compiled.runs_compiled(compiled.compiled_law(RFCSLaw(config=RFCSConfig(allocator=1))))
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "python")
    assert not compiled.runs_compiled(compiled.compiled_law(RFCSLaw()))              # FTFC_KERNELS=python
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "auto")
    monkeypatch.setattr(rfcs_compiled, "VERIFIED_SOURCE", "0" * 64)
    assert not compiled.runs_compiled(compiled.compiled_law(RFCSLaw()))              # fingerprint: Python
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "compiled")
    with pytest.raises(kernels.KernelUnavailable, match="controller RFCS: the compiled kernel does not implement"):
        compiled.compiled_law(RFCSLaw())
    monkeypatch.setattr(rfcs_compiled, "KERNEL", "rfcs_kernel: compiled kernel not available (test)")
    with pytest.raises(kernels.KernelUnavailable, match="rfcs_kernel: compiled kernel not available"):
        compiled.compiled_law(RFCSLaw())


def test_rfcs_kernel_bad_input(rfcs_kernel):
    with pytest.raises(ValueError, match="rfcs_kernel: the parameter block must be"):
        rfcs_kernel.step(b"", RFCSLaw(), ControllerInputs(), 0.0, 0.01)
    law = RFCSLaw()
    params = rfcs_compiled.kernel_parameters(law)
    assert len(params) == 8 * rfcs_kernel.parameter_count()
    law.step(ControllerInputs(), 0.0, 0.01)                       # started in Python
    with pytest.raises(AttributeError, match="p_ref"):
        rfcs_kernel.step(params, law, object(), 0.0, 0.01)


def test_the_rfcs_fmu_flies_the_same_flight_both_ways(fmu_dir, monkeypatch):
    from ftfc.run import run_scenario

    if "rfcs_kernel" not in bundled_kernels(fmu_dir / "ControllerRFCS.fmu"):
        pytest.skip("ControllerRFCS.fmu was built without rfcs_kernel (no compiler at build time)")
    runs = {}
    for mode in ("python", "compiled"):
        monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, mode)     # compiled: an error if unavailable
        runs[mode] = run_scenario(ROOT / "scenarios" / "surfaces" / "ochi-kanai-a.toml", controller="RFCS", out=None,
                                  fmu_dir=fmu_dir, build=False, plots=False, stop_time=63.0,
                                  parameters={"identifier.compiled": False})   # to a bound: test_compiled_identifier.py
    python, fast = runs["python"].results, runs["compiled"].results
    assert python.names == fast.names
    for name in python.names:
        assert list(python[name]) == list(fast[name]), name
    after = np.asarray(python.time) > 60.0
    assert max(np.asarray(python["controller.eta_change"])[after]) > 0.01      # the failure re-identified
    assert max(abs(v) for v in python["controller.da_left_cmd"]) > 0.001        # the law really commanded
