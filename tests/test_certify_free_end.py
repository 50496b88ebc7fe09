"""A contact a hair short of a free end is CLOSE, as one a hair short of a clamp.

Issue #10 (2026-12-24): the lean warm path's Newton crept to a merge and certified a
flat ending 45 nm (23.8 mm / 2^19) short of the strip's free end, where the cold solve
puts the flat's edge on the end. Why that cannot be the exact solution: the overhang
d beyond the flat weighs q g d per length, so the flat's end carries the moment
q g d^2 / 2 (+ m_end g d with a mass on the end), and a flat's end has
M = -EI kappa0. On a straight end piece (kappa0 = 0) that forces d = 0; a flat
d < 1e-6 L short passes the certificate only because q g d^2 / 2 < 5e-13 q g L^2 is
far below the moment tolerance (1e-9 x the weight x L). Both certify, so the normal
form must choose: the end. The tables are hand-built (the paper laminate's
whole-width values, as tests/test_topology.py); the expected values are the gaps
themselves, never a call of the function under test.
"""

from __future__ import annotations

import numpy as np
import pytest

from piezocrawl import load_robot, solve
from piezocrawl._beam import CLAMPED, FLAT, POINT, TIP, Feature, PieceTable
from piezocrawl._certify import _violations
from piezocrawl._kernel import K_CLAMP, K_FLAT, K_POINT, K_TIP, unpack_table
from piezocrawl._repair import repairs
from piezocrawl._topology import Tolerances, Violation, ViolationKind, check_solved

EI = 0.41641 * 0.025  # N m^2, whole width
Q = 1.46362 * 0.025  # kg/m
G = 9.8
L = 0.1
X0, X1 = -L / 2, L / 2
KINDS = {FLAT: K_FLAT, POINT: K_POINT, TIP: K_TIP, CLAMPED: K_CLAMP}


def table(kappa=(0.0,)):
    n = len(kappa)
    edges = [X0 + L * k / n for k in range(n + 1)]
    return PieceTable.build(edges, [EI] * n, list(kappa), [Q] * n, [], G)


def both_paths(tab, feats):
    """The CLOSE violations of ``check_solved`` (x, value) and the compiled twin's count
    of all violations (the contacts' positions alone decide: no solution, lowest point
    at height 0, no point forces)."""
    tol = Tolerances.for_table(tab, Q * G * L)
    found = check_solved(tab, feats, None, (0.0, 0.0), [], [], tol).violations
    kinds = np.array([KINDS[f.kind] for f in feats])
    fa = np.array([f.a for f in feats])
    fb = np.array([f.b for f in feats])
    cert = np.array([tol.below, tol.close, tol.pull, tol.moment])
    clamped = np.array([any(f.kind == CLAMPED and f.a == x for f in feats) for x in (X0, X1)])
    count = _violations(unpack_table(tab.kernel_table), kinds, fa, fb, 0.0, np.zeros((0, 2)),
                        cert, clamped)
    return [(v.x, v.value) for v in found if v.kind == ViolationKind.CLOSE], len(found), count


def short_of(side, kind, gap):
    """A contact ``gap`` short of the ``side`` end (free, nothing on it), a tip on the
    other end: a flat 1 cm long or a touch point."""
    if side == "left":
        x = X0 + gap
        c = Feature(FLAT, x, X0 + 0.01) if kind == FLAT else Feature(POINT, x, x)
        return [c, Feature(TIP, X1, X1)]
    x = X1 - gap
    c = Feature(FLAT, X1 - 0.01, x) if kind == FLAT else Feature(POINT, x, x)
    return [Feature(TIP, X0, X0), c]


@pytest.mark.parametrize("kind", [FLAT, POINT])
@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("gap_in_l, close", [(1e-8, True), (5e-7, True), (2e-6, False)])
def test_a_contact_a_hair_short_of_a_free_end_is_close(gap_in_l, close, side, kind):
    """Straight strip (kappa0 = 0, so a flat reaching the end has M = 0 there): a flat
    or touch point 1e-8 L or 5e-7 L short of a free end is CLOSE at that end, its value
    the gap; 2e-6 L short (beyond the 1e-6 L that separates contacts) it is not. The
    compiled twin counts exactly the violations the Python check lists."""
    tab = table()
    gap = gap_in_l * L
    closes, n_found, count = both_paths(tab, short_of(side, kind, gap))
    at = X0 if side == "left" else X1
    assert closes == ([(at, pytest.approx(gap, rel=1e-6))] if close else [])
    assert count == n_found


@pytest.mark.parametrize("side", ["left", "right"])
def test_a_flat_short_of_a_curled_free_end_is_not_close(side):
    """A curled end piece (kappa0 = 0.5 /m: |M| = EI kappa0 = 5.2e-3 N m, far over the
    moment tolerance 1e-9 q g L^2 = 3.6e-12 N m): a flat reaching that end is a FLAT_END
    violation, so a flat 5e-7 L short of it may be the exact one (with a heavy end mass
    the overhang's m_end g d balances M within a hair) and is not CLOSE; a touch point
    there is (a tip is its limit, no moment condition at either)."""
    tab = table(kappa=(0.5, 0.0, 0.5))
    gap = 5e-7 * L
    closes, n_found, count = both_paths(tab, short_of(side, FLAT, gap))
    assert closes == [] and count == n_found
    closes, n_found, count = both_paths(tab, short_of(side, POINT, gap))
    at = tab.x[0] if side == "left" else tab.x[-1]  # 3 pieces: x[-1] is 0.05 + 2e-17
    assert closes == [(at, pytest.approx(gap, rel=1e-6))]
    assert count == n_found


def test_a_flat_on_the_end_or_beside_a_clamp_is_not_close_at_a_free_end():
    """A flat reaching the free end (gap 0) is not close; a clamped end keeps its own
    check (a touch point 5e-7 L from the clamp is one CLOSE, at the clamp, not two)."""
    tab = table()
    closes, n_found, count = both_paths(tab, [Feature(FLAT, X0, X0 + 0.01), Feature(TIP, X1, X1)])
    assert closes == [] and count == n_found == 0
    gap = 5e-7 * L
    feats = [Feature(CLAMPED, X0, X0), Feature(POINT, X0 + gap, X0 + gap), Feature(TIP, X1, X1)]
    closes, n_found, count = both_paths(tab, feats)
    assert closes == [(X0, pytest.approx(gap, rel=1e-6))] and count == n_found == 1


@pytest.mark.parametrize("side", ["left", "right"])
def test_the_close_repair_puts_the_contact_on_the_free_end(side):
    """The repair of a CLOSE at a free end: the flat 5e-7 L short reaches the end (its
    other edge kept), the touch point becomes a tip there."""
    tab = table()
    tol = Tolerances.for_table(tab, Q * G * L)
    gap = 5e-7 * L
    at = X0 if side == "left" else X1
    problem = Violation(ViolationKind.CLOSE, at, gap)
    (fixed,) = repairs(short_of(side, FLAT, gap), problem, tab, tol)
    flat = Feature(FLAT, X0, X0 + 0.01) if side == "left" else Feature(FLAT, X1 - 0.01, X1)
    assert flat in fixed and len(fixed) == 2
    (fixed,) = repairs(short_of(side, POINT, gap), problem, tab, tol)
    assert fixed == [Feature(TIP, X0, X0), Feature(TIP, X1, X1)]


@pytest.mark.parametrize(
    "volts",
    [
        [0.0, 61.09775523210354, -304.5686848312199, 0.0, 0.0],  # set 48: 109 nm short
        [57.088756902872646, 213.7923077892467, 1391.9743150212614, 277.80930998018255, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0],  # set 501: flat 45 nm and 40 nm short of both ends
    ],
)
def test_a_near_warm_start_that_ended_short_equals_the_cold_solve(volts):
    """Sets of ``bench/warm_start.py --n 600`` (seed 1; indices 48, 136, 501 of its near
    starts) whose near warm start (every voltage 1 % of its rating above) certified, at
    a6ab618, a flat ending 40-136 nm short of a free end (beside a tip there, or
    nothing), where the cold solve's flat reaches the end. Now the near warm start's
    contacts are the cold solve's, kinds and edges to 1e-12 m; none stops within
    1e-6 L of a free end without reaching it."""
    robot = load_robot("paper")
    lo = np.array([robot.actuator_type(k).voltage_min for k in range(robot.n_actuators)])
    hi = np.array([robot.actuator_type(k).voltage_max for k in range(robot.n_actuators)])
    v = np.array(volts)
    near = solve(robot, np.clip(v + 0.01 * (hi - lo), lo, hi))
    warm = solve(robot, v, initial=near)
    cold = solve(robot, v)
    assert warm.success and cold.success
    assert [c.kind for c in warm.contacts] == [c.kind for c in cold.contacts]
    for c, d in zip(warm.contacts, cold.contacts, strict=True):
        assert abs(c.x_start - d.x_start) <= 1e-12 and abs(c.x_end - d.x_end) <= 1e-12
    x0, x1 = cold.pieces[0][0], cold.pieces[0][-1]
    hair = 1e-6 * (x1 - x0)
    for c in warm.contacts:
        assert not 0.0 < c.x_start - x0 < hair and not 0.0 < x1 - c.x_end < hair
