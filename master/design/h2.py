"""``ftfc design h2``: the reliable H2 automatic-landing law of [Liao2005] for the Citation.

The chain (each step its own function): trim and linearize the airframe at the approach
condition, normal and at the six vertex faults (``vertex_faults``); augment every vertex
(eq. 21-25) and weight it (eq. 47); the standard H2 law of the normal plant; the reliable law
(Theorem 4.1) and the common-Lyapunov law (Lemma 4.1); the achieved norms of the three laws at
every vertex from scipy's Lyapunov solver (``h2_lmi.h2_norm``). ``design`` returns all of it
as one ``Design``, ``h2_file.write_design`` stores it in ``fmus/data/h2_gains.toml``, which the
controller FMU bundles and rerunning this reproduces.

The Citation's aileron travel is 0.325 rad (18.6 deg) per aileron (half of the data file's
da limits, ``surfaces.surface_limits``), smaller than [Liao2005]'s 20 deg: its aileron vertex
faults are stuck at +-0.325 rad. The stabilator faults are the elevator halves stuck at 0.
"""

from __future__ import annotations

import tomllib
import warnings
from dataclasses import asdict, dataclass, field

import cvxpy as cp
import numpy as np
from ftfc_fmus.common.aircraft import DATA_FILE, Aircraft, citation
from ftfc_fmus.common.surfaces import surface_limits

from . import h2_lmi as lmi
from .h2_plant import STATE_NAMES, Linearization, StuckSurface, design_model, linearize, trim_point


@dataclass(frozen=True)
class H2Settings:
    """Everything the design depends on besides the data file (stored with the gains)."""

    altitude: float = 600.0
    """Trim altitude [m]: [Liao2005]'s wings-level segment before the glide path."""
    mu: float = 10.0
    """Bandwidth [rad/s] of the altitude-error rate filter mu / (s + mu) (eq. 21): ten times
    the fastest closed-loop path dynamics wanted and below the actuators' 13 rad/s."""
    c11: tuple[float, ...] = (0.5, 2.0, 0.5, 2.0, 4.0)
    """C_11 of eq. 47 (the paper's weights on the five augmented states)."""
    d1_weight: float = 6.0
    """D_1 = d1_weight [0; I] (eq. 47 has 1): the weight on the surfaces, which [Liao2005] says
    is adjusted to the surfaces' travel and rate. With 1 the reliable law's fastest closed-loop
    pole sits at -80 rad/s, beyond the Citation's 13 rad/s servos and the coupling delay, and it
    diverges on the nonlinear airframe on a 3 deg glide path capture. With 3 the linear closed
    loop is stable, but with the 13 rad/s servos and the master's delayed (Jacobi) coupling (a
    command acts two 0.01 s steps after its measurements) a 12 rad/s pitch mode grows at
    +0.48 1/s (normal vertex; the aileron vertices +0.1 to +0.24): the landing through the
    master oscillates into the elevators' travel. With 6 every vertex is stable with that delay."""
    d1_surface_factors: tuple[float, ...] = (1.5, 1.5, 1.0, 1.0, 1.0)
    """Per surface (``SPLIT_SURFACES``' order) the factor on ``d1_weight``: D_1 = d1_weight [0;
    diag(factors)]. The elevator halves weigh 1.5 x (9): with 1 the reliable law asks them for
    0.67 rad at eq. 16's reversal (a 21 m/s vertical-wind step; travel 0.35 rad), and through the
    master the elevators then go from stop to stop and the aircraft stalls; with 1.5 it asks 0.52
    rad and lands through the microburst (``vertical_gust_peaks``; docs/controllers.md, "The
    microburst"). With 2 the common-Lyapunov LMI ends "optimal_inaccurate"."""
    fault_bound_factor: float = 1.1
    """nu_i = this x the common-Lyapunov law's largest achieved fault norm: bounds shown to be
    reachable by one gain ([Liao2005]'s 12.9 is its common law's largest achieved norm)."""
    k_u: float = 0.13
    """Eq. 49's airspeed hold, per unit mass: thrust / m = -k_u (u - u_trim) [1/s] ..."""
    k_w: float = 0.03
    """... - k_w (w - w_trim) [1/s] ..."""
    k_iV: float = 0.014
    """... + k_iV int(V_r - V) [1/s2]. Eq. 49's ratios (0.0157 : 0.0036 : 0.0017) with k_u
    putting the airspeed mode at about -0.13 rad/s; the proportional part is closed in the
    design plant (without it the airspeed mode of the H2 loops sits at -0.001 rad/s and the
    LMIs are too ill-conditioned for an accurate optimum)."""
    relative_step: float = 1e-5
    """Central-difference step relative to each variable's scale (``h2_plant.linearize``)."""
    margin: float = 1e-5
    """Strictness margin of every LMI (above the solver tolerance)."""
    tolerance: float = 1e-6
    """The solver's gap and feasibility tolerance."""
    solver: str = "CLARABEL"
    """The cvxpy solver (CLARABEL; SCS the fallback when it fails)."""
    airspeed_vertices: tuple[float, ...] = ()
    """Airspeeds [m/s] at which the normal aircraft, in a steady updraft of ``updraft``, is a
    further vertex of the reliable law's LMIs (not of Table 1's fault polytope); none in the
    shipped design. The microburst's updraft can only be flown on the path by letting the
    airspeed rise from 65 to about 81 m/s, where the loop with x_p's v as designed is unstable
    (the law scales v by the airspeed instead). With a vertex at 80 m/s Clarabel ends "almost
    solved" (still air) or fails (in the updraft) (docs/controllers.md, "The microburst")."""
    updraft: float = 12.0
    """The steady updraft [m/s] of the airspeed vertices and of the growth-rate table's second
    row set (about eq. 16's 12.19 m/s)."""
    airspeed_bound_factor: float = 1.5
    """nu of an airspeed vertex = this x the optimal (Riccati) H2 norm of that vertex alone: a
    loose bound (the vertex is there for stability over the airspeed range, not its norm)."""
    robustness_airspeeds: tuple[float, ...] = (60.0, 65.0, 70.0, 75.0, 80.0, 82.0, 85.0)
    """Airspeeds [m/s] of the delayed-loop growth-rate check (``airspeed_growth_rates``)."""
    interior_points: int = 200
    """Random interior points of the polytope checked for stability."""
    seed: int = 28
    """Seed of the interior points."""


@dataclass(frozen=True)
class LawResult:
    """One law: gains K (5 x 15, u = K x_a), designed bounds per vertex (None where the law
    gives none), achieved norms per vertex (inf: unstable), solver report (None: Riccati)."""

    K: np.ndarray
    designed: tuple[float | None, ...]
    achieved: tuple[float, ...]
    solver: lmi.SolverReport | None


@dataclass
class Design:
    """The whole design: settings, approach airspeed, vertices, weights and the three laws."""

    settings: H2Settings
    airspeed: float
    faults: tuple[StuckSurface | None, ...]
    vertices: tuple[Linearization, ...]
    C1: np.ndarray
    D1: np.ndarray
    fault_bounds: tuple[float, ...]
    """nu_i of every vertex after the normal one: the six faults, then the airspeed vertices."""
    airspeeds: tuple[float, ...] = ()
    """The airspeed [m/s] of each vertex (the faults at ``airspeed``)."""
    laws: dict[str, LawResult] = field(default_factory=dict)
    interior_max_real: dict[str, float] = field(default_factory=dict)
    """Per law, the largest real part of the closed-loop eigenvalues over the interior points."""


def approach_airspeed(key: str = "V_glide") -> float:
    """The glide-path airspeed [m/s] of the data file's ``[approach]`` table."""
    with open(DATA_FILE, "rb") as f:
        table = tomllib.load(f).get("approach", {})
    if key not in table:
        raise ValueError(f"{DATA_FILE.name}: [approach] has no {key}")
    return float(table[key])


def vertex_faults(ac: Aircraft) -> tuple[StuckSurface | None, ...]:
    """None (normal) and [Liao2005]'s six vertex faults in its order: left aileron stuck
    trailing edge down, up; right aileron down, up (at the Citation's travel, module
    docstring); left, right elevator half stuck at 0. Our da_left > 0 is trailing edge up."""
    travel = surface_limits(ac.limits)["da_right"][1]
    return (None, StuckSurface("da_left", -travel), StuckSurface("da_left", travel),
            StuckSurface("da_right", travel), StuckSurface("da_right", -travel),
            StuckSurface("de_left", 0.0), StuckSurface("de_right", 0.0))


def linear_vertices(settings: H2Settings, airspeed: float, faults: tuple[StuckSurface | None, ...],
                    wind_down: float = 0.0) -> tuple[Linearization, ...]:
    """The plant linearized at each vertex's own trim (in a steady vertical wind ``wind_down``
    [m/s, down positive], ``h2_plant.linearize``)."""
    model = design_model(citation())
    return tuple(linearize(model, trim_point(model, settings.altitude, airspeed, f), f, settings.relative_step,
                           wind_down) for f in faults)


def _solve_scaled(law, plants, C1, D1, T, settings: H2Settings, *args):
    """Run one LMI law in the coordinates x_s = T^-1 x_a with the settings' solver, falling
    back to SCS when it fails; K in the original coordinates."""
    sc = [lmi.scaled(p, T) for p in plants]
    try:
        K_s, nu, rep = law(sc, C1 @ T, D1, *args, settings.margin, settings.solver, settings.tolerance)
    except (ValueError, ArithmeticError, cp.error.SolverError) as exc:
        if settings.solver == "SCS":
            raise
        warnings.warn(f"design h2: {settings.solver} failed ({exc}); trying SCS", stacklevel=2)
        K_s, nu, rep = law(sc, C1 @ T, D1, *args, settings.margin, "SCS", settings.tolerance)
    return K_s @ np.linalg.inv(T), nu, rep


def interior_max_real(plants, K: np.ndarray, count: int, seed: int) -> float:
    """Largest real part of the eigenvalues of A(Theta) + B(Theta) K over ``count`` points drawn
    uniformly from the simplex of eq. 18 (``seed``)."""
    rng = np.random.default_rng(seed)
    worst = -np.inf
    for theta in rng.dirichlet(np.ones(len(plants)), size=count):
        A = sum(t * (p.A + p.B @ K) for t, p in zip(theta, plants))
        worst = max(worst, float(np.max(np.linalg.eigvals(A).real)))
    return worst


def with_airspeed_hold(v: Linearization, s: H2Settings, mass: float) -> np.ndarray:
    """A_p with eq. 49's proportional thrust terms closed: thrust = -m (k_u u + k_w w)."""
    A = v.A.copy()
    A[:, STATE_NAMES.index("u")] -= mass * s.k_u * v.B_thrust
    A[:, STATE_NAMES.index("w")] -= mass * s.k_w * v.B_thrust
    return A


def augmented_vertices(s: H2Settings, vertices: tuple[Linearization, ...]) -> tuple[list[lmi.Plant], np.ndarray,
                                                                                  np.ndarray]:
    """Every vertex with the airspeed hold closed and augmented (eq. 25), and C_1, D_1 (eq. 47)."""
    mass = citation().mass
    plants = [lmi.augment(with_airspeed_hold(v, s, mass), v.B, v.G, v.C, s.mu) for v in vertices]
    C1, D1 = lmi.weights(s.c11, [s.d1_weight * f for f in s.d1_surface_factors], plants[0].A.shape[0],
                         plants[0].B.shape[1])
    return plants, C1, D1


def _record(d: Design, plants, name: str, K: np.ndarray, designed, report) -> None:
    achieved = tuple(lmi.h2_norm(p, K, d.C1, d.D1) for p in plants)
    d.laws[name] = LawResult(K, tuple(designed), achieved, report)
    faults = plants[:len(d.faults)]
    d.interior_max_real[name] = interior_max_real(faults, K, d.settings.interior_points, d.settings.seed)


def airspeed_bounds(s: H2Settings, extra: list[lmi.Plant], C1: np.ndarray, D1: np.ndarray) -> tuple[float, ...]:
    """The bound nu of each airspeed vertex (``extra``, the normal aircraft at
    ``s.airspeed_vertices``): ``s.airspeed_bound_factor`` x its own optimal H2 norm."""
    return tuple(s.airspeed_bound_factor * lmi.standard_law(p, C1, D1)[1] for p in extra)


def scaled_side_velocity_gains(K: np.ndarray, design_airspeed: float, airspeed: float) -> np.ndarray:
    """K of the law with ``scaled_side_velocity`` (``ftfc_fmus.controller.h2``) on the linear
    model at ``airspeed`` [m/s]: x_p's v fed back as v design_airspeed / airspeed."""
    T = np.eye(K.shape[1])
    k = len(lmi.AUGMENTED_NAMES) + STATE_NAMES.index("v")
    T[k, k] = design_airspeed / airspeed
    return K @ T


def airspeed_growth_rates(s: H2Settings, K: np.ndarray, airspeeds: tuple[float, ...] | None = None,
                          wind_down: float = 0.0, design_airspeed: float | None = None) -> dict[float, float]:
    """Growth rate [1/s] (``h2_lmi.delayed_growth_rate``: the master's 0.01 s steps, its two-step
    coupling delay, the 13 rad/s servos) of the normal aircraft under ``K`` at each airspeed
    (default ``s.robustness_airspeeds``) in a steady vertical wind ``wind_down`` [m/s, down
    positive]; negative: stable. With ``design_airspeed`` [m/s], the law's side velocity is
    scaled by it over the airspeed (``scaled_side_velocity_gains``)."""
    bandwidth = citation().bandwidth
    rates = {}
    for V in airspeeds or s.robustness_airspeeds:
        plant = augmented_vertices(s, linear_vertices(s, V, (None,), wind_down))[0][0]
        K_V = K if design_airspeed is None else scaled_side_velocity_gains(K, design_airspeed, V)
        rates[V] = lmi.delayed_growth_rate(plant, K_V, bandwidth, 0.01, 2)
    return rates


def growth_rate_sources(s: H2Settings, K: np.ndarray, airspeed: float, wind_down: float = 0.0) -> dict[str, float]:
    """What makes the normal aircraft's loop under ``K`` grow at ``airspeed`` [m/s] (in the
    vertical wind ``wind_down``): its growth rate [1/s] on the bare continuous plant (the
    design's loop), through the servos, and sampled with the master's two-step delay too."""
    plant = augmented_vertices(s, linear_vertices(s, airspeed, (None,), wind_down))[0][0]
    bandwidth = citation().bandwidth
    return {"plant": lmi.continuous_growth_rate(plant, K),
            "servos": lmi.continuous_growth_rate(plant, K, bandwidth),
            "servos, delay": lmi.delayed_growth_rate(plant, K, bandwidth, 0.01, 2)}


def vertical_gust_peaks(s: H2Settings, K: np.ndarray, airspeed: float, gust: float, duration: float = 4.0,
                        step: float = 0.01, delay_steps: int = 2) -> tuple[float, np.ndarray]:
    """(largest |q| [rad/s], largest |deflection| of each surface [rad]) of the normal aircraft's
    linear loop under ``K`` at ``airspeed`` [m/s] after a step of ``gust`` [m/s] in the body-z
    wind W_bz (eq. 16's reversal: 10.55 m/s up to 10.54 m/s down, 21.1 m/s), sampled every
    ``step`` with the master's delay and the servos, no travel limits: what the law asks of the
    surfaces, to compare with their travel."""
    plant = augmented_vertices(s, linear_vertices(s, airspeed, (None,)))[0][0]
    n, m = plant.A.shape[0], plant.B.shape[1]
    A_s, B_s = lmi.with_servos(plant, citation().bandwidth)
    gust_input = np.vstack([plant.G[:, -1:], np.zeros((m, 1))])        # W_bz, the last wind input
    A_d, inputs_d = lmi.zero_order_hold(A_s, np.hstack([gust_input, B_s]), step)
    G_d, B_d = inputs_d[:, 0], inputs_d[:, 1:]
    x, queue = np.zeros(n + m), [np.zeros(m)] * delay_steps
    q_index = len(lmi.AUGMENTED_NAMES) + STATE_NAMES.index("q")
    q_peak, u_peak = 0.0, np.zeros(m)
    for _ in range(round(duration / step)):
        queue.append(K @ x[:n])
        x = A_d @ x + B_d @ queue.pop(0) + G_d * gust
        q_peak, u_peak = max(q_peak, abs(x[q_index])), np.maximum(u_peak, np.abs(x[n:]))
    return q_peak, u_peak


def verified(name: str, law: LawResult) -> None:
    """Raise ValueError unless every achieved norm of ``law`` (scipy's Lyapunov equation) is
    finite and below its designed bound: the solver's answer checked independently."""
    for k, (a, b) in enumerate(zip(law.achieved, law.designed)):
        if b is not None and not a < b:
            raise ValueError(f"design h2: {name} law, vertex {k}: achieved H2 norm {a:.4g} not below its bound "
                             f"{b:.4g} (solver status {law.solver.status if law.solver else 'none'!r})")


def design(settings: H2Settings | None = None, airspeed: float | None = None, reliable: bool = True) -> Design:
    """The three laws of [Liao2005] Table 1 for the Citation (module docstring); without
    ``reliable`` the standard and common laws only (the reliable law's solve is most of the
    time: about a minute on one core)."""
    s = settings or H2Settings()
    V = approach_airspeed() if airspeed is None else airspeed
    faults = vertex_faults(citation())
    vertices = linear_vertices(s, V, faults) + tuple(linear_vertices(s, Va, (None,), -s.updraft)[0]
                                                      for Va in s.airspeed_vertices)
    every, C1, D1 = augmented_vertices(s, vertices)
    plants, extra = every[:len(faults)], every[len(faults):]
    K_std, nu_std = lmi.standard_law(plants[0], C1, D1)
    T = lmi.scaling(plants[0], K_std)
    K_com, nu_com, rep_com = _solve_scaled(lmi.common_law, plants, C1, D1, T, s)
    worst_common = max(lmi.h2_norm(p, K_com, C1, D1) for p in plants[1:])
    bounds = (tuple(s.fault_bound_factor * worst_common for _ in faults[1:])
              + airspeed_bounds(s, extra, C1, D1))
    d = Design(s, V, faults, vertices, C1, D1, bounds, (V,) * len(faults) + tuple(s.airspeed_vertices))
    if reliable:
        K_rel, nu0, rep_rel = _solve_scaled(lmi.reliable_law, every, C1, D1, T, s, bounds)
        _record(d, every, "reliable", K_rel, (nu0, *bounds), rep_rel)
        verified("reliable", d.laws["reliable"])
    _record(d, every, "standard", K_std, (nu_std,) + (None,) * len(bounds), None)
    _record(d, every, "common", K_com, (nu_com,) * len(plants) + (None,) * len(extra), rep_com)
    verified("common", d.laws["common"])
    return d


def settings_record(s: H2Settings) -> dict:
    """The settings as a plain table (for the data file)."""
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(s).items()}
