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
