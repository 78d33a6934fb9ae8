"""The identifier's compiled kernel (fmus/identifier/identifier_kernel.c) against the pure-Python
model it restates, step by step, and its fallback to Python.

The kernel keeps every elementwise operation of the Python code (bit for bit) but sums numpy's
dot products (vecmat, vecdot: OpenBLAS) in index order, so a step's results may differ from
numpy's in the last bits. The lockstep tests bound that per step: at every step of a recorded
input sequence the compiled twin is given the Python model's state (``_sync``), both take the
step, and every output and state agrees to ``PER_STEP_BOUND`` relative (``_step_differences``:
the floors and the measure of each kind of quantity); the discrete state (the gate's decisions,
the arming, the resets, the counters) is equal. Over a whole flight without re-syncing, the
events are the same and the estimates stay within ``FLIGHT_BOUND``.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import identifier_data as data
import numpy as np
import pytest
from ftfc.build import bundled_kernels
from ftfc_fmus.common import kernels
from ftfc_fmus.common.contract import CHANNELS, ESTIMATES, IDENTIFIER_INPUTS
from ftfc_fmus.identifier import compiled
from ftfc_fmus.identifier.excitation import RegressorGate
from ftfc_fmus.identifier.filters import IdentificationFilters
from ftfc_fmus.identifier.model import IdentifierModel
from ftfc_fmus.identifier.monitors import InnovationMonitors
from ftfc_fmus.identifier.normalization import NoiseVariance
from ftfc_fmus.identifier.rls import BatchRLS

ROOT = Path(__file__).resolve().parent.parent
PER_STEP_BOUND = 1e-12
"""The issue's bound on one step's relative difference (measured on the validation flight's
inputs: 4.4e-13, in s = lambda + a'P a; see ``_step_differences``)."""
FLIGHT_BOUND = 1e-6
"""Free-running over the validation flight's inputs, the largest relative difference of a
published estimate (floor COEFFICIENT_FLOOR) measured 3.0e-8: the first seconds' identification
from P0 = 1e6 amplifies the last-bit differences of single steps
(docs/architecture.md#compiled-kernels)."""
CLOSED_LOOP_BOUND = 1e-9
"""ANDI's closed loop (it flies the estimates): the largest relative difference (floor
COEFFICIENT_FLOOR) of an airframe output between the compiled and the Python identifier,
measured 2.2e-11 over the validation flight."""
COEFFICIENT_FLOOR = 1e-2
"""Absolute floor of the quantities in coefficient units (estimates, regressors and measured
coefficients, innovations, residuals): a value below it counts as 1e-2, about the smallest
derivative of the data file (Cn_da 0.006, Cl_dr 0.024). An estimate near zero moves by updates
of that size (with forgetting and the random walk), whose last bits decide its own."""
NORMALIZED_FLOOR = 10.0
"""Absolute floor of the normalized innovations the monitors watch in threshold_mode 1 (units of
the noise standard deviation), ten sd, above the default thresholds (2.66): one rounding of the
prediction, ulp(z) ~ 1e-16, divided by a noise sd of ~1e-4 is ~1e-12 sd, so an elementwise
measure below the sd scale would measure that division, not the kernel. What the monitors make
of the innovations (their ring, window sums, statistics, metric) is checked exact
(``_assert_monitors_exact``)."""
RAW_FLOOR = 1e-3
"""The same in threshold_mode 0, where the monitors watch the raw innovations (coefficient units,
below the estimates' scale)."""
THRESHOLD_FLOOR = 1e-8
"""Absolute floor of the thresholds and calibration peaks: innovation_floor^2, the lowest automatic
threshold."""
VALIDATION = {"calibration_end": 60.0, "P0": 1.0e6, "threshold_factor": 4.0}
"""The identifier parameters of scenarios/validation.toml."""
CAL = {"calibration_start": data.CALIBRATION[0], "calibration_end": data.CALIBRATION[1]}
CONFIGURATIONS = {
    "defaults": {},
    "calibrated, variance": {"threshold_mode": 0, **CAL},
    "calibrated, autocorrelation, a priori": {"threshold_mode": 0, "monitor": 1, "k_gap": 3,
                                              "innovation_a_priori": True, **CAL},
    "calibrated, moving average, forgetting, walk, fixed threshold": {
        "threshold_mode": 0, "monitor": 2, "lambda_L": 0.995, "lambda_N": 0.999, "process_noise": 5.0,
        "threshold_fixed_M": 1e-6, **CAL},
    "one filter, no gate, no weighting, no delay": {
        "detection_P0": 1e4, "detection_process_noise": 0.0, "detection_leak_compensation": 0.0,
        "excitation_snr": 0.0, "qbar_weighting": False, "deflection_delay": 0},
    "a priori, delay 2, no monitor": {"innovation_a_priori": True, "deflection_delay": 2, "monitor": 0},
}


@pytest.fixture(scope="module")
def identifier_kernel(compiled_kernel):
    """The identifier's kernel compiled from fmus/identifier/identifier_kernel.c."""
    return compiled_kernel(ROOT / "fmus" / "identifier" / "identifier_kernel.c")


def _twin(model: IdentifierModel, kernel) -> compiled.CompiledIdentifierModel:
    twin = copy.deepcopy(model)
    assert compiled.unsupported_reason(twin) is None
    return compiled.compiled_model(twin, kernel)


def _parts(m: IdentifierModel) -> tuple:
    f = m.filters
    return m, f, f.rls, f.gate, m.monitors, m.noise


_PART_TYPES = (IdentifierModel, IdentificationFilters, BatchRLS, RegressorGate, InnovationMonitors, NoiseVariance)


def _sync(source: IdentifierModel, target: IdentifierModel) -> None:
    """Every array (in place) and every other attribute of ``source`` and its parts into ``target``'s."""
    for src, dst in zip(_parts(source), _parts(target)):
        for name, value in vars(src).items():
            if name in ("_views", "step_signals") or isinstance(value, _PART_TYPES):
                continue
            if isinstance(value, np.ndarray):
                np.copyto(getattr(dst, name), value)
            else:                           # the lists (history, reset times) copied, the rest immutable
                setattr(dst, name, list(value) if isinstance(value, list) else value)


def _covariance_scale(m: IdentifierModel) -> np.ndarray:
    W = m.filters.rls.W
    d = np.sqrt(np.abs(np.einsum("rii->ri", W[:, :-1, :-1])))
    return d[:, :, None] * d[:, None, :]


def _relative(a: np.ndarray, b: np.ndarray, floor) -> float:
    return float(np.max(np.abs(a - b) / np.maximum(np.maximum(np.abs(a), np.abs(b)), floor), initial=0.0))


_COEFFICIENT_OUTPUTS = len(ESTIMATES) + len(CHANNELS)
"""The estimates and the innovations lead the output vector; the monitors' statistics follow."""


def _coefficients(m: IdentifierModel) -> np.ndarray:
    """Everything in coefficient units: estimates, innovations, both filters' theta, M2, residuals."""
    return np.concatenate([m._out[:_COEFFICIENT_OUTPUTS], m.filters.rls.W[:, :-1, -1].ravel(), m.filters.M2.ravel(),
                           m._residual2])


def _innovations(m: IdentifierModel) -> np.ndarray:
    """What the monitors watch: the normalized innovations (threshold_mode 1) or the published ones."""
    return m._nu if m._normalized else m.report[0]


def _monitors_copy(m: InnovationMonitors) -> InnovationMonitors:
    """A copy of the monitors with their own ring and sums (the rest is constant or scratch)."""
    clone = copy.copy(m)
    for name in ("ring", "sums", "_gathered", "_mean"):
        setattr(clone, name, getattr(m, name).copy())
    clone._make_views()
    return clone


def _assert_monitors_exact(before: InnovationMonitors, m: IdentifierModel) -> None:
    """The compiled step's monitors are the Python monitors fed with the compiled step's
    innovations, bit for bit (their arithmetic is elementwise): only the innovations differ."""
    expected = np.empty((3, len(CHANNELS)))
    before.update(_innovations(m), expected)
    assert np.array_equal(before.ring, m.monitors.ring) and np.array_equal(before.sums, m.monitors.sums)
    assert np.array_equal(expected, m.report[3:]), "acorr, mavg, var"
    if m.monitor:
        source = np.abs(m.report[3]) if m.monitor == 1 else m.report[{2: 4, 3: 5}[m.monitor]]
        assert np.array_equal(m.report[1], source), "metric"


def _step_differences(python: IdentifierModel, fast: IdentifierModel, covariance_before: np.ndarray) -> dict:
    """The largest relative difference of each kind of quantity after one step from equal states:
    coefficient units with COEFFICIENT_FLOOR, the innovations the monitors watch with the mode's
    floor, the thresholds and calibration peaks with THRESHOLD_FLOOR, the
    covariance P relative to sqrt(P_ii P_jj) (before or after the step: the entries' scale, which
    cancellation in P - g g' can leave far above an entry), s = lambda + a'P a and the noise
    variance (floor: the model's own, innovation_floor^2)."""
    floor = NORMALIZED_FLOOR if python._normalized else RAW_FLOOR
    W_py, W_fast = python.filters.rls.W[:, :-1, :-1], fast.filters.rls.W[:, :-1, :-1]
    scale = np.maximum(np.maximum(covariance_before, _covariance_scale(python)), 1e-300)
    return {"coefficients": _relative(_coefficients(python), _coefficients(fast), COEFFICIENT_FLOOR),
            "innovations watched": _relative(_innovations(python), _innovations(fast), floor),
            "thresholds and peaks": _relative(np.concatenate([python.report[2], python.peak.ravel()]),
                                              np.concatenate([fast.report[2], fast.peak.ravel()]), THRESHOLD_FLOOR),
            "covariance": float(np.max(np.abs(W_py - W_fast) / scale)),
            "s": _relative(python.filters.rls.s_over_lambda, fast.filters.rls.s_over_lambda, 1.0),
            "noise": _relative(python.noise.var, fast.noise.var, python.noise.floor2)}


def _discrete(m: IdentifierModel) -> tuple:
    g = m.filters.gate
    return (m.updates, m.reset_count, list(m.resets), list(m.reset_times), m.fault_detected, m.fault_events,
            m._calibrated, m._disarmed, m._armed.tolist(), g.excited.tolist(), g.active.tolist(), g.samples,
            m.monitors.i, m.monitors._since_recompute, m.noise.samples, m._t_first, m._t_last, m._qbar_ref,
            m.filters._t_gate, m.filters._t_diffused, m._deflections)


def _lockstep(python: IdentifierModel, fast: IdentifierModel, times, rows) -> dict:
    """Both models stepped through ``rows`` at ``times``, ``fast`` given ``python``'s state before
    every step; the largest per-step differences (``_step_differences``) over the sequence."""
    worst: dict = {}
    for t, row in zip(times, rows):
        _sync(python, fast)
        before, monitors = _covariance_scale(python), _monitors_copy(python.monitors)
        updated = python.step_signals(t, *row)
        assert fast.step_signals(t, *row) == updated, t
        if updated:
            _assert_monitors_exact(monitors, fast)
        assert _discrete(fast) == _discrete(python), t
        gate_py, gate_fast = python.filters.gate, fast.filters.gate
        for name in ("lp", "noise2", "_prev", "shift"):        # the gate's arithmetic is elementwise
            assert np.array_equal(getattr(gate_py, name), getattr(gate_fast, name)), (t, name)
        for kind, value in _step_differences(python, fast, before).items():
            worst[kind] = max(worst.get(kind, 0.0), value)
    return worst


def _validation_inputs(run) -> tuple[list[float], list[list[float]]]:
    """The identifier's inputs along a flight: the recorded airframe and actuator outputs."""
    source = {name: f"actuators.{name}" if name.endswith("_m") else f"airframe.{name}" for name in IDENTIFIER_INPUTS}
    source["thrust"] = "airframe.thrust_applied"
    res = run.results
    return res.time.tolist(), np.column_stack([res[source[n]] for n in IDENTIFIER_INPUTS]).tolist()


@pytest.fixture(scope="module")
def validation_inputs(validation_flight):
    return _validation_inputs(validation_flight("ANDI"))


def test_one_step_of_the_kernel_is_the_python_step_within_the_bound_over_the_validation_flight(
        identifier_kernel, validation_inputs):
    times, rows = validation_inputs
    python = IdentifierModel(**VALIDATION)
    fast = _twin(python, identifier_kernel)
    worst = _lockstep(python, fast, times, rows)
    assert python.updates == len(times) and python.resets.tolist() == [0, 1, 0, 1, 0, 1]   # the hardover found
    assert max(worst.values()) <= PER_STEP_BOUND, worst
    assert worst["coefficients"] > 0.0          # the dot products' order shows (else the bound is idle)


def test_the_compiled_identifier_flies_the_validation_flight_as_the_python_one(identifier_kernel, validation_inputs):
    times, rows = validation_inputs
    python = IdentifierModel(**VALIDATION)
    fast = _twin(python, identifier_kernel)
    worst = 0.0
    for t, row in zip(times, rows):
        python.step_signals(t, *row)
        fast.step_signals(t, *row)
        assert (fast.reset_times, fast.fault_detected) == (python.reset_times, python.fault_detected), t
        worst = max(worst, _relative(python._out[:31], fast._out[:31], COEFFICIENT_FLOOR))
    assert worst <= FLIGHT_BOUND
    assert [c for _, c in python.reset_times] == ["Y", "L", "N"]


@pytest.mark.parametrize("name", CONFIGURATIONS)
def test_every_configuration_steps_as_the_python_model(identifier_kernel, name):
    flight = data.hardover(noisy=True)
    n = 6000                                            # 60 s: the hardover at 45 s, the resets after it
    rows = np.column_stack([flight[s][:n] for s in IDENTIFIER_INPUTS]).tolist()
    rows[3][0] = 0.0                                    # a skipped sample (V < V_min)
    rows[4][5] = math.nan                               # and a non-finite one
    python = IdentifierModel(**CONFIGURATIONS[name])
    fast = _twin(python, identifier_kernel)
    worst = _lockstep(python, fast, flight["time"][:n].tolist(), rows)
    assert max(worst.values()) <= PER_STEP_BOUND, worst
    assert python.updates == len(rows) - 2
    if python.monitor:
        assert python.reset_count > 0 and python.fault_events > 0     # the failure was found both ways


def test_a_copy_of_the_compiled_model_goes_on_compiled(identifier_kernel, monkeypatch):
    # an FMU state save/restore (a deep copy) binds the copy's own arrays again
    monkeypatch.setattr(compiled, "KERNEL", identifier_kernel)
    flight = data.hardover(noisy=True)
    rows, t = np.column_stack([flight[s] for s in IDENTIFIER_INPUTS]).tolist(), flight["time"].tolist()
    fast = compiled.compiled_model(IdentifierModel(**CAL, threshold_mode=0), identifier_kernel)
    for k in range(4400):
        fast.step_signals(t[k], *rows[k])
    clone = copy.deepcopy(fast)
    assert compiled.runs_compiled(clone) and clone.filters.rls.W is not fast.filters.rls.W
    for m in (fast, clone):
        for k in range(4400, 4700):                     # through the failure and the resets
            m.step_signals(t[k], *rows[k])
    assert np.array_equal(fast.real_outputs(), clone.real_outputs()) and fast.reset_count == 3
    assert _discrete(fast) == _discrete(clone)
    monkeypatch.setattr(compiled, "KERNEL", "kernel missing")
    assert not compiled.runs_compiled(copy.deepcopy(fast))      # a copy where there is no kernel: Python


def test_the_verified_python_source_is_todays():
    assert compiled.python_source_fingerprint() == compiled.VERIFIED_SOURCE, (
        "an identifier source file changed: restate any change in identifier_kernel.c, run this file, then set "
        f"compiled.VERIFIED_SOURCE to {compiled.python_source_fingerprint()}")


def test_models_the_kernel_does_not_implement_run_in_python(identifier_kernel, monkeypatch):
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "auto")      # this test chooses the path itself
    model = IdentifierModel()
    model.filters.gate.hysteresis = 0.5                            # a feature the kernel does not know
    assert compiled.unsupported_reason(model) == "RegressorGate attributes hysteresis"
    assert compiled.unsupported_reason(type("Other", (IdentifierModel,), {})()) == "model type Other"
    monkeypatch.setattr(compiled, "KERNEL", identifier_kernel)
    said: list[str] = []
    assert compiled.runs_compiled(compiled.identifier_model(IdentifierModel(), log=said.append))
    assert not compiled.runs_compiled(compiled.identifier_model(IdentifierModel(), enabled=False, log=said.append))
    assert said == []
    assert not compiled.runs_compiled(compiled.identifier_model(model, log=said.append))
    monkeypatch.setattr(compiled, "VERIFIED_SOURCE", "0" * 64)
    assert not compiled.runs_compiled(compiled.identifier_model(IdentifierModel(), log=said.append))
    missing = "ftfc_fmus.identifier.identifier_kernel: compiled kernel not available"
    monkeypatch.setattr(compiled, "KERNEL", missing)
    monkeypatch.setattr(compiled, "import_kernel", lambda package, name: missing)   # nor in the cache
    assert type(compiled.identifier_model(IdentifierModel(), log=said.append)) is IdentifierModel
    assert said == ["identifier: the Python model runs: the compiled kernel does not implement this model "
                    "(RegressorGate attributes hysteresis)",
                    "identifier: the Python model runs: the compiled kernel does not implement this model (an "
                    "identifier source file changed since identifier_kernel.c was verified against it)",
                    "identifier: the Python model runs: ftfc_fmus.identifier.identifier_kernel: compiled kernel "
                    "not available"]
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "python")
    monkeypatch.setattr(compiled, "KERNEL", identifier_kernel)
    assert not compiled.runs_compiled(compiled.identifier_model(IdentifierModel(), log=said.append))
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "compiled")
    with pytest.raises(kernels.KernelUnavailable, match="identifier: the compiled kernel does not implement"):
        compiled.identifier_model(model)
    assert len(said) == 3


def test_identifier_kernel_bad_input(identifier_kernel):
    model = IdentifierModel()
    arrays = [compiled._array(model, path) for _, path in compiled.ARRAYS]
    parts = (model.filters, model.filters.gate, model.monitors, model.noise)
    assert identifier_kernel.array_names() == tuple(name for name, _ in compiled.ARRAYS)
    block = compiled.kernel_parameters(model)
    assert identifier_kernel.parameter_count() == len(block) // 8 - len(ESTIMATES)
    arrays[4] = np.zeros(3)
    with pytest.raises(ValueError, match="identifier_kernel.bind: array W is not 588 contiguous float64"):
        identifier_kernel.bind(block, tuple(arrays), parts)
    with pytest.raises(ValueError, match="identifier_kernel: the parameter block must be"):
        identifier_kernel.bind(block[:-8], tuple(arrays), parts)
    fast = compiled.compiled_model(model, identifier_kernel)
    with pytest.raises(TypeError, match="identifier_kernel.step: 19 arguments, expected 20"):
        fast.step_signals(0.0, *([90.0] * 16))


def test_the_fmu_runs_the_compiled_identifier_unless_told_otherwise(fmu_dir, identifier_kernel):
    from fmu_helpers import Slave

    fmu = fmu_dir / "Identifier.fmu"
    flight = data.hardover(noisy=True)
    n = 4700
    rows = np.column_stack([flight[s][:n] for s in IDENTIFIER_INPUTS])
    references = {True: IdentifierModel(**CAL), False: IdentifierModel(**CAL)}
    if kernels.mode() != "python":              # FTFC_KERNELS=python: both are the Python model
        compiled.compiled_model(references[True], identifier_kernel)
    for enabled, reference in references.items():
        s = Slave(fmu, parameters={**CAL, "compiled": enabled})
        for k in range(n - 1):
            s.set(dict(zip(IDENTIFIER_INPUTS, map(float, rows[k]))))
            s.time = flight["time"][k]
            s.step(0.01)
            reference.step_signals(flight["time"][k], *map(float, rows[k]))
        assert [s.get(name) for name in ("Cl_da", "innov_M", "var_Y")] == [
            reference.estimates()["Cl_da"], *reference.report[[0, 5], [4, 1]].tolist()], enabled
        assert s.get("resets_L") == 1 and s.get("fault_detected")
        s.close()


def test_the_closed_loop_with_the_compiled_identifier_is_the_python_one_to_the_bound(fmu_dir):
    from ftfc.run import run_scenario

    runs = {enabled: run_scenario(ROOT / "scenarios" / "smoke.toml", controller="ANDI", out=None, fmu_dir=fmu_dir,
                                  build=False, plots=False, parameters={"identifier.compiled": enabled}).results
            for enabled in (True, False)}
    fast, python = runs[True], runs[False]
    assert fast.names == python.names
    worst = {}
    for name in fast.names:
        group = name.split(".")[0]
        worst[group] = max(worst.get(group, 0.0), _relative(fast[name], python[name], COEFFICIENT_FLOOR))
    assert worst["airframe"] <= CLOSED_LOOP_BOUND and worst["identifier"] <= FLIGHT_BOUND, worst
    if kernels.mode() != "python":
        assert worst["identifier"] > 0.0         # the compiled identifier flew


_STEP_ONE_SECOND = """
import sys, fmpy
messages = []
try:
    res = fmpy.simulate_fmu(sys.argv[1], stop_time=1.0, output=["updates"], debug_logging=True,
                            start_values={"V": 90.0, "h": 2000.0},
                            logger=lambda *args: messages.append(args[-1].decode()))
    print("updates", res["updates"][-1], "|", " | ".join(m for m in messages if "identifier:" in m))
except Exception:
    print("failed:", " | ".join(m for m in messages if "Kernel" in m))
"""


def test_without_a_compiler_the_identifier_fmu_flies_in_python_and_says_why(tmp_path, monkeypatch):
    import os
    import subprocess
    import sys

    from ftfc.build import build_fmu
    from ftfc.system import FMUS

    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    fmu = build_fmu(next(s for s in FMUS if s.identifier == "Identifier"), tmp_path, log=lambda message: None)
    assert bundled_kernels(fmu) == []

    def step(mode: str) -> str:
        env = {**os.environ, kernels.ENVIRONMENT_VARIABLE: mode}
        return subprocess.run([sys.executable, "-c", _STEP_ONE_SECOND, str(fmu)], env=env, capture_output=True,
                              text=True, timeout=300).stdout.strip()

    flown = step("auto")
    assert flown.startswith("updates ") and int(flown.split()[1]) > 0, flown         # it updated, in Python
    assert ("identifier: the Python model runs: ftfcfmu_identifier.identifier.identifier_kernel: compiled kernel "
            "not available") in flown
    refused = step("compiled")
    assert refused.startswith("failed:") and "KernelUnavailable" in refused
