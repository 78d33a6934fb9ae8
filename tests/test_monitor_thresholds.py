"""The monitors' threshold distributions from scipy.special (identifier/normalization.py) equal
scipy.stats' chi2 and norm bit for bit, and the identifier does not import scipy.stats."""

import subprocess
import sys

import numpy as np
import pytest
from ftfc_fmus.identifier import normalization
from scipy import stats


def _cases(seed: int = 3):
    rng = np.random.default_rng(seed)
    for k in [*range(1, 120), 199, 299, 499, 999, 1999]:
        xs = np.concatenate((rng.uniform(1e-6, 3.0 * k + 50.0, 20), rng.exponential(k, 10)))
        ps = np.concatenate((rng.uniform(1e-12, 0.5, 5), 10.0 ** rng.uniform(-12, -1, 5)))
        yield k, [float(x) for x in xs], [float(p) for p in ps]


@pytest.mark.parametrize("name", ["pdf", "sf"])
def test_chi2_density_and_tail_equal_scipy_stats(name):
    ours = getattr(normalization, f"chi2_{name}")
    theirs = getattr(stats.chi2, name)
    differ = [(k, x) for k, xs, _ in _cases() for x in xs if ours(x, k) != float(theirs(x, k))]
    assert not differ, f"{len(differ)} values differ, first {differ[:3]}"


def test_quantiles_equal_scipy_stats():
    differ = [(k, p) for k, _, ps in _cases() for p in ps
              if normalization.chi2_isf(p, k) != float(stats.chi2.isf(p, k))
              or normalization.norm_isf(p) != float(stats.norm.isf(p))]
    assert not differ, f"{len(differ)} quantiles differ, first {differ[:3]}"


def test_identifier_does_not_import_scipy_stats():
    code = ("import sys, ftfc_fmus.identifier.fmu, ftfc_fmus.identifier.model; "
            "print('scipy.stats' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
