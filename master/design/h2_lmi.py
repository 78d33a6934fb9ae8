"""The reliable H2 law's LMIs ([Liao2005] sec. III-IV): the augmented plant (eq. 21-25), the
reliable law of Theorem 4.1 (eq. 44-46, parameter-dependent Lyapunov matrices), the common-
Lyapunov law of Lemma 4.1 (eq. 34-36), the standard H2 law (Riccati, normal plant only), and the
closed loop's H2 norm computed independently of any solver (scipy's Lyapunov equation).

Every LMI is written as ``M << -margin I`` (``M >> margin I``) with ``margin`` above the solver's
tolerance, so a reported solution satisfies the strict inequality. The problem is solved in
scaled state coordinates x_a = T x_s (``scaling``): the H2 norm does not depend on the state's
coordinates, and K = K_s T^-1.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
from scipy.linalg import expm, solve_continuous_are, solve_continuous_lyapunov

AUGMENTED_NAMES = ("int_e_beta", "edot_h", "int_e_lat", "e_h", "int_e_h")
"""The five states [Liao2005] eq. 23 puts before x_p: the integral of the sideslip error
[rad s], the filtered altitude-error rate [m/s], the integral of the lateral error [m s], the
altitude error [m] and its integral [m s]."""
REFERENCE_NAMES = ("beta_r", "hdot_r", "d_lat_r")
"""The reference inputs of w_a = [r, w] (eq. 23)."""


@dataclass(frozen=True)
class Plant:
    """One vertex of the augmented polytope: x_a' = A x_a + B u + G w_a, z = C1 x_a + D1 u."""

    A: np.ndarray
    B: np.ndarray
    G: np.ndarray


@dataclass(frozen=True)
class SolverReport:
    """What the solver said: its name, status, optimal value and tolerances used."""

    solver: str
    status: str
    value: float
    tolerances: dict[str, float]


def augment(A_p: np.ndarray, B_p: np.ndarray, G_p: np.ndarray, C_p: np.ndarray, mu: float) -> Plant:
    """[Liao2005] eq. 25: the plant with the integrals of the sideslip and lateral errors, the
    altitude error, its integral and its derivative filtered by mu / (s + mu) (eq. 21-22)."""
    n, m, k = A_p.shape[0], B_p.shape[1], G_p.shape[1]
    na = len(AUGMENTED_NAMES)
    A = np.zeros((na + n, na + n))
    A[0, na:] = -C_p[0]
    A[1, 1] = -mu
    A[1, na:] = -mu * C_p[1]
    A[2, na:] = -C_p[2]
    A[3, 1] = 1.0
    A[4, 3] = 1.0
    A[na:, na:] = A_p
    B = np.zeros((na + n, m))
    B[na:] = B_p
    G = np.zeros((na + n, len(REFERENCE_NAMES) + k))
    G[0, 0], G[1, 1], G[2, 2] = 1.0, mu, 1.0
    G[na:, len(REFERENCE_NAMES):] = G_p
    return Plant(A, B, G)


def weights(c11: Sequence[float], d1: Sequence[float], n_states: int, n_inputs: int) -> tuple[np.ndarray, np.ndarray]:
    """C_1, D_1 of eq. 47: C_11 = diag(c11) on the five augmented states, D_1 = [0; diag(d1)]
    (one weight per input)."""
    if len(d1) != n_inputs:
        raise ValueError(f"D_1: {len(d1)} surface weights for {n_inputs} inputs")
    na = len(AUGMENTED_NAMES)
    C1 = np.zeros((na + n_inputs, n_states))
    C1[:na, :na] = np.diag(c11)
    D1 = np.vstack([np.zeros((na, n_inputs)), np.diag(np.asarray(d1, dtype=float))])
    return C1, D1


def h2_norm(plant: Plant, K: np.ndarray, C1: np.ndarray, D1: np.ndarray) -> float:
    """The closed loop's H2 norm from w_a to z, or inf when A + B K is not Hurwitz: from the
    controllability Gramian (scipy's Lyapunov solver), no LMI solver involved."""
    A = plant.A + plant.B @ K
    if np.max(np.linalg.eigvals(A).real) >= 0.0:
        return float("inf")
    L = solve_continuous_lyapunov(A, -plant.G @ plant.G.T)
    C = C1 + D1 @ K
    return float(np.sqrt(np.trace(C @ L @ C.T)))


def standard_law(plant: Plant, C1: np.ndarray, D1: np.ndarray) -> tuple[np.ndarray, float]:
    """The optimal H2 state feedback of one plant (D1' C1 = 0): K = -(D1' D1)^-1 B' P with the
    Riccati equation's stabilizing P; its optimal norm sqrt(trace(G' P G))."""
    R = D1.T @ D1
    P = solve_continuous_are(plant.A, plant.B, C1.T @ C1, R)
    K = -np.linalg.solve(R, plant.B.T @ P)
    return K, float(np.sqrt(np.trace(plant.G.T @ P @ plant.G)))


def scaling(plant: Plant, K: np.ndarray) -> np.ndarray:
    """T = diag(rms state) of the closed loop ``plant`` with ``K`` under unit white w_a: the state
    coordinates in which every state has about unit size."""
    L = solve_continuous_lyapunov(plant.A + plant.B @ K, -plant.G @ plant.G.T)
    return np.diag(np.sqrt(np.maximum(np.diag(L), 1e-12)))


def scaled(plant: Plant, T: np.ndarray) -> Plant:
    """The plant in coordinates x_s = T^-1 x_a."""
    Ti = np.linalg.inv(T)
    return Plant(Ti @ plant.A @ T, Ti @ plant.B, Ti @ plant.G)


def _solve(problem: cp.Problem, solver: str, tolerance: float) -> SolverReport:
    if solver == "CLARABEL":
        tol = {"tol_gap_abs": tolerance, "tol_gap_rel": tolerance, "tol_feas": tolerance}
    elif solver == "SCS":
        tol = {"eps_abs": tolerance, "eps_rel": tolerance, "max_iters": 200000}
    else:
        raise ValueError(f"solver = {solver!r}: must be CLARABEL or SCS")
    problem.solve(solver=solver, **tol)
    if problem.status not in ("optimal",):
        raise ValueError(f"LMI problem: solver {solver} ended with status {problem.status!r}")
    return SolverReport(solver, problem.status, float(problem.value), tol)


def reliable_law(plants: Sequence[Plant], C1_s: np.ndarray, D1: np.ndarray, fault_bounds: Sequence[float],
                 margin: float, solver: str, tolerance: float) -> tuple[np.ndarray, float, SolverReport]:
    """Theorem 4.1 in scaled coordinates: minimize nu_0^2 subject to eq. 44-46 for every vertex
    (plants[0] the normal one), trace(Q_i) <= nu_i^2 - margin for the faults. Returns K_s = W V^-1,
    the designed nu_0 and the solver's report."""
    n, m = plants[0].B.shape
    q = C1_s.shape[0]
    V = cp.Variable((n, n))
    W = cp.Variable((m, n))
    nu0_sq = cp.Variable()
    cons = []
    for i, pl in enumerate(plants):
        X = cp.Variable((n, n), symmetric=True)
        Q = cp.Variable((pl.G.shape[1],) * 2, symmetric=True)
        AV = pl.A @ V + pl.B @ W
        CV = C1_s @ V + D1 @ W
        M = cp.bmat([[-(V + V.T), AV.T + X, CV.T, V.T],
                     [AV + X, -X, np.zeros((n, q)), np.zeros((n, n))],
                     [CV, np.zeros((q, n)), -np.eye(q), np.zeros((q, n))],
                     [V, np.zeros((n, n)), np.zeros((n, q)), -X]])
        cons += [(M + M.T) / 2 << -margin * np.eye(M.shape[0]), X >> margin * np.eye(n),
                 cp.bmat([[X, pl.G], [pl.G.T, Q]]) >> margin * np.eye(n + pl.G.shape[1])]
        bound = nu0_sq if i == 0 else fault_bounds[i - 1] ** 2
        cons.append(cp.trace(Q) <= bound - margin)
    report = _solve(cp.Problem(cp.Minimize(nu0_sq), cons), solver, tolerance)
    return W.value @ np.linalg.inv(V.value), float(np.sqrt(nu0_sq.value)), report


def common_law(plants: Sequence[Plant], C1_s: np.ndarray, D1: np.ndarray, margin: float, solver: str,
               tolerance: float) -> tuple[np.ndarray, float, SolverReport]:
    """Lemma 4.1 in scaled coordinates: one Y, Q, Z for every vertex (eq. 34-36), minimizing
    nu^2. Returns K_s = Z Y^-1, the designed nu and the solver's report."""
    n, m = plants[0].B.shape
    q = C1_s.shape[0]
    Y = cp.Variable((n, n), symmetric=True)
    Z = cp.Variable((m, n))
    Q = cp.Variable((plants[0].G.shape[1],) * 2, symmetric=True)
    nu_sq = cp.Variable()
    cons = [Y >> margin * np.eye(n), cp.trace(Q) <= nu_sq - margin]
    for pl in plants:
        AY = pl.A @ Y + pl.B @ Z
        CY = C1_s @ Y + D1 @ Z
        M = cp.bmat([[AY + AY.T, CY.T], [CY, -np.eye(q)]])
        cons += [(M + M.T) / 2 << -margin * np.eye(n + q),
                 cp.bmat([[Y, pl.G], [pl.G.T, Q]]) >> margin * np.eye(n + pl.G.shape[1])]
    report = _solve(cp.Problem(cp.Minimize(nu_sq), cons), solver, tolerance)
    return Z.value @ np.linalg.inv(Y.value), float(np.sqrt(nu_sq.value)), report


def continuous_growth_rate(plant: Plant, K: np.ndarray, bandwidth: float | None = None) -> float:
    """Largest real part [1/s] of the continuous closed loop u = K x_a: on the bare plant (the
    design's loop), or through first-order servos of ``bandwidth`` [rad/s]. With
    ``delayed_growth_rate`` it separates what the plant, the servos and the master's sampling
    and delay each contribute to a growth rate."""
    if bandwidth is None:
        return float(np.max(np.linalg.eigvals(plant.A + plant.B @ K).real))
    A, B = with_servos(plant, bandwidth)
    return float(np.max(np.linalg.eigvals(A + B @ np.hstack([K, np.zeros((K.shape[0], K.shape[0]))])).real))


def with_servos(plant: Plant, bandwidth: float) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the plant behind first-order servos of ``bandwidth`` [rad/s]: the state
    [x_a; u] (u the surfaces' positions), driven by the surface commands."""
    n, m = plant.A.shape[0], plant.B.shape[1]
    A = np.block([[plant.A, plant.B], [np.zeros((m, n)), -bandwidth * np.eye(m)]])
    B = np.vstack([np.zeros((n, m)), bandwidth * np.eye(m)])
    return A, B


def zero_order_hold(A: np.ndarray, B: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """(A_d, B_d) of x' = A x + B u with u held over ``step`` [s] (the exponential of the
    augmented matrix [[A, B], [0, 0]] step)."""
    n, k = A.shape[0], B.shape[1]
    M = expm(np.block([[A, B], [np.zeros((k, n + k))]]) * step)
    return M[:n, :n], M[:n, n:]


def delayed_growth_rate(plant: Plant, K: np.ndarray, bandwidth: float, step: float, delay_steps: int) -> float:
    """Largest growth rate [1/s] (ln|z| / step of the discrete closed loop's largest eigenvalue;
    negative: stable) of u = K x_a sampled every ``step`` [s], held, acting ``delay_steps``
    steps after its measurement through first-order servos of ``bandwidth`` [rad/s]: the loop
    as the master flies it (delayed coupling: 2 steps), which the continuous design ignores."""
    n, m = plant.A.shape[0], plant.B.shape[1]
    A_d, B_d = zero_order_hold(*with_servos(plant, bandwidth), step)
    size = n + m + delay_steps * m
    F = np.zeros((size, size))
    F[:n + m, :n + m] = A_d
    if delay_steps == 0:
        F[:n + m, :n] += B_d @ K
    else:
        F[:n + m, size - m:] = B_d                      # the oldest held command acts now
        F[n + m:n + 2 * m, :n] = K                      # the newest command enters the queue
        for k in range(1, delay_steps):
            F[n + m + k * m:n + m + (k + 1) * m, n + m + (k - 1) * m:n + m + k * m] = np.eye(m)
    return float(np.log(np.max(np.abs(np.linalg.eigvals(F)))) / step)
