"""The reliable H2 landing law's design ([Liao2005]; ``ftfc design h2``): the linearization,
the shipped gains checked independently of the LMI solver (scipy's Lyapunov equation), and the
design rerun reproducing the shipped file."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from ftfc_fmus.common.aircraft import citation
from ftfc_fmus.common.surfaces import SPLIT_SURFACES, surface_limits
from ftfc_fmus.controller.h2 import GAINS_FILE

pytest.importorskip("cvxpy")

from ftfc.design import h2  # noqa: E402
from ftfc.design import h2_lmi as lmi
from ftfc.design.h2_plant import STATE_NAMES, design_model, linearize, trim_point  # noqa: E402


@pytest.fixture(scope="module")
def shipped() -> dict:
    with open(GAINS_FILE, "rb") as f:
        return tomllib.load(f)


def _plants(data: dict, faults_only: bool = False) -> tuple[list[lmi.Plant], np.ndarray, np.ndarray]:
    """The augmented vertices rebuilt from the file's linear models (airspeed hold closed): all
    of them, or only the fault polytope's (the vertices at the design airspeed)."""
    st = data["settings"]
    mass = citation().mass
    plants = []
    for v in data["vertex"]:
        if faults_only and v["airspeed"] != st["airspeed"]:
            continue
        A = np.array(v["A"])
        Bt = np.array(v["B_thrust"])
        A[:, STATE_NAMES.index("u")] -= mass * st["k_u"] * Bt
        A[:, STATE_NAMES.index("w")] -= mass * st["k_w"] * Bt
        plants.append(lmi.augment(A, np.array(v["B"]), np.array(v["G"]), np.array(v["C"]), st["mu"]))
    return plants, np.array(data["weights"]["C1"]), np.array(data["weights"]["D1"])


def test_vertex_faults_use_the_citation_aileron_travel():
    faults = h2.vertex_faults(citation())
    assert faults[0] is None and len(faults) == 7
    assert [f.surface for f in faults[1:]] == ["da_left", "da_left", "da_right", "da_right", "de_left", "de_right"]
    assert all(abs(abs(f.angle) - 0.325) < 1e-12 for f in faults[1:5])      # 18.6 deg < 20 deg
    assert all(f.angle == 0.0 for f in faults[5:])


def test_linearization_is_converged_in_its_step_and_holds_the_stuck_surface():
    model = design_model(citation())
    fault = h2.vertex_faults(citation())[1]
    tp = trim_point(model, 600.0, 65.0, fault)
    assert tp.surfaces[SPLIT_SURFACES.index("da_left")] == fault.angle
    lin = linearize(model, tp, fault, 1e-5)
    coarse = linearize(model, tp, fault, 1e-3)
    assert lin.step_error < 1e-6
    assert np.allclose(lin.A, coarse.A, rtol=1e-3, atol=1e-6)       # a 100x step changes little: smooth
    assert np.all(lin.B[:, SPLIT_SURFACES.index("da_left")] == 0.0)
    # kinematics: theta' = q, P_E' = V psi at the trim (psi = 0, level)
    assert lin.A[STATE_NAMES.index("theta"), STATE_NAMES.index("q")] == pytest.approx(1.0, abs=1e-6)
    assert lin.A[STATE_NAMES.index("P_E"), STATE_NAMES.index("psi")] == pytest.approx(65.0, rel=1e-3)


def test_h2_norm_agrees_with_the_riccati_optimum(shipped):
    plants, C1, D1 = _plants(shipped)
    K, nu = lmi.standard_law(plants[0], C1, D1)
    assert lmi.h2_norm(plants[0], K, C1, D1) == pytest.approx(nu, rel=1e-6)
    assert np.allclose(K, np.array(shipped["laws"]["standard"]["K"]), rtol=1e-6, atol=1e-9)


def test_reliable_law_stabilizes_every_vertex_and_interior_point_within_its_bounds(shipped):
    plants, C1, D1 = _plants(shipped)
    law = shipped["laws"]["reliable"]
    K = np.array(law["K"])
    achieved = [lmi.h2_norm(p, K, C1, D1) for p in plants]
    assert all(math.isfinite(a) for a in achieved)
    assert all(a < b for a, b in zip(achieved, law["designed"])), (achieved, law["designed"])
    faults, _, _ = _plants(shipped, faults_only=True)
    assert len(faults) == 7 and len(plants) == 7 + len(shipped["settings"]["airspeed_vertices"])
    rng = np.random.default_rng(2005)
    for theta in rng.dirichlet(np.ones(len(faults)), size=200):
        A = sum(t * (p.A + p.B @ K) for t, p in zip(theta, faults))
        assert np.max(np.linalg.eigvals(A).real) < 0.0
    nu_std = lmi.h2_norm(plants[0], np.array(shipped["laws"]["standard"]["K"]), C1, D1)
    assert achieved[0] <= 1.1 * nu_std      # the price of reliability in the normal case: < 10 %


def test_reliable_law_is_stable_at_every_vertex_with_the_servos_and_the_masters_delay(shipped):
    """The loop as the master flies it: 0.01 s steps, a command acting two steps after its
    measurements (delayed coupling), the 13 rad/s servos. With D_1 = 3 [0; I] the normal vertex
    grew at +0.48 1/s (a 12 rad/s pitch mode); the shipped design must not."""
    plants, _, _ = _plants(shipped)
    K = np.array(shipped["laws"]["reliable"]["K"])
    bandwidth = citation().bandwidth
    rates = [lmi.delayed_growth_rate(p, K, bandwidth, 0.01, 2) for p in plants]
    assert max(rates) < 0.0, rates
    # the check can fail: without feedback the normal plant (spiral mode, integrators) is not stable
    assert lmi.delayed_growth_rate(plants[0], np.zeros_like(K), bandwidth, 0.01, 2) > 0.0


def test_standard_law_is_unstable_or_worse_at_some_fault(shipped):
    plants, C1, D1 = _plants(shipped)
    K_std = np.array(shipped["laws"]["standard"]["K"])
    K_rel = np.array(shipped["laws"]["reliable"]["K"])
    worse = [lmi.h2_norm(p, K_std, C1, D1) > lmi.h2_norm(p, K_rel, C1, D1) for p in plants[1:]]
    assert any(worse)


def test_common_law_achieves_its_bound_and_is_conservative(shipped):
    plants, C1, D1 = _plants(shipped, faults_only=True)
    law = shipped["laws"]["common"]
    achieved = [lmi.h2_norm(p, np.array(law["K"]), C1, D1) for p in plants]
    assert max(achieved) < law["designed"][0]


def _assert_reproduces(d, shipped, names) -> None:
    tol = d.settings.tolerance ** 0.5          # gains: to the square root of the solver's gap tolerance
    for name in names:
        K_file = np.array(shipped["laws"][name]["K"])
        assert np.allclose(d.laws[name].K, K_file, rtol=tol, atol=tol * np.abs(K_file).max()), name
        assert np.allclose(d.laws[name].achieved, shipped["laws"][name]["achieved"], rtol=tol), name


@pytest.fixture(scope="module")
def rerun():
    """The whole design run again from the data file (the three laws: 1-2 min, the reliable
    law's solve most of it)."""
    return h2.design()


def test_rerunning_the_design_reproduces_the_vertices(rerun, shipped):
    d = rerun
    for v, row in zip(d.vertices, shipped["vertex"]):
        assert np.allclose(v.A, np.array(row["A"]), rtol=1e-9, atol=1e-12)
        assert np.allclose(v.B, np.array(row["B"]), rtol=1e-9, atol=1e-12)
        assert v.trim.alpha == pytest.approx(row["alpha"], abs=1e-12)
    assert np.allclose(d.fault_bounds, shipped["weights"]["fault_bounds"], rtol=d.settings.tolerance ** 0.5)


def test_rerunning_the_design_reproduces_the_three_laws(rerun, shipped):
    _assert_reproduces(rerun, shipped, ("reliable", "standard", "common"))


def test_the_reliable_law_is_stable_only_near_its_design_airspeed(shipped):
    """The cause of the reliable law's departure in the microburst (docs/controllers.md, "The
    microburst"): held on the path in the updraft at the thrust floor the airspeed rises to
    77 m/s, and the normal aircraft linearized there is not stabilized by K_reliable (the
    sampled, delayed loop as the master flies it: measured -0.050 1/s at 65 m/s, +0.004 at 70,
    +0.585 at 75, a lateral mode in v, P_E, int e_lat, r, psi at 1.8 rad/s), while the standard
    law holds to 75 m/s (-0.071) in still air."""
    reliable, standard = (np.array(shipped["laws"][n]["K"]) for n in ("reliable", "standard"))
    s = h2.H2Settings()
    rates = h2.airspeed_growth_rates(s, reliable, (65.0, 75.0))
    assert rates[65.0] < -0.04
    assert rates[75.0] > 0.4
    assert h2.airspeed_growth_rates(s, standard, (75.0,))[75.0] < -0.05


def test_a_steady_updraft_destabilizes_the_lateral_mode(shipped):
    """In a steady vertical wind the attitude turns the wind into the body axes (a bank phi
    gives a sideslip of about W phi / V), which the still-air design model lacks: in eq. 16's
    12 m/s updraft the reliable law's loop grows at +0.75 1/s at 70 m/s (+0.004 in still air),
    and the standard law's already at 65 m/s (+1.57 1/s), which is why it departs in Fig. 7
    (the microburst with lateral turbulence) and survives the symmetric microburst (nothing
    excites the mode). Still air gives the still-air linearization to the last bit."""
    reliable, standard = (np.array(shipped["laws"][n]["K"]) for n in ("reliable", "standard"))
    s = h2.H2Settings()
    assert h2.airspeed_growth_rates(s, reliable, (65.0,), -12.0)[65.0] < -0.04
    assert h2.airspeed_growth_rates(s, reliable, (70.0,), -12.0)[70.0] > 0.5
    assert h2.airspeed_growth_rates(s, standard, (65.0,), -12.0)[65.0] > 1.0
    model = design_model(citation())
    tp = trim_point(model, 600.0, 65.0)
    still, zero_wind = linearize(model, tp, None, 1e-5), linearize(model, tp, None, 1e-5, 0.0)
    assert np.array_equal(still.A, zero_wind.A)
    updraft = linearize(model, tp, None, 1e-5, -12.0)
    # P_E' = ... - w_ground phi: the ground-relative w includes the updraft's -12 m/s
    k, j = STATE_NAMES.index("P_E"), STATE_NAMES.index("phi")
    assert updraft.A[k, j] - still.A[k, j] == pytest.approx(12.0, rel=0.01)


def test_the_air_relative_side_velocity_removes_the_updrafts_effect(shipped):
    """The updraft's coupling enters through x_p's v, the body velocity over the ground: fed back
    as the air-relative v (v - W cos(theta) phi on the linear model: the same gains on
    transformed coordinates) the loop in the 12 m/s updraft grows as in still air
    (docs/controllers.md, "The microburst"), while on the ground-relative v it does not."""
    K = np.array(shipped["laws"]["reliable"]["K"])
    s = h2.H2Settings()
    na = len(lmi.AUGMENTED_NAMES)
    iv, iphi = na + STATE_NAMES.index("v"), na + STATE_NAMES.index("phi")
    bandwidth = citation().bandwidth
    for V in (65.0, 75.0):
        still = h2.airspeed_growth_rates(s, K, (V,))[V]
        vertex = h2.linear_vertices(s, V, (None,), -12.0)[0]
        plant = h2.augmented_vertices(s, (vertex,))[0][0]
        T = np.eye(K.shape[1])
        T[iv, iphi] = 12.0 * math.cos(vertex.trim.state[7])
        assert lmi.delayed_growth_rate(plant, K @ T, bandwidth, 0.01, 2) == pytest.approx(still, abs=2e-3)
        if V == 75.0:       # measured +1.272 against +0.585 in still air
            assert lmi.delayed_growth_rate(plant, K, bandwidth, 0.01, 2) > still + 0.5


def test_the_plant_not_the_delay_or_the_servos_destabilizes_it_away_from_65_m_s(shipped):
    """Where the reliable law's loop grows, it grows on the bare continuous plant the design uses
    already (measured: 75 m/s +0.581 1/s bare, +0.564 with the servos, +0.560 sampled with the
    master's delay; 80 m/s +1.098, +1.043, +1.026; 70 m/s in the 12 m/s updraft +0.676, +0.704,
    +0.713; the side velocity as designed, not scaled): the servos and the delay change it by
    less than 0.1 1/s."""
    K = np.array(shipped["laws"]["reliable"]["K"])
    s = h2.H2Settings()
    for V, wind_down in ((75.0, 0.0), (80.0, 0.0), (70.0, -12.0)):
        rates = h2.growth_rate_sources(s, K, V, wind_down)
        assert rates["plant"] > 0.5
        assert abs(rates["servos"] - rates["plant"]) < 0.1
        assert abs(rates["servos, delay"] - rates["plant"]) < 0.1


def test_the_side_velocity_equation_is_what_changes_with_the_airspeed_and_the_updraft(shipped):
    """Of the 65 m/s plant's rows, only v's (v' = ... + w p - u r + g cos(theta) sin(phi): its
    kinematic coefficients are the trim's u and the ground-relative w, which holds the updraft)
    decides: the 80 m/s plant with the 65 m/s v row is stable under K_reliable (measured
    -0.072 1/s), the 65 m/s plant with the 80 m/s v row is not (+0.936), and the same for 70 m/s
    in the 12 m/s updraft (-0.049, +0.739)."""
    K = np.array(shipped["laws"]["reliable"]["K"])
    s = h2.H2Settings()
    at_65 = h2.augmented_vertices(s, h2.linear_vertices(s, 65.0, (None,)))[0][0]
    k = len(lmi.AUGMENTED_NAMES) + STATE_NAMES.index("v")
    for V, wind_down in ((80.0, 0.0), (70.0, -12.0)):
        other = h2.augmented_vertices(s, h2.linear_vertices(s, V, (None,), wind_down))[0][0]
        A = other.A.copy()
        A[k] = at_65.A[k]
        assert lmi.continuous_growth_rate(lmi.Plant(A, other.B, other.G), K) < -0.04
        A = at_65.A.copy()
        A[k] = other.A[k]
        assert lmi.continuous_growth_rate(lmi.Plant(A, at_65.B, at_65.G), K) > 0.5


def test_the_scaled_side_velocity_keeps_the_loop_stable_past_the_microbursts_airspeed(shipped):
    """Fed back as v V_design / V (the law's ``scaled_side_velocity``), the v equation's -u r
    keeps its design coefficient: the shipped gains' sampled, delayed loop is stable from 60 to
    82 m/s in still air (measured at most -0.040 1/s; +0.177 at 85) and to 80 m/s in the 12 m/s
    updraft (-0.001; +0.017 at 82), against +0.560 (75 m/s) and +1.246 (75 m/s, updraft)
    unscaled. The microburst's flights reach 81 m/s."""
    K = np.array(shipped["laws"]["reliable"]["K"])
    s = h2.H2Settings()
    V0 = shipped["settings"]["airspeed"]
    still = h2.airspeed_growth_rates(s, K, (60.0, 65.0, 75.0, 82.0), design_airspeed=V0)
    assert max(still.values()) < -0.03
    updraft = h2.airspeed_growth_rates(s, K, (65.0, 75.0, 80.0), -12.0, design_airspeed=V0)
    assert max(updraft.values()) < 0.0
    assert h2.airspeed_growth_rates(s, K, (75.0,))[75.0] > 0.5
    assert h2.airspeed_growth_rates(s, K, (65.0,), design_airspeed=V0)[65.0] == h2.airspeed_growth_rates(
        s, K, (65.0,))[65.0]


def test_the_elevator_weight_keeps_the_reversals_demand_near_the_elevators_travel(shipped):
    """Eq. 16's reversal at 300 ft (10.55 m/s up to 10.54 m/s down, a 21.1 m/s step) on the
    linear loop without travel limits: with D_1's elevator halves at 1.5 x the reliable law asks
    them for 0.515 rad at 65 m/s and 0.523 at 80 m/s (measured; the first design, all surfaces
    alike, 0.669 and 0.682, and it stalled after the reversal; travel -0.35 to +0.26 rad) with a
    pitch rate below 1.1 rad/s; the standard law, leaning on the ailerons as flaps, stays within
    the travel (0.196, 0.189 rad)."""
    s = h2.H2Settings()
    travel = max(abs(v) for v in surface_limits(citation().limits)["de_left"])
    for V in (65.0, 80.0):
        q, peaks = h2.vertical_gust_peaks(s, np.array(shipped["laws"]["reliable"]["K"]), V, 21.1)
        assert max(peaks[:2]) < 0.55
        assert q < 1.1
        _, peaks = h2.vertical_gust_peaks(s, np.array(shipped["laws"]["standard"]["K"]), V, 21.1)
        assert max(peaks[:2]) < travel
