"""The identifier's compiled path: ``identifier_kernel.c`` (the whole of
``IdentifierModel.step_signals``) as the model's ``step_signals``.

``identifier_model(model, enabled, log)`` gives the model the FMU steps: ``model`` made a
:class:`CompiledIdentifierModel` (its ``step_signals`` one C call per step) when the compiled
kernel is available and implements ``model`` (``unsupported_reason``), otherwise ``model``
itself (the pure-Python reference, ``common.kernels``; ``log`` is told why). The kernel works on
the model's own numpy arrays and attributes (bound once, ``bind``), so everything that reads
the model (the FMU adapter, FMU state save/restore, tests) sees the Python model's state; the
rare events (the monitors' exact re-summation, the end of the calibration window, a reset) run
the model's own Python methods.

Exactness: every elementwise operation is the Python code's, in its order, bit for bit; the
dot products (numpy's vecmat and vecdot, through OpenBLAS) are plain sums in index order in C,
so a sum may differ from numpy's in its last bits, and the estimates, innovations and
covariances follow within the bound tests/test_compiled_identifier.py measures over the
validation flight (docs/architecture.md#compiled-kernels).

The kernel implements exactly today's identifier (model.py, filters.py, excitation.py, rls.py,
monitors.py, normalization.py, reconstruction.py, common/atmosphere.py: ``VERIFIED_SOURCE``):
a model with another type, an attribute the kernel does not list or another channel layout
runs in Python.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from types import ModuleType
from typing import Any

from ..common import atmosphere
from ..common.kernels import (
    import_kernel,
    isa_parameters,
    mode,
    pack_parameters,
    select_kernel,
    shape_reason,
    source_fingerprint,
    unsupported,
)
from . import excitation, filters, model, monitors, normalization, reconstruction, rls
from .excitation import RegressorGate
from .filters import IdentificationFilters
from .model import _EST_W_IDX, _METRIC_KIND, REPORT_KINDS, IdentifierModel
from .monitors import InnovationMonitors
from .normalization import NoiseVariance
from .rls import BatchRLS

KERNEL = import_kernel(__package__, "identifier_kernel")
"""The compiled module, or why it is missing (``common.kernels.import_kernel``)."""
VERIFIED_SOURCE = "290aaf6fec5510850fb260cbcf5cbb295ad4ede73de1e137d0c8a07f18d9c42d"
"""sha256 of the Python source files identifier_kernel.c restates (``python_source_fingerprint``);
the compiled path runs only while they match (tests/test_compiled_identifier.py checks it)."""
CHANNEL_LAYOUT = (("X", "Y", "Z", "L", "M", "N"), 6)
"""The channels and the padded regressor length whose formulas (``reconstruction._rows``) the
kernel states."""
ARRAYS: tuple[tuple[str, str], ...] = (
    ("OUT", "_out"), ("M2", "filters.M2"), ("RESIDUAL2", "_residual2"), ("NU", "_nu"), ("W", "filters.rls.W"),
    ("LAM", "filters.rls.lam"), ("P0", "filters.rls.P0"), ("P0_LAM", "filters.rls._P0_lam"),
    ("FORGET", "filters.rls._forget"), ("S_OVER_LAMBDA", "filters.rls.s_over_lambda"),
    ("MASK", "filters.rls.mask"), ("WALK_RATE", "filters._walk_rate"), ("MEASURED", None),
    ("LP", "filters.gate.lp"), ("NOISE2", "filters.gate.noise2"), ("PREV", "filters.gate._prev"),
    ("EXCITED", "filters.gate.excited"), ("ACTIVE", "filters.gate.active"), ("SHIFT", "filters.gate.shift"),
    ("UNGATED", "filters.gate._ungated"), ("RING", "monitors.ring"), ("SUMS", "monitors.sums"),
    ("SCALE", "monitors._scale"), ("VAR", "noise.var"), ("ARMED", "_armed"), ("REARM", "_rearm"),
    ("REARM_AT", "_rearm_at"), ("LAST_RESET", "_last_reset"), ("CONTROL", "_control"), ("PEAK", "peak"),
    ("FACTOR", "_factor"), ("FLOOR", "_floor"), ("AUTO", "_auto"), ("GIVEN", "_given"))
"""The arrays the kernel binds, in the order of identifier_kernel.c's ARRAYS: its name there and
the model's attribute path (None: ``filters._MEASURED``, a module constant)."""
_ATTRIBUTES = {
    IdentifierModel: frozenset({
        "_M", "_V_min", "_a_priori", "_all_auto", "_armed", "_auto", "_cal", "_calibrated", "_control",
        "_deflections", "_disarmed", "_factor", "_floor", "_given", "_holdoff", "_last_reset", "_metric_row",
        "_normalized", "_nu", "_out", "_qbar_ref", "_rearm", "_rearm_at", "_reconstruction", "_residual2",
        "_t_first", "_t_last", "_views", "_weighting", "constants", "deflection_delay", "fault_detected",
        "fault_events", "filters", "monitor", "monitors", "noise", "peak", "reset_count", "reset_times", "resets",
        "settings", "updates"}),
    IdentificationFilters: frozenset({"M2", "_leak", "_leak_walk", "_t_diffused", "_t_gate", "_walk", "_walk_rate",
                                      "_walking", "_z", "det", "gate", "rls", "two_filters"}),
    BatchRLS: frozenset({"P0", "W", "_P0_lam", "_P0_used", "_P_init", "_factors", "_forget", "_g_ext", "_outer",
                         "_outer_factors", "_per_entry", "_u", "_used_diagonal", "_views", "forgetting", "lam",
                         "mask", "n", "s_over_lambda"}),
    RegressorGate: frozenset({"_prev", "_ungated", "active", "excited", "lp", "noise2", "noise_tau", "on", "samples",
                              "shift", "snr2", "tau"}),
    InnovationMonitors: frozenset({"C", "_gather", "_gathered", "_mean", "_scale", "_since_recompute", "_views",
                                   "_windows", "i", "k_gap", "length", "n_av", "ring", "sums", "window"}),
    NoiseVariance: frozenset({"_sample", "floor2", "samples", "tau", "tau_rise", "var"}),
}
"""The instance attributes of the model and of each of its parts that the kernel knows."""


def python_source_fingerprint() -> str | None:
    """The fingerprint of the Python code the kernel restates (None: source unreadable)."""
    return source_fingerprint(model, filters, excitation, rls, monitors, normalization, reconstruction, atmosphere)


_FINGERPRINT = python_source_fingerprint()
"""Taken at import: the FMU's extraction folder (the source files) may be gone later."""


def _parts(m: IdentifierModel) -> tuple[Any, ...]:
    """The model's parts the kernel reads, in the order of ``_ATTRIBUTES``."""
    f = m.filters
    return m, f, f.rls, f.gate, m.monitors, m.noise


def unsupported_reason(m: IdentifierModel) -> str | None:
    """Why the kernel cannot step ``m`` (None: it can)."""
    if type(m) is not IdentifierModel:
        return f"model type {type(m).__name__}"
    for part, (kind, attributes) in zip(_parts(m), _ATTRIBUTES.items()):
        reason = shape_reason(part, kind, attributes, kind.__name__)
        if reason is not None:
            return reason
    if (reconstruction.CHANNEL_NAMES, reconstruction.NPAR) != CHANNEL_LAYOUT:
        return f"channels {', '.join(reconstruction.CHANNEL_NAMES)} with {reconstruction.NPAR} regressors"
    if _FINGERPRINT != VERIFIED_SOURCE:
        return "an identifier source file changed since identifier_kernel.c was verified against it"
    return None


def _flags(m: IdentifierModel) -> list[float]:
    """The switches and sizes of the parameter block (its first entries)."""
    f = m.filters
    source = REPORT_KINDS.index(_METRIC_KIND.get(m.monitor, "acorr"))
    switches = (f.gate.on, f.two_filters, f._walking, f._leak, m._weighting, m._normalized, m._a_priori, m.monitor,
                source, m._metric_row, m.deflection_delay, f.rls.forgetting, m._all_auto)
    return [len(reconstruction.CHANNEL_NAMES), f.rls.W.shape[0], reconstruction.NPAR, *map(float, switches)]


def kernel_parameters(m: IdentifierModel) -> bytes:
    """The kernel's parameter block of ``m``: every constant its step reads, in the order of
    identifier_kernel.c's enum, then the flat indices of the published estimates in W."""
    gate, mon, noise = m.filters.gate, m.monitors, m.noise
    times = [m._V_min, *m._cal, m._holdoff, gate.snr2, gate.tau, gate.noise_tau, noise.tau, noise.tau_rise,
             noise.floor2, normalization.CLIP]
    ring = [len(mon.ring), *mon._windows, mon.k_gap, mon.length]
    air = isa_parameters()
    return pack_parameters(_flags(m) + times + ring + list(m._reconstruction) + air + [len(_EST_W_IDX), *_EST_W_IDX])


def _array(m: IdentifierModel, path: str | None):
    """The array of ``m`` at the attribute ``path`` of ``ARRAYS``."""
    if path is None:
        return filters._MEASURED
    return functools.reduce(getattr, path.split("."), m)


def bind(kernel, m: IdentifierModel) -> Callable[..., bool]:
    """``m.step_signals`` in the compiled ``kernel``, bound to ``m``'s own arrays and parts."""
    f = m.filters
    binding = kernel.bind(kernel_parameters(m), tuple(_array(m, path) for _, path in ARRAYS),
                          (f, f.gate, m.monitors, m.noise))
    return functools.partial(kernel.step, binding, m)


class CompiledIdentifierModel(IdentifierModel):
    """An ``IdentifierModel`` whose ``step_signals`` is the compiled kernel's (an instance
    attribute, bound to its own state); every other method is the Python model's. A copy (FMU
    state save/restore, pickle) binds the copy's state again, or steps in Python where the
    kernel is missing."""

    def __getstate__(self) -> dict[str, Any]:
        state = super().__getstate__()
        state.pop("step_signals", None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        super().__setstate__(state)
        if not isinstance(KERNEL, str):
            self.step_signals = bind(KERNEL, self)


def identifier_model(m: IdentifierModel, enabled: bool = True,
                     log: Callable[[str], None] | None = None) -> IdentifierModel:
    """``m``, stepping in the compiled kernel when it is enabled, available and implements ``m``
    (then ``m`` is made a :class:`CompiledIdentifierModel`), else unchanged (``common.kernels``);
    ``log`` (if given) is told why an enabled kernel is not used."""
    found = current_kernel()
    kernel = select_kernel(found, enabled)
    if kernel is None:
        if enabled and isinstance(found, str) and mode() != "python" and log is not None:
            log(f"identifier: the Python model runs: {found}")
        return m
    reason = unsupported_reason(m)
    unsupported(reason, "identifier")
    if reason is not None:
        if log is not None:
            log(f"identifier: the Python model runs: the compiled kernel does not implement this model ({reason})")
        return m
    return compiled_model(m, kernel)


def current_kernel() -> ModuleType | str:
    """:data:`KERNEL`, looked up again while it is missing from the master's package
    (``ftfc_fmus``): a Dask worker puts its client's module into the cache after this module
    was imported (``kernels.install_cached_modules``). An FMU's bundle is not looked up again."""
    global KERNEL
    if isinstance(KERNEL, str) and __package__.partition(".")[0] == "ftfc_fmus":
        KERNEL = import_kernel(__package__, "identifier_kernel")
    return KERNEL


def compiled_model(m: IdentifierModel, kernel) -> CompiledIdentifierModel:
    """``m`` made a :class:`CompiledIdentifierModel` stepping in ``kernel`` (the compiled
    module; ``identifier_model`` checks first that it implements ``m``)."""
    m.__class__ = CompiledIdentifierModel
    m.step_signals = bind(kernel, m)
    return m


def runs_compiled(m: IdentifierModel) -> bool:
    """True if ``m`` steps in the compiled kernel (``identifier_model``)."""
    return "step_signals" in vars(m)
