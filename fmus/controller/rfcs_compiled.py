"""The restructurable law's compiled path: ``rfcs_kernel.c`` (``RFCSLaw.step`` with the fixed
distributor) as the law's ``step``.

``compiled_rfcs_law(law, enabled)`` gives the law the FMU steps: ``law`` itself, whose ``step``
is the compiled kernel when the kernel is available and implements ``law``
(``unsupported_reason``), otherwise unchanged (the pure-Python reference,
``common.kernels``); ``compiled.compiled_law`` hands an ``RFCSLaw`` here. The kernel reads
and writes the attributes of the law and of its parts (the state stays the Python law's: the
FMU adapter, FMU state save/restore and tests read it as before) and calls the law's own
Python for the rare events whose numpy it does not restate: ``start``, the covariance reset
at a failure, the regression with the RLS update (every ``update_interval``), the guarded
inverse of B'_G (once per update) and the limit handling's reduced solve. So its results are
the Python law's bit for bit (tests/test_compiled_rfcs.py).

The kernel implements every ``RFCSGains`` and ``RFCSConfig`` option but ``allocator`` 1 (the
bounded allocation, scipy's BVLS, and the check of the failed surfaces: those steps run in
Python), on CPython before 3.12: J is the builtin ``sum`` of floats, which 3.12 made a
compensated sum, and the kernel restates 3.11's left-to-right one. A law with an attribute
or a part the kernel does not list, or changed Python source (``VERIFIED_SOURCE``), runs in
Python.
"""

from __future__ import annotations

import numpy as np

from ..common import atmosphere
from ..common.kernels import (
    bind_step,
    configuration_reason,
    float_sum_reason,
    import_kernel,
    isa_parameters,
    pack_parameters,
    shape_reason,
    source_fingerprint,
)
from ..common.surfaces import SPLIT_SURFACES
from . import common, rfcs, rfcs_distributor, rfcs_identification, rfcs_model, rfcs_reference
from .common import CommonConfig
from .rfcs import DERIVATIVE_STEP, FAILED, MEASURED, RFCSConfig, RFCSGains, RFCSLaw
from .rfcs_distributor import Distributor
from .rfcs_model import GENERIC, REGRESSORS, OutputModel
from .rfcs_reference import References, SecondOrderFilters

KERNEL = import_kernel(__package__, "rfcs_kernel")
"""The compiled module, or why it is missing (``common.kernels.import_kernel``)."""
VERIFIED_SOURCE = "819b10e389728cb7b66b13173749d9a4313ebe1d53619114e34b927f51440493"
"""sha256 of the Python source files rfcs_kernel.c restates (rfcs.py, rfcs_reference.py,
rfcs_model.py, rfcs_identification.py, rfcs_distributor.py, common.py and
common/atmosphere.py, ``python_source_fingerprint``); the compiled path runs only while they
match (tests/test_compiled_rfcs.py checks it)."""
_LAW_ATTRIBUTES = frozenset({
    "gains", "cfg", "common", "dist", "model", "T", "time_constants", "eta0", "follow", "allocator", "_g1", "_g2",
    "_measured_rates", "_limit_handling", "refs", "_p0_scale", "_e_limits", "_e_travel", "started", "p_c", "q_c",
    "beta_c", "r_c", "betadot_c", "u_g", "u_cd", "y", "m_r", "J", "on_limit", "identifier", "_theta", "_phi", "_v",
    "_history", "_failed", "_lag", "_change", "_command_gains", "_inverse_at", "step"})
"""The law's attributes (before and after ``start``; ``step``: the compiled path's own)."""
_REFERENCE_ATTRIBUTES = frozenset({"filters", "g_theta", "g_phi", "g_v", "mass", "S", "b", "CL_a", "thrust", "CY",
                                   "theta_ref", "phi_ref", "band", "alpha_released", "v_ref", "alpha0", "cl0"})
_CONFIG_FIELDS = {
    CommonConfig: ("tau_cmd", "tau_beta", "k_beta", "ki_beta", "beta_feedforward", "turn_coordination"),
    RFCSGains: ("g1_alpha", "g2_alpha", "g1_q", "g2_q", "g1_r", "g2_r", "g1_p", "g2_p", "g_theta", "g_phi", "g_v",
                "w_ref_alpha", "w_ref_rate"),
    RFCSConfig: ("p_e", "p_ed", "p_s", "p_a", "p_r", "restructure", "update_interval", "svf_lambda", "forgetting",
                 "rls_p0", "rls_input_weight", "min_effectiveness", "input_delay", "limit_handling", "s_max",
                 "attitude_band", "singular_cutoff", "measured_rates", "allocator"),
}
"""The fields of each configuration the kernel was written for; one with other fields runs in Python."""


def python_source_fingerprint() -> str | None:
    """The fingerprint of the Python code the kernel restates (None: source unreadable)."""
    return source_fingerprint(rfcs, rfcs_reference, rfcs_model, rfcs_identification, rfcs_distributor, common,
                              atmosphere)


_FINGERPRINT = python_source_fingerprint()
"""Taken at import: the FMU's extraction folder (the source files) may be gone later."""


def _shape_reason(law: RFCSLaw) -> str | None:
    """Why the law's configurations and parts are not those the kernel restates (None: they are)."""
    reason = configuration_reason((law.common, law.gains, law.cfg), _CONFIG_FIELDS)
    if reason is not None:
        return reason
    if (len(SPLIT_SURFACES), len(GENERIC), len(REGRESSORS)) != (5, 4, 6) or (len(MEASURED), len(FAILED)) != (5, 5):
        return "vector sizes"
    parts = ((law.dist, Distributor), (law.model, OutputModel), (law.refs, References),
             (law.refs.filters, SecondOrderFilters))
    for part, kind in parts:
        if type(part) is not kind:
            return f"part {type(part).__name__}"
    if law.dist.P.shape != (5, 4) or len(law.refs.filters.omega) != 4:
        return "distributor or reference sizes"
    return shape_reason(law.refs, References, _REFERENCE_ATTRIBUTES, "references")


def unsupported_reason(law: RFCSLaw) -> str | None:
    """Why the kernel cannot step ``law`` (None: it can)."""
    reason = shape_reason(law, RFCSLaw, _LAW_ATTRIBUTES, "law")
    if reason is not None:
        return reason
    if law.cfg.allocator != 0:
        return f"allocator {law.cfg.allocator} (the bounded allocation runs in Python)"
    if law.reads_reset:
        return f"reads_reset {law.reads_reset}"
    reason = _shape_reason(law)
    if reason is not None:
        return reason
    if (reason := float_sum_reason()) is not None:
        return reason
    if _FINGERPRINT != VERIFIED_SOURCE:
        return "a restructurable-law source file changed since rfcs_kernel.c was verified against it"
    return None


def _distributor_parameters(dist: Distributor) -> list[float]:
    """P by rows, the limits, the shared inputs, the shared rows and each own input's clip."""
    shared = [1.0 if sh else 0.0 for sh in dist._shared]
    rows = [1.0 if i in dist._shared_rows else 0.0 for i in range(len(SPLIT_SURFACES))]
    clips = [value for j in range(len(GENERIC)) for value in dist._clips.get(j, (0.0, 0.0))]
    return [*np.asarray(dist.P, dtype=float).ravel(), *dist._lower, *dist._upper, *shared, *rows, *clips]


def kernel_parameters(law: RFCSLaw) -> bytes:
    """The kernel's parameter block of ``law``: every constant its step reads, in the order of
    rfcs_kernel.c's enum."""
    m, r = law.model, law.refs
    frame = [common.V_MIN, atmosphere.G0, law.common.tau_cmd, law.common.tau_beta, law.T, DERIVATIVE_STEP,
             1.0 if law._measured_rates else 0.0, 1.0 if law._limit_handling else 0.0]
    model = [m.S, m.b, m.c, m.m, m.Ixx, m.Iyy, m.Izz, m.Ixz, m.i11, m.i13, m.i33, m.thrust]
    refs = [r.g_theta, r.g_phi, r.g_v, r.mass, r.S, r.b, r.CL_a, r.thrust, r.band, *r.CY, *r.filters.omega]
    return pack_parameters(frame + model + refs + list(law._g1) + list(law._g2) + list(law.time_constants)
                           + _distributor_parameters(law.dist) + isa_parameters())


def compiled_rfcs_law(law: RFCSLaw, enabled: bool = True) -> RFCSLaw:
    """``law``, stepping in the compiled kernel when it is enabled, available and implements
    ``law`` (its ``step`` then is the kernel's), else unchanged (``common.kernels``)."""
    return bind_step(law, KERNEL, enabled, unsupported_reason, kernel_parameters, f"controller {law.name}")
