"""Excitation gate of the RLS regressors: errors in variables kept out of the estimates.

A regressor measured with noise (beta, p, q, r, alpha) that is *not excited* is nothing but
its noise: in coordinated flight beta is about 0 and its measurement is white noise of 1e-3
rad. Fed to RLS, that noise is information the estimator believes (P shrinks along Cn_b,
CY_b) while the estimate is pulled towards zero (errors in variables: z does not correlate
with the regressor's noise); the first real excitation of the axis then gives an innovation
many predicted standard deviations large, i.e. a false alarm (docs/identifier.md).

The gate feeds RLS's gain and covariance update, per regressor entry, the measured value
while it is excited and a low-passed (noise-free) value while it is not; the innovation stays
the measured one (z is shifted by the difference times the estimate, :meth:`RegressorGate.apply`):

    n^2  <- running mean of (second difference of a)^2 / 6     (noise variance of a)
    a_lp <- a_lp + (dt / tau) (a - a_lp)                       (low-pass, time constant tau)
    used  = a       if |a - a_lp| > k n   (excited: the signal stands out of its noise)
            a_lp    otherwise

For white noise of variance n^2 on a smooth signal the second difference has variance
6 n^2 (the signal's own curvature, a dt^2, is negligible at 100 Hz), so n is learnt on line
from the regressor itself, no sensor-noise model needed. With k = 3 a pure-noise regressor
passes 0.27 % of its samples, which carry 3 % of the noise's information (E[x^2; |x| > 3]
for a unit normal), and the low-passed value keeps dt / (2 tau) of the noise variance (1/20
with tau = 0.1 s): P shrinks along an axis that has seen only noise about 12x more slowly
(after 60 s of beta noise 1946 instead of 162 of P0 1e4, in the test), so its first
excitation meets a wider covariance. (A longer tau, 1 s, gave more study alarms: 148 against
130 per hour.) Noise-free regressors (the
deflections, the constant) pass unchanged while they move and settle on their value while
they do not. Since the prediction uses the measured regressors, the lag of a_lp costs no
model error; it only delays the information of an excursion until it stands out of the noise.
(Substituting a_lp in the prediction as well was tried first: its lag error, up to k n times the
derivative, is many noise sd in X, Y and Z, where the accelerometers are precise, and more than
trebled the Z alarms.)
"""

from __future__ import annotations

import numpy as np

from .rls import vecdot


class RegressorGate:
    """The excitation gate of a regressor array of fixed shape (module docstring).

    ``snr`` is k (0: off, the measured regressors pass unchanged), ``tau`` [s] the low-pass
    time constant, ``noise_tau`` [s] the time constant of the noise-variance mean (a
    cumulative mean for its first noise_tau / dt samples), ``rows`` (bool (C,)) the channels
    gated (default all; the others pass unchanged).
    """

    def __init__(self, shape: tuple[int, int], snr: float, tau: float, noise_tau: float,
                 rows: np.ndarray | None = None) -> None:
        if snr < 0.0:
            raise ValueError(f"excitation_snr = {snr}: must be >= 0")
        if not tau > 0.0:
            raise ValueError(f"excitation_time = {tau} s: must be positive")
        self.snr2 = float(snr) ** 2
        self.tau = float(tau)
        self.noise_tau = float(noise_tau)
        self.on = snr > 0.0
        self.lp = np.zeros(shape)
        self.noise2 = np.zeros(shape)
        self._prev = np.zeros((2, *shape))
        self.samples = 0
        self.excited = np.ones(shape, dtype=bool)
        """Entries the last sample passed measured (excited, or in a row not gated)."""
        self.active = np.ones(shape, dtype=bool)
        """Entries whose last sample stood out of their noise, in every row (gated or not)."""
        self.shift = np.zeros(shape)
        """a - a_lp on the entries the last sample gated (0 elsewhere): what :meth:`apply` took
        out of the regressors; another estimator shifts its z by ``shift`` times its estimates."""
        self._ungated = np.zeros(shape, dtype=bool)
        if rows is not None:
            self._ungated[~np.asarray(rows, dtype=bool)] = True

    def apply(self, M: np.ndarray, dt: float, theta: np.ndarray) -> None:
        """Gate one sample ``M`` = [A | z] (C, n+1) in place, dt [s] after the previous one,
        with the current estimates ``theta`` (C, n): the unexcited entries of A are replaced
        by their low-passed values a_lp and z by z - (a - a_lp)' theta, so that the RLS
        innovation z - A theta is the measured one (no lag error in the prediction) while the
        gain and the covariance update see only the excited part of the regressors."""
        a = M[:, :-1]
        if not self.on:
            return
        self.samples += 1
        if self.samples == 1:
            self.lp[:] = a
            self._prev[:] = a
            return
        if self.samples > 2:
            d2 = a - 2.0 * self._prev[1] + self._prev[0]
            w = max(1.0 / (self.samples - 2), min(dt / self.noise_tau, 1.0))
            self.noise2 += w * (d2 * d2 / 6.0 - self.noise2)
        self._prev[0] = self._prev[1]
        self._prev[1] = a
        self.lp += min(dt / self.tau, 1.0) * (a - self.lp)
        dev = self.shift
        np.subtract(a, self.lp, out=dev)
        np.greater(dev * dev, self.snr2 * self.noise2, out=self.active)
        np.logical_or(self.active, self._ungated, out=self.excited)
        np.copyto(dev, 0.0, where=self.excited)         # a - a_lp on the gated entries
        M[:, -1] -= vecdot(dev, theta)
        np.copyto(a, self.lp, where=~self.excited)
