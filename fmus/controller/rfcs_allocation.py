"""Control allocation beyond the fixed distributor (the restructurable law's ``allocator``
option; pure model code, numpy and scipy).

The fixed P sends the generic command U_CG to the surfaces as U_CD = P U_CG. The allocator
keeps what that command is meant to do, its virtual controls: the axis deflections
d = W M P U_CG (M [5 x 5]: de, the roll, dr, the differential elevator d_ed and the
symmetric aileron d_as of the five surfaces, ``SURFACE_TO_AXES``; W their weights, the three
axes first, the asymmetric parts second). The roll row is the rolling moment in radians of
da (``rfcs_effectiveness.roll_row``: da plus the differential elevator's roll, 0.15 rad of da
per rad of one elevator half), so that an elevator half moving alone does not roll the
aircraft. It finds the surfaces that produce d with the surfaces that follow their commands,
each at its effectiveness k_s (``rfcs_effectiveness.FollowCheck``: 1 until a failure is
judged, the estimate for a weakened surface, 0 for a stuck one, which is dropped), inside
their travel:

    min over u_k  || W M_k K_k u_k - d ||^2 + w^2 || u_k - (P U_CG)_k ||^2,   lower <= u_k <= upper

(weighted least squares with bounds, the problem of Harkegaard's QCAT: the unconstrained
solution, by a pseudo-inverse formed once per effectiveness vector, when it lies inside the
bounds, else ``scipy.optimize.lsq_linear``'s bounded-variable least squares, an active-set
method that starts from it). The
small regularization w picks P U_CG itself whenever it is feasible and nothing has failed,
so the allocator changes nothing until a surface is judged; a dropped surface whose
virtual controls no kept surface shares (the rudder) changes nothing either. A stuck
elevator half makes the other half take the whole elevator deflection, a weakened aileron
the other more of the roll; an axis no kept surface reaches is simply not produced: the
bounds hold every surface inside its travel, so an unreachable axis never gets a huge
command. The virtual controls are axis deflections rather than moments so that a failed
rudder does not send the ailerons chasing a yawing moment they cannot make (their yaw
derivative is 3 % of the rudder's): the cross-axis trade is left to the feedback
linearization above. What a stuck surface does at its angle is left to the identification
(its bias); subtracting it here (the estimated angle, Harkegaard's formulation) was
measured worse on case a (docs/controllers.md).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import lsq_linear

SURFACE_TO_AXES = np.array([
    [0.5, 0.5, 0.0, 0.0, 0.0],     # de  = (de_left + de_right) / 2
    [0.0, 0.0, 1.0, 1.0, 0.0],     # da  = da_left + da_right
    [0.0, 0.0, 0.0, 0.0, 1.0],     # dr
    [0.5, -0.5, 0.0, 0.0, 0.0],    # d_ed = (de_left - de_right) / 2
    [0.0, 0.0, -0.5, 0.5, 0.0],    # d_as = (da_right - da_left) / 2
])
"""[5 axis deflections x 5 surfaces] (``surfaces.axis_deflections`` and ``asymmetry``)."""
AXIS_WEIGHTS = np.array([1.0, 1.0, 1.0, 0.1, 0.3])
"""W: de, da, dr first; the differential elevator (2 % of the roll power) and the direct
lift of the symmetric aileron second."""


class BoundedAllocator:
    """Bounded weighted least squares over the surfaces that follow (module text)."""

    def __init__(self, lower: np.ndarray, upper: np.ndarray, regularization: float,
                 roll: np.ndarray | None = None) -> None:
        rows = SURFACE_TO_AXES.copy()
        if roll is not None:
            rows[1] = roll
        self.effect = AXIS_WEIGHTS[:, None] * rows
        self.lower, self.upper = lower, upper
        self.w = regularization
        self._free: tuple[bytes, np.ndarray, np.ndarray] = (b"", np.zeros((0, 0)), np.zeros((0, 0)))

    def allocate(self, u_p: np.ndarray, effectiveness: np.ndarray) -> np.ndarray:
        """Surface commands [5] that give the nominal effect of u_p = P U_CG [5] with the
        surfaces at their ``effectiveness`` [5] (0: stuck, dropped, its command left at u_p),
        inside their limits."""
        kept = effectiveness > 0.0
        lo, hi = self.lower[kept], self.upper[kept]
        target = np.clip(u_p[kept], lo, hi)
        weak = bool(np.any(effectiveness[kept] < 1.0))
        if np.array_equal(target, u_p[kept]) and not weak and not self._coupled(~kept):
            return u_p.copy()
        A = self._problem(effectiveness)
        b = np.concatenate((self.effect @ u_p, self.w * target))
        solution = self._free[1] @ b
        if np.any(solution < lo) or np.any(solution > hi):
            solution = lsq_linear(A, b, bounds=(lo, hi), method="bvls").x
        u = u_p.copy()
        u[kept] = solution
        return u

    def _problem(self, effectiveness: np.ndarray) -> np.ndarray:
        """The least-squares matrix [W M_k K_k; w I] of the kept surfaces, and (in
        ``_free``) its pseudo-inverse, the solution when no bound is active; both formed
        once per effectiveness vector (it changes only when a surface is judged)."""
        key = effectiveness.tobytes()
        if self._free[0] != key:
            kept = effectiveness > 0.0
            A = np.vstack((self.effect[:, kept] * effectiveness[kept], self.w * np.eye(int(kept.sum()))))
            self._free = key, np.linalg.pinv(A), A
        return self._free[2]

    @staticmethod
    def elevator_share(effectiveness: np.ndarray) -> float:
        """The share of the nominal elevator deflection de the two halves make at their
        ``effectiveness`` [5] (1 with both healthy, 0.5 with one stuck): the kept halves make
        the whole de, so the elevator input's travel shrinks by it."""
        row = SURFACE_TO_AXES[0]
        return float(np.sum(row * effectiveness) / np.sum(row))

    def _coupled(self, dropped: np.ndarray) -> bool:
        """Whether a dropped surface shares a virtual control with a kept one (otherwise the
        kept ones can only keep their own share: P U_CG is the solution)."""
        rows = self.effect != 0.0
        return bool(np.any(rows[:, dropped].any(axis=1) & rows[:, ~dropped].any(axis=1)))
