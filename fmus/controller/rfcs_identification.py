"""On-line identification of the restructurable law ([OchiKanai1991] eq. 16-18): state-
variable filters 1/(s + lambda) and recursive least squares (pure model code, numpy).

Eq. 6 filtered by 1/(s + lambda) (eq. 16) needs no differentiated output:

    Y - lambda Y_f - k_f  =  [(s xi)_f ; (s U_G)_f]^T eta          (eq. 17, per channel)

with k the known part and s the scale of ``rfcs_model``. The filters run every
communication step (one filter over the outputs, the known parts and the 40 regressors
together); the regression itself runs only every ``update_interval`` (the paper: 0.05 s):
the equation's target, epsilon (eq. 18, the filtered equation's error with the estimates
before the update, held between updates) and the RLS update of the four channels at once,
with a forgetting factor and the covariance bounded by ``P0`` so that it cannot wind up in
hands-off flight.
"""

from __future__ import annotations

import math

import numpy as np


class StateVariableFilter:
    """The filter 1/(s + lambda) on a vector signal sampled every step: exact for an input
    that moves linearly between samples, to first order (the mean of the last two samples
    held over the step), so the output and its regressors are filtered alike. ``step`` keeps
    the array it is given as the last sample (the caller passes a fresh one)."""

    def __init__(self, lam: float) -> None:
        self.lam = lam
        self.x: np.ndarray | None = None
        self.last: np.ndarray | None = None
        self._h = -1.0
        self._a = self._b = 0.0

    def start(self, u: np.ndarray) -> None:
        """Start in steady state for the input u (x = u / lambda)."""
        self.last = np.array(u, dtype=float)
        self.x = self.last / self.lam

    def step(self, u: np.ndarray, h: float) -> np.ndarray:
        """Advance over the step h [s] that ends at the sample u; the filtered signal there."""
        if h != self._h:
            self._h = h
            self._a = math.exp(-self.lam * h)
            self._b = 0.5 * (1.0 - self._a) / self.lam
        self.x = self._a * self.x + self._b * (self.last + u)
        self.last = u
        return self.x


class ChannelRLS:
    """Recursive least squares on y = phi^T eta for the four channels at once (one
    covariance each, updated together as a stack), with forgetting factor ``forgetting``
    per update; each covariance starts diagonal at ``p0`` [4 x n]; a diagonal element that
    would exceed its start value is brought back to it by the congruence D P D (D diagonal,
    1 for the others), so an unexcited direction cannot wind up while the excited ones keep
    their covariance (a uniform scaling of the whole matrix, as first written, shrank the
    excited directions by the forgetting factor at every update and stopped the adaptation:
    case a's pitch channel kept an identification error 0.015 for good). ``reset`` returns
    it to the start (after a failure)."""

    def __init__(self, eta0: np.ndarray, p0: np.ndarray, forgetting: float) -> None:
        self.eta = np.array(eta0, dtype=float)
        self.p_max = np.broadcast_to(np.asarray(p0, dtype=float).reshape(len(eta0), -1), eta0.shape).copy()
        self.forgetting = forgetting
        self.reset()

    def reset(self) -> None:
        """The covariance back to its start."""
        n = self.eta.shape[1]
        self.P = self.p_max[:, :, None] * np.eye(n)[None, :, :]

    def update(self, phi: np.ndarray, y: np.ndarray) -> np.ndarray:
        """One update of every channel from regressors phi [4 x n] and outputs y [4]; the a
        priori errors [4]."""
        err = y - (phi * self.eta).sum(axis=1)
        Pf = np.matmul(self.P, phi[:, :, None])[:, :, 0]
        gain = Pf / (self.forgetting + (phi * Pf).sum(axis=1))[:, None]
        self.eta += gain * err[:, None]
        P = (self.P - gain[:, :, None] * Pf[:, None, :]) / self.forgetting
        diagonal = np.diagonal(P, axis1=1, axis2=2)
        if (diagonal > self.p_max).any():
            d = np.sqrt(np.minimum(1.0, self.p_max / diagonal))
            P = d[:, :, None] * P * d[:, None, :]
        self.P = P
        return err


class Identifier:
    """The state-variable filters and RLS of eq. 16-18 for the four channels.

    ``start`` sets the filter in steady state at the first sample; ``step`` filters one
    sample (outputs Y [4], known parts k [4], scales s [4], state regressor xi [6],
    generic inputs U_G [4]; sequences of floats) and, every ``every`` samples, forms eq.
    17, sets ``epsilon`` (eq. 18 per channel, held until the next) and, when ``adapt`` is
    on, updates the parameters, keeping the ``floors`` (``_project``). ``rows`` holds the
    estimates as 4 lists of floats for the law's plain-float step.
    """

    def __init__(self, eta0: np.ndarray, p0: np.ndarray, forgetting: float, lam: float,
                 every: int, adapt: bool, floors: tuple[tuple[int, int, float], ...] = ()) -> None:
        self.rls = ChannelRLS(eta0, p0, forgetting)
        self.floors = floors
        self.lam, self.every, self.adapt = lam, every, adapt
        self.channels, self.n = eta0.shape
        self.filter = StateVariableFilter(lam)
        self.count = 0
        self.updates = 0
        self.epsilon = [0.0] * self.channels
        self.rows = self.rls.eta.tolist()

    @property
    def eta(self) -> np.ndarray:
        """The current parameter estimates [4 x n]."""
        return self.rls.eta

    def _sample(self, y, k, s, xi, u_g) -> np.ndarray:
        """[Y, k, (s [xi, U_G]) by rows]: the signals the filter runs on, one array."""
        c = self.channels
        sample = np.empty(2 * c + c * self.n)
        sample[:c] = y
        sample[c:2 * c] = k
        np.multiply.outer(s, xi + tuple(u_g), out=sample[2 * c:].reshape(c, self.n))
        return sample

    def start(self, y, k, s, xi, u_g) -> None:
        """Filter in steady state at this sample."""
        self.filter.start(self._sample(y, k, s, xi, u_g))

    def step(self, y, k, s, xi, u_g, h: float) -> None:
        """Filter one sample held over h [s]; the regression on every ``every``-th."""
        filtered = self.filter.step(self._sample(y, k, s, xi, u_g), h)
        self.count += 1
        if self.count % self.every == 0:
            self._regress(np.asarray(y, dtype=float), filtered)

    def _regress(self, y: np.ndarray, filtered: np.ndarray) -> None:
        """Eq. 17's target from the filtered signals, epsilon, and the update when adapting."""
        c = self.channels
        target = y - self.lam * filtered[:c] - filtered[c:2 * c]
        phi_f = filtered[2 * c:].reshape(c, self.n)
        self.epsilon = (target - (phi_f * self.rls.eta).sum(axis=1)).tolist()
        if self.adapt:
            self.rls.update(phi_f, target)
            self._project()
            self.updates += 1
            self.rows = self.rls.eta.tolist()

    def _project(self) -> None:
        """Keep each channel's own effectiveness (channel, column, signed floor) on its
        initial side: eta[i, j] / floor >= 1 (a control reversal would make the inverse
        command the wrong way). The projection is the smallest change in the covariance's
        metric (eta += P e_j (floor - eta_j) / P_jj): the parameters correlated with the
        clipped one (the bias, when the input is nearly constant) take up what it cannot,
        so the prediction stays consistent instead of the error being left to the next
        update."""
        eta = self.rls.eta
        for i, j, floor in self.floors:
            if eta[i, j] / floor < 1.0:
                P = self.rls.P[i]
                eta[i] += P[:, j] * ((floor - eta[i, j]) / P[j, j])
                eta[i, j] = floor
