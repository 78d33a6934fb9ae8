"""The restructurable law's allocator option: which failed surfaces follow their commands
(``rfcs_effectiveness.FollowCheck``, judged from the motion) and the allocation over them
(``rfcs_allocation.BoundedAllocator``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ftfc_fmus.common.aircraft import citation
from ftfc_fmus.common.surfaces import surface_limits
from ftfc_fmus.controller.rfcs import RFCSConfig, RFCSLaw
from ftfc_fmus.controller.rfcs_allocation import BoundedAllocator
from ftfc_fmus.controller.rfcs_distributor import Distributor
from ftfc_fmus.controller.rfcs_effectiveness import (
    CONFIDENT_WITHIN,
    MIN_SAMPLES,
    FollowCheck,
    aileron_drag,
    roll_row,
    surface_coefficients,
)

STATE = (85.0, 0.07, 0.02, 0.05, -0.02, 0.03, 0.2, 0.08, 1900.0)
"""(V, alpha, beta, p, q, r, phi, theta, h) of the synthetic samples."""


def _fly_check(applied, measured: np.ndarray, failed_from: int) -> FollowCheck:
    """A FollowCheck fed ``measured`` [n x 5] surfaces and the angular accelerations that the
    data file's model gives for the surfaces ``applied(u)`` actually take, one step later (the
    delayed coupling); the flags of the stuck left elevator half and the weakened left
    aileron rise at sample ``failed_from``."""
    ac = citation()
    law = RFCSLaw()
    check = FollowCheck(ac, law.eta0)
    B, drag = surface_coefficients(ac), aileron_drag(ac)
    k, s, xi = law.model.terms(*STATE)
    state_part = law.eta0[1:, :6] @ np.asarray(xi)
    flags = np.array([True, False, True, False, False])
    previous = measured[0]
    for n, u in enumerate(measured):
        surfaces = applied(previous) if n > failed_from else previous
        coefficient = state_part + B @ surfaces + drag * (surfaces[3] ** 2 - surfaces[2] ** 2)
        accelerations = np.asarray(k[1:]) + np.asarray(s[1:]) * coefficient
        check.step(k, s, xi, accelerations, u, flags if n >= failed_from else np.zeros(5, dtype=bool))
        previous = u
    return check


def _moving_surfaces(n: int) -> np.ndarray:
    """[n x 5] measured surfaces moving at unrelated frequencies (rad)."""
    t = np.arange(n) * 0.01
    return np.array([0.05 * np.sin(w * t + phase)
                     for w, phase in ((1.3, 0.0), (1.3, 0.0), (2.1, 0.5), (0.7, 1.0), (1.7, 2.0))]).T


def _stuck_and_weak(u: np.ndarray) -> np.ndarray:
    """The left elevator half stuck at -0.2 rad, the left aileron at half effectiveness."""
    out = np.array(u, dtype=float)
    out[0], out[2] = -0.2, 0.5 * u[2]
    return out


def test_a_stuck_surface_is_dropped_and_a_weakened_one_kept_at_its_effectiveness():
    """Both flags up: the stuck elevator half (its measured position follows the command, the
    motion does not) is judged stuck, the weakened aileron is kept at 0.5 (to the standard
    error the rule judges at); the surfaces without a flag stay at 1, and before the flags
    nothing is judged."""
    u = _moving_surfaces(400)
    before = _fly_check(_stuck_and_weak, u[:50], failed_from=60)
    assert np.array_equal(before.effectiveness, np.ones(5)) and not before.stuck.any()
    check = _fly_check(_stuck_and_weak, u, failed_from=50)
    assert check.stuck.tolist() == [True, False, False, False, False]
    assert check.effectiveness[0] == 0.0
    assert check.effectiveness[2] == pytest.approx(0.5, abs=CONFIDENT_WITHIN)   # judged at that error
    assert check.effectiveness[[1, 3, 4]].tolist() == [1.0, 1.0, 1.0]


def test_an_unexcited_failed_surface_is_not_judged():
    """A flagged surface whose measured position does not move cannot be told stuck from
    weak: it stays at 1 (as the fixed P keeps it), however long the samples run."""
    u = _moving_surfaces(400)
    u[:, 0] = u[:, 1] = 0.02            # the elevator halves held still
    check = _fly_check(_stuck_and_weak, u, failed_from=50)
    assert check.effectiveness[0] == 1.0 and not check.stuck[0]
    assert check.effectiveness[2] == pytest.approx(0.5, abs=CONFIDENT_WITHIN)


def test_the_judgement_waits_for_min_samples():
    """Fewer samples than MIN_SAMPLES after the flags (and the settling ones): no judgement."""
    u = _moving_surfaces(60 + MIN_SAMPLES)
    check = _fly_check(_stuck_and_weak, u, failed_from=60)
    assert not check.stuck.any()


def _allocator() -> tuple[Distributor, BoundedAllocator]:
    c = RFCSConfig()
    dist = Distributor.of(c.p_e, c.p_ed, c.p_s, c.p_a, c.p_r, surface_limits(citation().limits))
    roll = roll_row(surface_coefficients(citation()))
    return dist, BoundedAllocator(dist.lower, dist.upper, 1e-3, roll)


def test_the_roll_row_is_the_rolling_moment_in_aileron_radians():
    """The allocator's roll virtual control: 1 per aileron radian, the elevator halves'
    differential roll (opposite signs, a fifth of an aileron's at most), no rudder."""
    roll = roll_row(surface_coefficients(citation()))
    assert roll[2] == roll[3] == 1.0 and roll[4] == 0.0
    assert roll[0] == -roll[1] and 0.0 < abs(roll[0]) < 0.2


def test_the_allocator_makes_up_for_a_weakened_surface_and_keeps_the_roll_of_a_stuck_half():
    """A weakened left aileron (0.5): the ailerons' effective roll is P's; a stuck left
    elevator half: the right half makes the elevator deflection, the ailerons the right
    half's extra roll, so the roll is P's; only the rudder dropped (it shares no virtual
    control): P U_CG itself."""
    dist, alloc = _allocator()
    u_p = dist.P @ np.array([0.1, 0.05, 0.2, 0.1])
    weak = np.array([1.0, 1.0, 0.5, 1.0, 1.0])
    u = alloc.allocate(u_p, weak)
    assert 0.5 * u[2] + u[3] == pytest.approx(u_p[2] + u_p[3], rel=1e-3)
    stuck = np.array([0.0, 1.0, 1.0, 1.0, 1.0])
    u = alloc.allocate(u_p, stuck)
    roll = alloc.effect[1] / alloc.effect[1, 2]
    assert u[1] == pytest.approx(2.0 * u_p[1], rel=0.02)
    assert roll[1:] @ u[1:] == pytest.approx(roll @ u_p, rel=1e-3)
    rudder = np.array([1.0, 1.0, 1.0, 1.0, 0.0])
    assert np.array_equal(alloc.allocate(u_p, rudder), u_p)


def test_the_elevator_travel_shrinks_to_the_kept_halves_share():
    """elevator_share: 1 healthy, 0.5 with one half stuck, 0.25 with the other at 0.5 too."""
    assert BoundedAllocator.elevator_share(np.ones(5)) == 1.0
    assert BoundedAllocator.elevator_share(np.array([0.0, 1.0, 1.0, 1.0, 1.0])) == 0.5
    assert BoundedAllocator.elevator_share(np.array([0.0, 0.5, 1.0, 1.0, 1.0])) == 0.25


def test_the_law_with_the_allocator_starts_trimmed_and_commands_p_without_failure():
    """allocator = 1 and no flag: the commands are the fixed P's, bit for bit, step after step."""
    from ftfc_fmus.controller.common import ControllerInputs

    fixed, allocated = RFCSLaw(), RFCSLaw(config=RFCSConfig(allocator=1))
    s = ControllerInputs()
    s.V, s.h, s.alpha, s.theta = 90.0, 2000.0, 0.05, 0.05
    for n in range(30):
        s.p_ref = 0.05 * math.sin(0.3 * n)
        assert allocated.step(s, 0.01 * n, 0.01) == fixed.step(s, 0.01 * n, 0.01)
