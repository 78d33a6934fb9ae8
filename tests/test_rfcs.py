"""ControllerRFCS ([OchiKanai1991]): the output model against the airframe, the distributor's
M_r and eq. 4, the identification, the trimmed start and the freeze switch."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ftfc.run import run_scenario
from ftfc_fmus.airframe.model import AirframeModel
from ftfc_fmus.airframe.trim import default_trim
from ftfc_fmus.common.aircraft import citation
from ftfc_fmus.common.surfaces import asymmetry, axis_deflections, surface_limits
from ftfc_fmus.controller.common import ControllerInputs
from ftfc_fmus.controller.rfcs import RFCSConfig, RFCSLaw, solve_guarded
from ftfc_fmus.controller.rfcs_distributor import Distributor, compensated_commands
from ftfc_fmus.controller.rfcs_identification import ChannelRLS, StateVariableFilter
from ftfc_fmus.controller.rfcs_model import OutputModel, initial_parameters, rates


def _distributor(p_ed: float | None = None) -> Distributor:
    c = RFCSConfig()
    return Distributor.of(c.p_e, c.p_ed if p_ed is None else p_ed, c.p_s, c.p_a, c.p_r,
                          surface_limits(citation().limits))


def _state(V=85.0, alpha=0.07, beta=0.03, p=0.1, q=-0.05, r=0.04, phi=0.3, theta=0.1, h=1800.0):
    """An airframe state (u, v, w, p, q, r, phi, theta, psi, x, y, z_d) and its air data."""
    u, v, w = V * math.cos(alpha) * math.cos(beta), V * math.sin(beta), V * math.sin(alpha) * math.cos(beta)
    return [u, v, w, p, q, r, phi, theta, 0.0, 0.0, 0.0, -h], (V, alpha, beta, p, q, r, phi, theta, h)


def test_the_output_model_with_its_initial_parameters_is_the_airframe():
    """alpha', q', r', p' of eq. 6 with the data file's parameters equal the airframe's own
    derivatives at a state off trim with every generic input deflected (the aileron-drag yaw
    term, quadratic in the surfaces, is the only piece left out: it is switched off here)."""
    ac = citation()
    dist = _distributor()
    thrust = 2500.0
    x, air = _state()
    u_g = np.array([0.05, 0.1, -0.2, 0.15])
    surfaces = dist.P @ u_g
    cross = {name: e.value for name, e in ac.estimates.items() if e.enabled and name != "Cn_da2"}
    truth = AirframeModel(ac, cross=cross)   # the airframe FMU's default effects
    de, da, dr = axis_deflections(*surfaces)
    d_ed, d_as, _ = asymmetry(*surfaces[:4])
    dx = truth.derivatives(x, de, da, dr, thrust, asym=(d_ed, d_as, 0.0))
    V, alpha, beta = air[:3]
    u, v, w = x[:3]
    alpha_dot = (u * dx[2] - w * dx[0]) / (u * u + w * w)
    k, s, xi = OutputModel(ac, thrust).terms(*air)
    A, B = rates(k, s, xi, initial_parameters(ac, dist.axis_of_generic))
    model = A + B @ u_g
    assert model == pytest.approx([alpha_dot, dx[4], dx[5], dx[3]], rel=1e-9, abs=1e-12)


def test_m_r_exceeds_one_only_when_a_surface_would_leave_its_travel_and_eq_4_holds():
    """M_r = 1 leaves commands inside the travel alone; beyond it the generic inputs are
    divided by M_r and the surfaces P U_G' stay inside the travel, on a limit (eq. 4-5, 25).
    With the differential elevator in the roll input, e, s and a share surfaces."""
    dist = _distributor(p_ed=-0.05)
    assert list(dist.shared) == [True, True, True, False]
    inside = np.array([0.3, 0.2, -0.3, 0.5])
    out, m_r = dist.modify(inside)
    assert m_r == 1.0 and np.array_equal(out, inside)
    beyond = np.array([0.9, 0.6, -0.7, 1.8])
    out, m_r = dist.modify(beyond)
    u = dist.P @ out
    assert m_r > 1.0
    assert np.all(u <= dist.upper + 1e-12) and np.all(u >= dist.lower - 1e-12)
    shared = dist.P @ np.where(dist.shared, out, 0.0)
    assert np.max(dist.ratio(shared)[:4]) == pytest.approx(1.0)
    assert out[:3] == pytest.approx(beyond[:3] / m_r)
    assert out[3] == pytest.approx(dist.upper[4] / dist.P[4, 3])   # the rudder alone: clipped


def test_without_the_differential_elevator_the_elevator_is_clipped_alone():
    """The default P (p_ed = 0): M_r scales the aileron inputs s and a only; the elevator
    input is clipped at its own travel and keeps its authority."""
    dist = _distributor()
    assert list(dist.shared) == [False, True, True, False]
    out, m_r = dist.modify(np.array([0.5, 0.9, 0.7, 0.0]))
    assert m_r == pytest.approx((0.9 + 0.7) * dist.P[3, 1] / dist.upper[3])
    assert out[0] == 0.5 and out[1:3] == pytest.approx(np.array([0.9, 0.7]) / m_r)


def test_eq_23_with_equal_time_constants_passes_the_command_and_otherwise_speeds_the_servo():
    u_cd, u = np.array([0.1, -0.2]), np.array([0.0, 0.05])
    assert np.array_equal(compensated_commands(u_cd, u, np.array([0.05, 0.05]), 0.05), u_cd)
    fast = compensated_commands(u_cd, u, np.array([0.025, 0.05]), 0.05)
    assert fast[0] == pytest.approx(0.05) and fast[1] == pytest.approx(-0.2)


def test_the_state_variable_filter_is_one_over_s_plus_lambda():
    f = StateVariableFilter(30.0)
    f.start(np.array([1.0]))
    assert f.x == pytest.approx([1.0 / 30.0])
    for _ in range(100):
        f.step(np.array([2.0]), 0.01)
    assert f.x == pytest.approx([2.0 / 30.0], rel=1e-9)


def test_rls_finds_the_parameters_of_a_linear_model():
    rng = np.random.default_rng(3)
    truth = np.array([[1.0, -2.0, 0.5], [0.3, 0.0, 4.0]])
    rls = ChannelRLS(np.zeros((2, 3)), np.array([1e4, 1e4]), 1.0)
    for _ in range(200):
        phi = rng.normal(size=(2, 3))
        rls.update(phi, np.einsum("ij,ij->i", phi, truth))
    assert rls.eta == pytest.approx(truth, abs=1e-4)   # the prior at P0 = 1e4 biases by ~1/(P0 N)


def test_an_unexcited_direction_at_its_bound_does_not_stop_the_excited_ones():
    """Only the first regressor is excited; the second's covariance winds up to its bound
    under forgetting. Bounding it must leave the first direction's covariance alone, so a
    later change of the first parameter is still tracked (a uniform scaling of the whole
    matrix had shrunk it to 5e-4 and the estimate moved by 0.025 in 50 updates)."""
    rls = ChannelRLS(np.zeros((1, 2)), np.array([[1.0, 1.0]]), 0.99)
    phi = np.array([[1.0, 0.0]])
    for _ in range(2000):
        rls.update(phi, np.array([0.0]))
    assert rls.P[0, 1, 1] == pytest.approx(1.0) and rls.P[0, 0, 0] > 5e-3
    for _ in range(50):
        rls.update(phi, np.array([1.0]))
    assert rls.eta[0, 0] > 0.3


def test_a_failure_flag_returns_the_covariance_to_its_start():
    """The rising edge of a surface's failure flag resets every channel's covariance (what
    it had learnt of the healthy aircraft is stale); a flag that stays on does not again."""
    s = _trim_inputs()
    law = RFCSLaw()
    for k in range(100):
        law.step(s, 0.01 * k, 0.01)
    start = np.array([np.diag(p) for p in law.identifier.rls.p_max])
    assert not np.allclose(law.identifier.rls.P, start)
    s.de_left_failed = True
    law.step(s, 1.0, 0.01)
    # the reset comes before this step's filtering; no update on this step (every 5th)
    assert np.array_equal(law.identifier.rls.P, start)
    for k in range(101, 200):
        law.step(s, 0.01 * k, 0.01)
    assert not np.allclose(law.identifier.rls.P, start)


def test_a_near_singular_effectiveness_gets_no_huge_command():
    """An axis left without effector (a zero column and row) gets no command; the others
    are solved exactly."""
    B = np.diag([2.0, 1.0, 1e-9, 4.0])
    u = solve_guarded(B, np.array([2.0, 1.0, 1.0, 4.0]), 1e-3)
    assert u == pytest.approx([1.0, 1.0, 0.0, 1.0])


def _trim_inputs() -> ControllerInputs:
    t = default_trim()
    s = ControllerInputs(alpha=t.alpha, theta=t.alpha, de_trim=t.de)
    for name in ("de_left_m", "de_right_m"):
        setattr(s, name, t.de)
    return s


@pytest.mark.parametrize("restructure", [True, False])
def test_trimmed_start_holds_the_trim_without_transient(restructure):
    """At the trim the law commands the trim surfaces, the errors are zero and the estimates
    do not move; frozen, they never move."""
    s = _trim_inputs()
    law = RFCSLaw(config=RFCSConfig(restructure=restructure))
    for k in range(200):
        commands = law.step(s, 0.01 * k, 0.01)
    assert commands == pytest.approx([s.de_trim, s.de_trim, 0.0, 0.0, 0.0], abs=1e-9)
    assert law.m_r == 1.0
    assert np.max(np.abs(law.epsilon)) < 1e-9
    assert law.parameter_change() < 1e-9
    assert law.identifier.updates == (40 if restructure else 0)


def test_an_elevator_input_beyond_its_travel_is_held_there_and_the_pitch_channel_left_out():
    """limit_handling: U_CG with e beyond its travel holds e on the limit, serves the
    alpha, r and p channels exactly with s, a, r (B'_G rows over their scales times the
    input steps / T equal the right-hand sides), and holds the direct lift at +-s_max when
    it would leave it, still serving r and p exactly."""
    law = RFCSLaw()
    law.step(_trim_inputs(), 0.0, 0.01)
    n = 6
    B = law.identifier.eta[:, n:]
    lo, hi = law._e_limits
    nu = [0.02, -3.0, 0.1, -0.2]
    u = law._on_limits(hi + 0.5, nu)
    assert u[0] == hi
    step = (np.array(u) - np.array(law.u_g)) / law.T
    assert B[[0, 2, 3]] @ step == pytest.approx(np.array(nu)[[0, 2, 3]], rel=1e-9, abs=1e-12)
    assert abs(u[1]) <= law.cfg.s_max
    big = law._on_limits(lo - 1.0, [-50.0, 3.0, 0.1, -0.2])
    assert big[0] == lo and abs(big[1]) == pytest.approx(law.cfg.s_max)
    step = (np.array(big) - np.array(law.u_g)) / law.T
    assert B[[2, 3]] @ step == pytest.approx([0.1, -0.2], rel=1e-9, abs=1e-12)


def _allocator():
    from ftfc_fmus.controller.rfcs_allocation import BoundedAllocator

    dist = _distributor()
    return dist, BoundedAllocator(dist.lower, dist.upper, 1e-3)


def test_the_allocator_changes_nothing_without_failure_and_redistributes_after_one():
    """No failure, commands inside the travel: exactly P U_CG. The left elevator half
    stuck (effectiveness 0): the right half alone makes the pitch effect of both (twice its share), inside
    its travel; a command beyond what the healthy surfaces can do is held at their limits."""
    dist, alloc = _allocator()
    u_p = dist.P @ np.array([0.2, 0.1, -0.2, 0.3])
    none = np.ones(5)
    assert np.array_equal(alloc.allocate(u_p, none), u_p)
    left = np.array([0.0, 1.0, 1.0, 1.0, 1.0])
    u = alloc.allocate(u_p, left)
    assert u[1] == pytest.approx(2.0 * u_p[1], rel=0.02)   # the d_ed term (weight 0.1) pulls 1 % back
    assert u[0] == u_p[0]
    big = alloc.allocate(dist.P @ np.array([0.9, 0.0, 0.0, 0.0]), left)
    assert big[1] == pytest.approx(dist.upper[1])


# ---------------------------------------------------------------- the FMU through the master
@pytest.fixture(scope="module")
def case_a(fmu_dir, root):
    """Ochi-Kanai case a (left elevator half stuck at -0.2 rad, rudder at half effectiveness,
    at 60 s) flown by ControllerRFCS to 68 s."""
    return run_scenario(root / "scenarios" / "surfaces" / "ochi-kanai-a.toml", controller="RFCS", out=None,
                        fmu_dir=fmu_dir, build=False, plots=False, stop_time=68.0).results


def test_rfcs_commands_the_five_surfaces_from_a_trimmed_start(case_a):
    """The master wires the five surface commands (surface_commands): the halves move
    apart after the failure; before it the start is trimmed (no transient in the first
    second: rates below 1e-6 rad/s) and M_r stays 1."""
    r = case_a
    t = np.asarray(r.time)
    first = t < 1.0
    for rate in ("p", "q", "r"):
        assert np.max(np.abs(np.asarray(r[f"airframe.{rate}"])[first])) < 1e-6
    before = t < 60.0
    assert np.all(np.asarray(r["controller.M_r"])[before] == 1.0)
    after = t > 61.0
    de_left, de_right = np.asarray(r["actuators.de_left"]), np.asarray(r["actuators.de_right"])
    assert np.min(de_right[after] - de_left[after]) > 0.2     # the right half works against the stuck one


def test_m_r_above_one_only_with_a_surface_on_its_limit_and_eq_4_holds(case_a):
    """Whenever M_r > 1 a surface command sits on its travel limit; and the healthy servos'
    measured positions are P U_G of the law's imaginary actuator one recorded step later
    (the delayed coupling), to 1e-9 rad: the generic inputs stay consistent with the real inputs."""
    from ftfc_fmus.common.surfaces import SPLIT_SURFACES

    r = case_a
    dist = _distributor()
    commands = np.column_stack([np.asarray(r[f"controller.{s}_cmd"]) for s in SPLIT_SURFACES])
    m_r = np.asarray(r["controller.M_r"])
    saturating = m_r > 1.0
    assert saturating.any()
    on_limit = np.isclose(commands, dist.upper, atol=1e-9) | np.isclose(commands, dist.lower, atol=1e-9)
    assert np.all(on_limit[saturating].any(axis=1))
    u_g = np.column_stack([np.asarray(r[f"controller.u_g_{g}"]) for g in "esar"])
    measured = np.column_stack([np.asarray(r[f"actuators.{s}_m"]) for s in SPLIT_SURFACES])
    delay = 1
    predicted = (dist.P @ u_g[:-delay].T).T
    healthy = [1, 2, 3]          # de_right, da_left, da_right (de_left locked, rudder at half effectiveness)
    # from the first step on (at t = 0 the outputs hold their start values)
    assert np.max(np.abs(measured[delay + 1:, healthy] - predicted[1:, healthy])) < 1e-9


@pytest.fixture(scope="module")
def case_a_whole(fmu_dir, root):
    """Case a flown to its end (130 s): the Run."""
    return _fly(fmu_dir, root, "ochi-kanai-a.toml")


def _rms(r, name: str, start: float, stop: float) -> float:
    t = np.asarray(r.time)
    x = np.asarray(r[name])[(t >= start) & (t < stop)]
    return float(np.sqrt(np.mean(x * x)))


def test_case_a_tracking_errors_settle_and_epsilon_converges(case_a_whole):
    """Case a ([OchiKanai1991] Fig. 6): the four tracking errors settle (RMS over the last
    10 s; measured alpha, theta 4e-4 rad, v 0.026 m/s, phi 3e-4 rad, where the first version
    kept alpha and theta at 0.027 and 0.024 rad) and every channel's identification error
    falls by more than ten times from the first 5 s after the failure to the last 10 s
    (measured: pitch 0.010 -> 0.0002)."""
    r = case_a_whole.results
    assert _rms(r, "controller.y_alpha", 120.0, 130.0) < 2e-3
    assert _rms(r, "controller.y_theta", 120.0, 130.0) < 2e-3
    assert _rms(r, "controller.y_v", 120.0, 130.0) < 0.1
    assert _rms(r, "controller.y_phi", 120.0, 130.0) < 2e-3
    for channel in ("alpha", "q", "r", "p"):
        name = f"controller.eps_{channel}"
        assert _rms(r, name, 120.0, 130.0) < 0.1 * _rms(r, name, 60.0, 65.0), channel


def _fly(fmu_dir, root, scenario: str, parameters: dict | None = None):
    """One of scenarios/surfaces/ flown by ControllerRFCS to its end (the Run)."""
    return run_scenario(root / "scenarios" / "surfaces" / scenario, controller="RFCS", out=None,
                        fmu_dir=fmu_dir, build=False, plots=False, parameters=parameters or {})


@pytest.fixture(scope="module")
def case_b(fmu_dir, root):
    """Case b flown to its end with the law's defaults (the fixed P, limit handling on)."""
    return _fly(fmu_dir, root, "ochi-kanai-b.toml")


@pytest.mark.parametrize("handling", [True, False])
def test_case_b_with_limit_handling_is_bounded(fmu_dir, root, case_b, handling):
    """Case b (the elevator's nose-down authority gone: no level flight above about 71 m/s):
    with limit_handling the flight stays bounded (measured: V 46-90.5 m/s after the failure,
    |phi| up to 0.60 rad, no height lost: the pilot's airspeed hold at full thrust climbs);
    the paper's law (limit_handling false) diverges (V beyond 140 m/s, |phi| past 1.5 rad)."""
    run = case_b if handling else _fly(fmu_dir, root, "ochi-kanai-b.toml", {"controller.limit_handling": False})
    r = run.results
    t = np.asarray(r.time)
    after = t >= 60.0
    V, phi, h = (np.asarray(r[f"airframe.{n}"])[after] for n in ("V", "phi", "h"))
    bounded = V.min() > 40.0 and V.max() < 95.0 and np.abs(phi).max() < 0.7 and h.min() > 1990.0
    assert bounded == handling, (V.min(), V.max(), np.abs(phi).max(), h.min())


def test_the_allocator_is_no_worse_on_the_roll_rate_than_the_fixed_p_and_better_on_a_case(
        fmu_dir, root, case_a_whole, case_b):
    """The allocator option against the fixed P on cases a and b, in the check's measure: the
    RMS roll-rate error after the failure (the master's, against the common reference model,
    60-120 s). Measured: case a 0.0080 against 0.0091 rad/s, case b 0.0129 against 0.0236."""
    allocator = {"controller.allocator": 1}
    flights = {"a": (case_a_whole, _fly(fmu_dir, root, "ochi-kanai-a.toml", allocator)),
               "b": (case_b, _fly(fmu_dir, root, "ochi-kanai-b.toml", allocator))}
    p = {case: tuple(run.summary["metrics"]["rms_p_error_after"] for run in pair) for case, pair in flights.items()}
    assert all(allocated <= fixed for fixed, allocated in p.values()), p
    assert any(allocated < 0.95 * fixed for fixed, allocated in p.values()), p
