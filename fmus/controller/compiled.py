"""The controllers' compiled path: ``controller_kernel.c`` (the whole step of the PI, the
ANDI, the INDI, the ANSC and the SAMI law: ``RateLaw.step`` with the law's surfaces) as the
law's ``step``.

``compiled_law(law, enabled)`` gives the law the FMU steps: ``law`` itself, whose ``step`` is
the compiled kernel when the kernel is available and implements ``law``
(``unsupported_reason``), otherwise unchanged (the pure-Python reference,
``common.kernels``). The kernel reads and writes the law's own attributes (the state stays
the Python law's: the FMU adapter, FMU state save/restore and tests read it as before) and
calls the law's Python ``start`` and ``reset_integrators`` for those rare events. Its
results are the Python law's bit for bit (tests/test_compiled_controllers.py).

The kernel implements exactly today's PI and ANDI laws with the time engagement, the INDI law
(every ``INDIConfig`` option: the filters, ``u0_delay``, ``measured_acceleration``), and on
CPython before 3.12 the ANSC law (every ``ANSCGains`` and ``NetworkConfig`` option) and the
SAMI law (every ``SAMIGains`` and ``AdaptationConfig`` option: the tracking and prediction
update laws with their dead zones and projections, hedging or freezing, the servo regressor,
both acceleration sources, the filter, both prediction delays, ``adapt`` false): ANSC's and
SAMI's Python sum floats with the builtin ``sum``, which 3.12 made a compensated sum, and the
kernel restates 3.11's left-to-right one (from 0.0, in SAMI's ``SUM_ORDER``). A law of another
type, with an attribute the kernel does not list (SAMI's adaptation, servo and measurement
included), ANDI's ``engage_on_convergence``, or changed Python source (``VERIFIED_SOURCE``)
runs in Python.

The H2 landing law is no ``RateLaw``: it has a kernel of its own, ``h2_kernel.c`` with
``h2_compiled`` (to a stated bound), to which ``compiled_law`` and ``unsupported_reason`` hand
an ``H2Law``.
"""

from __future__ import annotations

import sys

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
from . import (
    andi,
    ansc,
    common,
    h2_compiled,
    indi,
    inversion_error,
    onboard_model,
    pi,
    rotational,
    sami,
    sami_prediction,
)
from .andi import GUARDED, MOMENT_ESTIMATES, ANDILaw, EffectivenessGuard, GuardConfig
from .ansc import AXIS_SURFACES, ANSCGains, ANSCLaw, NetworkConfig
from .common import CommonConfig, RateLaw
from .h2 import H2Law
from .indi import INDIConfig, INDILaw
from .inversion_error import InversionError
from .onboard_model import DA, DE, DR, OnboardModel, RateDifference, ServoLag
from .pi import PIGains, PILaw
from .rotational import RateLoopGains
from .sami import SUM_ORDER, Adaptation, AdaptationConfig, SAMIGains, SAMILaw
from .sami_prediction import AccelerationMeasurement

KERNEL = import_kernel(__package__, "controller_kernel")
"""The compiled module, or why it is missing (``common.kernels.import_kernel``)."""
VERIFIED_SOURCE = "c0b49ba10377bb4874be4cb37c8c55bf5c947c32ba4bef7024d3655bdfaa8824"
"""sha256 of the Python source files controller_kernel.c restates (common.py, pi.py,
rotational.py, andi.py, indi.py, ansc.py, inversion_error.py, onboard_model.py,
common/atmosphere.py, sami.py and sami_prediction.py,
``python_source_fingerprint``); the compiled path runs only while they match
(tests/test_compiled_controllers.py checks it)."""
LAWS = {PILaw: 0.0, ANDILaw: 1.0, INDILaw: 2.0, ANSCLaw: 3.0, SAMILaw: 4.0}
"""The law types the kernel implements, with their code in the parameter block (P_LAW)."""
_RATE_LAW_ATTRIBUTES = frozenset({
    "config", "aircraft", "de_lim", "da_lim", "dr_lim", "started", "_reset_prev", "_h", "_g_cmd", "_g_beta",
    "p_c", "q_c", "beta_c", "pdot_c", "qdot_c", "betadot_c", "r_c", "i_p", "i_q", "i_r", "i_beta",
    "de", "da", "dr", "resets"})
_ATTRIBUTES = {
    PILaw: _RATE_LAW_ATTRIBUTES | {"gains", "_int_sign"},
    ANDILaw: _RATE_LAW_ATTRIBUTES | {"gains", "pi_gains", "engage_config", "model", "guard", "engaged",
                                     "engage_at", "_conv_ref", "_conv_since", "_int_sign", "_cmd"},
    INDILaw: _RATE_LAW_ATTRIBUTES | {"gains", "indi", "model", "_coef", "_coef_h", "xf", "_u_hist",
                                     "_effectiveness", "_w_prev", "wdot0", "u0"},
    ANSCLaw: _RATE_LAW_ATTRIBUTES | {"gains", "network", "model", "derivatives", "_axis_limits", "_axis_gains",
                                     "weights", "s", "nu_nn", "nu_s", "nu", "prediction_error", "inversion_error"},
    SAMILaw: _RATE_LAW_ATTRIBUTES | {"gains", "adapt_config", "_ndi", "lam", "model", "derivatives", "adaptation",
                                     "y", "_unlimited", "servo", "y_known", "_w_r_prev", "kh", "_cmd", "measurement",
                                     "eps"},
}
_INVERSION_ERROR_ATTRIBUTES = frozenset({"_difference", "_prev", "delta"})
_GUARD_ATTRIBUTES = frozenset({"config", "priors", "accepted", "rejections", "_bounds"})
_SAMI_PARTS = {"adaptation": (Adaptation, frozenset({"config", "P", "gamma_e", "gamma_d", "e_limits", "C", "D", "E",
                                                     "frozen"})),
               "servo": (ServoLag, frozenset({"bandwidth", "_h", "_g", "position", "previous"})),
               "measurement": (AccelerationMeasurement, frozenset({"filter_bandwidth", "_gf", "_filtered",
                                                                   "_difference", "_a_prev", "_b_prev", "_h",
                                                                   "_primed"}))}
"""SAMI's parts the kernel reads and writes, with their types and instance attributes."""
_CONFIG_FIELDS = {CommonConfig: ("tau_cmd", "tau_beta", "k_beta", "ki_beta", "beta_feedforward",
                                 "turn_coordination"),
                  PIGains: ("kp_da", "ki_da", "kp_de", "ki_de", "kp_dr", "ki_dr"),
                  RateLoopGains: ("kp_p", "ki_p", "kp_q", "ki_q", "kp_r", "ki_r", "feedforward"),
                  GuardConfig: ("floor", "ceiling", "cross_ratio"),
                  INDIConfig: ("Cl_da", "Cl_dr", "Cm_de", "Cn_da", "Cn_dr", "filter_wn", "filter_zeta", "u0_delay",
                               "measured_acceleration"),
                  ANSCGains: ("K_p", "K_q", "K_r", "h_p", "h_q", "h_r", "eps_p", "eps_q", "eps_r", "gamma_p", "gamma_q",
                              "gamma_r", "eta_p", "eta_q", "eta_r", "compensation", "composite", "k_eps_p", "k_eps_q",
                              "k_eps_r", "eps_dead"),
                  NetworkConfig: ("width", "bias", "p_scale", "q_scale", "r_scale", "beta_scale", "pdot_scale",
                                  "qdot_scale"),
                  SAMIGains: ("kh_p", "lam_p", "kh_q", "lam_q", "kh_r", "lam_r", "feedforward"),
                  AdaptationConfig: ("adapt", "wn_e", "u_ref", "gamma_ca", "q_p", "q_q", "q_r", "d_min", "d_max",
                                     "ca_bound", "freeze_on_saturation", "hedge_saturation", "servo_regressor",
                                     "dead_zone", "dead_zone_r", "prediction", "prediction_rate", "prediction_filter",
                                     "prediction_delay", "measured_acceleration", "dead_zone_prediction")}
"""The fields of each configuration the kernel reads (PIGains and RateLoopGains in the order of
its parameter block); a configuration with other fields runs in Python."""


def python_source_fingerprint() -> str | None:
    """The fingerprint of the Python code the kernel restates (None: source unreadable)."""
    return source_fingerprint(common, pi, rotational, andi, indi, ansc, inversion_error, onboard_model, atmosphere,
                              sami, sami_prediction)


_FINGERPRINT = python_source_fingerprint()
"""Taken at import: the FMU's extraction folder (the source files) may be gone later."""


def _configuration_reason(law: RateLaw) -> str | None:
    configs = [law.config, law.gains] + ([law.pi_gains, law.guard.config] if isinstance(law, ANDILaw) else [])
    if isinstance(law, INDILaw):
        configs.append(law.indi)
    if isinstance(law, ANSCLaw):
        configs.append(law.network)
    if isinstance(law, SAMILaw):
        configs += [law.adapt_config, law._ndi]
    return configuration_reason(configs, _CONFIG_FIELDS)


def _ansc_reason(law: ANSCLaw) -> str | None:
    """Why the kernel cannot step the ANSC law ``law`` beyond its attributes (None: it can)."""
    if (reason := float_sum_reason()) is not None:
        return reason
    if (DE, DA, DR) != (0, 1, 2) or AXIS_SURFACES != (DA, DE, DR):
        return "surface order"
    error = law.inversion_error
    if type(error) is not InversionError or set(vars(error)) != _INVERSION_ERROR_ATTRIBUTES:
        return f"inversion error {type(error).__name__}"
    if type(error._difference) is not RateDifference or set(vars(error._difference)) != {"previous"}:
        return "inversion error's rate difference"
    if [len(w) for w in law.weights] != [8, 6, 8]:
        return "network sizes"
    return None


def _sami_reason(law: SAMILaw) -> str | None:
    """Why the kernel cannot step the SAMI law ``law`` beyond its attributes (None: it can)."""
    if (reason := float_sum_reason()) is not None:
        return reason
    if (DE, DA, DR) != (0, 1, 2) or sorted(SUM_ORDER) != [0, 1, 2]:
        return "surface order"
    for name, (kind, attributes) in _SAMI_PARTS.items():
        part = getattr(law, name)
        if type(part) is not kind or set(vars(part)) != attributes:
            return f"{name} {type(part).__name__}"
    if law.adaptation.config is not law.adapt_config:
        return "adaptation's configuration"
    difference = law.measurement._difference
    if type(difference) is not RateDifference or set(vars(difference)) != {"previous"}:
        return "measurement's rate difference"
    return None


def unsupported_reason(law: RateLaw) -> str | None:
    """Why the kernel cannot step ``law`` (None: it can; the H2 law: ``h2_compiled``'s)."""
    kind = type(law)
    if kind is H2Law:
        return h2_compiled.unsupported_reason(law)
    if kind not in LAWS:
        return f"law type {kind.__name__}"
    reason = shape_reason(law, kind, _ATTRIBUTES[kind], "law")
    if reason is not None:
        return reason
    if law.reads_reset != (kind not in (ANSCLaw, SAMILaw)):        # ANSC and SAMI have no reset input
        return f"reads_reset {law.reads_reset}"
    reason = _configuration_reason(law)
    if reason is not None:
        return reason
    if kind in (ANDILaw, INDILaw, ANSCLaw, SAMILaw) and type(law.model) is not OnboardModel:
        return f"on-board model {type(law.model).__name__}"
    if kind is ANSCLaw:
        reason = _ansc_reason(law)
        if reason is not None:
            return reason
    if kind is SAMILaw:
        reason = _sami_reason(law)
        if reason is not None:
            return reason
    if kind is ANDILaw:
        if type(law.guard) is not EffectivenessGuard or set(vars(law.guard)) - _GUARD_ATTRIBUTES:
            return f"guard {type(law.guard).__name__}"
        if law.engage_config.engage_on_convergence:
            return "engage_on_convergence"
    if _FINGERPRINT != VERIFIED_SOURCE:
        return "a controller source file changed since controller_kernel.c was verified against it"
    return None


def _rate_loop_parameters(law: RateLaw) -> list[float]:
    """The rate-loop gains (ANDI, INDI; SAMI's equivalent NDI gains) and the on-board model
    (ANDI, INDI, ANSC, SAMI) of an inversion law (zeros where a law has none: never read)."""
    gains = [0.0] * 7
    if isinstance(law, (ANDILaw, INDILaw, SAMILaw)):
        g = law._ndi if isinstance(law, SAMILaw) else law.gains
        gains = [g.kp_p, g.ki_p, g.kp_q, g.ki_q, g.kp_r, g.ki_r, 1.0 if g.feedforward else 0.0]
    if not isinstance(law, (ANDILaw, INDILaw, ANSCLaw, SAMILaw)):
        return gains + [0.0] * 7
    m = law.model
    return gains + [m.S, m.b, m.c, m.Ixx, m.Iyy, m.Izz, m.Ixz]


def _andi_parameters(law: RateLaw) -> list[float]:
    """The ANDI part of the parameter block (zeros for the other laws: never read)."""
    if not isinstance(law, ANDILaw):
        return [0.0] * (1 + 9 + 3)
    guard = law.guard
    bounds = [value for bound in guard._bounds for value in bound]
    cross = [guard.priors[GUARDED[3]], guard.priors[GUARDED[4]], guard.config.cross_ratio]
    return [law.engage_config.andi_engage_time] + bounds + cross


def _indi_parameters(law: RateLaw) -> list[float]:
    """The INDI part of the parameter block: the law's effectiveness (Cm_de, Cl_da, Cl_dr,
    Cn_da, Cn_dr) and filter (zeros for the other laws: never read)."""
    if not isinstance(law, INDILaw):
        return [0.0] * (5 + 3)
    c = law.indi
    return [*law._effectiveness, c.filter_wn, c.filter_zeta, 1.0 if c.measured_acceleration else 0.0]


def _ansc_parameters(law: RateLaw) -> list[float]:
    """The ANSC part of the parameter block: the per-axis gains, the switches, the network,
    the inverse inertia, the axes' surface limits and indices and the data file's derivatives
    (SAMI: the inverse inertia and the derivatives alone; zeros for the other laws and parts:
    never read)."""
    if isinstance(law, SAMILaw):
        inverse = [value for row in law.model.inertia_inverse for value in row]
        derivatives = [getattr(law.derivatives, name) for name in MOMENT_ESTIMATES]
        return [0.0] * (18 + 3 + 8) + inverse + [0.0] * (6 + 3) + derivatives
    if not isinstance(law, ANSCLaw):
        return [0.0] * (18 + 3 + 8 + 9 + 6 + 3 + 16)
    g, n = law.gains, law.network
    gains = [value for axis in law._axis_gains for value in axis]
    switches = [1.0 if g.compensation else 0.0, 1.0 if g.composite else 0.0, g.eps_dead]
    network = [getattr(n, name) for name in _CONFIG_FIELDS[NetworkConfig]]
    inverse = [value for row in law.model.inertia_inverse for value in row]
    limits = [value for pair in law._axis_limits for value in pair]
    derivatives = [getattr(law.derivatives, name) for name in MOMENT_ESTIMATES]
    return gains + switches + network + inverse + limits + list(AXIS_SURFACES) + derivatives


def _sami_parameters(law: RateLaw) -> list[float]:
    """The SAMI part of the parameter block: lambda, -A_h, the adaptation's constants, the
    surfaces' sum order, the configuration's values and the servo and filter bandwidths
    (zeros for the other laws: never read)."""
    if not isinstance(law, SAMILaw):
        return [0.0] * (6 * 3 + 6 + 16 + 2)
    ad, c = law.adaptation, law.adapt_config
    limits = [value for pair in ad.e_limits for value in pair]
    values = [c.u_ref ** 2 if name == "u_ref" else getattr(c, name)         # the update law's u_ref ** 2
              for name in _CONFIG_FIELDS[AdaptationConfig] if name not in _SAMI_TRIM_ONLY]
    return [*law.lam, *law.kh, *ad.P, *ad.gamma_e, *ad.gamma_d, *limits, *SUM_ORDER, *values,
            law.measurement.filter_bandwidth, law.servo.bandwidth]


_SAMI_TRIM_ONLY = ("wn_e", "q_p", "q_q", "q_r", "prediction_filter")
"""AdaptationConfig fields the kernel does not read: used at construction only (in the
adaptation's constants P, gamma_e, gamma_d and the measurement's filter bandwidth)."""


def kernel_parameters(law: RateLaw) -> bytes:
    """The kernel's parameter block of ``law``: every constant its step reads, in the order of
    controller_kernel.c's enum."""
    c = law.config
    frame = [LAWS[type(law)], 1.0 if law.reads_reset else 0.0, c.tau_cmd, c.tau_beta, c.k_beta, c.ki_beta,
             1.0 if c.beta_feedforward else 0.0, 1.0 if c.turn_coordination else 0.0, atmosphere.G0, common.V_MIN,
             *law.de_lim, *law.da_lim, *law.dr_lim]
    pi_gains = law.pi_gains if isinstance(law, ANDILaw) else law.gains if isinstance(law, PILaw) else None
    gains = [0.0 if pi_gains is None else getattr(pi_gains, name) for name in _CONFIG_FIELDS[PIGains]]
    air = isa_parameters()
    return pack_parameters(frame + gains + _rate_loop_parameters(law) + _andi_parameters(law)
                           + _indi_parameters(law) + _ansc_parameters(law) + _sami_parameters(law) + air)


def compiled_law(law: RateLaw, enabled: bool = True) -> RateLaw:
    """``law``, stepping in the compiled kernel when it is enabled, available and implements
    ``law`` (its ``step`` then is the kernel's), else unchanged (``common.kernels``). The H2
    law and the restructurable law have kernels of their own (``h2_compiled``,
    ``rfcs_compiled``). A law type no kernel has a step for (not in ``LAWS``, nor H2 or RFCS)
    is unchanged in every mode, ``FTFC_KERNELS=compiled`` included: it has no compiled path
    to require."""
    if type(law) is H2Law:
        return h2_compiled.compiled_law(law, enabled)
    rfcs = sys.modules.get(f"{__package__}.rfcs")     # loaded where an RFCSLaw exists; not imported here
    if rfcs is not None and type(law) is rfcs.RFCSLaw:  # (rfcs pulls scipy in, which the other FMUs need not load)
        from .rfcs_compiled import compiled_rfcs_law

        return compiled_rfcs_law(law, enabled)
    if type(law) not in LAWS:
        return law
    return bind_step(law, KERNEL, enabled, unsupported_reason, kernel_parameters, f"controller {law.name}")


def runs_compiled(law: RateLaw) -> bool:
    """True if ``law`` steps in the compiled kernel (``compiled_law``)."""
    return "step" in vars(law)
