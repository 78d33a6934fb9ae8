"""Identifier: reconstruction, RLS, monitors, resets (model modules) and Identifier.fmu."""

from __future__ import annotations

import copy
import math

import identifier_data as data
import numpy as np
import pytest
from fmpy.util import write_csv
from fmu_helpers import Slave
from ftfc.build import bundled_kernels
from ftfc.results import read_results
from ftfc_fmus.airframe.model import AirframeModel
from ftfc_fmus.common.aircraft import citation
from ftfc_fmus.common.contract import CHANNELS, ESTIMATES, IDENTIFIER_INPUTS, IDENTIFIER_OUTPUTS
from ftfc_fmus.identifier.model import REAL_OUTPUTS, IdentifierModel
from ftfc_fmus.identifier.monitors import InnovationMonitors
from ftfc_fmus.identifier.offline import identify, reidentify
from ftfc_fmus.identifier.reconstruction import constants, measurements
from ftfc_fmus.identifier.rls import BatchRLS
from ftfc_fmus.identifier.settings import PARAMETERS, SettingsError, settings

AERO = citation().aero
CAL = {"calibration_start": data.CALIBRATION[0], "calibration_end": data.CALIBRATION[1], "threshold_mode": 0}
"""The calibrated mode (threshold_mode 0) these tests were written for (test_detection: mode 1)."""
LINEAR = ("Y", "L", "M", "N")   # channels whose truth model is exactly linear in the regressors


def _truth_theta(channel: str) -> np.ndarray:
    return np.array([AERO[name] for name in CHANNELS[channel]])


# ---------------------------------------------------------------- reconstruction
def test_reconstruction_inverts_the_airframe_and_matches_the_regressors():
    model = AirframeModel()
    rng = np.random.default_rng(0)
    k = constants()
    rows = []
    for _ in range(50):
        x = [90 + 5 * rng.standard_normal(), 3 * rng.standard_normal(), 6 + 2 * rng.standard_normal(),
             *(0.3 * rng.standard_normal(3)), 0.2, 0.05, 0.0, 0.0, 0.0, -2000 - 500 * rng.random()]
        de, da, dr = 0.05 * rng.standard_normal(3)
        thrust = 3000.0
        out = model.outputs(x, de, da, dr, thrust)
        args = (out["V"], out["alpha"], out["beta"], x[3], x[4], x[5], out["pdot"], out["qdot"], out["rdot"],
                out["Ax"], out["Ay"], out["Az"], -x[11], thrust, de, da, dr)
        rows.append(args)
        M = measurements(*args, k)
        z, A = M[:, 6], M[:, :6]
        X, Y, Z = model.forces_moments(x, de, da, dr, thrust)[:3]
        qS = out["qbar"] * k.S
        # forces: aerodynamic only (the thrust input is removed from CX), exactly
        assert z[0] == pytest.approx((X - thrust) / qS, rel=1e-12)
        assert z[1] == pytest.approx(Y / qS, rel=1e-12, abs=1e-15)
        assert z[2] == pytest.approx(Z / qS, rel=1e-12)
        # the linear channels: z = A theta_truth to rounding (eq. 1.6 inverts I wdot = M - w x Iw)
        for c in LINEAR:
            i = list(CHANNELS).index(c)
            n = len(CHANNELS[c])
            assert z[i] == pytest.approx(A[i, :n] @ _truth_theta(c), rel=1e-9, abs=1e-13)
            assert np.all(A[i, n:] == 0.0)
    # the array path is the same function: identical numbers
    cols = [np.array(c) for c in zip(*rows)]
    Ma = measurements(*cols, k)
    for j, args in enumerate(rows):
        assert np.array_equal(Ma[j], measurements(*args, k))


# ---------------------------------------------------------------- RLS
def _batch(C: int, n: int, lam=1.0, P0=1e4) -> BatchRLS:
    return BatchRLS(P0, np.zeros((C, n)), np.full(C, lam), np.ones((C, n), bool))


def test_rls_equals_regularized_least_squares():
    rng = np.random.default_rng(1)
    C, n, K = 3, 4, 400
    A = rng.standard_normal((K, C, n))
    z = rng.standard_normal((K, C))
    theta0 = rng.standard_normal((C, n))
    rls = BatchRLS(10.0, theta0, np.ones(C), np.ones((C, n), bool))
    priors, posts = [], []
    for k in range(K):
        theta_old = rls.theta
        e_prior, e_post = rls.update(A[k], z[k])
        priors.append(np.allclose(e_prior, z[k] - np.einsum("ci,ci->c", A[k], theta_old), atol=1e-12))
        posts.append(np.allclose(e_post, z[k] - np.einsum("ci,ci->c", A[k], rls.theta), atol=1e-12))
    assert all(priors) and all(posts)
    for c in range(C):
        info = A[:, c].T @ A[:, c] + np.eye(n) / 10.0
        theta = np.linalg.solve(info, A[:, c].T @ z[:, c] + theta0[c] / 10.0)
        assert np.allclose(rls.theta[c], theta, rtol=1e-9, atol=1e-12)
        assert np.allclose(rls.P[c], np.linalg.inv(info), rtol=1e-9, atol=1e-14)


def test_rls_forgetting_equals_weighted_least_squares():
    rng = np.random.default_rng(2)
    n, K, lam = 3, 300, 0.97
    A = rng.standard_normal((K, 1, n))
    z = rng.standard_normal((K, 1))
    rls = _batch(1, n, lam=lam, P0=1e4)
    for k in range(K):
        rls.update(A[k], z[k])
    w = lam ** np.arange(K - 1, -1, -1)
    info = (A[:, 0].T * w) @ A[:, 0] + lam ** K * np.eye(n) / 1e4
    theta = np.linalg.solve(info, (A[:, 0].T * w) @ z[:, 0])
    assert np.allclose(rls.theta[0], theta, rtol=1e-8)
    assert np.allclose(rls.P[0], np.linalg.inv(info), rtol=1e-8)


def test_rls_padding_stays_exactly_zero_and_reset_restores_P0():
    mask = np.array([[True, True, False], [True, True, True]])
    rls = BatchRLS(1e4, np.array([[1.0, 2.0, 0.0], [0.0, 0.0, 0.0]]), np.ones(2), mask)
    rng = np.random.default_rng(3)
    for _ in range(100):
        rls.update(rng.standard_normal((2, 3)) * mask, rng.standard_normal(2))
    assert rls.theta[0, 2] == 0.0 and np.all(rls.P[0, 2, :] == 0.0) and np.all(rls.P[0, :, 2] == 0.0)
    theta = rls.theta
    rls.reset(np.array([True, False]))
    assert np.array_equal(rls.P[0], np.diag([1e4, 1e4, 0.0]))
    assert np.array_equal(rls.theta, theta)   # estimates kept ("melted", not forgotten)
    assert rls.P[1, 0, 0] < 1.0


def test_rls_stays_symmetric_positive_definite_over_a_million_updates():
    """Four stress channels, 1e6 updates each: persistent excitation (P -> 1e-6 P0 scale),
    forgetting with rare excitation bursts (windup), nearly collinear regressors with
    forgetting, regressor scales 1e-3 .. 1e2."""
    rng = np.random.default_rng(4)
    C, n, chunk, total = 4, 3, 20000, 1_000_000
    lam = np.array([1.0, 0.98, 0.995, 1.0])
    rls = BatchRLS(1e4, np.zeros((C, n)), lam, np.ones((C, n), bool))
    theta_true = np.array([0.5, -1.0, 2.0])
    update = rls.update_augmented
    worst_eig, worst_asym, worst_diag = np.inf, 0.0, 0.0
    for _ in range(total // chunk):
        x = rng.standard_normal((chunk, C, n))
        A = x.copy()
        A[:, 1, :] *= (rng.random(chunk) < 0.01)[:, None]
        A[:, 2, 0], A[:, 2, 1] = 1.0, 1.0 + 1e-3 * x[:, 2, 1]
        A[:, 3, 0], A[:, 3, 1], A[:, 3, 2] = 1.0, 1e-3 * x[:, 3, 1], 1e2 * x[:, 3, 2]
        z = A @ theta_true + 1e-3 * rng.standard_normal((chunk, C))
        Az = np.concatenate((A, z[:, :, None]), axis=2)
        for k in range(chunk):
            update(Az[k])
        P = rls.P
        worst_eig = min(worst_eig, np.linalg.eigvalsh(P).min())
        worst_asym = max(worst_asym, np.abs(P - P.transpose(0, 2, 1)).max())
        worst_diag = max(worst_diag, np.diagonal(P, axis1=1, axis2=2).max())
        assert np.all(np.isfinite(P))
    assert worst_asym == 0.0          # exactly symmetric by construction
    assert worst_eig > 0.0            # positive definite throughout
    assert worst_diag <= 1e4          # forgetting bounded by P0 (no windup)
    # converged where informative (the 1e-3-scaled regressor of channel 3 carries 1e-6 the
    # information of the others: its estimate is good to about 1e-3)
    assert np.allclose(rls.theta[0], theta_true, atol=1e-5)
    assert np.allclose(rls.theta[3], theta_true, atol=[1e-5, 5e-3, 1e-5])
    assert np.allclose(rls.theta[[1, 2]], theta_true, atol=2e-2)


# ---------------------------------------------------------------- monitors
@pytest.mark.parametrize("n_av, window, k_gap", [(50, 50, 5), (25, 80, 1), (100, 30, 29), (1, 2, 1)])
def test_running_monitors_equal_the_textbook_formulas(n_av, window, k_gap):
    rng = np.random.default_rng(5)
    mon = InnovationMonitors(3, n_av, window, k_gap)
    history = rng.standard_normal((700, 3)) * [1.0, 1e-3, 50.0] + [0.0, 2e-3, 10.0]
    out = np.zeros((3, 3))
    for k in range(len(history)):
        mon.update(history[k], out)
        if k % 7 == 0 or k > 650:
            ref = mon.reference(history[:k + 1])
            assert np.allclose(out, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max()), k


def test_monitor_parameters_are_validated():
    with pytest.raises(ValueError, match="k_gap"):
        InnovationMonitors(6, 50, 10, 10)


# ---------------------------------------------------------------- settings
@pytest.mark.parametrize("name, value", [("lambda_L", 0.0), ("lambda_X", 1.2), ("lambda_N", -0.5),
                                         ("n_av", 0), ("monitor", 4), ("monitor", -1), ("P0", 0.0),
                                         ("k_gap", 50), ("window", 1), ("reset_holdoff", -1.0),
                                         ("calibration_end", 1.0), ("mass", 0.0), ("P0", math.nan),
                                         ("deflection_delay", -1), ("threshold_factor", 0.0),
                                         ("detection_P0", 0.0), ("detection_process_noise", -1.0),
                                         ("detection_leak_compensation", -0.5)])
def test_bad_settings_name_the_parameter(name, value):
    with pytest.raises(SettingsError, match=name):
        settings(**{name: value})


def test_settings_defaults_and_names():
    s = settings()
    assert s["P0"] == 1e4 and s["monitor"] == 3 and s["threshold_mode"] == 1
    assert all(s[f"lambda_{c}"] == 1.0 for c in CHANNELS)
    assert s["mass"] == citation().mass
    assert {f"prior_{n}" for n in ESTIMATES} <= set(PARAMETERS)
    assert not set(PARAMETERS) & set(IDENTIFIER_OUTPUTS)      # no name clash with the outputs
    with pytest.raises(SettingsError, match="unknown"):
        settings(lamda_X=1.0)


# ---------------------------------------------------------------- identification on airframe data
def _error(out, name, k=-1):
    return out[name][k] - AERO[name]


def test_nominal_derivatives_from_open_loop_3211s():
    flight = data.nominal(noisy=False)
    out = identify(flight["time"], flight)
    for name in ("Cl_da", "Cm_de", "Cn_dr", "Cl_p", "Cm_q", "Cn_r"):
        assert abs(_error(out, name)) <= 0.05 * abs(AERO[name]), (name, out[name][-1])
    for c in LINEAR:
        for name in CHANNELS[c]:
            assert abs(_error(out, name)) <= max(0.10 * abs(AERO[name]), 0.01), (name, out[name][-1])
    # defaults (false-alarm-rate thresholds): no reset on the lateral channels; X, Z (not
    # linear in their regressors) and M (prior bias of Cm_q at P0 = 1e4) may reset on this
    # noise-free flight (docs/identifier.md); the calibrated mode resets nothing
    assert all(out[f"resets_{c}"][-1] == 0 for c in ("Y", "L", "N"))
    calibrated = identify(flight["time"], flight, threshold_mode=0, monitor=2)
    assert all(calibrated[f"resets_{c}"][-1] == 0 for c in CHANNELS)


def test_nominal_primary_derivatives_with_sensor_noise():
    flight = data.nominal(noisy=True)
    out = identify(flight["time"], flight)
    for name in ("Cl_da", "Cm_de", "Cn_dr", "Cl_p", "Cm_q", "Cn_r"):
        assert abs(_error(out, name)) <= 0.05 * abs(AERO[name]), (name, out[name][-1])


def test_thrust_is_removed_from_the_measured_CX():
    # the truth model's CX at alpha = q = de = 0: -(CD_0 + CD_k CL_0^2) (lift and drag in wind axes)
    cx_aero_0 = -(AERO["CD_0"] + AERO["CD_k"] * AERO["CL_0"] ** 2)
    flight = data.nominal(noisy=False)
    out = identify(flight["time"], flight)
    assert abs(out["CX_0"][-1] - cx_aero_0) <= 0.02 * abs(cx_aero_0), out["CX_0"][-1]
    # without the thrust input CX_0 absorbs T / (qbar S) (about 0.031 here): far off
    blind = identify(flight["time"], {**flight, "thrust": np.zeros_like(flight["thrust"])})
    assert blind["CX_0"][-1] - cx_aero_0 > 0.02, blind["CX_0"][-1]


def _reset_times(out, channel):
    r = out[f"resets_{channel}"]
    return out["time"][np.flatnonzero(np.diff(r)) + 1]


@pytest.mark.parametrize("monitor", [1, 2, 3])
@pytest.mark.parametrize("noisy", [False, True], ids=["clean", "noisy"])
def test_aileron_hardover_detection_and_reidentification(noisy, monitor):
    flight = data.hardover(noisy=noisy)
    out = identify(flight["time"], flight, monitor=monitor, **CAL)
    tf = data.FAILURE_TIME
    t = out["time"]
    for c in ("L", "N", "Y"):
        times = _reset_times(out, c)
        assert len(times) == 1, (c, times)                       # one event, one reset
        assert tf < times[0] <= tf + 0.5, (c, times)
    for c in ("X", "Z", "M"):
        assert out[f"resets_{c}"][-1] == 0, c                    # 61 s after the failure
    assert t[-1] >= tf + 60.0
    # fault_detected: one pulse (L and N fired together), from the reset until L, N re-arm
    fd = out["fault_detected"]
    rises = t[1:][fd[1:] & ~fd[:-1]]
    assert len(rises) == 1 and tf < rises[0] <= tf + 0.5, rises
    assert not fd[-1]
    # 10 s of excitation after the reset
    k = np.searchsorted(t, _reset_times(out, "L")[0] + 10.0)
    cl_da, cn_da, cy_da = AERO["Cl_da"], AERO["Cn_da"], AERO["CY_da"]
    assert out["Cl_da"][k] == pytest.approx(0.5 * cl_da, rel=0.10)
    assert out["Cl_0"][k] == pytest.approx(cl_da * 0.28, rel=0.15)
    for name, predicted in (("Cn_0", cn_da * 0.28), ("Cn_da", 0.5 * cn_da),
                            ("CY_0", cy_da * 0.28), ("CY_da", 0.5 * cy_da)):
        assert abs(out[name][k] - predicted) <= 0.005, (name, out[name][k], predicted)


@pytest.mark.parametrize("monitor", [1, 2, 3])
@pytest.mark.parametrize("noisy", [False, True], ids=["clean", "noisy"])
def test_no_false_alarms_in_cruise_or_nominal_manoeuvres(noisy, monitor):
    cruise = data.cruise(noisy=noisy)
    out = identify(cruise["time"], cruise, monitor=monitor, **CAL)
    hands_off = cruise["time"] >= 45.0
    assert cruise["time"][-1] - 45.0 >= 59.9
    assert np.ptp(cruise["de_m"][hands_off]) < 2e-3          # really no input
    assert all(out[f"resets_{c}"][-1] == 0 for c in CHANNELS)
    assert not out["fault_detected"][-1]
    # the hardover flight's manoeuvres without the failure: no reset either
    flight = data.hardover(noisy=noisy, failure=False)
    out = identify(flight["time"], flight, monitor=monitor, **CAL)
    assert all(out[f"resets_{c}"][-1] == 0 for c in CHANNELS)


def test_fixed_thresholds_and_monitor_none():
    flight = data.hardover(noisy=False)
    fixed = {f"threshold_fixed_{c}": 1e-4 for c in CHANNELS}
    out = identify(flight["time"], flight, monitor=2, **CAL, **fixed)
    assert np.all(out["threshold_L"][1:] == 1e-4)
    assert len(_reset_times(out, "L")) == 1 and out["resets_N"][-1] == 0   # Cn signature < 1e-2
    none = identify(flight["time"], flight, monitor=0, **CAL)
    assert not none["fault_detected"].any() and np.all(none["metric_L"] == 0.0)
    before = flight["time"] <= data.FAILURE_TIME
    assert np.array_equal(none["mavg_L"][before], out["mavg_L"][before])    # still computed
    assert none["mavg_L"].max() > 1e-4


# ---------------------------------------------------------------- offline API on a results file
def _results(flight, n=None) -> np.ndarray:
    n = n or len(flight["time"])
    cols = [("time", float)] + [(("actuators." if s.endswith("_m") else "airframe.") + s, float)
                                for s in IDENTIFIER_INPUTS] + [("identifier.fault_detected", bool)]
    res = np.zeros(n, dtype=cols)
    res["time"] = flight["time"][:n]
    for s in IDENTIFIER_INPUTS:
        res[("actuators." if s.endswith("_m") else "airframe.") + s] = flight[s][:n]
    return res


def test_reidentify_a_results_csv_with_other_settings(tmp_path):
    flight = data.hardover(noisy=True)
    path = tmp_path / "results.csv"
    write_csv(str(path), _results(flight))
    loaded = read_results(path)
    assert "airframe.p" in loaded.names and "actuators.da_m" in loaded.names
    out = reidentify(loaded, monitor=1, k_gap=3, **CAL)
    ref = identify(flight["time"], flight, monitor=1, k_gap=3, **CAL)
    for name in ("Cl_da", "acorr_L", "metric_N", "resets_Y"):
        assert np.allclose(out[name], ref[name], rtol=1e-12, atol=1e-15), name
    assert out["resets_L"][-1] == 1


# ---------------------------------------------------------------- model state
def test_deep_copied_model_continues_identically():
    flight = data.hardover(noisy=True)
    rows = np.column_stack([flight[s] for s in IDENTIFIER_INPUTS])
    t = flight["time"]
    model = IdentifierModel(**CAL)
    for k in range(4400):
        model.step_signals(t[k], *rows[k])
    clone = copy.deepcopy(model)
    for m in (model, clone):
        for k in range(4400, 4700):                 # through the failure and the resets
            m.step_signals(t[k], *rows[k])
    assert np.array_equal(model.real_outputs(), clone.real_outputs())
    assert np.array_equal(model.resets, clone.resets) and model.resets.sum() == 3


def test_deflection_delay_pairs_the_accelerations_with_the_deflections_that_caused_them():
    flight = data.hardover(noisy=True)
    n = 3000
    rows = np.column_stack([flight[s][:n] for s in IDENTIFIER_INPUTS])
    shifted = rows.copy()
    shifted[1:, -3:] = rows[:-1, -3:]          # de_m, da_m, dr_m one step older
    delayed, direct = IdentifierModel(deflection_delay=1), IdentifierModel(deflection_delay=0)
    for k in range(n):
        delayed.step_signals(flight["time"][k], *rows[k])
        direct.step_signals(flight["time"][k], *shifted[k])
    assert np.array_equal(delayed.real_outputs(), direct.real_outputs())
    # on the Jacobi-timed data, no delay misattributes the one-step deflection change
    nominal = data.nominal()
    good = identify(nominal["time"], nominal)
    bad = identify(nominal["time"], nominal, deflection_delay=0)
    assert abs(_error(good, "Cm_q")) < 0.05 * abs(AERO["Cm_q"]) < abs(_error(bad, "Cm_q"))


def test_zero_and_nonfinite_inputs_are_skipped():
    model = IdentifierModel()
    before = model.real_outputs()
    assert not model.step_signals(0.0, *([0.0] * len(IDENTIFIER_INPUTS)))
    n = len(IDENTIFIER_INPUTS)
    assert not model.step_signals(0.0, 90.0, math.nan, *([0.0] * (n - 2)))
    assert not model.step_signals(0.0, 20.0, *([0.0] * (n - 1)))      # below V_min
    assert np.array_equal(model.real_outputs(), before) and model.updates == 0


# ---------------------------------------------------------------- the FMU
@pytest.fixture(scope="module")
def identifier_fmu(fmu_dir):
    return fmu_dir / "Identifier.fmu"


def test_fmu_validates_and_has_the_contract_interface(identifier_fmu):
    from fmpy import read_model_description
    from ftfc.validate import validate_file

    assert validate_file(identifier_fmu) == []
    md = read_model_description(str(identifier_fmu))
    by = {}
    for v in md.modelVariables:
        by.setdefault(v.causality, []).append(v.name)
    assert tuple(by["input"]) == IDENTIFIER_INPUTS
    assert set(IDENTIFIER_OUTPUTS) <= set(by["output"])
    assert set(by["parameter"]) == set(PARAMETERS) | {"compiled"}      # compiled: test_compiled_identifier.py
    types = {v.name: v.type for v in md.modelVariables}
    assert types["resets_L"] == "Integer" and types["fault_detected"] == "Boolean"
    assert all(types[n] == "Real" for n in REAL_OUTPUTS)


def test_fmu_survives_zero_inputs_at_the_first_step(identifier_fmu):
    s = Slave(identifier_fmu, parameters={"prior_Cl_da": -0.2})
    assert s.get("Cl_da") == -0.2 and s.get("P0") == 1e4
    s.set({name: 0.0 for name in IDENTIFIER_INPUTS})       # what fmpy.ssp feeds at the first step
    s.step(0.01)
    assert s.get("updates") == 0 and s.get("Cl_da") == -0.2
    assert all(math.isfinite(s.get(name)) for name in REAL_OUTPUTS)
    flight = data.nominal()
    for k in range(1, 200):
        s.set({name: float(flight[name][k]) for name in IDENTIFIER_INPUTS})
        s.step(0.01)
    assert s.get("updates") == 199 and all(math.isfinite(s.get(name)) for name in REAL_OUTPUTS)
    s.close()


@pytest.mark.parametrize("compiled", [False, True])
def test_fmu_equals_the_model_module(identifier_fmu, compiled):
    """The FMU and offline ``identify`` step alike: both in Python, or both in the compiled
    kernel (the FMU's bundled module, offline the build check's cached one)."""
    from ftfc_fmus.identifier import compiled as kernel

    if compiled and (isinstance(kernel.KERNEL, str) or "identifier_kernel" not in bundled_kernels(identifier_fmu)):
        pytest.skip("the identifier kernel is not compiled here (no compiler): the Python path only")
    flight = data.hardover(noisy=True)
    n = 4700
    ref = identify(flight["time"][:n], {k: flight[k][:n] for k in IDENTIFIER_INPUTS}, **CAL, compiled=compiled)
    s = Slave(identifier_fmu, parameters={**CAL, "compiled": compiled})
    names = ("Cl_da", "CX_a2", "mavg_N", "acorr_L", "var_Y", "threshold_N", "innov_M", "resets_L",
             "fault_detected")
    got = {name: [s.get(name)] for name in names}
    for k in range(n - 1):
        s.set({name: float(flight[name][k]) for name in IDENTIFIER_INPUTS})
        s.time = flight["time"][k]        # the same sample times (no accumulated rounding)
        s.step(0.01)
        for name in names:
            got[name].append(s.get(name))
    for name in names:      # the FMU publishes the update with the inputs at t_k at t_k+1
        assert np.array_equal(np.array(got[name]), ref[name]), name
    assert got["resets_L"][-1] == 1 and got["fault_detected"][-1]
    s.close()


def test_fmu_state_round_trip_includes_the_hidden_rls_state(identifier_fmu):
    flight = data.hardover(noisy=True)
    s = Slave(identifier_fmu, parameters=CAL)

    def run(k0, k1):
        vals = []
        for k in range(k0, k1):
            s.set({name: float(flight[name][k]) for name in IDENTIFIER_INPUTS})
            s.step(0.01)
            vals.append([s.get(name) for name in ("Cl_da", "Cl_0", "mavg_L", "acorr_N", "var_Y",
                                                  "innov_M", "resets_L", "fault_detected")])
        return vals

    run(0, 4450)
    state = s.fmu.getFMUstate()
    t_saved = s.time
    first = run(4450, 4700)          # through the failure at 45 s: resets, re-identification
    s.fmu.setFMUstate(state)
    s.time = t_saved
    again = run(4450, 4700)
    assert again == first
    assert first[-1][6] == 1 and first[-1][7]
    s.fmu.freeFMUstate(state)
    s.close()


@pytest.mark.parametrize("name, value", [("lambda_L", 1.5), ("n_av", 0), ("monitor", 7)])
def test_fmu_rejects_bad_parameters_with_a_message(identifier_fmu, name, value):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import (
        FMU2Slave,
        calloc,
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
        free,
    )

    md = read_model_description(str(identifier_fmu))
    var = {v.name: v for v in md.modelVariables}[name]
    messages = []
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: messages.append(msg.decode()))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(identifier_fmu)), modelIdentifier="Identifier",
                    instanceName="bad")
    fmu.instantiate(callbacks=cb, loggingOn=True)
    fmu.setupExperiment(startTime=0.0)
    if var.type == "Real":
        fmu.setReal([var.valueReference], [value])
    else:
        fmu.setInteger([var.valueReference], [value])
    with pytest.raises(Exception, match="fmi2EnterInitializationMode"):
        fmu.enterInitializationMode()
    fmu.freeInstance()  # while cb (and its logger) is still alive
    assert f"{name} = {value}" in " ".join(messages)
