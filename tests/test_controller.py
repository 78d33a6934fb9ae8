"""Controller laws (PI, ANDI, INDI; SAMI and ANSC: test_sami.py, test_ansc.py) in closed loop
with delayed coupling, and their FMUs.

The closed-loop numbers come from ``closed_loop_harness`` (truth airframe, 13 rad/s servo,
Jacobi coupling at 0.01 s, one first-order reference model with tau 0.5 s for every law).
"""

from __future__ import annotations

import math
import random
from pathlib import Path

import closed_loop_harness as H
import numpy as np
import pytest
from fmu_helpers import Slave
from ftfc_fmus.airframe.model import AirframeModel
from ftfc_fmus.airframe.trim import trim
from ftfc_fmus.common.aircraft import citation
from ftfc_fmus.common.atmosphere import G0
from ftfc_fmus.common.contract import AXIS_COMMANDS, CONTROLLER_INPUTS, ESTIMATES
from ftfc_fmus.controller.andi import (
    MOMENT_ESTIMATES,
    ANDILaw,
    EffectivenessGuard,
    EngageConfig,
    GuardConfig,
)
from ftfc_fmus.controller.common import CommonConfig, ControllerInputs, coordination_yaw_rate
from ftfc_fmus.controller.indi import INDIConfig, INDILaw, expm2, lowpass_filter
from ftfc_fmus.controller.onboard_model import accel_terms
from ftfc_fmus.controller.pi import PIGains, PILaw

DEG = H.DEG
ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "custom_controller"
LAWS = {
    "PI": lambda: PILaw(),
    "ANDI": lambda: ANDILaw(engage=EngageConfig(andi_engage_time=2.0)),
    "INDI": lambda: INDILaw(),
}
TF = H.FAILURE_TIME


def inputs(**values) -> ControllerInputs:
    """Inputs of a trimmed, level aircraft with perfect estimates, plus ``values``."""
    tr = trim(AirframeModel(), 2000.0, 90.0)
    s = ControllerInputs(alpha=tr.alpha, theta=tr.alpha, de_trim=tr.de, de_m=tr.de, **H.truth_estimates())
    for k, v in values.items():
        setattr(s, k, v)
    return s


# ---------------------------------------------------------------- signs, limits, reset, anti-windup
@pytest.mark.parametrize("name", LAWS)
def test_positive_rate_errors_give_negative_deflections(name):
    """Cl_da, Cm_de, Cn_dr < 0: a positive error in p, q, r asks for negative da, de, dr."""
    law = LAWS[name]()
    if isinstance(law, ANDILaw):
        law.engage_config.andi_engage_time = 0.0
    s = inputs()
    de0, da0, dr0 = law.step(s, 0.0, 0.01)
    s.p, s.q, s.r = -0.05, -0.05, -0.05        # errors +0.05 rad/s (r_c = 0 at beta = 0)
    de, da, dr = law.step(s, 0.01, 0.01)
    assert da < da0 - 0.005 and de < de0 - 0.005 and dr < dr0 - 0.005


@pytest.mark.parametrize("name", LAWS)
def test_trimmed_start_has_no_transient(name):
    flight = H.fly(LAWS[name](), H.Setup(lambda t, x, y: (0.0, 0.0, 0.0), 20.0))
    de_trim = trim(AirframeModel(), 2000.0, 90.0).de
    for sig in ("p", "q", "r"):
        assert flight.peak(sig, 0, 20.1) < 1e-5, sig
    assert np.max(np.abs(flight["de_cmd"] - de_trim)) < 1e-5
    assert flight.peak("da_cmd", 0, 20.1) < 1e-6 and flight.peak("dr_cmd", 0, 20.1) < 1e-6


@pytest.mark.parametrize("name", LAWS)
def test_commands_stay_inside_surface_limits(name):
    def violent(t, x, y):
        sign = 1.0 if int(t / 1.5) % 2 == 0 else -1.0
        return sign * 3.0, -sign * 0.5, sign * 0.3
    flight = H.fly(LAWS[name](), H.Setup(violent, 6.0))
    for sf in ("de", "da", "dr"):
        lo, hi = citation().limits[sf]
        cmd = flight[f"{sf}_cmd"]
        assert cmd.min() >= lo - 1e-12 and cmd.max() <= hi + 1e-12
    # the limits are reached: the test exercises them
    assert flight.peak("da_cmd", 0, 6.1) == pytest.approx(0.65)


@pytest.mark.parametrize("name", ("PI", "ANDI"))
def test_reset_rising_edge_zeroes_integrators(name):
    law = LAWS[name]()
    s = inputs(p=-0.02, q=-0.01, r=-0.01, beta=0.01)
    for k in range(50):
        law.step(s, k * 0.01, 0.01)
    assert law.i_p > 0.009 and law.i_q > 0.004 and law.i_r != 0.0 and law.i_beta != 0.0
    s.reset = True
    law.step(s, 0.5, 0.01)
    assert law.i_p == pytest.approx(0.02 * 0.01)    # reset, then one step integrated
    for k in range(20):                             # reset held high: no further reset
        law.step(s, 0.51 + k * 0.01, 0.01)
    assert law.i_p == pytest.approx(21 * 0.02 * 0.01)
    s.reset = False
    law.step(s, 0.8, 0.01)
    s.reset = True
    law.step(s, 0.81, 0.01)                         # a new rising edge
    assert law.i_p == pytest.approx(0.02 * 0.01)


def test_anti_windup_freezes_integrator_at_a_limit():
    law = PILaw()
    s = inputs(p=-1.0)                              # e_p = 1 rad/s: da = -1 - 0.5 i_p < -0.65
    for k in range(100):
        law.step(s, k * 0.01, 0.01)
    assert law.da == -0.65 and law.i_p == 0.0      # never integrated while saturated
    s.p = 1.0                                       # saturated at the other limit: still frozen
    law.step(s, 1.0, 0.01)
    assert law.da == 0.65 and law.i_p == 0.0
    s.p = -0.2                                      # inside the limits again: integrates
    law.step(s, 1.01, 0.01)
    assert law.da == pytest.approx(-0.2) and law.i_p == pytest.approx(0.002)
    # without anti-windup the integrator would have grown to 1 rad: check the law integrates
    law2 = PILaw()
    s2 = inputs(p=-0.1)                             # unsaturated: da = -0.1 - 0.5 i_p
    for k in range(100):
        law2.step(s2, k * 0.01, 0.01)
    assert law2.i_p == pytest.approx(0.1)


def test_turn_coordination_yaw_rate():
    phi, theta, V = 30 * DEG, 0.05, 90.0
    assert coordination_yaw_rate(phi, theta, V) == pytest.approx(G0 * 0.5 * math.cos(0.05) / 90.0)
    law = PILaw()
    law.step(inputs(phi=phi, theta=theta, V=V), 0.0, 0.01)
    assert law.r_c == pytest.approx(coordination_yaw_rate(phi, theta, V))
    law = PILaw(config=CommonConfig(turn_coordination=False))
    law.step(inputs(phi=phi, theta=theta, V=V), 0.0, 0.01)
    assert law.r_c == 0.0


def test_sideslip_loop_sign():
    """beta below beta_ref: yaw left (r_c < 0), since beta dot = -r + ..."""
    law = PILaw()
    law.step(inputs(beta=-0.02), 0.0, 0.01)
    assert law.r_c < 0.0


# ---------------------------------------------------------------- ANDI
def test_andi_inversion_solves_the_rotational_equations():
    """u = b^-1 (v - a) gives wdot = v on the truth model (its moments are the model of eq.
    1.7-1.8 with the data file's derivatives), and a(x), b(x) of ``accel_terms`` agree."""
    rng = random.Random(3)
    model = AirframeModel()
    ac = model.aircraft
    law = ANDILaw(engage=EngageConfig(andi_engage_time=0.0))
    est = H.truth_estimates()
    for _ in range(20):
        V, alpha, beta = rng.uniform(70, 120), rng.uniform(0.0, 0.12), rng.uniform(-0.05, 0.05)
        p, q, r = (rng.uniform(-0.3, 0.3) for _ in range(3))
        h = rng.uniform(500, 6000)
        v = [rng.uniform(-1, 1) for _ in range(3)]
        s = inputs(V=V, alpha=alpha, beta=beta, p=p, q=q, r=r, h=h)
        de, da, dr = law.invert(s, *v)
        u_ = V * math.cos(alpha) * math.cos(beta)
        x = [u_, V * math.sin(beta), V * math.sin(alpha) * math.cos(beta), p, q, r, 0, 0, 0, 0, 0, -h]
        L, M, N = model.forces_moments(x, de, da, dr, 0.0)[3:6]
        wdot = model.angular_acceleration(p, q, r, L, M, N)
        assert wdot == pytest.approx(v, abs=1e-9)
        a, b = accel_terms(est, ac, V, alpha, beta, p, q, r, h)
        u = (de, da, dr)
        assert [a[i] + sum(b[i][j] * u[j] for j in range(3)) for i in range(3)] == pytest.approx(v, abs=1e-9)


def test_andi_flies_pi_until_engaged_then_resets_integrators():
    andi = ANDILaw(engage=EngageConfig(andi_engage_time=1.0))
    pi = PILaw()
    s = inputs(p=-0.01, q=0.005, beta=0.003, p_ref=0.02)
    for k in range(100):
        assert andi.step(s, k * 0.01, 0.01) == pi.step(s, k * 0.01, 0.01)
    assert not andi.engaged and andi.i_p != 0.0
    andi.step(s, 1.0, 0.01)
    assert andi.engaged and andi.engage_at == 1.0
    assert andi.i_p == pytest.approx(0.03 * 0.01)  # reset at engagement, then one step


def test_andi_engages_on_convergence():
    law = ANDILaw(engage=EngageConfig(andi_engage_time=-1.0, engage_on_convergence=True,
                                      convergence_window=1.0, convergence_tol=0.05))
    s = inputs()
    s.Cl_da = 0.0                                   # identifier not started: not converged
    for k in range(200):
        law.step(s, k * 0.01, 0.01)
    assert not law.engaged
    s.Cl_da = -0.185
    for k in range(200, 400):
        law.step(s, k * 0.01, 0.01)
        if law.engaged:
            break
    assert law.engaged and law.engage_at == pytest.approx(3.0)


def test_andi_guard_rejects_wrong_sign_and_limits_small_estimates():
    aero = citation().aero
    guard = EffectivenessGuard(aero, GuardConfig(floor=0.25))
    assert guard.primary(0, -0.1) == -0.1                     # accepted
    assert guard.primary(0, +0.185) == -0.1                   # wrong sign: last accepted held
    assert guard.primary(0, float("nan")) == -0.1
    assert guard.primary(0, -1e-6) == pytest.approx(-0.25 * 0.185)   # floor
    l_da, n_dr, l_dr, n_da = guard.lateral(-0.185, -0.101, 0.5, 0.5)  # huge cross terms
    assert abs(l_dr * n_da) <= 0.5 * abs(l_da * n_dr) + 1e-15
    assert l_da * n_dr - l_dr * n_da >= 0.5 * l_da * n_dr - 1e-15


@pytest.mark.parametrize("bad", [+0.185, -1e-6, 0.0, float("nan")])
def test_andi_bad_aileron_estimate_does_not_command_full_deflection(bad):
    """A roll-rate error of 5 deg/s with a wrong-signed, zero, NaN or near-zero Cl_da."""
    ref = ANDILaw(engage=EngageConfig(andi_engage_time=0.0))
    law = ANDILaw(engage=EngageConfig(andi_engage_time=0.0))
    s = inputs(p=-5 * DEG)
    assert law.step(s, 0.0, 0.01) == ref.step(s, 0.0, 0.01)
    good = ref.step(s, 0.01, 0.01)[1]
    assert -0.1 < good < -0.01
    s.Cl_da = bad
    da = law.step(s, 0.01, 0.01)[1]
    assert abs(da) < 0.5 * 0.65
    if bad == -1e-6:
        # clamped to the floor: the law flies as with Cl_da = 0.25 x prior (about 4x the command)
        floor = ANDILaw(engage=EngageConfig(andi_engage_time=0.0))
        s_floor = inputs(p=-5 * DEG)
        floor.step(s_floor, 0.0, 0.01)
        s_floor.Cl_da = -0.25 * 0.185
        assert da == floor.step(s_floor, 0.01, 0.01)[1]
        assert 3.5 * abs(good) < abs(da) < 4.5 * abs(good)
        assert abs(good * -0.185 / bad) > 0.65      # unguarded: full deflection
    else:
        # rejected: the last accepted value (the prior) is held
        assert da == good


def test_andi_non_finite_estimate_holds_commands():
    law = ANDILaw(engage=EngageConfig(andi_engage_time=0.0))
    s = inputs(p=-0.01)
    before = law.step(s, 0.0, 0.01)
    s.Cl_0 = float("nan")
    after = law.step(s, 0.01, 0.01)
    assert after == before and all(math.isfinite(v) for v in after)


# ---------------------------------------------------------------- INDI
def test_indi_acceleration_estimate_differentiates_a_ramp_without_bias():
    P11, P12, P21, P22, G1, G2 = lowpass_filter(50.0, 0.7, 0.01)
    x1 = x2 = 0.0
    for _ in range(300):
        x1, x2 = P11 * x1 + P12 * x2 + G1 * 1.0, P21 * x1 + P22 * x2 + G2 * 1.0
    assert x1 == pytest.approx(1.0, abs=1e-9) and x2 == pytest.approx(0.0, abs=1e-9)
    law = INDILaw()
    s = inputs()
    for k in range(300):                            # roll rate ramping at 0.2 rad/s2
        s.p = 0.2 * k * 0.01
        law.step(s, k * 0.01, 0.01)
    assert law.wdot0[0] == pytest.approx(0.2, rel=1e-9)
    e = expm2([[0.0, 1.0], [-4.0, 0.0]])            # rotation: exp = [[cos 2, sin 2 / 2], ...]
    assert e[0][0] == pytest.approx(math.cos(2.0)) and e[0][1] == pytest.approx(math.sin(2.0) / 2)


@pytest.mark.parametrize("field,value", [("Cl_da", 0.185), ("Cm_de", 0.0), ("Cn_dr", float("nan")),
                                         ("Cl_dr", 2.0), ("filter_wn", 0.0), ("filter_zeta", -1.0),
                                         ("u0_delay", 6), ("u0_delay", 0.5)])
def test_indi_rejects_bad_configuration(field, value):
    with pytest.raises(ValueError, match=field):
        INDILaw(indi=INDIConfig(**{field: value}))


def test_indi_uses_measured_positions_not_its_own_commands():
    """u = u0 + b^-1 (v - wdot0): with steady rates and no error, the command equals the
    measured position, whatever the law commanded before."""
    law = INDILaw()
    s = inputs(da_m=0.1, dr_m=-0.05)
    for k in range(100):
        de, da, dr = law.step(s, k * 0.01, 0.01)
    assert da == pytest.approx(0.1, abs=1e-9) and dr == pytest.approx(-0.05, abs=1e-9)


# ---------------------------------------------------------------- closed loop: nominal doublets
@pytest.fixture(scope="module")
def doublet_flights():
    return {name: H.fly(make(), H.Setup(H.doublet_pilot(), 30.0)) for name, make in LAWS.items()}


@pytest.mark.parametrize("name", LAWS)
def test_nominal_doublets_are_tracked_without_oscillation(doublet_flights, name):
    f = doublet_flights[name]
    # 10 deg/s roll-rate doublet 5-9 s, 5 deg/s pitch-rate doublet 20-24 s (2 s halves)
    assert f.rms("e_p", 5, 15) < 1.0 * DEG
    assert f.rms("e_q", 20, 30) < 1.0 * DEG
    assert f.peak("e_p", 10.5, 15) < 0.05 * 10 * DEG      # settled: below 5 % of the amplitude
    assert f.peak("e_q", 25.5, 30) < 0.05 * 5 * DEG
    assert f.rms("e_beta", 0, 30.1) < 0.5 * DEG
    assert f.peak("p", 5, 9) > 8 * DEG                     # the doublet was flown


def test_ndi_laws_track_better_than_pi(doublet_flights):
    for name in ("ANDI", "INDI"):
        assert doublet_flights[name].rms("e_p", 5, 15) < 0.7 * doublet_flights["PI"].rms("e_p", 5, 15)


# ---------------------------------------------------------------- closed loop: aileron hardover
def _validation(law, estimate_delay: float = 0.04, detect_delay: float = 0.03) -> H.Flight:
    pilot = H.bank_pilot(H.VALIDATION_SCHEDULE, excitation=H.VALIDATION_EXCITATION)
    return H.fly(law, H.Setup(pilot, 120.0, failure_time=TF, estimate_delay=estimate_delay,
                              detect_delay=detect_delay))


@pytest.fixture(scope="module")
def hardover():
    eng = EngageConfig(andi_engage_time=5.0)
    return {"PI": _validation(PILaw()), "ANDI": _validation(ANDILaw(engage=eng)),
            "INDI": _validation(INDILaw())}


def bank_excursion(f: H.Flight) -> float:
    """Largest |phi - phi(t_f)| [rad] in the 10 s after the failure."""
    i0 = int(np.argmax(f.t >= TF - 1e-9))
    return float(np.max(np.abs(f["phi"][f.window(TF, TF + 10)] - f["phi"][i0])))


def rms_p_after(f: H.Flight) -> float:
    return f.rms("e_p", TF, TF + 60)


@pytest.mark.parametrize("name", ("ANDI", "INDI"))
def test_hardover_keeps_aircraft_controllable(hardover, name):
    f = hardover[name]
    assert bank_excursion(f) < 20 * DEG
    assert f.rms("e_beta", TF, TF + 60) < 0.5 * DEG           # 2 deg sideslip 3211 included
    assert np.min(f["phi"][f.window(75, 90)]) < -25 * DEG      # the left turn after the failure
    assert f.peak("phi", 110, 120.1) < 3 * DEG                 # back to wings level


def test_pi_loses_more_bank_than_20_deg(hardover):
    assert bank_excursion(hardover["PI"]) > 20 * DEG


@pytest.mark.parametrize("name", ("ANDI", "INDI"))
def test_hardover_roll_rate_error_at_most_half_of_pi(hardover, name):
    assert rms_p_after(hardover[name]) <= 0.5 * rms_p_after(hardover["PI"])


def test_andi_with_a_slow_identifier_stays_controllable():
    """Estimates 0.2 s after the failure (five times the project identifier's latency)."""
    f = _validation(ANDILaw(engage=EngageConfig(andi_engage_time=5.0)), estimate_delay=0.2, detect_delay=0.05)
    assert bank_excursion(f) < 20 * DEG
    assert f.rms("e_beta", TF, TF + 60) < 0.5 * DEG


def test_oracle_andi_misses_one_deg_per_s():
    """ANDI fed the exact post-failure model at the first sample in which the failure is
    observable (0.01 s after it) still exceeds 1 deg/s: two coupling steps, the 13 rad/s
    servo and the half-effective aileron let the 6.3 rad/s2 hardover roll the aircraft
    before the law can cancel it (benchmarks/hardover_bound.py: no law at all gets below
    0.92 deg/s)."""
    f = _validation(ANDILaw(engage=EngageConfig(andi_engage_time=5.0)), estimate_delay=0.01, detect_delay=0.01)
    assert rms_p_after(f) > 1.0 * DEG
    assert f.peak("e_p", TF, TF + 1) > 15 * DEG


# ---------------------------------------------------------------- FMUs
@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> dict[str, Path]:
    from ftfc.build import FMUS, KernelModules, build_fmu

    out = tmp_path_factory.mktemp("controller_fmus")
    modules = KernelModules()        # the controller kernels compiled once for the seven FMUs, as ftfc build does
    return {spec.identifier: build_fmu(spec, out, modules=modules) for spec in FMUS
            if spec.identifier.startswith("Controller")}


FMU_NAMES = ("ControllerPI", "ControllerANDI", "ControllerINDI")


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmu_validates_clean(fmus, name):
    from fmpy.validation import validate_fmu
    from ftfc.validate import validate_file

    assert validate_fmu(str(fmus[name])) == []
    assert validate_file(fmus[name]) == []


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmu_honours_the_interface(fmus, name):
    from fmpy import read_model_description

    md = read_model_description(str(fmus[name]))
    assert md.coSimulation.modelIdentifier == name
    ins = {v.name for v in md.modelVariables if v.causality == "input"}
    outs = {v.name for v in md.modelVariables if v.causality == "output"}
    params = {v.name for v in md.modelVariables if v.causality == "parameter"}
    assert ins <= set(CONTROLLER_INPUTS)
    assert set(AXIS_COMMANDS) <= outs
    assert {"p_ref", "q_ref", "beta_ref", "reset", "de_trim"} <= ins
    if name == "ControllerPI":
        assert not ins & set(ESTIMATES) and {"kp_da", "ki_da", "tau_cmd", "k_beta"} <= params
    if name == "ControllerANDI":
        assert set(MOMENT_ESTIMATES) <= ins and {"andi_engage_time", "guard_floor", "pi_kp_da"} <= params
    if name == "ControllerINDI":
        assert {"de_m", "da_m", "dr_m", "p", "q", "r"} <= ins and not ins & set(ESTIMATES)
        assert {"Cl_da", "Cm_de", "Cn_dr", "Cl_dr", "Cn_da", "filter_wn", "u0_delay"} <= params


def _scripted_inputs(k: int) -> dict[str, float]:
    t = k * 0.01
    return {"p_ref": H.doublet(t, 0.2, 0.1, 0.3), "q_ref": H.doublet(t, 0.5, 0.05, 0.3), "beta_ref": 0.01,
            "p": 0.05 * math.sin(3 * t), "q": 0.02 * math.sin(2 * t), "r": 0.01 * math.cos(t),
            "phi": 0.2 * math.sin(t), "beta": 0.005 * math.sin(5 * t), "de_m": 0.01 * math.sin(4 * t),
            "da_m": 0.02 * math.sin(3 * t), "dr_m": 0.0, "reset": 60 <= k < 80}


def _law_of(name: str, engage_time: float):
    if name == "ControllerPI":
        return PILaw()
    if name == "ControllerANDI":
        return ANDILaw(engage=EngageConfig(andi_engage_time=engage_time))
    return INDILaw()


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmu_matches_model_law(fmus, name):
    """The adapter only copies: the FMU's commands equal the model law's on one input history."""
    tr = trim(AirframeModel(), 2000.0, 90.0)
    params = {"andi_engage_time": 0.5} if name == "ControllerANDI" else {}
    slave = Slave(fmus[name], parameters=params)
    law = _law_of(name, 0.5)
    est = H.truth_estimates()
    s = inputs(theta=tr.alpha)
    try:
        base = {"de_trim": tr.de, "theta": tr.alpha, "alpha": tr.alpha, "V": 90.0, "h": 2000.0}
        base.update({k: v for k, v in est.items() if k in slave.vars and slave.vars[k].causality == "input"})
        slave.set({k: v for k, v in base.items() if k in slave.vars})
        for k in range(150):
            u = _scripted_inputs(k)
            slave.set({n: v for n, v in u.items() if n in slave.vars})
            for n, v in u.items():
                setattr(s, n, v)
            slave.step(0.01)
            expected = law.step(s, k * 0.01, 0.01)
            got = (slave.get("de_cmd"), slave.get("da_cmd"), slave.get("dr_cmd"))
            assert got == pytest.approx(expected, abs=1e-12), k
        assert max(abs(v) for v in got) > 1e-3
    finally:
        slave.close()


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmu_state_round_trip_is_bit_identical(fmus, name):
    params = {"andi_engage_time": 0.9} if name == "ControllerANDI" else {}
    slave = Slave(fmus[name], parameters=params)
    try:
        for k in range(50):
            slave.set({n: v for n, v in _scripted_inputs(k).items() if n in slave.vars})
            slave.step(0.01)
        state = slave.fmu.getFMUstate()
        t0 = slave.time

        def run() -> list[tuple[float, float, float]]:
            out = []
            for k in range(50, 150):     # crosses the reset pulse and ANDI's engagement
                slave.set({n: v for n, v in _scripted_inputs(k).items() if n in slave.vars})
                slave.step(0.01)
                out.append((slave.get("de_cmd"), slave.get("da_cmd"), slave.get("dr_cmd")))
            return out

        first = run()
        slave.fmu.setFMUstate(state)
        slave.time = t0
        second = run()
        assert first == second
        assert len(set(first)) > 50
        slave.fmu.freeFMUstate(state)
    finally:
        slave.close()


@pytest.mark.parametrize("name,parameter,value", [
    ("ControllerPI", "tau_cmd", -1.0), ("ControllerPI", "kp_da", 1.0),
    ("ControllerANDI", "guard_floor", 0.0), ("ControllerANDI", "kp_p", -2.0),
    ("ControllerANDI", "convergence_window", 0.0),
    ("ControllerINDI", "Cl_da", 0.185), ("ControllerINDI", "filter_wn", 0.0)])
def test_fmu_rejects_bad_parameter(fmus, name, parameter, value, tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmus[name]))
    unzipped = extract(str(fmus[name]), unzipdir=str(tmp_path / "u"))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=name, instanceName="bad")
    fmu.instantiate(loggingOn=True, callbacks=None)
    vr = {v.name: v.valueReference for v in md.modelVariables}[parameter]
    fmu.setupExperiment(startTime=0.0)
    fmu.setReal([vr], [value])
    with pytest.raises(Exception):  # noqa: B017 (fmpy raises a plain Exception on fmi2Error)
        fmu.enterInitializationMode()


def test_fmu_elevator_starts_at_de_trim(fmus):
    slave = Slave(fmus["ControllerPI"], parameters={})
    try:
        slave.set({"de_trim": 0.0123})               # as the master does before the first step
        assert slave.get("de_cmd") == pytest.approx(0.0123)
        slave.step(0.01)
        assert slave.get("de_cmd") == pytest.approx(0.0123)
        assert slave.get("da_cmd") == 0.0 and slave.get("dr_cmd") == 0.0
    finally:
        slave.close()


# ---------------------------------------------------------------- the user example
@pytest.fixture(scope="module")
def example_fmus(tmp_path_factory) -> dict[str, Path]:
    from pythonfmu import FmuBuilder

    out = tmp_path_factory.mktemp("example_fmus")
    return {script: Path(FmuBuilder.build_FMU(EXAMPLE / f"{script}.py", dest=out))
            for script in ("my_ftfc_controller", "broken_controller")}


def test_example_controller_builds_validates_and_instantiates_twice(example_fmus):
    from fmpy.validation import validate_fmu
    from ftfc.validate import validate_file

    path = example_fmus["my_ftfc_controller"]
    assert path.name == "MyController.fmu"
    assert validate_fmu(str(path)) == []
    assert validate_file(path) == []                # units too, added by its to_xml
    a, b = Slave(path, instance="a"), Slave(path, instance="b")
    try:
        for slave, p in ((a, 0.02), (b, -0.02)):
            slave.set({"p": p, "de_trim": 0.002})
            slave.step(0.01)
        assert a.get("da_cmd") == pytest.approx(0.02) and b.get("da_cmd") == pytest.approx(-0.02)
        assert a.get("de_cmd") == pytest.approx(0.002)
    finally:
        a.close()
        b.close()


def test_broken_example_lacks_da_cmd(example_fmus):
    from fmpy import read_model_description

    path = example_fmus["broken_controller"]
    outs = {v.name for v in read_model_description(str(path)).modelVariables if v.causality == "output"}
    assert outs == {"de_cmd", "dr_cmd"}
    from ftfc import checks  # the project's own module: an import error is a failure

    with pytest.raises(Exception, match="da_cmd"):
        checks.check_role("controller", path)


def test_pi_gain_validation():
    with pytest.raises(ValueError, match="kp_de"):
        PILaw(PIGains(kp_de=2.0))
    with pytest.raises(ValueError, match="tau_cmd"):
        PILaw(config=CommonConfig(tau_cmd=-0.1))


def test_controller_adapters_declare_parameters_through_law_parameters():
    """A law adapter that overrides declare_parameters (the old hook) is refused at once."""
    from ftfc_fmus.controller.fmu_base import ControllerSlave

    with pytest.raises(TypeError, match="law_parameters"):
        type("Old", (ControllerSlave,), {"declare_parameters": lambda self: None})


def test_one_rate_loop_gain_class_with_each_laws_defaults_and_rules():
    """ANDI and INDI share RateLoopGains: INDI's default has no integral and accepts ki = 0,
    ANDI needs every gain > 0."""
    import dataclasses

    from ftfc_fmus.controller.andi import ANDI_DEFAULT_GAINS
    from ftfc_fmus.controller.indi import INDI_DEFAULT_GAINS
    from ftfc_fmus.controller.rotational import RateLoopGains

    assert INDILaw().gains == INDI_DEFAULT_GAINS and ANDILaw().gains == ANDI_DEFAULT_GAINS
    assert INDI_DEFAULT_GAINS.ki_p == 0.0 and ANDI_DEFAULT_GAINS.ki_p > 0.0
    with pytest.raises(ValueError, match=r"ki_q = 0.0: must be > 0"):
        ANDILaw(dataclasses.replace(ANDI_DEFAULT_GAINS, ki_q=0.0))
    with pytest.raises(ValueError, match=r"ki_r = -1.0: must be >= 0"):
        INDILaw(dataclasses.replace(INDI_DEFAULT_GAINS, ki_r=-1.0))
    with pytest.raises(ValueError, match=r"kp_p = 0.0: must be > 0"):
        INDILaw(dataclasses.replace(INDI_DEFAULT_GAINS, kp_p=0.0))
    with pytest.raises(TypeError):
        RateLoopGains()                               # no law-neutral defaults
