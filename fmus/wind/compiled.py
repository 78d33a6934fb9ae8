"""The wind's compiled path: ``wind_kernel.c`` (the whole ``WindModel.step`` after the noise
draw: the Dryden filters, their cached coefficients and the coefficients' recomputation, the
[Liao2005] log gust, the 1 - cos gust, the shear and mean-wind profiles, compose) behind the
interface of ``model.WindModel``.

``wind_model(model, enabled)`` gives the model the FMU steps: a ``CompiledWindModel`` when
the compiled kernel is available and implements ``model`` (``unsupported_reason``),
otherwise ``model`` itself (the pure-Python reference, ``common.kernels``). The compiled
model draws the step's normals in Python (``model.Noise``, numpy) and runs the rest in one C
call with the same operation order, bit-identical to the Python model. The state is the
Python model's own (``time``, ``gust_distance``, ``x_log_gust``, ``turbulent``, ``output``,
``dryden.x``), except the cached turbulence coefficients, which live here (``cache``, the
flat form of ``Dryden._cached``).

The kernel implements exactly today's ``model.py``, ``turbulence.py`` and ``profiles.py``: a
model with anything else (a new attribute or setting, changed equations: ``VERIFIED_SOURCE``)
runs in Python.
"""

from __future__ import annotations

import math
import struct
from copy import deepcopy
from itertools import chain

from ..common.kernels import (
    implementing_kernel,
    import_kernel,
    pack_parameters,
    shape_reason,
    source_fingerprint,
)
from . import model as model_module
from . import profiles, turbulence
from .model import Dryden, Noise, WindModel, WindSettings

KERNEL = import_kernel(__package__, "wind_kernel")
"""The compiled module, or why it is missing (``common.kernels.import_kernel``)."""
VERIFIED_SOURCE = "4c6b2ec89ae0d5b27bc54747536a2d956077b75648a2ce8ef07c6657eb2881fe"
"""sha256 of the Python source files wind_kernel.c restates (model.py, turbulence.py and
profiles.py, ``python_source_fingerprint``); the compiled path runs only while they match
(tests/test_compiled_wind.py checks it)."""
CACHE_COUNT = 29
"""Doubles of the coefficient cache: valid flag, dt, h, V and the 25 numbers of
``Dryden.coefficients`` in their order (wind_kernel.c's C_ enum)."""
_MODEL_ATTRIBUTES = frozenset({"settings", "span", "dryden", "_enabled", "_all_enabled", "_random", "_mean",
                               "noise", "time", "gust_distance", "x_log_gust", "turbulent", "output"})
_DRYDEN_ATTRIBUTES = frozenset({"W20", "exceedance", "span", "airspeed_min", "tolerance", "airspeed_tolerance",
                                "gain_q", "gain_r", "x", "_cached"})
_NOISE_ATTRIBUTES = frozenset({"generators", "_rows", "_next"})


def python_source_fingerprint() -> str | None:
    """The fingerprint of the Python code the kernel restates (None: source unreadable)."""
    return source_fingerprint(model_module, turbulence, profiles)


_FINGERPRINT = python_source_fingerprint()
"""Taken at import: the FMU's extraction folder (the source files) may be gone later."""


def unsupported_reason(model: WindModel) -> str | None:
    """Why the kernel cannot step ``model`` (None: it can)."""
    reason = (shape_reason(model, WindModel, _MODEL_ATTRIBUTES)
              or shape_reason(model.settings, WindSettings, frozenset(vars(WindSettings())), "settings")
              or shape_reason(model.noise, Noise, _NOISE_ATTRIBUTES, "noise"))
    if reason is not None:
        return reason
    if model.dryden is not None:
        reason = shape_reason(model.dryden, Dryden, _DRYDEN_ATTRIBUTES, "dryden")
        if reason is not None:
            return reason
        if model.dryden.exceedance not in turbulence.POE_SIGMA_FT_S:
            return f"dryden exceedance {model.dryden.exceedance!r} not in the table"
    if _FINGERPRINT != VERIFIED_SOURCE:
        return "model.py, turbulence.py or profiles.py changed since wind_kernel.c was verified against them"
    return None


def _dryden_parameters(dryden: Dryden | None) -> list[float]:
    """The Dryden block: W20, span, airspeed_min, the two tolerances, the two gains, the
    exceedance table's altitudes [ft] and sigmas [ft/s] (zeros without turbulence)."""
    points = len(turbulence.POE_ALTITUDES_FT)
    if dryden is None:
        return [0.0] * (7 + 2 * points)
    return [dryden.W20, dryden.span, dryden.airspeed_min, dryden.tolerance, dryden.airspeed_tolerance,
            dryden.gain_q, dryden.gain_r, *turbulence.POE_ALTITUDES_FT, *turbulence.POE_SIGMA_FT_S[dryden.exceedance]]


def _constants() -> list[float]:
    """The named constants of turbulence.py and profiles.py the kernel uses, in its order."""
    t, p = turbulence, profiles
    return [t.FT, t.LOW_ALTITUDE_TOP, t.HIGH_ALTITUDE_BOTTOM, t.HIGH_ALTITUDE_SCALE, t.MIN_HEIGHT, t.DRYDEN2_C1,
            t.DRYDEN2_C2, math.pi, math.pi ** 2, p.PROFILE_KNEE, p.PROFILE_TOP, p.PROFILE_FACTOR,
            p.LOG_PROFILE_TOP, p.LOG_PROFILE_BOTTOM, p.LOG_51]


def kernel_parameters(model: WindModel) -> bytes:
    """The kernel's parameter block of ``model``, in the order of wind_kernel.c's P_ enum."""
    s = model.settings
    values = [s.h_ground, s.airspeed_min, model._random, model.dryden is not None, *model._enabled,
              s.log_gust, s.log_gust_u0, s.log_gust_noise_variance,
              s.gust_amplitude, s.gust_length, s.gust_start, s.gust_axis, s.gust_hold,
              s.microburst, s.microburst_w0, s.microburst_h_shear, s.wind_profile, *model._mean,
              *_dryden_parameters(model.dryden), *_constants()]
    return pack_parameters(values)


def cache_of(dryden: Dryden | None) -> bytearray:
    """The kernel's coefficient cache of ``dryden`` (its ``_cached``, flattened; not valid
    where there is none)."""
    cached = dryden._cached if dryden is not None else None
    if cached is None:
        return bytearray(CACHE_COUNT * 8)
    dt, h, V, (u, v, w, p, q, r, sc, sp) = cached
    values = [1.0, dt, h, V, *chain(u, v, w, p, q, r, sc), sp]
    return bytearray(struct.pack(f"{CACHE_COUNT}d", *values))


class CompiledWindModel:
    """``WindModel`` with ``step`` in C; every other attribute is the Python model's
    (``python``)."""

    def __init__(self, python: WindModel, step, cache: bytearray | None = None) -> None:
        self.python = python
        self._params = kernel_parameters(python)
        self._step = step
        self.cache = cache if cache is not None else cache_of(python.dryden)

    def __reduce__(self):
        """Pickle and copy by the Python model, the kernel's function and the cache."""
        return type(self), (self.python, self._step, self.cache)

    def __deepcopy__(self, memo: dict) -> CompiledWindModel:
        """A copy with deep copies of the Python model and the cache (the kernel is shared)."""
        return type(self)(deepcopy(self.python, memo), self._step, bytearray(self.cache))

    def __getattr__(self, name: str):
        if name == "python":
            raise AttributeError(name)
        return getattr(self.python, name)

    def start(self, t0: float, h: float, V: float, psi: float) -> tuple[float, ...]:
        """``WindModel.start`` (in Python: once per flight)."""
        return self.python.start(t0, h, V, psi)

    def step(self, t: float, dt: float, h: float, V: float, psi: float) -> tuple[float, ...]:
        """``WindModel.step`` in C (the noise drawn in Python)."""
        m = self.python
        dryden = m.dryden
        return self._step(self._params, m, None if dryden is None else dryden.x, self.cache,
                          m.noise.draw() if m._random else None, t, dt, h, V, psi)


def wind_model(model: WindModel, enabled: bool = True) -> WindModel | CompiledWindModel:
    """The model to step: ``model`` on the compiled kernel when it is enabled, available and
    implements ``model``, else ``model`` itself (``common.kernels``)."""
    kernel = implementing_kernel(model, KERNEL, enabled, unsupported_reason, "wind")
    return model if kernel is None else CompiledWindModel(model, kernel.step)
