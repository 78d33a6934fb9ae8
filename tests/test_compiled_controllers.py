"""The controllers' compiled kernel (fmus/controller/controller_kernel.c: the PI, the ANDI, the
INDI, the ANSC and the SAMI law's whole step) against the pure-Python laws it restates, bit for bit, and
its fallback."""

from __future__ import annotations

import copy
import math
import random
from pathlib import Path
from types import SimpleNamespace

import pytest
from ftfc.build import bundled_kernels
from ftfc_fmus.common import kernels
from ftfc_fmus.common.aircraft import citation
from ftfc_fmus.controller import compiled
from ftfc_fmus.controller.andi import MOMENT_ESTIMATES, ANDILaw, EngageConfig, GuardConfig
from ftfc_fmus.controller.ansc import ANSCGains, ANSCLaw, NetworkConfig
from ftfc_fmus.controller.common import CommonConfig, ControllerInputs
from ftfc_fmus.controller.h2 import H2Law
from ftfc_fmus.controller.indi import INDIConfig, INDILaw
from ftfc_fmus.controller.pi import PIGains, PILaw
from ftfc_fmus.controller.rotational import RateLoopGains
from ftfc_fmus.controller.sami import AdaptationConfig, SAMIGains, SAMILaw

ROOT = Path(__file__).resolve().parent.parent
AERO = citation().aero


@pytest.fixture(scope="module")
def controller_kernel(compiled_kernel):
    """The controllers' kernel compiled from fmus/controller/controller_kernel.c."""
    return compiled_kernel(ROOT / "fmus" / "controller" / "controller_kernel.c")


LAWS = {
    "PI": lambda: PILaw(),
    "PI, no filters, no coordination": lambda: PILaw(PIGains(ki_da=0.0), CommonConfig(
        tau_cmd=0.0, tau_beta=0.0, beta_feedforward=False, turn_coordination=False)),
    "ANDI, engaged at 1 s": lambda: ANDILaw(engage=EngageConfig(andi_engage_time=1.0)),
    "ANDI, engaged at once, tight guard": lambda: ANDILaw(guard=GuardConfig(floor=0.9, ceiling=1.1, cross_ratio=0.01),
                                                          engage=EngageConfig(andi_engage_time=0.0)),
    "INDI": lambda: INDILaw(),
    "INDI, measured accelerations, 3 steps delay, integrators, no feedforward": lambda: INDILaw(
        RateLoopGains(kp_p=9.0, ki_p=2.0, kp_q=6.0, ki_q=1.5, kp_r=5.0, ki_r=0.5, feedforward=False),
        INDIConfig(filter_wn=20.0, filter_zeta=1.1, u0_delay=3, measured_acceleration=True)),
    "INDI, no delay, fast filter, other priors": lambda: INDILaw(indi=INDIConfig(
        Cl_da=-0.2, Cm_de=-1.1, Cn_dr=-0.09, Cl_dr=0.01, filter_wn=200.0, filter_zeta=0.3, u0_delay=0)),
    "ANSC": lambda: ANSCLaw(),
    "ANSC, its paper's update (no composite learning), other network": lambda: ANSCLaw(
        ANSCGains(composite=False, gamma_p=30.0, eta_q=0.0, eps_r=0.02), NetworkConfig(width=0.5, bias=1.0)),
    "ANSC, the DI baseline (no compensation)": lambda: ANSCLaw(ANSCGains(compensation=False)),
    "SAMI": lambda: SAMILaw(),
    "SAMI, rate difference, filtered, Gauss-Seidel, frozen on saturation, no hedging": lambda: SAMILaw(
        adaptation=AdaptationConfig(measured_acceleration=False, prediction_filter=30.0, prediction_delay=0,
                                    freeze_on_saturation=True, hedge_saturation=False, dead_zone_prediction=0.5)),
    "SAMI, tracking laws only, no servo regressor, no feedforward, other gains": lambda: SAMILaw(
        SAMIGains(kh_p=6.0, lam_p=1.5, kh_q=4.0, lam_q=1.0, kh_r=3.0, lam_r=0.5, feedforward=False),
        AdaptationConfig(prediction=False, servo_regressor=False, dead_zone=0.0, dead_zone_r=0.01, wn_e=8.0,
                         u_ref=0.1, gamma_ca=1.0, d_min=0.5, d_max=1.2, ca_bound=0.2, q_r=1.0)),
    "SAMI, prediction alone (frozen tracking laws), slow rate, measured and filtered": lambda: SAMILaw(
        adaptation=AdaptationConfig(freeze_on_saturation=True, dead_zone=10.0, dead_zone_r=10.0,
                                    prediction_rate=20.0, prediction_filter=50.0, dead_zone_prediction=0.0)),
    "SAMI, the non-adaptive baseline": lambda: SAMILaw(adaptation=AdaptationConfig(adapt=False)),
}


def _inputs(rng: random.Random, k: int) -> ControllerInputs:
    s = ControllerInputs(p_ref=rng.uniform(-0.3, 0.3), q_ref=rng.uniform(-0.2, 0.2), beta_ref=rng.uniform(-0.05, 0.05),
                         p=rng.uniform(-0.5, 0.5), q=rng.uniform(-0.3, 0.3), r=rng.uniform(-0.3, 0.3),
                         V=rng.choice((rng.uniform(60.0, 150.0), 10.0)), beta=rng.uniform(-0.1, 0.1),
                         phi=rng.uniform(-1.0, 1.0), theta=rng.uniform(-0.3, 0.3), alpha=rng.uniform(-0.1, 0.3),
                         h=rng.choice((2000.0, 12500.0)), de_trim=-0.02, reset=(k // 37) % 2 == 1)
    for name in ("de_m", "da_m", "dr_m"):
        setattr(s, name, rng.uniform(-0.1, 0.1))
    for name in ("pdot", "qdot", "rdot"):
        setattr(s, name, rng.uniform(-1.0, 1.0))
    for name in MOMENT_ESTIMATES:
        value = AERO[name] * rng.uniform(0.5, 1.5)
        setattr(s, name, value)
    if k % 29 == 5:
        s.Cl_da = -s.Cl_da              # wrong-signed: rejected, the accepted value held
    if k % 31 == 7:
        s.Cn_da = math.nan              # the cross terms fall back to the priors
    if k % 53 == 11:
        s.Cm_0 = math.inf               # a non-finite inversion: the commands held
    return s


def _state(law) -> dict:
    state = {k: v for k, v in vars(law).items() if k not in ("step", "guard", "model", "config", "aircraft")}
    if isinstance(law, ANDILaw):
        state["guard"] = (list(law.guard.accepted), law.guard.rejections)
    if isinstance(law, ANSCLaw):
        error = law.inversion_error
        state["inversion_error"] = (error.delta, error._prev, error._difference.previous)
    if isinstance(law, SAMILaw):
        for part in ("adaptation", "servo", "measurement"):
            state[part] = dict(vars(getattr(law, part)))
        state["measurement"]["_difference"] = law.measurement._difference.previous
    return state


def _fly(python, fast, steps: int, seed: int, h: float = 0.01) -> None:
    rng = random.Random(seed)
    for k in range(steps):
        s = _inputs(rng, k)
        assert fast.step(s, k * h, h) == python.step(s, k * h, h), f"step {k}"
        assert _state(fast) == _state(python), f"step {k}"


@pytest.mark.parametrize("name", LAWS)
def test_controller_kernel_is_the_python_law_bit_for_bit(controller_kernel, name, monkeypatch):
    monkeypatch.setattr(compiled, "KERNEL", controller_kernel)
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "auto")      # this test chooses the path itself
    python, fast = LAWS[name](), compiled.compiled_law(LAWS[name]())
    assert compiled.runs_compiled(fast) and not compiled.runs_compiled(python)
    _fly(python, fast, 500, seed=len(name))
    assert python.resets > 5 or not python.reads_reset
    if isinstance(python, ANDILaw):
        assert python.engaged and python.guard.rejections > 5
    if isinstance(python, INDILaw):
        assert fast._u_hist.maxlen == python.indi.u0_delay + 1 and all(x != 0.0 for x in python.wdot0 + python.u0)
    if isinstance(python, ANSCLaw):
        learned = [w != 0.0 for weights in python.weights for w in weights]
        assert all(learned) if python.gains.compensation else not any(learned)
        assert all(e != 0.0 for e in python.prediction_error) == (python.gains.compensation and python.gains.composite)
    if isinstance(python, SAMILaw):
        adapted = python.adaptation
        cfg = python.adapt_config
        assert (adapted.D != [1.0, 1.0, 1.0] and adapted.C[0] != [1.0, 0.0, 0.0]) == cfg.adapt
        assert all(e != 0.0 for e in python.eps) == (cfg.adapt and cfg.prediction)


@pytest.mark.parametrize("name", [name for name in LAWS if name.startswith(("INDI", "SAMI"))])
def test_the_compiled_indi_and_sami_laws_follow_a_change_of_step_size(controller_kernel, name, monkeypatch):
    monkeypatch.setattr(compiled, "KERNEL", controller_kernel)
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "auto")      # this test chooses the path itself
    python, fast = LAWS[name](), compiled.compiled_law(LAWS[name]())
    for seed, h in enumerate((0.01, 0.02, 0.001, 0.05, 0.01)):      # filter and servo gains recomputed each time
        _fly(python, fast, 60, seed=seed, h=h)
        if isinstance(python, INDILaw):
            assert fast._coef_h == h and fast._coef == python._coef
        elif python.adapt_config.adapt:
            cfg = python.adapt_config
            assert fast.servo._h == (h if cfg.prediction or cfg.servo_regressor else -1.0)
            assert fast.measurement._h == (h if cfg.prediction else -1.0)


@pytest.mark.parametrize("name", ["ANDI, engaged at 1 s", "INDI", "ANSC", "SAMI",
                                  "SAMI, rate difference, filtered, Gauss-Seidel, frozen on saturation, no hedging"])
def test_a_copy_of_the_compiled_law_goes_on_as_the_python_law(controller_kernel, monkeypatch, name):
    monkeypatch.setattr(compiled, "KERNEL", controller_kernel)
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "auto")      # this test chooses the path itself
    make = LAWS[name]
    python, fast = make(), compiled.compiled_law(make())
    _fly(python, fast, 150, seed=1)
    python_copy, fast_copy = copy.deepcopy(python), copy.deepcopy(fast)
    assert compiled.runs_compiled(fast_copy) and fast_copy.step.args[1] is fast_copy
    _fly(python, fast, 50, seed=2)
    _fly(python_copy, fast_copy, 50, seed=2)
    assert _state(fast_copy) == _state(python)


def test_the_verified_python_source_is_todays():
    assert compiled.python_source_fingerprint() == compiled.VERIFIED_SOURCE, (
        "a controller source file (common, pi, rotational, andi, indi, ansc, inversion_error, onboard_model, "
        "atmosphere, sami, sami_prediction) changed: restate "
        "any change in controller_kernel.c, run this file, then set compiled.VERIFIED_SOURCE to "
        f"{compiled.python_source_fingerprint()}")


def test_laws_the_kernel_does_not_implement_run_in_python(controller_kernel, monkeypatch):
    assert compiled.unsupported_reason(H2Law()) is None                  # h2_compiled's kernel
    assert compiled.unsupported_reason(type("MyLaw", (PILaw,), {})()) == "law type MyLaw"
    assert compiled.unsupported_reason(SAMILaw()) is None
    law = SAMILaw()
    law.servo.notch = 1.0
    assert compiled.unsupported_reason(law) == "servo ServoLag"
    law = SAMILaw()
    law.measurement._difference.extra = 1.0
    assert compiled.unsupported_reason(law) == "measurement's rate difference"
    law = INDILaw()
    law.notch = 1.0
    assert "notch" in compiled.unsupported_reason(law)
    assert compiled.unsupported_reason(ANSCLaw()) is None
    law = ANSCLaw()
    law.inversion_error.extra = 1.0
    assert compiled.unsupported_reason(law) == "inversion error InversionError"
    monkeypatch.setattr(kernels, "sys", SimpleNamespace(version_info=(3, 12, 0)))
    assert compiled.unsupported_reason(ANSCLaw()).startswith("Python 3.12 or later (sum() of floats is compensated")
    assert compiled.unsupported_reason(SAMILaw()).startswith("Python 3.12 or later (sum() of floats is compensated")
    monkeypatch.undo()
    assert compiled.unsupported_reason(ANDILaw(engage=EngageConfig(engage_on_convergence=True))) == \
        "engage_on_convergence"
    law = PILaw()
    law.notch = 1.0
    assert "notch" in compiled.unsupported_reason(law)
    monkeypatch.setattr(compiled, "KERNEL", controller_kernel)
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "auto")      # this test chooses the path itself
    assert not compiled.runs_compiled(compiled.compiled_law(PILaw(), enabled=False))
    assert compiled.runs_compiled(compiled.compiled_law(INDILaw()))
    assert compiled.runs_compiled(compiled.compiled_law(SAMILaw()))
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "python")
    assert not compiled.runs_compiled(compiled.compiled_law(INDILaw()))                 # FTFC_KERNELS=python
    assert not compiled.runs_compiled(compiled.compiled_law(SAMILaw()))
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "auto")
    monkeypatch.setattr(compiled, "VERIFIED_SOURCE", "0" * 64)
    assert not compiled.runs_compiled(compiled.compiled_law(PILaw()))       # fingerprint: Python
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "compiled")
    with pytest.raises(kernels.KernelUnavailable, match="controller PI: the compiled kernel does not implement"):
        compiled.compiled_law(PILaw())
    mine = type("MyLaw", (PILaw,), {})()
    assert compiled.compiled_law(mine) is mine and not compiled.runs_compiled(mine)   # no kernel: no error
    with pytest.raises(kernels.KernelUnavailable, match="controller INDI: the compiled kernel does not implement"):
        compiled.compiled_law(INDILaw())


def test_controller_kernel_bad_input(controller_kernel):
    with pytest.raises(ValueError, match="controller_kernel: the parameter block must be"):
        controller_kernel.step(b"", PILaw(), ControllerInputs(), 0.0, 0.01)
    law = PILaw()
    params = compiled.kernel_parameters(law)
    assert len(params) == 8 * controller_kernel.parameter_count()
    with pytest.raises(AttributeError, match="p_ref"):
        controller_kernel.step(params, law, object(), 0.0, 0.01)


@pytest.mark.parametrize("law", ["PI", "ANDI", "INDI", "ANSC", "SAMI"])
def test_the_controller_and_actuator_fmus_fly_the_same_flight_both_ways(fmu_dir, monkeypatch, law):
    from ftfc.run import run_scenario

    for fmu, kernel in ((f"Controller{law}.fmu", "controller_kernel"), ("Actuators.fmu", "actuators_kernel")):
        if kernel not in bundled_kernels(fmu_dir / fmu):
            pytest.skip(f"{fmu} was built without {kernel} (no compiler at build time)")
    runs = {}
    for mode in ("python", "compiled"):
        monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, mode)     # compiled: an error if unavailable
        runs[mode] = run_scenario(ROOT / "scenarios" / "smoke.toml", controller=law, out=None, fmu_dir=fmu_dir,
                                  build=False, plots=False, stop_time=8.0,
                                  parameters={"identifier.compiled": False})   # to a bound: test_compiled_identifier.py
    python, fast = runs["python"].results, runs["compiled"].results
    assert python.names == fast.names
    for name in python.names:
        assert list(python[name]) == list(fast[name]), name
    assert max(abs(v) for v in python["controller.da_cmd"]) > 0.001      # the law really commanded
