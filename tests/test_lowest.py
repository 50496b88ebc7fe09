"""The lowest point of a piecewise quartic from its coefficients (piezocrawl._lowest).

Every expected value comes another way: PPoly's own derivative roots (eigenvalues of
a companion matrix), a dense sampling refined by a local quadratic, or a closed form.
"""

import numpy as np
import pytest
from scipy.interpolate import PPoly

from piezocrawl import load_robot, solve
from piezocrawl._lowest import lowest_of_quartics


def by_ppoly_roots(poly):
    """The former check: PPoly's critical points and the breakpoints as candidates."""
    crit = poly.derivative().roots(extrapolate=False)
    crit = crit[np.isfinite(crit)]
    cand = np.concatenate([crit, poly.x])
    yv = poly(cand)
    k = int(np.nanargmin(yv))
    return float(cand[k]), float(yv[k])


def random_quartics(rng, n_pieces):
    """Continuous piecewise quartics with coefficients over six decades."""
    breaks = np.cumsum(np.concatenate([[rng.normal()], rng.uniform(0.01, 1.0, n_pieces)]))
    coef = rng.normal(size=(5, n_pieces)) * 10.0 ** rng.uniform(-3, 3, size=(5, 1))
    for k in range(1, n_pieces):  # continuous, as a beam's y
        coef[4, k] = np.polyval(coef[:, k - 1], breaks[k] - breaks[k - 1])
    return breaks, coef


@pytest.mark.parametrize("seed", range(40))
def test_random_quartics_agree_with_ppoly_roots(seed):
    """On random piecewise quartics (coefficients over six decades) the lowest value
    agrees with PPoly's roots to round-off of the values, and lies at or below every
    point of a dense sampling."""
    rng = np.random.default_rng(seed)
    breaks, coef = random_quartics(rng, int(rng.integers(1, 12)))
    poly = PPoly(coef, breaks)
    x, y = lowest_of_quartics(breaks, coef)
    xr, yr = by_ppoly_roots(poly)
    scale = np.max(np.abs(poly(np.linspace(breaks[0], breaks[-1], 2001)))) + 1e-300
    assert y == pytest.approx(yr, abs=1e-12 * scale)
    assert float(poly(x)) == pytest.approx(y, abs=1e-13 * scale)
    dense = poly(np.linspace(breaks[0], breaks[-1], 200001))
    assert y <= dense.min() + 1e-13 * scale


def test_a_double_root_and_a_touching_minimum():
    """y = (x - 0.3)^2 (x - 0.7)^2 on [0, 1]: minima y = 0 at 0.3 and 0.7 (y' has a root
    there, y'' does not vanish) and a maximum between; y = (x - 0.5)^4 - 1e-14: a
    quadruple root of y' at 0.5 (y'' = 0 there too), lowest value -1e-14 exactly."""
    c = np.polynomial.polynomial.polyfromroots([0.3, 0.3, 0.7, 0.7])[::-1]  # highest first
    x, y = lowest_of_quartics(np.array([0.0, 1.0]), c.reshape(5, 1))
    assert y == pytest.approx(0.0, abs=1e-16)
    assert min(abs(x - 0.3), abs(x - 0.7)) < 1e-7  # y ~ (x - x0)^2 near a minimum
    c = np.polynomial.polynomial.polyfromroots([0.5] * 4)[::-1].copy()
    c[-1] -= 1e-14
    x, y = lowest_of_quartics(np.array([0.0, 1.0]), c.reshape(5, 1))
    assert y == pytest.approx(-1e-14, abs=1e-17) and x == pytest.approx(0.5, abs=1e-3)


def test_lower_degrees_and_flat_pieces():
    """A cubic (leading zero), a line and a flat piece: y = x^3 - x on [0, 2] is lowest
    at 1/sqrt(3), -2/(3 sqrt(3)); a falling line is lowest at its right end; a piece
    identically zero is lowest (0) at a breakpoint."""
    x, y = lowest_of_quartics(np.array([0.0, 2.0]), np.array([[0.0], [1.0], [0.0], [-1.0], [0.0]]))
    assert x == pytest.approx(1 / np.sqrt(3), rel=1e-12)
    assert y == pytest.approx(-2 / (3 * np.sqrt(3)), rel=1e-14)
    x, y = lowest_of_quartics(np.array([0.0, 1.0]), np.array([[-2.0], [1.0]]))
    assert (x, y) == (1.0, pytest.approx(-1.0))
    x, y = lowest_of_quartics(np.array([0.0, 1.0, 2.0]), np.zeros((5, 2)))
    assert (x, y) == (0.0, 0.0)


@pytest.mark.parametrize(
    "volts,kwargs",
    [
        ([300, 300, 1000, 300, 300], {}),
        ([0, 300, 0, 300, 0], {"masses": [(-0.1, 0.005)]}),
        ([300, 0, 0, 0, 300], {}),
        ([-60, 300, 1000, 300, -60], {"clamp": "both"}),
        ([6.1e-5] * 5, {}),
    ],
)
def test_solved_shapes_agree_with_ppoly_roots(volts, kwargs):
    """On solved shapes (point and flat contacts, clamps, sub-volt bumps) the lowest
    point is PPoly's to 1e-18 m, and nothing of a fine grid is lower."""
    eq = solve(load_robot("paper"), volts, **kwargs)
    x, y = lowest_of_quartics(eq.shape.x, eq.shape.c)
    xr, yr = by_ppoly_roots(eq.shape)
    assert y == pytest.approx(yr, abs=1e-18)
    assert y <= eq.height(eq.grid(20001)).min() + 1e-18


def _searched(breaks, coef, search_all):
    from piezocrawl import _lowest

    return _lowest._compiled(np.ascontiguousarray(breaks, dtype=float),
                             np.ascontiguousarray(coef, dtype=float), search_all)


@pytest.mark.parametrize("seed", range(12))
def test_skipping_pieces_above_the_lowest_breakpoint_changes_nothing(seed):
    """A piece bounded below by more than the lowest breakpoint is not searched (issue
    #10): on random piecewise quartics, some lifted by up to a millimetre, some with a
    minimum within round-off of the lowest breakpoint (a near tie, which the bound must
    not skip), the answer is the full search's bit for bit."""
    rng = np.random.default_rng(seed)
    for _ in range(200):
        breaks, coef = random_quartics(rng, int(rng.integers(1, 12)))
        coef = coef * 10.0 ** rng.uniform(-6, 0)
        k = int(rng.integers(coef.shape[1]))
        if rng.random() < 0.5:  # a lifted piece: a bump far above the rest
            coef[4, k] += abs(coef[4]).max() * rng.uniform(1, 1e3)
        else:  # a piece whose minimum (at its start) ties the lowest breakpoint
            y0 = min(np.polyval(coef[:, j], t) for j, t in
                     zip(range(coef.shape[1]), np.diff(breaks), strict=True))
            coef[:, k] = [abs(coef[0, k]), 0.0, abs(coef[2, k]), 0.0,
                          y0 * (1 + rng.choice([-1.0, 0.0, 1.0]) * 2.0**-52)]
        fast, full = _searched(breaks, coef, False), _searched(breaks, coef, True)
        assert np.array_equal(np.array(fast), np.array(full), equal_nan=True)
        assert np.signbit(fast[1]) == np.signbit(full[1])


@pytest.mark.parametrize("volts", [[300, 300, 1000, 300, 300], [0, 300, 0, 300, 0],
                                   [300, 0, 0, 0, 300], [6.1e-5] * 5,
                                   [-60, 300, 1500, 300, -60]])
def test_skipping_pieces_on_solved_shapes_changes_nothing(volts):
    """The same on solved shapes (humps, flats, a sub-volt bump): the full search's
    answer bit for bit."""
    eq = solve(load_robot("paper"), volts)
    assert _searched(eq.shape.x, eq.shape.c, False) == _searched(eq.shape.x, eq.shape.c, True)


def test_the_bound_skips_a_lifted_piece_and_keeps_one_that_reaches_the_floor():
    """y = 1e-3 + (x - 0.5)^2 on [0, 1] beside a piece at 0: the bound 1e-3 - 0.25
    does not exceed the floor 0, so the piece is searched; y = 1e-3 + x^2 on [0, 1]
    is at least 1e-3 > 0 and is skipped; a NaN coefficient is never skipped."""
    from piezocrawl import _lowest

    assert not _lowest._above(0.0, 0.0, 1.0, -1.0, 0.25 + 1e-3, 0.0, 1.0, 0.0)
    assert _lowest._above(0.0, 0.0, 1.0, 0.0, 1e-3, 0.0, 1.0, 0.0)
    assert not _lowest._above(np.nan, 0.0, 1.0, 0.0, 1e-3, 0.0, 1.0, 0.0)
    assert not _lowest._above(0.0, 0.0, 0.0, 0.0, 1e-3, 0.0, 1.0, 1e-3)
