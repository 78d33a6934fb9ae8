"""results.csv's rows in C (ftfc.csv_kernel): the same bytes as numpy.savetxt's "%.17g", the
fallback, and FTFC_KERNELS."""

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
from ftfc import csv_kernel
from ftfc.kernel_build import ensure_cached
from ftfc_fmus.common import kernels

needs_compiler = pytest.mark.skipif(shutil.which(os.environ.get("CC") or "cc") is None,
                                    reason="no C compiler (cc): the CSV rows are written by numpy.savetxt")


def _hard_values(seed: int = 7) -> np.ndarray:
    """Values whose text is easy to get wrong: signed zeros, NaN of either sign, infinities,
    subnormals, the extremes, integers, exact decimals, powers of ten, random magnitudes."""
    rng = np.random.default_rng(seed)
    special = [0.0, -0.0, np.nan, -np.nan, np.inf, -np.inf, 5e-324, -5e-324, 2.2250738585072014e-308,
               1.7976931348623157e308, -1.7976931348623157e308, 1.0, -1.0, 0.1, 1e16, 1e17, 123456789012345678.0,
               1e-4, 9.9999999999999995e-5, 1e-5, 0.5, 100.0, 1e21, 1e22]
    powers = [10.0 ** k for k in range(-320, 309, 7)]
    random = rng.normal(size=3000) * 10.0 ** rng.integers(-30, 30, size=3000)
    bits = rng.integers(0, 2**63, size=3000, dtype=np.uint64).view(np.float64)
    return np.concatenate((special, powers, -np.array(powers), random, bits))


@needs_compiler
def test_compiled_rows_equal_savetxt():
    path = ensure_cached(csv_kernel.SOURCE)
    assert path is not None
    values = _hard_values()
    values = values[: len(values) // 7 * 7]
    time, block = values[::7].copy(), values.reshape(-1, 7)[:, 1:]
    module = kernels.load_module("csv_text", path)      # the C module itself, whatever FTFC_KERNELS says
    assert not isinstance(module, str), module
    text = module.format_rows(np.ascontiguousarray(time), np.ascontiguousarray(block))
    assert text == csv_kernel._savetxt_rows(time, block)


@needs_compiler
def test_compiled_rows_of_a_strided_or_integer_block():
    ensure_cached(csv_kernel.SOURCE)
    block = np.arange(60, dtype=np.int64).reshape(6, 10)[:, ::2]
    time = np.linspace(0.0, 0.05, 6)
    assert csv_kernel.csv_rows(time, block) == csv_kernel._savetxt_rows(time, block.astype(float))


def test_wrong_arrays_are_refused_with_a_message():
    module = csv_kernel.row_formatter()
    if module is None:
        pytest.skip("the compiled module is not available here")
    with pytest.raises(TypeError, match="float64"):
        module.format_rows(np.zeros(3, dtype=np.float32), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="row counts"):
        module.format_rows(np.zeros(3), np.zeros((4, 2)))


def _run(code: str, **env) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, **env})


def test_python_mode_and_a_missing_module(tmp_path):
    code = ("import numpy as np; from ftfc import csv_kernel as c; "
            "print(c.row_formatter() is None, c.csv_rows(np.zeros(2), np.ones((2, 2))) == b'0,1,1\\n0,1,1\\n')")
    python = _run(code, FTFC_KERNELS="python")
    assert python.stdout.split() == ["True", "True"], python.stderr
    empty = _run(code, FTFC_KERNELS="auto", XDG_CACHE_HOME=str(tmp_path))
    assert empty.stdout.split() == ["True", "True"], empty.stderr
    required = _run(code, FTFC_KERNELS="compiled", XDG_CACHE_HOME=str(tmp_path))
    assert required.returncode != 0 and "not compiled" in required.stderr



def _ties() -> np.ndarray:
    """Values whose exact decimal expansion has 18 significant digits ending in 5 (m / 4 and
    m / 8 for odd m near 4e15): "%.17g" must round these ties to even as Python does (the
    C library's printf and the module's integer path alike)."""
    m = np.arange(4_000_000_000_000_001, 4_000_000_000_000_001 + 4000, 2, dtype=np.int64).astype(float)
    return np.concatenate((m / 4.0, -m / 4.0, m / 8.0, -m / 8.0))


def _exact_path_values(seed: int = 3) -> np.ndarray:
    """Values at the edges of the C module's integer path (1e-11 <= |x| < 1e38, the rest by
    printf): powers of ten and five neighbours each way from 1e-15 to 1e39, the 17-nines
    numbers whose rounding carries into the next power, ties m / 2^j and m 2^j for 53-bit m,
    and random magnitudes across the range and past both ends."""
    rng = np.random.default_rng(seed)
    near = []
    for power in 10.0 ** np.arange(-15, 40):
        for direction in (0.0, np.inf):
            x = power
            for _ in range(5):
                x = np.nextafter(x, direction)
                near.append(x)
        near.append(power)
    carries = [float(f"{digits}e{n}") for n in range(-12, 39)
               for digits in ("9.99999999999999999", "9.9999999999999999", "9.99999999999999995")]
    m = rng.integers(2**52, 2**53, 2000).astype(float)
    ties = np.concatenate([m / 2.0**j for j in range(1, 8)] + [m * 2.0**j for j in range(1, 8)])
    magnitudes = rng.standard_normal(40000) * 10.0 ** rng.uniform(-14.0, 40.0, 40000)
    values = np.concatenate((near, carries, ties, magnitudes))
    return np.concatenate((values, -values))


@needs_compiler
@pytest.mark.parametrize("threads", [1, 2, 3, 64])
def test_compiled_rows_of_ties_in_any_number_of_threads_equal_savetxt(threads):
    path = ensure_cached(csv_kernel.SOURCE)
    module = kernels.load_module("csv_text", path)
    assert not isinstance(module, str), module
    values = np.concatenate((_ties(), _hard_values(), _exact_path_values()))
    values = values[: len(values) // 5 * 5]
    time, block = values[::5].copy(), values.reshape(-1, 5)[:, 1:].copy()
    assert module.format_rows(time, block, threads) == csv_kernel._savetxt_rows(time, block)
    assert module.format_rows(time[:0], block[:0], threads) == b""
