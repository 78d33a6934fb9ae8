"""Which failed surfaces still follow their commands: the allocator's check of the
restructurable law (pure model code, numpy; no FMI).

A ``<surface>_failed`` flag says that a failure is active, not which: a stuck (locked,
floating, hard-over) surface and a weakened one (loss of effectiveness) raise the same flag,
and the measured position ``<surface>_m`` is the healthy servo's, taken before the failure
block, so it follows the command in both cases. What tells them apart is the motion: a
surface that follows moves the aircraft when its measured position moves, a stuck one does
not. So, for the pitch, yaw and roll channels c = q, r, p, with the measured angular
accelerations and the data file's model (``rfcs_model``: exact for the healthy aircraft,
up to the aileron-drag yaw),

    z_c = (Ydot_c - k_c) / s_c - xi^T eta_A0,c - sum_s B_cs u_s
        = sum_{s failed} (k_s - 1) B_cs u_s + b_c                                  (1)

with u_s the measured surface positions one step back (the delayed coupling: the
accelerations at t_k are those of the surfaces at t_k-1; the aileron-drag yaw, quadratic in
the ailerons, is subtracted too while neither aileron has failed: the angle of a failed one
is not measured, and at the hard-over's 0.14 rad off its measured angle the wrong drag split
the two ailerons 0.60 / 0.40 instead of 0.5 / 0.5), B_cs the channel coefficient of
one radian of each surface, k_s the effectiveness of each failed surface (0 stuck, 1 healthy)
and b_c a constant per channel (what the stuck surfaces do at their unknown angles). The
equations of all samples since the last flag rose are accumulated (normal equations, no
forgetting: a failure stays) and solved for k_s and b_c; each channel is weighted by its
strongest surface's coefficient, so that its residual is in radians of that surface.

The rule: a failed surface is judged stuck (effectiveness 0: dropped by the allocator) when
its estimated effectiveness is below ``STUCK_BELOW`` (0.25, half-way between stuck and the
halved effectiveness of a loss) with a standard error below ``CONFIDENT_WITHIN`` (0.05),
from at least ``MIN_SAMPLES`` samples. A failed surface whose estimate is known to that
standard error and not stuck is kept at its estimate (clipped to [STUCK_BELOW, 1]), which
the allocator makes up for with more deflection. Each judgement, stuck or weak, then holds
(a failure stays; a stuck surface does not come back), and once every failed surface is
judged the check stops (no cost until another flag rises). Until a surface is judged, and
while the samples cannot tell two surfaces apart (the elevator halves of case b, both
failed and commanded alike, are told apart only by the differential elevator's roll), a
failed surface is kept at 1, as the fixed P keeps it. Once MIN_SAMPLES are in, the
judgement comes as soon as the standard error allows: in cases a and b 0.06-0.35 s after
the flags (docs/controllers.md).
(The constants b_c also give a stuck surface's angle, b over its coefficients; the allocator
does not use it, ``rfcs_allocation``.)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..common.aircraft import Aircraft
from ..common.surfaces import SPLIT_SURFACES
from .rfcs_allocation import SURFACE_TO_AXES
from .rfcs_model import REGRESSORS, channel_derivatives

CHANNELS = ("q", "r", "p")
"""The channels with a measured angular acceleration (``OutputModel`` index 1, 2, 3)."""
AILERONS = [SPLIT_SURFACES.index("da_left"), SPLIT_SURFACES.index("da_right")]
"""The ailerons' indices (the aileron-drag yaw needs both applied angles: with either failed
it is left to the residual)."""
STUCK_BELOW = 0.25
"""Effectiveness below which a failed surface counts as not following its command."""
CONFIDENT_WITHIN = 0.05
"""Largest standard error of the effectiveness for a judgement."""
MIN_SAMPLES = 3
"""Samples (steps) after a flag rose before a judgement."""
SETTLE = 2
"""Samples skipped after a flag rose (the accelerations of the step the flag rises at, and
the next, were made before the failure acted)."""
RESIDUAL_FLOOR = 1e-3
"""[rad] floor of the residual's standard deviation in the standard error (the model is
exact for the healthy aircraft, so the residual of a right fit can be nothing)."""
RIDGE = 1e-12
"""Relative ridge on the normal equations (an unexcited surface gets a large standard
error instead of a singular solve)."""


def aileron_drag(aircraft: Aircraft) -> np.ndarray:
    """[3] Each channel's coefficient per rad2 of da_right^2 - da_left^2 (the aileron profile
    drag's yaw, Cn_da2, when the data file enables it; the law's model leaves it out)."""
    estimate = aircraft.estimates.get("Cn_da2")
    cn = estimate.value if estimate is not None and estimate.enabled else 0.0
    return np.array([0.0, cn, aircraft.Ixz / aircraft.Izz * cn])


def surface_coefficients(aircraft: Aircraft) -> np.ndarray:
    """B [3 channels q, r, p x 5 surfaces]: each channel's coefficient per radian of each
    surface (``SPLIT_SURFACES`` order) from the data file."""
    derivs = channel_derivatives(aircraft)
    per_axis = np.array([[derivs[c][key] for key in ("de", "da", "dr", "ded", "das")] for c in CHANNELS])
    return per_axis @ SURFACE_TO_AXES


def roll_row(B: np.ndarray) -> np.ndarray:
    """[5] The rolling moment of each surface in radians of da (the p channel's coefficients
    over an aileron's), the elevator halves' (the differential elevator) and the ailerons'
    only: the allocator's roll virtual control."""
    p = B[CHANNELS.index("p")]
    row = p / p[2]
    row[4] = 0.0
    return row


class FollowCheck:
    """Least squares of eq. (1) over the samples since the last failure flag rose (module
    text). ``effectiveness`` [5] is the allocator's (1 healthy or not judged, the estimate
    of a weakened surface, 0 stuck); ``stuck`` [5 bool] the surfaces judged stuck."""

    def __init__(self, aircraft: Aircraft, eta0: np.ndarray) -> None:
        self.B = surface_coefficients(aircraft)
        self.drag = aileron_drag(aircraft)
        self.weights = 1.0 / np.max(np.abs(self.B), axis=1)
        self.eta_state = np.asarray(eta0, dtype=float)[1:, :len(REGRESSORS)]
        self.n_surfaces = self.B.shape[1]
        self.stuck = np.zeros(self.n_surfaces, dtype=bool)
        self.effectiveness = np.ones(self.n_surfaces)
        self._known = np.zeros(self.n_surfaces, dtype=bool)
        self._failed = np.zeros(self.n_surfaces, dtype=bool)
        self._previous: np.ndarray | None = None
        self._restart()

    def _restart(self) -> None:
        """Empty sums for the failed set now in force."""
        self._index = np.flatnonzero(self._failed)
        n = len(self._index) + len(CHANNELS)
        self._normal, self._right, self._zz, self._samples = np.zeros((n, n)), np.zeros(n), 0.0, 0
        self._skip = SETTLE

    def step(self, k: Sequence[float], s: Sequence[float], xi: Sequence[float], accelerations: Sequence[float],
             measured: Sequence[float], failed: Sequence[bool]) -> None:
        """One sample: the law's model terms (k, s, xi of the four channels), the measured
        angular accelerations (qdot, rdot, pdot) and surfaces [5] and the failure flags [5]."""
        failed = np.asarray(failed, dtype=bool)
        if np.any(failed & ~self._failed):
            self._failed = failed | self._failed
            self._restart()
        u = self._previous
        self._previous = np.asarray(measured, dtype=float)
        if u is None or not self._failed.any() or self._known[self._failed].all():
            return
        if self._skip > 0:
            self._skip -= 1
            return
        self._accumulate(k, s, xi, accelerations, u)
        self._judge()

    def _accumulate(self, k, s, xi, accelerations, u: np.ndarray) -> None:
        """Add one sample's three weighted equations (1) to the normal equations."""
        xi = np.asarray(xi, dtype=float)
        known = np.asarray(k[1:], dtype=float)
        z = (np.asarray(accelerations, dtype=float) - known) / np.asarray(s[1:], dtype=float)
        drag = 0.0 if self._failed[AILERONS].any() else u[AILERONS[1]] ** 2 - u[AILERONS[0]] ** 2
        z = self.weights * (z - self.eta_state @ xi - self.B @ u - self.drag * drag)
        rows = np.hstack((self.weights[:, None] * self.B[:, self._index] * u[self._index],
                          np.diag(self.weights)))
        self._normal += rows.T @ rows
        self._right += rows.T @ z
        self._zz += float(z @ z)
        self._samples += 1

    def estimate(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(effectiveness [failed], its standard error [failed], constants b [3]) of the
        samples so far."""
        n = len(self._index)
        normal = self._normal + RIDGE * max(float(np.trace(self._normal)), 1e-12) * np.eye(len(self._right))
        inverse = np.linalg.inv(normal)
        theta = inverse @ self._right
        dof = max(3 * self._samples - len(theta), 1)
        variance = max((self._zz - float(theta @ self._right)) / dof, RESIDUAL_FLOOR ** 2)
        error = np.sqrt(variance * np.diag(inverse)[:n])
        return 1.0 + theta[:n], error, theta[n:]

    def _judge(self) -> None:
        """The rule of the module text."""
        if self._samples < MIN_SAMPLES:
            return
        k, error, _ = self.estimate()
        new = (error < CONFIDENT_WITHIN) & ~self._known[self._index]
        index = self._index[new]
        self._known[index] = True
        self.stuck[index] = k[new] < STUCK_BELOW
        self.effectiveness[index] = np.where(self.stuck[index], 0.0, np.clip(k[new], STUCK_BELOW, 1.0))
