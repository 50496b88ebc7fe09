"""The per-step contact solve (piezocrawl._dyn_contact) against brute force.

The normal LCP against the enumeration of every active set (small cases: the unique
solution of a P-matrix LCP is the one complementary basis whose z and w are both
>= 0); the 1-D Coulomb minimiser against a dense grid of the objective and against
its optimality condition.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from piezocrawl._dyn_contact import LCP_OK, friction_1d, lcp_murty


def _spd(rng, n):
    a = rng.standard_normal((n, n))
    return a @ a.T + 0.1 * np.eye(n)


def _lcp_enumerated(D, b):
    n = b.size
    for mask in itertools.product([False, True], repeat=n):
        s = np.flatnonzero(mask)
        z = np.zeros(n)
        if s.size:
            z[s] = np.linalg.solve(D[np.ix_(s, s)], -b[s])
        w = D @ z + b
        if np.all(z >= -1e-12) and np.all(w >= -1e-12):
            return z
    raise AssertionError("no complementary basis")


@pytest.mark.parametrize("seed", range(40))
def test_lcp_matches_enumeration(seed):
    rng = np.random.default_rng(seed)
    n = 1 + seed % 7
    D = _spd(rng, n)
    b = rng.standard_normal(n)
    start = rng.random(n) < 0.5
    z, status, _ = lcp_murty(D, b, start.copy(), 500)
    assert status == LCP_OK
    np.testing.assert_allclose(z, _lcp_enumerated(D, b), atol=1e-10)
    w = D @ z + b
    assert np.all(z >= 0) and np.all(w >= -1e-12) and abs(z @ w) < 1e-10


def test_lcp_delassus_of_a_beam():
    """A Delassus matrix of the dynamics (a principal submatrix of W^-1, badly
    scaled: masses of grams, stiffness of a strip) is solved as well."""
    from piezocrawl import load_robot
    from piezocrawl._dyn_model import build_strip

    m = build_strip(load_robot("paper"), [], 0.02)
    h = 1e-3
    W = m.M + (0.5 * h) ** 2 * m.K
    D = np.linalg.inv(W)[0::2, 0::2][:6, :6]
    rng = np.random.default_rng(3)
    b = rng.standard_normal(6) * 0.01
    z, status, _ = lcp_murty(D, b, np.zeros(6, dtype=bool), 500)
    assert status == LCP_OK
    np.testing.assert_allclose(z, _lcp_enumerated(D, b), rtol=1e-8, atol=1e-14)


def _objective(V, mass, v_free, b, a):
    return 0.5 * mass * (V - v_free) ** 2 + np.sum(a * np.abs(V[..., None] - b), axis=-1)


@pytest.mark.parametrize("seed", range(60))
def test_friction_minimiser_matches_grid(seed):
    rng = np.random.default_rng(seed)
    n = seed % 6
    mass = 10 ** rng.uniform(-2, 0)
    b = rng.standard_normal(n) * 0.01
    if n >= 3 and seed % 3 == 0:
        b[1] = b[0]  # tied breakpoints: a flat contact region at one slip velocity
    a = rng.random(n) * 0.01 * mass
    v_free = rng.standard_normal() * 0.02
    V, lam, stuck = friction_1d(mass, v_free, b, a)
    grid = np.linspace(-0.1, 0.1, 400001)
    Vg = grid[np.argmin(_objective(grid, mass, v_free, b, a))]
    assert abs(V - Vg) <= 1e-6
    assert _objective(np.array([V]), mass, v_free, b, a)[0] <= _objective(
        np.array([Vg]), mass, v_free, b, a
    )[0] + 1e-15
    # the friction impulses sum to the momentum change and stay in their cones
    assert abs(np.sum(lam) - mass * (V - v_free)) <= 1e-12 * max(1.0, mass)
    assert np.all(np.abs(lam) <= a * (1 + 1e-12) + 1e-18)
    for k in range(n):
        if not stuck[k]:
            assert lam[k] == pytest.approx(-a[k] * np.sign(V - b[k]))
        else:
            assert V == b[k]


def test_friction_free_body_and_full_stick():
    assert friction_1d(1.0, 0.3, np.zeros(0), np.zeros(0))[0] == 0.3
    # one contact strong enough to hold: V = b, the impulse takes all the momentum
    V, lam, stuck = friction_1d(2.0, 0.1, np.array([0.0]), np.array([1.0]))
    assert V == 0.0 and stuck[0] and lam[0] == pytest.approx(-0.2)
    # too weak: slides, decelerated by a
    V, lam, stuck = friction_1d(2.0, 0.1, np.array([0.0]), np.array([0.05]))
    assert V == pytest.approx(0.1 - 0.05 / 2.0) and not stuck[0]


def test_friction_ties_within_tolerance():
    """Contacts creeping apart at 1e-13 m/s act as one: on a slope whose pull the
    static friction of all of them can hold, the body stays (V = b)."""
    b = np.array([0.0, 1e-13, -2e-13, 3e-13])
    a = np.full(4, 0.1)
    V, lam, stuck = friction_1d(1.0, -0.35, b, a, 1e-8)
    assert abs(V) <= 1e-12 and np.all(stuck)
    assert np.sum(lam) == pytest.approx(0.35)
    # without the tolerance the exact minimiser lets two of them pull the other way
    V0, lam0, stuck0 = friction_1d(1.0, -0.35, b, a)
    assert np.sum(np.abs(lam0)) > 0.35 + 1e-9 or stuck0.sum() < 4


def test_lowest_interior_point_against_a_dense_grid():
    """The closed-form lowest point of an element's cubic (roots of the derivative)
    against a grid of 20,001 points: the same interior minimum, or none."""
    from piezocrawl._dyn_points import lowest_interior, shape_row

    rng = np.random.default_rng(7)
    h = 5e-3
    row = np.zeros(4)
    t = np.linspace(0.0, 1.0, 20001)
    for _ in range(300):
        u = rng.standard_normal(4) * np.array([1e-6, 1e-3, 1e-6, 1e-3])
        slope = rng.standard_normal() * 1e-3 if rng.random() < 0.3 else 0.0
        rows = np.array([shape_row(tt, h, row) or row.copy() for tt in t])
        y = rows @ u - slope * h * t
        interior = np.flatnonzero((y[1:-1] < y[:-2]) & (y[1:-1] < y[2:])) + 1
        got = lowest_interior(u, h, slope)
        if interior.size == 0:
            assert got == -1.0
        else:
            assert got == pytest.approx(t[interior[0]], abs=1e-4)


def test_partial_contraction_is_the_integral_of_the_slope_squared():
    """int_0^t y'^2 over an element from the Gauss rule against the trapezoid rule on
    a fine grid of the same cubic's slope (finite differences of its heights)."""
    from piezocrawl._dyn_points import partial_forms, shape_row

    h = 4e-3
    u = np.array([1e-5, 2e-3, -3e-6, -1e-3])
    w = np.array([0.0, 1.0, 0.0, 0.5])
    row = np.zeros(4)
    t = np.linspace(0.0, 0.7, 70001)
    y = np.array([shape_row(tt, h, row) or row @ u for tt in t])
    z = np.array([shape_row(tt, h, row) or row @ w for tt in t])
    dy, dz = np.gradient(y, t * h), np.gradient(z, t * h)
    cc, cw = partial_forms(u, w, 0.7, h)
    assert cc == pytest.approx(np.trapezoid(dy * dy, t * h), rel=1e-6)
    assert cw == pytest.approx(np.trapezoid(dy * dz, t * h), rel=1e-6)
