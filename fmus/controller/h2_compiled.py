"""The H2 landing law's compiled path: ``h2_kernel.c`` (``H2Law.step`` after the first step)
as the law's ``step``; ``compiled.compiled_law`` hands an ``H2Law`` here.

``compiled_law(law, enabled)`` gives the law the FMU steps: ``law`` itself, whose ``step`` is
the compiled kernel when the kernel is available and implements ``law``
(``unsupported_reason``), otherwise unchanged (the pure-Python reference,
``common.kernels``). The kernel reads and writes the law's own attributes and runs the law's
Python step for the first step (the engagement's least-squares fit).

Not bit for bit in one place (``SURFACE_BOUND``): numpy takes ``K @ x_a`` with BLAS gemv,
whose summation order (and FMA use) depends on the BLAS build and the processor; the kernel
sums each row left to right. Nothing of the law's state reads the surface commands, so every
state, the thrust and the mode stay the Python law's bit for bit, and the surfaces differ by
the rounding of one 15-term dot product per surface (tests/test_compiled_h2.py, in lockstep
over the law's reference flights). Every ``H2Config`` option is implemented; a law with an
attribute the kernel does not list, other gains' shapes, or changed Python source
(``VERIFIED_SOURCE``) runs in Python.
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np

from ..common import atmosphere
from ..common.kernels import bind_step, import_kernel, pack_parameters, shape_reason, source_fingerprint
from ..common.surfaces import SPLIT_SURFACES
from . import h2
from .h2 import MODES, H2Config, H2Gains, H2Law

KERNEL = import_kernel(__package__, "h2_kernel")
"""The compiled module, or why it is missing (``common.kernels.import_kernel``)."""
VERIFIED_SOURCE = "ff8664b927df413929b52000eb7b7261aba2a7b88043d17e10136791ada3f615"
"""sha256 of h2.py, the Python source h2_kernel.c restates (``python_source_fingerprint``);
the compiled path runs only while it matches (tests/test_compiled_h2.py checks it)."""
SURFACES, PLANT, STATES = 5, 10, 15
"""The sizes h2_kernel.c is written for: surfaces, x_p, x_a."""
_TERMS = STATES + 2
"""The terms of one surface command: u_trim, the STATES products K_ij x_j, u_fade."""
SURFACE_BOUND = 2.0 * _TERMS * 2.0 ** -53 / (1.0 - _TERMS * 2.0 ** -53)
"""The largest difference of a surface command between the kernel and the Python step from the
same state and inputs, relative to |u_trim| + sum_j |K_ij x_j| + |u_fade| of its row (3.8e-15):
twice the worst-case rounding error of a floating-point sum of that many terms in any order
(with or without FMA), so it holds whatever the BLAS build. Measured over the reference
flights (tests/test_compiled_h2.py): at most 3.85e-16."""
_ATTRIBUTES = frozenset({
    "config", "aircraft", "V_glide", "V_flare", "thrust_floor", "gains", "lo", "hi", "started", "x_a", "u_fade",
    "i_V", "mode", "surfaces", "thrust", "gamma_f", "runway_heading", "go_around_start"})
_CONFIG_FIELDS = ("law", "h_flare", "tau_engage", "tau_path", "go_around", "go_around_dV", "go_around_climb",
                  "go_around_height", "scaled_side_velocity")
"""The fields of H2Config the kernel reads (``law`` through the gains); other fields run in Python."""
_GAINS_FIELDS = ("K", "mu", "surfaces", "state", "thrust", "airspeed", "k_u", "k_w", "k_iV")


def python_source_fingerprint() -> str | None:
    """The fingerprint of the Python code the kernel restates (None: source unreadable)."""
    return source_fingerprint(h2)


_FINGERPRINT = python_source_fingerprint()
"""Taken at import: the FMU's extraction folder (the source files) may be gone later."""


def _array_reason(law: H2Law) -> str | None:
    """Why the law's arrays are not the ones the kernel is written for (None: they are)."""
    g = law.gains
    if len(SPLIT_SURFACES) != SURFACES or np.shape(g.K) != (SURFACES, STATES):
        return f"gain matrix of shape {np.shape(g.K)}"
    if len(g.surfaces) != SURFACES or len(g.state) < PLANT:
        return "trim of other sizes"
    for name, size in (("x_a", STATES), ("u_fade", SURFACES), ("surfaces", SURFACES)):
        array = getattr(law, name)
        if not (type(array) is np.ndarray and array.dtype == np.float64 and array.shape == (size,)
                and array.flags.c_contiguous):
            return f"{name} not a float64 array of {size}"
    return None


def unsupported_reason(law: H2Law) -> str | None:
    """Why the kernel cannot step ``law`` (None: it can)."""
    reason = shape_reason(law, H2Law, _ATTRIBUTES, "law")
    if reason is not None:
        return reason
    if type(law.config) is not H2Config or tuple(f.name for f in fields(law.config)) != _CONFIG_FIELDS:
        return f"configuration {type(law.config).__name__}"
    if type(law.gains) is not H2Gains or tuple(f.name for f in fields(law.gains)) != _GAINS_FIELDS:
        return f"gains {type(law.gains).__name__}"
    reason = _array_reason(law)
    if reason is not None:
        return reason
    if _FINGERPRINT != VERIFIED_SOURCE:
        return "h2.py changed since h2_kernel.c was verified against it"
    return None


def kernel_parameters(law: H2Law) -> bytes:
    """The kernel's parameter block of ``law``: every constant its step reads, in the order of
    h2_kernel.c's enum."""
    g, c, a = law.gains, law.config, law.aircraft
    values = [*np.asarray(g.K, dtype=float).ravel(), g.mu, *g.surfaces, *g.state[:PLANT], g.thrust, g.airspeed, g.k_u,
              g.k_w, g.k_iV, a.mass, atmosphere.G0, a.alpha_max, law.V_glide, law.V_flare, law.thrust_floor,
              *law.lo, *law.hi, c.h_flare, c.tau_engage, c.tau_path, c.go_around, c.go_around_dV, c.go_around_climb,
              c.go_around_height, c.scaled_side_velocity, math.tau, MODES.index("glide"), MODES.index("flare"),
              h2.GO_AROUND]
    return pack_parameters(values)


def compiled_law(law: H2Law, enabled: bool = True) -> H2Law:
    """``law``, stepping in the compiled kernel when it is enabled, available and implements
    ``law`` (its ``step`` then is the kernel's), else unchanged (``common.kernels``)."""
    return bind_step(law, KERNEL, enabled, unsupported_reason, kernel_parameters, f"controller {law.name}")

