"""Batched recursive least squares with forgetting (pure numpy).

C independent channels of n parameters each are updated as one batch: one call costs a
handful of small numpy operations whatever C is. For channel c with regressor a, measurement
z, estimate theta, covariance P and forgetting factor lambda:

    e      = z - a' theta                      (a-priori innovation)
    s      = lambda + a' P a
    theta <- theta + P a e / s
    P     <- (P - (P a)(P a)' / s) / lambda
    r      = z - a' theta_new = e lambda / s   (a-posteriori residual)

Numerics, for long runs (checked over 1e6 updates in the tests):

- the covariance downdate is written as P <- P - g g' with g = P a / sqrt(s), a symmetric
  rank-one update: with P symmetric, g_i g_j and g_j g_i are the same floating-point number,
  so P stays exactly symmetric, not only up to rounding;
- forgetting is bounded (anti-windup): a channel's P is divided by lambda only while its
  largest diagonal element stays at or below the initial value P0. Without excitation plain
  exponential forgetting makes P grow as lambda^-k until it overflows; bounded, P stays in
  [0, P0] on the diagonal and the estimator stays responsive;
- estimate and covariance live in one array ``W = [[P, theta], [0, -1]]`` of shape
  (C, n+1, n+1): one batched product [a, z]' W gives P a and a' theta - z together;
- no BLAS call per update (numpy's own vecmat/vecdot loops and elementwise operations): for
  these 7 x 7 matrices BLAS dispatch costs more than the arithmetic, and inside an FMU
  OpenBLAS's thread pool made a step with ``matmul`` three times slower;
- an update is a dozen numpy calls whose cost is overhead, not arithmetic, and an operation
  on equal-shape arrays is about twice as cheap as a broadcasting one: so the factors of
  g g' (and the sqrt(s) dividing each entry of g) are gathered with ``take`` into full
  arrays instead of being broadcast. The gathered row factor is 0 on the constant last row,
  which ``W -= g g'`` thus leaves exactly as it is ([0 ... 0, -1]).

Random-walk parameters (optional, :meth:`BatchRLS.diffuse`): the Kalman-filter form of
tracking. Between updates each used parameter's variance grows by q dt (P units, i.e. per
sigma^2): P <- P + q dt I, only on the diagonal entries still below P0 (adding a
non-negative diagonal keeps P positive semi-definite; the bound keeps an unexcited
parameter's P from growing without limit, as the bounded forgetting does). With it the
predicted innovation variance sigma^2 (1 + a'P a) keeps a floor that grows with the
excitation a: it says "the linear model's coefficients drift with the flight condition".

Zero-padded regressor entries (channels with fewer than n parameters) have zero prior
covariance: their estimate, covariance row and column stay exactly zero.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .views import KeepsViews

# numpy >= 2.2 has the vecmat/vecdot gufuncs (own loops, about 1 us here); einsum otherwise.
_vecmat = getattr(np, "vecmat", None) or (lambda a, W, out: np.einsum("ci,cij->cj", a, W, out=out))
vecdot = getattr(np, "vecdot", None) or (lambda a, b: np.einsum("ci,ci->c", a, b))
"""Row-wise dot product of two (C, n) arrays (numpy's gufunc, einsum before numpy 2.0)."""


class _Views(NamedTuple):
    """The arrays an update uses: the state W, its scratch arrays and views of them (see
    ``views``), unpacked at once."""

    W: np.ndarray
    lam: np.ndarray
    u: np.ndarray             # [P a, a'theta - z]  (C, n+1)
    Pa: np.ndarray            # u[:, :n]
    u_last: np.ndarray        # u[:, n] = a'theta - z = -e
    per_entry: np.ndarray     # index of the channel of each entry of u
    g_ext: np.ndarray         # g = u / sqrt(s) (C rows), then a row of zeros
    g: np.ndarray             # g_ext[:-1]
    outer_factors: np.ndarray     # index of the factors of g g' in g_ext
    factors: np.ndarray       # [g_i (0 on the constant row), g_j]  (2, C, n+1, n+1)
    row_factors: np.ndarray   # factors[0]
    col_factors: np.ndarray   # factors[1]
    outer: np.ndarray         # g g'


class BatchRLS(KeepsViews):
    """C recursive least-squares estimators with n parameters each, updated in one batch.

    ``P0`` is the initial covariance scale (P = P0 I on the used parameters; one number or one
    per channel), ``theta0`` the
    initial estimates (C, n), ``lam`` the forgetting factors (C,) in (0, 1], ``mask`` (C, n)
    marks the parameters a channel actually has (False: zero padding).

    State: ``W`` (C, n+1, n+1) holds [[P, theta], [0, -1]] per channel; the constant last row
    makes one batched product [a, z]' W give [P a, a' theta - z] directly.
    """

    def __init__(self, P0: float | np.ndarray, theta0: np.ndarray, lam: np.ndarray, mask: np.ndarray) -> None:
        theta0 = np.asarray(theta0, dtype=float)
        C, n = theta0.shape
        self.n = n
        self.P0 = np.broadcast_to(np.asarray(P0, dtype=float), (C,)).copy()
        """Initial and reset covariance scale per channel (C,)."""
        self.mask = np.asarray(mask, dtype=bool).copy()
        self.lam = np.asarray(lam, dtype=float).reshape(C).copy()
        self.forgetting = bool(np.any(self.lam != 1.0))
        self._P_init = self.P0[:, None, None] * np.einsum("ci,ij->cij", self.mask.astype(float), np.eye(n))
        self.W = np.zeros((C, n + 1, n + 1))
        self.W[:, :n, :n] = self._P_init
        self.W[:, :n, n] = np.where(self.mask, theta0, 0.0)
        self.W[:, n, n] = -1.0
        # scratch of the update: u, g (C rows, then a row of zeros that stays zero), the
        # factors of g g' and g g'
        m = n + 1
        self._u = np.zeros((C, m))
        self._g_ext = np.zeros((C + 1, m))
        self._factors = np.zeros((2, C, m, m))
        self._outer = np.zeros((C, m, m))
        # index of sqrt(s) for each entry of [P a, -e] (C, m), and of the factors of g g' in
        # the flat g: [g_i (the zero row for i = n), g_j] (2, C, m, m)
        self._per_entry = np.repeat(np.arange(C), m).reshape(C, m)
        c, i, j = np.meshgrid(np.arange(C), np.arange(m), np.arange(m), indexing="ij")
        self._outer_factors = np.stack((np.where(i < n, c * m + i, C * m), c * m + j))
        self._P0_lam = self.P0 * self.lam
        # flat index in W of the diagonal entry of each used parameter (the random walk's)
        self._used_diagonal = np.array([(ch * m + i) * m + i for ch, i in zip(*np.nonzero(self.mask))])
        self._P0_used = self.P0[np.nonzero(self.mask)[0]]        # the random walk's bound per entry
        # forgetting as one multiplication of W: 1/lambda on the P block, 1 (exact) elsewhere
        self._forget = np.ones((C, n + 1, n + 1))
        self._forget[:, :n, :n] = (1.0 / self.lam)[:, None, None]
        self.s_over_lambda = np.ones(C)
        """(1 + a'P a / lambda) of the last update per channel: var(e_prior) / sigma^2."""
        self._make_views()

    def _make_views(self) -> None:
        u, n, g_ext, factors = self._u, self.n, self._g_ext, self._factors
        self._views = _Views(self.W, self.lam, u, u[:, :n], u[:, n], self._per_entry, g_ext, g_ext[:-1],
                             self._outer_factors, factors, factors[0], factors[1], self._outer)

    @property
    def theta(self) -> np.ndarray:
        """Current estimates (C, n) (a copy)."""
        return self.W[:, :self.n, self.n].copy()

    @property
    def P(self) -> np.ndarray:
        """Current covariances (C, n, n) (a copy)."""
        return self.W[:, :self.n, :self.n].copy()

    def update(self, A: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One update of every channel with regressors A (C, n) and measurements z (C,).

        Returns the a-priori innovations z - A theta_old and the a-posteriori residuals
        z - A theta_new, both (C,). Same as ``update_augmented(concatenate([A, z]))``.
        """
        return self.update_augmented(np.concatenate((A, np.asarray(z, float)[:, None]), axis=1))

    def update_augmented(self, Az: np.ndarray, residual: np.ndarray | None = None
                         ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`update` with the regressors and the measurement in one array Az (C, n+1)
        = [A, z] (the layout of ``reconstruction.measurements``). If ``residual`` (C,) is
        given, the a-posteriori residuals are written into it (and returned)."""
        (W, lam, u, Pa, u_last, per_entry, g_ext, g, outer_factors, factors, row_factors,
         col_factors, outer) = self._views
        _vecmat(Az, W, u)                                # [P a, a'theta - z]  (C, n+1)
        s = vecdot(Pa, Az[:, :self.n])                   # a'P a
        s += lam
        np.divide(u, np.sqrt(s).take(per_entry), g)      # [P a, -e] / sqrt(s)
        # P -= g g' (exactly symmetric);  theta += P a e / s;  the constant row stays
        g_ext.take(outer_factors, out=factors, mode="clip")    # (valid indices: no buffering)
        np.multiply(row_factors, col_factors, outer)
        np.subtract(W, outer, W)
        e_prior = -u_last
        if self.forgetting:
            # bounded forgetting: P /= lambda only in the channels whose max diag(P) <= P0 lambda
            # (the full diagonal's last entry, -1, never decides the comparison)
            grows = np.maximum.reduce(W.diagonal(0, 1, 2), axis=1) <= self._P0_lam
            flags = grows.tolist()
            if all(flags):
                np.multiply(W, self._forget, W)
            elif any(flags):
                np.multiply(W, np.where(grows[:, None, None], self._forget, 1.0), W)
            s /= lam
        self.s_over_lambda = s          # 1 + a'P a / lambda: var(e_prior) / sigma^2
        return e_prior, np.divide(e_prior, s, out=residual)

    def diffuse(self, q_dt: float | np.ndarray) -> None:
        """Random-walk step: P += q_dt I on each used parameter whose variance is below P0
        (module docstring); q_dt is the growth of the variance [P units] over this step, one
        number or one per parameter (C, n)."""
        flat, idx = self.W.reshape(-1), self._used_diagonal      # W is contiguous: a view
        diag = flat.take(idx)
        grown = diag + (q_dt[self.mask] if isinstance(q_dt, np.ndarray) else q_dt)
        np.copyto(diag, grown, where=grown <= self._P0_used)
        flat.put(idx, diag)

    def reset(self, channels: np.ndarray) -> None:
        """Reset the covariance of the selected channels (bool (C,)) to P0; estimates kept."""
        idx = np.flatnonzero(channels)
        self.W[idx, :self.n, :self.n] = self._P_init[idx]
