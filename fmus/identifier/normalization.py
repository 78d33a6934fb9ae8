"""Normalized innovations and false-alarm-rate thresholds of the monitors (pure numpy/scipy).

For an RLS channel with covariance P (``rls.BatchRLS``: P is the inverse information matrix,
i.e. the parameter covariance divided by the measurement-noise variance sigma^2) the
a-priori innovation e = z - a' theta(k-1) of a correct model has the variance

    var(e) = sigma^2 (1 + a' P a / lambda) = sigma^2 s / lambda,     s = lambda + a' P a

so nu = e / sqrt(sigma^2 s / lambda) is a unit-variance white sequence (the a-posteriori
residual r = e lambda / s gives the same nu: r sqrt(s / lambda) / sigma).

sigma^2 is estimated on line (:class:`NoiseVariance`): an exponential average, time
constant ``tau``, of the samples e^2 lambda / s (each an unbiased sample of sigma^2); a
cumulative mean while fewer than tau / dt samples have been seen; after the arming time each
sample is clipped at ``CLIP`` sigma^2 (a failure's large innovations raise the estimate at
most by the factor 1 + (CLIP - 1) dt / tau per step); frozen on a channel while its reset is
pending; never below ``floor``^2.

Thresholds (:func:`thresholds`) are the (1 - p) quantiles of each statistic of a unit white
sequence, with the per-sample false-alarm probability p = rate dt / 3600 (rate per channel
per flight hour, dt the sample time): an alarm is an up-crossing of the threshold, and the
up-crossings per sample never exceed the exceedances per sample, so the expected alarm rate
is at most ``rate``. Overlapping windows make exceedances come in clusters of a few samples,
so the actual rate is a few times lower (docs/identifier.md has the Monte Carlo numbers).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import integrate, optimize, special

# The distributions' functions straight from scipy.special (what scipy.stats' chi2 and norm
# evaluate, in the same operations: equal bit for bit, tests/test_monitor_thresholds.py), so
# that an FMU instance does not import scipy.stats (about a tenth of a second per process).


def chi2_isf(p: float, k: float) -> float:
    """The chi-square(k) quantile exceeded with probability p (``scipy.stats.chi2.isf``)."""
    return float(special.chdtri(k, p))


def chi2_sf(x: float, k: float) -> float:
    """P(X > x) for X chi-square(k) (``scipy.stats.chi2.sf``)."""
    return float(special.chdtrc(k, x))


def chi2_pdf(x: float, k: float) -> float:
    """The chi-square(k) density at x > 0 (``scipy.stats.chi2.pdf``, its log-density's terms
    in its order)."""
    return float(np.exp(special.xlogy(k / 2.0 - 1, x) - x / 2.0 - special.gammaln(k / 2.0) - (np.log(2) * k) / 2.0))


def norm_isf(p: float) -> float:
    """The unit normal's quantile exceeded with probability p (``scipy.stats.norm.isf``)."""
    return float(-special.ndtri(p))

CLIP = 9.0
"""Samples of e^2 lambda / s above CLIP sigma^2 are clipped in the sigma^2 average once armed."""

SECONDS_PER_HOUR = 3600.0


def sample_probability(rate_per_hour: float, sample_time: float) -> float:
    """Per-sample exceedance probability that bounds the alarm rate by ``rate_per_hour``."""
    return rate_per_hour * sample_time / SECONDS_PER_HOUR


def thresholds(rate_per_hour: float, sample_time: float, n_av: int, window: int,
               k_gap: int) -> tuple[float, float, float]:
    """Thresholds of [|acorr|, mavg, var] (eq. 1.9-1.11 as ``monitors`` computes them) on a
    unit white Gaussian sequence, for ``rate_per_hour`` false alarms per hour at most
    (:func:`threshold` of each statistic)."""
    return tuple(threshold(i, rate_per_hour, sample_time, n_av, window, k_gap) for i in range(3))


def threshold(statistic: int, rate_per_hour: float, sample_time: float, n_av: int, window: int,
              k_gap: int) -> float:
    """Threshold of statistic 0 |acorr|, 1 mavg or 2 var on a unit white Gaussian sequence:

    - mavg = (1/n_av) sum of n_av squares: chi-square(n_av) / n_av;
    - var = windowed sample variance over N: chi-square(N - 1) / (N - 1);
    - acorr = (1/N) sum of the m = N - k_gap lag products: mean 0, variance m / N^2; the
      products are uncorrelated but heavier-tailed than normal, so the sum is taken as the
      sum of m independent products of two unit normals, distributed as (X1 - X2) / 2 with
      X1, X2 independent chi-square(m) (their moment-generating functions agree); two-sided:
      |acorr| exceeds with probability p (:func:`product_sum_isf`).
    """
    if not rate_per_hour > 0.0:
        raise ValueError(f"false_alarms_per_hour = {rate_per_hour}: must be positive")
    if not sample_time > 0.0:
        raise ValueError(f"sample time = {sample_time} s: must be positive")
    p = min(sample_probability(rate_per_hour, sample_time), 0.5)
    if statistic == 1:
        return chi2_isf(p, n_av) / n_av
    if statistic == 2:
        return chi2_isf(p, window - 1) / (window - 1)
    return product_sum_isf(p / 2.0, window - k_gap) / window


def product_sum_sf(x: float, m: int) -> float:
    """P(S > x) for S the sum of m independent products of two independent unit normals,
    S = (X1 - X2) / 2 with X1, X2 chi-square(m): the integral over X2 of the chi-square tail."""
    def integrand(y: float) -> float:
        return chi2_pdf(y, m) * chi2_sf(2.0 * x + y, m)
    return float(integrate.quad(integrand, 0.0, np.inf, limit=200)[0])


def product_sum_isf(p: float, m: int) -> float:
    """The x with P(S > x) = p (:func:`product_sum_sf`), found by bracketing."""
    sd = math.sqrt(m)
    hi = sd * max(norm_isf(p), 1.0)
    while product_sum_sf(hi, m) > p:
        hi *= 1.5
    return float(optimize.brentq(lambda x: math.log(product_sum_sf(x, m)) - math.log(p), 0.0, hi,
                                 xtol=1e-10 * sd))


class NoiseVariance:
    """On-line estimate of each channel's measurement-noise variance sigma^2 (module
    docstring): ``update`` with the a-priori innovations e and s / lambda, ``normalize``."""

    def __init__(self, n_channels: int, tau: float, floor: float, tau_rise: float | None = None) -> None:
        if not tau > 0.0:
            raise ValueError(f"noise_time_constant = {tau} s: must be positive")
        self.tau = float(tau)
        self.tau_rise = self.tau if tau_rise is None else float(tau_rise)
        self.floor2 = max(float(floor) ** 2, 1e-300)
        self.var = np.full(n_channels, self.floor2)
        self.samples = 0
        self._sample = np.zeros(n_channels)

    def update(self, e: np.ndarray, s_over_lambda: np.ndarray, dt: float, frozen: np.ndarray,
               clip: bool) -> None:
        """One sample: channels not ``frozen`` move towards e^2 lambda / s (clipped at CLIP
        sigma^2 if ``clip``); dt [s] is the sample time (for the time constant)."""
        self.samples += 1
        w = self._sample
        np.divide(e * e, s_over_lambda, out=w)
        if clip:
            np.minimum(w, CLIP * self.var, out=w)
        gain = max(1.0 / self.samples, min(dt / self.tau, 1.0))
        rise = max(gain, min(dt / self.tau_rise, 1.0))
        new = self.var + np.where(w > self.var, rise, gain) * (w - self.var)
        np.maximum(new, self.floor2, out=new)
        self.var = np.where(frozen, self.var, new)

    def normalize(self, e: np.ndarray, s_over_lambda: np.ndarray, out: np.ndarray) -> np.ndarray:
        """nu = e / sqrt(sigma^2 s / lambda), written into ``out``."""
        return np.divide(e, np.sqrt(self.var * s_over_lambda), out=out)
