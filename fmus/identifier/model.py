"""Identifier model: six RLS channels, innovation monitors, covariance resets (no FMI).

:class:`IdentifierModel` is what Identifier.fmu runs once per communication step and what
``offline.reidentify`` runs over a recorded flight. One :meth:`IdentifierModel.step` is

1. coefficient reconstruction and regressors (``reconstruction.measurements``), skipped
   (nothing changes) while V < V_min or an input is not finite;
2. one RLS update of the six channels X, Y, Z, L, M, N as a batch (``rls.BatchRLS``), in
   two filters on the same samples: the estimator (published estimates, plain RLS) and, in
   threshold_mode 1 with its own settings, the detection filter (random walk, the gate's
   noise information given back), whose innovations the monitors watch;
3. the innovation of each channel pushed into the three monitors (``monitors``);
4. threshold calibration inside the calibration window; after it, a channel whose selected
   metric exceeds its threshold gets its covariance reset (in both filters; estimates kept), once per
   event: after a reset the channel is re-armed only when the hold-off time has passed AND
   its metric has come back to ``rearm_level`` x the threshold.

Every setting is a named parameter (:data:`PARAMETERS`, the same names as the FMU's
parameters); :func:`settings` fills defaults and validates, raising
:class:`SettingsError` with the parameter name and value.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from ..common.aircraft import citation
from ..common.contract import CHANNELS, CONTROL_CHANNELS, ESTIMATES
from ..common.parameters import Param
from .excitation import RegressorGate
from .monitors import MONITOR_NAMES, InnovationMonitors
from .normalization import NoiseVariance, threshold
from .reconstruction import CHANNEL_NAMES, NPAR, air_density, constants, measurements_into, reconstruction_constants
from .rls import BatchRLS, vecdot
from .views import KeepsViews

DEFAULT_MONITOR = 3
"""Windowed variance (eq. 1.11) of the normalized innovation: it ignores the slowly varying
bias a model error gives in turns (the moving average of squares, the calibrated mode's choice
in the monitor study, counts it); see docs/identifier.md, "False-alarm-rate thresholds"."""

GATED_CHANNELS = ("Y", "L", "M", "N")
"""Channels whose regressors pass the excitation gate (excitation.py). Not X and Z: their
truth is not linear in their regressors (wind-axis lift and drag), their residual is a
manoeuvre-correlated model error, and withholding the unexcited alpha information moved that
error into the arming time (Z reset at 30.01 s on tests/data/new_user.toml with the gate)."""

DEFAULT_PROCESS_NOISE = 0.0
"""Random-walk growth of the estimator's P per second (P units): off, plain RLS. A walk (30 /s)
silences the monitors but leaves Cl_da 8 % off on the open-loop identification flight (plain
RLS: within 5 %), so it lives in the detection filter instead (``detection_process_noise``)."""

DEFAULT_NOISE_RISE_TIME = 5.0
"""Time constant [s] of the noise-variance estimate when a sample is above it: the monitors
then compare an innovation with the recent noise level (docs/identifier.md)."""

DEFAULT_DETECTION_P0 = 1.0e6
DEFAULT_DETECTION_PROCESS_NOISE = 50.0
DEFAULT_DETECTION_LEAK_COMPENSATION = 1.0
"""The detection filter (docs/identifier.md, "The detection filter"): a second RLS on the same
gated, weighted samples with a wider prior (P0 1e6), a random walk (50 /s) and the information
of the gate's low-passed noise given back, so that its predicted innovation variance covers the
estimates' steps at a manoeuvre; the monitors watch it, the published estimates stay plain
RLS's. The 554 study flights flown with it: 1 false alarm (Y) in 16.7 h, against 571 with the
monitors on the estimator; 554 fresh flights with the target 1e-3: 1 (Y, light turbulence) in
16.7 h, none in the 11.66 h of still air. The cost is the slow failures."""

THRESHOLD_MODES = {0: "calibrated", 1: "false-alarm rate"}
"""Values of the ``threshold_mode`` parameter."""

DEFAULT_THRESHOLD_MODE = 1
"""False-alarm-rate thresholds on the normalized innovation (docs/identifier.md)."""

DEFAULT_REARM_LEVEL = 0.5
"""Re-arming after a reset at half the threshold (hysteresis): a failure's transient that
rings about the threshold for seconds after the reset is one event, not several (one rising
edge of fault_detected per failure; docs/identifier.md, "Re-arming")."""

DEFAULT_FALSE_ALARMS_PER_HOUR = 1.0e-3
"""The target false-alarm rate per channel per flight hour, an upper bound for white noise:
issue 14 asks for no alarm in 10 h, and 6 channels x 10 h x 1e-3 bounds the expected count
at 0.06 (0.01 bounded it at 0.6, a coin toss); docs/identifier.md, "The default target"."""


# Over 60 lines because it is one table (the parameter declarations, read by the FMU, the
# settings check and the docs): split, the table would be in pieces.
def _parameters() -> dict[str, tuple[str, Any, str | None, str]]:
    ac = citation()
    table: dict[str, tuple[str, Any, str | None, str]] = {
        "monitor": ("Integer", DEFAULT_MONITOR, None,
                    "innovation monitor that triggers covariance resets: 0 none, 1 autocorrelation "
                    "(eq. 1.9), 2 moving average of the squared innovation (eq. 1.10), 3 variance (eq. 1.11)"),
        "P0": ("Real", 1.0e4, "1", "initial and reset covariance P0 (P = P0 I)"),
        "process_noise": ("Real", DEFAULT_PROCESS_NOISE, "1/s",
                          "random-walk growth of each parameter's covariance per second, in P's units "
                          "(P += process_noise dt I while below P0; 0: none, plain RLS)"),
        "detection_P0": ("Real", DEFAULT_DETECTION_P0, "1",
                         "threshold_mode 1: initial and reset covariance of the detection filter, the RLS "
                         "whose innovations the monitors watch (equal to P0 with equal process noise: no "
                         "second filter, the monitors watch the estimator)"),
        "detection_process_noise": ("Real", DEFAULT_DETECTION_PROCESS_NOISE, "1/s",
                                    "threshold_mode 1: random-walk growth of the detection filter's covariance "
                                    "per second, in P's units (equal to process_noise with equal P0s: no "
                                    "second filter)"),
        "detection_leak_compensation": ("Real", DEFAULT_DETECTION_LEAK_COMPENSATION, "1",
                                        "threshold_mode 1: factor on the covariance the detection filter gets back, "
                                        "per step, for the information the low-passed noise of an unexcited "
                                        "measured-state regressor carries (1: all of it, 0: none)"),
        "threshold_mode": ("Integer", DEFAULT_THRESHOLD_MODE, None,
                           "0: thresholds calibrated on the calibration window's peak (raw innovation); "
                           "1: monitors on the innovation normalized by its predicted standard deviation, "
                           "thresholds from false_alarms_per_hour"),
        "false_alarms_per_hour": ("Real", DEFAULT_FALSE_ALARMS_PER_HOUR, "1/h",
                                  "threshold_mode 1: target false-alarm rate per channel per flight hour "
                                  "(an upper bound for a correct model with white noise)"),
        "noise_time_constant": ("Real", 120.0, "s",
                                "threshold_mode 1: time constant of the on-line measurement-noise "
                                "variance estimate"),
        "noise_rise_time": ("Real", DEFAULT_NOISE_RISE_TIME, "s",
                            "threshold_mode 1: time constant of the noise variance estimate when a sample "
                            "is above it (samples clipped at 9 sigma^2 once armed)"),
        "excitation_snr": ("Real", 3.0, "1", "excitation gate (Y, L, M, N): a regressor informs the update only "
                           "while it deviates from its low-pass by more than this many noise sd (0: off)"),
        "qbar_weighting": ("Boolean", True, None,
                           "weight each sample's regressors and measurements by its dynamic pressure (over "
                           "the first update's): the coefficients' sensor noise scales as 1/qbar"),
        "excitation_time": ("Real", 0.1, "s", "excitation gate: time constant of the low-passed regressors"),
    }
    for c in CHANNELS:
        table[f"lambda_{c}"] = ("Real", 1.0, "1", f"forgetting factor of channel {c}, in (0, 1]")
    for c in CHANNELS:
        table[f"threshold_fixed_{c}"] = ("Real", 0.0, "1",
                                         f"fixed reset threshold of channel {c} on the selected metric "
                                         "(<= 0: calibrate automatically)")
    table.update({
        "threshold_factor": ("Real", 3.0, "1",
                             "automatic threshold = factor x peak of the metric in the calibration window"),
        "innovation_floor": ("Real", 1.0e-4, "1",
                             "automatic thresholds are at least innovation_floor^2 (RMS innovation "
                             "below which no channel resets)"),
        "calibration_start": ("Real", 5.0, "s", "start of the nominal calibration window"),
        "calibration_end": ("Real", 30.0, "s",
                            "end of the calibration window; resets are armed from then on"),
        "reset_holdoff": ("Real", 2.0, "s", "minimum time between two covariance resets of a channel"),
        "rearm_level": ("Real", DEFAULT_REARM_LEVEL, "1",
                        "after a reset a channel is re-armed once the hold-off has passed and its metric "
                        "is at most rearm_level x its threshold (1: back below the threshold)"),
        "n_av": ("Integer", 50, None, "samples of the moving average of the squared innovation (eq. 1.10)"),
        "window": ("Integer", 50, None, "window length N of the autocorrelation and variance (eq. 1.9, 1.11)"),
        "k_gap": ("Integer", 2, None, "lag of the autocorrelation monitor in samples (eq. 1.9)"),
        "innovation_a_priori": ("Boolean", False, None,
                                "monitor the a-priori innovation z - A theta(k-1) instead of the "
                                "residual z - A theta(k) of eq. 1.12"),
        "deflection_delay": ("Integer", 1, None,
                             "communication steps by which de_m, da_m, dr_m are delayed before use, so "
                             "that they match the deflections behind the airframe's accelerations "
                             "(1: delayed/Jacobi coupling, 0: ordered coupling or consistent data)"),
        "mass": ("Real", ac.mass, "kg", "aircraft mass used in the force coefficients"),
        "V_min": ("Real", 30.0, "m/s", "below this airspeed (or on non-finite inputs) no update is made"),
    })
    for name in ESTIMATES:
        table[f"prior_{name}"] = ("Real", 0.0, "1", f"initial estimate of {name}")
    return table


PARAMETERS: dict[str, Param] = {name: Param(*row) for name, row in _parameters().items()}
"""Every identifier setting: name -> (FMI type, default, unit, description)."""

REPORT_KINDS = ("innov", "metric", "threshold", "acorr", "mavg", "var")
"""Real per-channel outputs, in the row order of :attr:`IdentifierModel.report`."""

REAL_OUTPUTS: tuple[str, ...] = ESTIMATES + tuple(f"{k}_{c}" for k in REPORT_KINDS for c in CHANNEL_NAMES)
"""Names of :meth:`IdentifierModel.real_outputs`, in order."""

_NE = len(ESTIMATES)
_NC = len(CHANNELS)
_MASK = np.array([[i < len(names) for i in range(NPAR)] for names in CHANNELS.values()])
_MEASURED = np.array([[i < len(names) and names[i].split("_", 1)[1] not in ("0", "de", "da", "dr")
                       for i in range(NPAR)] for names in CHANNELS.values()])
"""Parameters whose regressor is a measured state (alpha, alpha^2, q, beta, p, r): noisy, gated."""
_EST_IDX = np.flatnonzero(_MASK.ravel())     # flat theta index of each ESTIMATES entry
_EST_W_IDX = np.array([(c * (NPAR + 1) + i) * (NPAR + 1) + NPAR for c, names in enumerate(CHANNELS.values())
                       for i in range(len(names))])   # flat index of each estimate in BatchRLS.W


def _report_row(kind: str, rows: int = 1) -> slice:
    """Where ``rows`` consecutive rows of the report, starting at ``kind``, lie in the
    output vector of :meth:`IdentifierModel.real_outputs`."""
    start = _NE + REPORT_KINDS.index(kind) * _NC
    return slice(start, start + rows * _NC)


_ESTIMATES = slice(0, _NE)
_INNOV = _report_row("innov")
_METRIC = _report_row("metric")
_THRESHOLD = _report_row("threshold")
_ACORR = _report_row("acorr")
_MONITORS = _report_row("acorr", 3)          # acorr, mavg, var: what InnovationMonitors.update writes
_MAVG_VAR = _report_row("mavg", 2)
_METRIC_KIND = {1: "acorr", 2: "mavg", 3: "var"}
"""Report row of the metric each ``monitor`` setting selects (autocorrelation: its absolute value)."""


class _Views(NamedTuple):
    """Views of the output vector used every step (see ``views``)."""

    estimates: np.ndarray
    innov: np.ndarray
    metric: np.ndarray
    threshold: np.ndarray
    acorr: np.ndarray
    monitors: np.ndarray          # acorr, mavg, var rows (3, C)
    metric_source: np.ndarray     # the report row the selected metric copies (acorr: |acorr|)


class SettingsError(ValueError):
    """An identifier setting is invalid; the message names it and its value."""


def _check_threshold_mode(out: dict[str, Any], bad) -> None:
    """The settings of the false-alarm-rate thresholds and the detection filter (``bad(name,
    rule)`` makes the error)."""
    if out["threshold_mode"] not in THRESHOLD_MODES:
        raise bad("threshold_mode", "unknown mode (0 calibrated, 1 false-alarm rate)")
    if out["excitation_snr"] < 0.0:
        raise bad("excitation_snr", "must be >= 0 (0: no excitation gate)")
    for name in ("false_alarms_per_hour", "noise_time_constant", "noise_rise_time", "excitation_time",
                 "detection_P0"):
        if not out[name] > 0.0:
            raise bad(name, "must be positive")
    for name in ("detection_process_noise", "detection_leak_compensation"):
        if out[name] < 0.0:
            raise bad(name, "must be >= 0 (0: none)")


def _coerce(out: dict[str, Any]) -> None:
    """Each value of ``out`` converted in place to its parameter's kind (Real: a finite
    float, Integer: an int, Boolean: a bool), SettingsError naming the parameter if it is not."""
    for name, (kind, _, _, _) in PARAMETERS.items():
        v = out[name]
        if kind == "Real":
            out[name] = v = float(v)
            if not math.isfinite(v):
                raise SettingsError(f"{name} = {v}: must be finite")
        elif kind == "Integer":
            if isinstance(v, float) and not v.is_integer():
                raise SettingsError(f"{name} = {v}: must be an integer")
            out[name] = int(v)
        else:
            out[name] = bool(v)


def settings(**values: Any) -> dict[str, Any]:
    """All settings with defaults filled in, validated.

    Raises SettingsError for an unknown name, lambda outside (0, 1], P0 <= 0, n_av < 1,
    window < 2, k_gap outside [1, window), an unknown monitor, a negative hold-off, a
    rearm_level outside (0, 1], a calibration window that ends before it starts, mass <= 0,
    non-finite reals, and the false-alarm-rate and detection-filter settings
    (``_check_threshold_mode``).
    """
    out = {name: spec[1] for name, spec in PARAMETERS.items()}
    for name, value in values.items():
        if name not in PARAMETERS:
            raise SettingsError(f"unknown identifier setting {name!r}")
        out[name] = value
    _coerce(out)

    def bad(name: str, rule: str) -> SettingsError:
        return SettingsError(f"{name} = {out[name]!r}: {rule}")

    _check_threshold_mode(out, bad)
    if out["monitor"] not in MONITOR_NAMES:
        raise bad("monitor", "unknown monitor (0 none, 1 autocorrelation, 2 moving average, 3 variance)")
    for c in CHANNELS:
        if not 0.0 < out[f"lambda_{c}"] <= 1.0:
            raise bad(f"lambda_{c}", "a forgetting factor must lie in (0, 1]")
    if not out["P0"] > 0.0:
        raise bad("P0", "must be positive")
    if out["process_noise"] < 0.0:
        raise bad("process_noise", "must be >= 0 (0: no random walk)")
    if out["n_av"] < 1:
        raise bad("n_av", "must be >= 1 (the seed suggests 25-100 samples)")
    if out["window"] < 2:
        raise bad("window", "must be >= 2")
    if not 1 <= out["k_gap"] < out["window"]:
        raise bad("k_gap", f"must satisfy 1 <= k_gap < window = {out['window']}")
    if not out["threshold_factor"] > 0.0:
        raise bad("threshold_factor", "must be positive")
    if out["innovation_floor"] < 0.0:
        raise bad("innovation_floor", "must be >= 0")
    if out["reset_holdoff"] < 0.0:
        raise bad("reset_holdoff", "must be >= 0")
    if not 0.0 < out["rearm_level"] <= 1.0:
        raise bad("rearm_level", "must be in (0, 1]")
    if out["calibration_end"] < out["calibration_start"]:
        raise bad("calibration_end", f"must not be before calibration_start = {out['calibration_start']}")
    if not out["mass"] > 0.0:
        raise bad("mass", "must be positive")
    if out["V_min"] < 0.0:
        raise bad("V_min", "must be >= 0")
    if out["deflection_delay"] < 0:
        raise bad("deflection_delay", "must be >= 0")
    return out


class IdentifierModel(KeepsViews):
    """The identifier's state and one-sample update (see the module docstring).

    Public state after each step: :attr:`report` (6 kinds x 6 channels, rows
    ``REPORT_KINDS``), :attr:`resets` (int per channel), :attr:`fault_detected`,
    :attr:`updates` (number of RLS updates made); :meth:`estimates` and :meth:`real_outputs`.
    """

    def __init__(self, **values: Any) -> None:
        s = settings(**values)
        self.settings = s
        self.constants = constants(s["mass"])
        self._reconstruction = reconstruction_constants(self.constants)
        C = len(CHANNEL_NAMES)
        self._init_filters(s)
        self.monitors = InnovationMonitors(C, s["n_av"], s["window"], s["k_gap"])
        self.monitor = s["monitor"]
        self._metric_row = REPORT_KINDS.index(_METRIC_KIND[self.monitor]) if self.monitor else 0
        given = np.array([s[f"threshold_fixed_{c}"] for c in CHANNEL_NAMES])
        self._auto = given <= 0.0
        self._given = np.where(self._auto, 0.0, given)
        self._all_auto = bool(self._auto.all())
        # as (C,) arrays: equal-shape operations are numpy's fast path (same numbers as scalars)
        self._factor = np.full(C, s["threshold_factor"])
        self._floor = np.full(C, s["innovation_floor"] ** 2)
        self._cal = (s["calibration_start"], s["calibration_end"])
        self._holdoff = s["reset_holdoff"]
        self._rearm = np.full(C, s["rearm_level"])
        self._rearm_at = np.zeros(C)
        self._normalized = s["threshold_mode"] == 1
        self.noise = NoiseVariance(C, s["noise_time_constant"], s["innovation_floor"], s["noise_rise_time"])
        self.gate = RegressorGate((C, NPAR), s["excitation_snr"], s["excitation_time"], s["noise_time_constant"],
                                  np.array([c in GATED_CHANNELS for c in CHANNEL_NAMES]))
        self._t_gate: float | None = None
        self._t_diffused: float | None = None
        self._weighting = s["qbar_weighting"]
        self._qbar_ref: float | None = None
        self._nu = np.zeros(C)
        self._t_first = self._t_last = None
        self._control = np.array([c in CONTROL_CHANNELS for c in CHANNEL_NAMES])
        self.fault_events = 0
        self._a_priori = s["innovation_a_priori"]
        self._V_min = s["V_min"]
        self.deflection_delay = s["deflection_delay"]
        self._deflections: list[tuple[float, float, float]] = []
        self.peak = np.zeros((3, C))          # calibration peaks of [|acorr|, mavg, var]
        self._out = np.zeros(len(REAL_OUTPUTS))
        self._out[:len(ESTIMATES)] = self.rls.W[:, :NPAR, NPAR].ravel()[_EST_IDX]
        self.report[2] = self._given if self.monitor else 0.0
        self.resets = np.zeros(C, dtype=int)
        self.reset_count = 0
        self.reset_times: list[tuple[float, str]] = []
        self.fault_detected = False
        self.updates = 0
        self._calibrated = False
        self._armed = np.ones(C, dtype=bool)
        self._disarmed = False
        self._last_reset = np.full(C, -math.inf)
        self._make_views()

    def _init_filters(self, s: dict[str, Any]) -> None:
        """The estimator and, when its settings differ, the detection filter (one BatchRLS),
        their sample array, random walks and leak compensation."""
        C = _NC
        theta0 = np.zeros(_MASK.size)
        theta0[_EST_IDX] = [s[f"prior_{n}"] for n in ESTIMATES]
        lam = np.array([s[f"lambda_{c}"] for c in CHANNEL_NAMES])
        separate = ((s["detection_P0"], s["detection_process_noise"]) != (s["P0"], s["process_noise"])
                    or s["detection_leak_compensation"] > 0.0)
        self.two_filters = separate and s["threshold_mode"] == 1
        """Whether the monitors watch a detection filter of their own (rows C..2C-1 of ``rls``)
        instead of the estimator (rows 0..C-1)."""
        k = 2 if self.two_filters else 1
        P0 = np.repeat([s["P0"], s["detection_P0"]][:k], C)
        self.rls = BatchRLS(P0, np.tile(theta0.reshape(_MASK.shape), (k, 1)), np.tile(lam, k), np.tile(_MASK, (k, 1)))
        """Estimator and detection filter as one batch: the second filter costs a few elementwise
        operations on twice the rows, not a second update."""
        self._M2 = np.zeros((k * C, NPAR + 1))
        self._det = slice(C, 2 * C) if self.two_filters else slice(0, C)
        self._z = np.zeros(C)
        rates = np.repeat([s["process_noise"], s["detection_process_noise"]][:k], C)
        self._walk_rate = rates[:, None] * np.tile(_MASK, (k, 1))
        self._walking = bool(rates.any())
        self._leak = s["detection_leak_compensation"] if self.two_filters else 0.0
        self._walk = np.zeros((k * C, NPAR))
        self._leak_walk = np.zeros((k * C, NPAR))      # estimator rows stay 0
        self._residual2 = np.zeros(k * C)

    def _make_views(self) -> None:
        self._M = self._M2[:_NC]              # [A | z] of the current sample (measurements_into)
        out = self._out
        self._views = _Views(out[_ESTIMATES], out[_INNOV], out[_METRIC], out[_THRESHOLD], out[_ACORR],
                             out[_MONITORS].reshape(3, _NC), out[_report_row(_METRIC_KIND.get(self.monitor, "acorr"))])

    # ------------------------------------------------------------------ outputs
    @property
    def report(self) -> np.ndarray:
        """Per-channel reals (6 kinds x 6 channels, rows ``REPORT_KINDS``); a view."""
        return self._out[len(ESTIMATES):].reshape(len(REPORT_KINDS), len(CHANNEL_NAMES))

    @property
    def normalized_innovation(self) -> np.ndarray:
        """threshold_mode 1: the last a-priori innovations divided by their predicted standard
        deviation, per channel (what the monitors see); a copy."""
        return self._nu.copy()

    @property
    def noise_std(self) -> np.ndarray:
        """threshold_mode 1: the current measurement-noise standard deviation estimates."""
        return np.sqrt(self.noise.var)

    def estimates(self) -> dict[str, float]:
        """The 31 current estimates by name."""
        return dict(zip(ESTIMATES, self._out[:len(ESTIMATES)].tolist()))

    def real_outputs(self) -> np.ndarray:
        """Estimates and per-channel reals in the order of :data:`REAL_OUTPUTS` (a copy)."""
        return self._out.copy()

    def real_output_list(self) -> list[float]:
        """:meth:`real_outputs` as a list of floats (what the FMU publishes)."""
        return self._out.tolist()

    # ------------------------------------------------------------------ update
    def step_signals(self, t: float, V: float, alpha: float, beta: float, p: float, q: float,
                     r: float, pdot: float, qdot: float, rdot: float, Ax: float, Ay: float,
                     Az: float, h: float, thrust: float, de_m: float, da_m: float, dr_m: float) -> bool:
        """One sample of the identifier inputs (SI, rad, Ax..Az in g, thrust [N]) at time t [s].

        The deflections used are those of ``deflection_delay`` calls earlier (the first
        call's while there is no history). Returns False (and changes nothing else) when the
        sample is skipped: V < V_min or an input is not finite (e.g. the all-zero inputs an
        importer feeds at the first step).
        """
        if self.deflection_delay:
            history = self._deflections
            history.append((de_m, da_m, dr_m))
            if len(history) <= self.deflection_delay:
                history[:0] = [history[0]] * (self.deflection_delay + 1 - len(history))
            de_m, da_m, dr_m = history.pop(0)
        if not (V >= self._V_min and V > 0.0):
            return False
        args = (V, alpha, beta, p, q, r, pdot, qdot, rdot, Ax, Ay, Az, h, thrust, de_m, da_m, dr_m)
        if not math.isfinite(sum(args)):    # inf - inf and nan give nan
            return False
        self.step(t, measurements_into(self._M, *args, self._reconstruction), 0.5 * air_density(h) * V * V)
        return True

    def step(self, t: float, M: np.ndarray, qbar: float | None = None) -> None:
        """One RLS, monitor and reset update at time t [s] with the padded regressors and
        measured coefficients M (6, 7) of ``reconstruction.measurements`` (changed in place
        when it is the model's own array, the one ``step_signals`` fills; else copied)
        and the dynamic pressure qbar [Pa] (for ``qbar_weighting``; None: weight 1).

        Every result is written in place into the output vector (slices of it, no
        temporaries kept), in as few numpy calls as the logic allows.
        """
        self._update(t, M, self._weight(qbar))
        if self.monitor:
            self._check(t)

    def _update(self, t: float, M: np.ndarray, w: float) -> None:
        """The sample's RLS update (gated, diffused and weighted by w as the settings say), the
        published estimates and innovations, and the monitors' statistics."""
        estimates, innov, _, _, _, monitors, _ = self._views
        rls, two, C = self.rls, self.two_filters, _NC
        M2 = self._M2
        if M is not self._M:
            M2[:C] = M
        if two:
            self._z[:] = M2[:C, NPAR]
        if self.gate.on:    # regressors of unexcited axes low-passed (excitation.py); changed in place
            self.gate.apply(self._M, 0.0 if self._t_gate is None else t - self._t_gate, rls.W[:C, :NPAR, NPAR])
            self._t_gate = t
        if two:             # the same gated regressors, z shifted with the detector's own estimates
            M2[C:, :NPAR] = M2[:C, :NPAR]
            if self.gate.on:
                np.subtract(self._z, vecdot(self.gate.shift, rls.W[C:, :NPAR, NPAR]), out=M2[C:, NPAR])
            else:
                M2[C:, NPAR] = self._z
        if self._walking or self._leak:
            self._diffuse(t, w)
        if w != 1.0:
            M2 *= w
        det = self._det
        if self._normalized:
            e = rls.update_augmented(M2, self._residual2)[0][det]
            innov[:] = e if self._a_priori else self._residual2[det]
            statistic = self._normalize(t, e)
        else:
            if self._a_priori:
                innov[:] = rls.update_augmented(M2)[0]
            else:
                rls.update_augmented(M2, innov)
            statistic = innov               # the monitors see it unweighted, as published
        if w != 1.0:
            innov /= w
        self.monitors.update(statistic, monitors)
        rls.W.take(_EST_W_IDX, out=estimates, mode="clip")   # indices valid: no 'raise' buffering
        self.updates += 1

    def _check(self, t: float) -> None:
        """The selected monitor's metric against its threshold (calibrated first in mode 0),
        the channels re-armed after their hold-off, and the resets of those that fire."""
        _, _, metric, threshold, acorr, _, metric_source = self._views
        if self.monitor == 1:
            np.abs(acorr, metric)
        else:
            metric[:] = metric_source
        if not self._calibrated:
            t0, t1 = self._cal
            if t < t1:
                if t >= t0 and not self._normalized:
                    peak = self.peak
                    np.maximum(peak[0], np.abs(acorr), out=peak[0])
                    np.maximum(peak[1:], self._out[_MAVG_VAR].reshape(2, _NC), out=peak[1:])
                    self._set_thresholds()
                return
            self._calibrated = True
            self._set_thresholds()
        exceed = metric > threshold
        if self._disarmed:
            armed = self._armed
            np.multiply(threshold, self._rearm, out=self._rearm_at)
            armed |= ~(metric > self._rearm_at) & (t - self._last_reset >= self._holdoff)
            self._disarmed = not all(armed.tolist())
            self.fault_detected = not all(armed[self._control].tolist())
        if any(exceed.tolist()):            # (a list of 6 bools is tested faster than the array)
            fire = exceed & self._armed
            if any(fire.tolist()):
                self._reset(t, fire)

    def _compensate_leak(self, dt: float, w: float) -> None:
        """Give the detection filter back what the gate's low-passed noise teaches it: an
        unexcited measured-state regressor enters the update as its low-pass, whose noise has
        variance n^2 alpha / (2 - alpha) (alpha = dt / tau, n^2 the gate's noise estimate), so
        its parameter's variance loses about P_ii^2 times that per step; the same is added back
        (times ``detection_leak_compensation``) on the detector's rows, only while the low-pass
        lies within the gate's k noise sd of zero (noise, not a steady value such as the trim
        alpha)."""
        gate = self.gate
        alpha = min(dt / gate.tau, 1.0)
        leak = np.greater(_MEASURED, gate.active)
        leak &= gate.lp * gate.lp < gate.snr2 * gate.noise2      # only at zero: noise, not a steady value
        diag = self.rls.W.diagonal(0, 1, 2)[_NC:, :NPAR]
        walk = self._leak_walk[_NC:]
        np.multiply(leak, diag * diag * gate.noise2 * (self._leak * w * w * alpha / (2.0 - alpha)), out=walk)
        self.rls.diffuse(self._leak_walk)

    def _diffuse(self, t: float, w: float = 1.0) -> None:
        """The parameters' random walk over the time since the last update (``process_noise``,
        ``detection_process_noise``), then the leak compensation (``_compensate_leak``)."""
        if self._t_diffused is not None and t > self._t_diffused:
            dt = t - self._t_diffused
            if self._walking:
                np.multiply(self._walk_rate, dt, out=self._walk)
                self.rls.diffuse(self._walk)
            if self._leak:
                self._compensate_leak(dt, w)
        self._t_diffused = t

    def _weight(self, qbar: float | None) -> float:
        """The weight of a sample of dynamic pressure qbar: qbar over the first update's."""
        if not self._weighting or qbar is None:
            return 1.0
        if self._qbar_ref is None:
            self._qbar_ref = qbar
        return qbar / self._qbar_ref

    def _normalize(self, t: float, e: np.ndarray) -> np.ndarray:
        """The a-priori innovations e normalized by their predicted standard deviation (with
        the noise variance before this sample), then the noise variance updated with e."""
        s_ratio = self.rls.s_over_lambda[self._det]
        nu = self.noise.normalize(e, s_ratio, self._nu)
        dt = 0.0 if self._t_last is None else t - self._t_last
        if self._t_first is None:
            self._t_first = t
        self._t_last = t
        if t >= self._cal[0]:       # after the start-up transient of the estimates
            self.noise.update(e, s_ratio, dt, ~self._armed, self._calibrated)
        return nu

    def _sample_time(self) -> float:
        """Mean interval [s] between the updates made so far (0.01 s before two updates)."""
        if self.updates < 2:
            return 0.01
        return (self._t_last - self._t_first) / (self.updates - 1)

    def _set_thresholds(self) -> None:
        if self._normalized:
            s = self.settings
            auto = np.full(_NC, threshold(self._metric_row - 3, s["false_alarms_per_hour"],
                                          self._sample_time(), s["n_av"], s["window"], s["k_gap"]))
            self._views.threshold[:] = np.where(self._auto, auto, self._given)
            return
        auto = np.multiply(self.peak[self._metric_row - 3], self._factor)
        np.maximum(auto, self._floor, out=auto)
        self._views.threshold[:] = auto if self._all_auto else np.where(self._auto, auto, self._given)

    def _reset(self, t: float, fire: np.ndarray) -> None:
        self.rls.reset(np.tile(fire, 2) if self.two_filters else fire)
        self.resets += fire
        self.reset_count = int(self.resets.sum())
        self._last_reset[fire] = t
        self._armed[fire] = False
        self._disarmed = True
        if any(fire[self._control].tolist()):
            self.fault_detected = True
            self.fault_events += 1
        self.reset_times += [(t, c) for c, f in zip(CHANNEL_NAMES, fire) if f]
