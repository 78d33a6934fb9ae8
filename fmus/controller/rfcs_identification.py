"""On-line identification of the restructurable law ([OchiKanai1991] eq. 16-18): state-
variable filters 1/(s + lambda) and recursive least squares (pure model code, numpy).

Eq. 6 filtered by 1/(s + lambda) (eq. 16) needs no differentiated output:

    Y - lambda Y_f - k_f  =  [(s xi)_f ; (s U_G)_f]^T eta          (eq. 17, per channel)

with k the known part and s the scale of ``rfcs_model``. The filters run every
communication step; the
parameters are updated every ``update_interval`` (the paper: 0.05 s) by RLS with a
forgetting factor, the covariance bounded by ``P0`` so that it cannot wind up in hands-off
flight. epsilon (eq. 18) is the filtered equation's error with the current estimates.
"""

from __future__ import annotations

import math

import numpy as np


class StateVariableFilter:
    """The filter 1/(s + lambda) on a vector signal sampled every step: exact for an input
    that moves linearly between samples, to first order (the mean of the last two samples
    held over the step), so the output and its regressors are filtered alike."""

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
            self._b = (1.0 - self._a) / self.lam
        self.x = self._a * self.x + self._b * 0.5 * (self.last + u)
        self.last = np.array(u, dtype=float)
        return self.x


class ChannelRLS:
    """Recursive least squares on y = phi^T eta for the four channels at once (one
    covariance each), with forgetting factor ``forgetting`` per update; each covariance
    starts diagonal at ``p0`` [4 x n]; a diagonal element that would exceed its start value
    is brought back to it by the congruence D P D (D diagonal, 1 for the others), so an
    unexcited direction cannot wind up while the excited ones keep their covariance (a
    uniform scaling of the whole matrix, as first written, shrank the excited directions by
    the forgetting factor at every update and stopped the adaptation: case a's pitch channel
    kept an identification error 0.015 for good). ``reset`` returns it to the start (after a
    failure)."""

    def __init__(self, eta0: np.ndarray, p0: np.ndarray, forgetting: float) -> None:
        self.eta = np.array(eta0, dtype=float)
        self.p_max = np.broadcast_to(np.asarray(p0, dtype=float).reshape(len(eta0), -1), eta0.shape).copy()
        self.P = np.array([np.diag(p) for p in self.p_max])
        self.forgetting = forgetting

    def reset(self) -> None:
        """The covariance back to its start (after a failure)."""
        self.P = np.array([np.diag(p) for p in self.p_max])

    def update(self, phi: np.ndarray, y: np.ndarray) -> np.ndarray:
        """One update of every channel from regressors phi [4 x n] and outputs y [4]; the a
        priori errors [4]."""
        err = y - np.einsum("ij,ij->i", phi, self.eta)
        for i in range(len(y)):
            P, f = self.P[i], phi[i]
            Pf = P @ f
            gain = Pf / (self.forgetting + f @ Pf)
            self.eta[i] += gain * err[i]
            P = (P - np.outer(gain, Pf)) / self.forgetting
            d = np.sqrt(np.minimum(1.0, self.p_max[i] / np.diag(P)))
            self.P[i] = d[:, None] * P * d[None, :]
        return err


class Identifier:
    """The state-variable filters and RLS of eq. 16-18 for the four channels.

    ``start`` sets the filters in steady state at the first sample; ``step`` filters one
    sample (outputs Y [4], known parts k [4], scales s [4], state regressor xi [6],
    generic inputs U_G [4]) and, every ``every`` samples when ``adapt`` is on, updates the
    parameters, keeping the ``floors`` (``_project``). ``epsilon`` holds eq. 18's error per channel after each step.
    """

    def __init__(self, eta0: np.ndarray, p0: np.ndarray, forgetting: float, lam: float,
                 every: int, adapt: bool, floors: tuple[tuple[int, int, float], ...] = ()) -> None:
        self.rls = ChannelRLS(eta0, p0, forgetting)
        self.floors = floors
        self.lam, self.every, self.adapt = lam, every, adapt
        self.f_y, self.f_k, self.f_phi = (StateVariableFilter(lam) for _ in range(3))
        self.count = 0
        self.updates = 0
        self.epsilon = np.zeros(eta0.shape[0])

    @property
    def eta(self) -> np.ndarray:
        """The current parameter estimates [4 x n]."""
        return self.rls.eta

    @staticmethod
    def regressors(s: np.ndarray, xi: np.ndarray, u_g: np.ndarray) -> np.ndarray:
        """The unfiltered regressors [4 x n]: the scale times [xi, U_G] per channel."""
        return s[:, None] * np.concatenate((xi, u_g))[None, :]

    def start(self, y: np.ndarray, k: np.ndarray, s: np.ndarray, xi: np.ndarray, u_g: np.ndarray) -> None:
        """Filters in steady state at this sample."""
        self.f_y.start(y)
        self.f_k.start(k)
        self.f_phi.start(self.regressors(s, xi, u_g))

    def step(self, y: np.ndarray, k: np.ndarray, s: np.ndarray, xi: np.ndarray, u_g: np.ndarray,
             h: float) -> None:
        """Filter one sample held over h [s]; update the estimates on every ``every``-th."""
        y_f = self.f_y.step(y, h)
        k_f = self.f_k.step(k, h)
        phi_f = self.f_phi.step(self.regressors(s, xi, u_g), h)
        target = y - self.lam * y_f - k_f
        self.epsilon = target - np.einsum("ij,ij->i", phi_f, self.rls.eta)
        self.count += 1
        if self.adapt and self.count % self.every == 0:
            self.rls.update(phi_f, target)
            self._project()
            self.updates += 1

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
