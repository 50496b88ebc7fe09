"""The lowest point of a piecewise quartic, from its coefficient arrays (a small kernel).

Private module. :func:`lowest_of_quartics` is what the complementarity check asks of
every exact solution: where y(x) is lowest and how low. The candidates are those of
``PPoly.derivative().roots()`` plus the breakpoints: on each piece the roots of the
cubic y', found without a general root finder. y'' is a quadratic, so its roots
(closed form) cut the piece into at most three stretches on which y' is monotone; a
stretch whose ends differ in the sign of y' holds exactly one root, found by
bisection to the last bit of its position. That is as reliable as the eigenvalue
roots of ``PPoly`` (every root of y' in the piece is found, double roots included:
one at a root of y'' is a stretch end) and costs a few microseconds compiled.

A piece that cannot come below the lowest breakpoint is not searched: the
breakpoints' lowest value is found first, and a piece whose quartic is bounded
below, over its whole length, by more than that value (the bound :func:`_above`
allows for the rounding of every evaluation) holds no candidate that could be the
lowest point or tie with it. So the answer is the full search's, bit for bit
(``search_all=True`` runs that), and a solved shape's lifted pieces, a millimetre
above the ground, cost a bound each instead of their roots.

The kernel is compiled with numba when it is installed (lazily, on the first check,
and cached on disk), else it runs as Python (:data:`COMPILED` says which); tests
compare it with dense sampling and with ``PPoly``'s roots, on random quartics and on
solved shapes.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["COMPILED", "lowest_kernel", "lowest_of_quartics"]

EPS = 2.0**-52
"""numpy's ``finfo(float).eps`` (twice the unit roundoff)."""
BISECTION_STEPS = 200
"""Most halvings of a stretch that brackets a root of y' (each halves it; the loop
stops earlier when the midpoint no longer differs from an end: the root is then at
the last bit). 200 covers any stretch of doubles."""


def _horner(c0, c1, c2, c3, c4, t):
    return (((c0 * t + c1) * t + c2) * t + c3) * t + c4


def _slope(c0, c1, c2, c3, t):
    return ((4.0 * c0 * t + 3.0 * c1) * t + 2.0 * c2) * t + c3


def _root_in(c0, c1, c2, c3, u, v, du):
    """The root of the monotone y' in [u, v], by bisection (y'(u) = du, signs differ)."""
    for _ in range(BISECTION_STEPS):
        m = 0.5 * (u + v)
        if m <= u or m >= v:
            break
        dm = _slope(c0, c1, c2, c3, m)
        if dm == 0.0:
            return m
        if (dm < 0.0) == (du < 0.0):
            u, du = m, dm
        else:
            v = m
    return 0.5 * (u + v)


def _curvature_roots(c0, c1, c2, h):
    """The roots of y'' = 12 c0 t^2 + 6 c1 t + 2 c2 strictly inside (0, h), ascending
    (NaN where there is none)."""
    a, b, c = 12.0 * c0, 6.0 * c1, 2.0 * c2
    r1 = r2 = math.nan
    if a == 0.0:
        if b != 0.0:
            r1 = -c / b
    else:
        disc = b * b - 4.0 * a * c
        if disc >= 0.0:
            # the stable form: no cancellation between b and the root of disc
            s = -0.5 * (b + math.copysign(math.sqrt(disc), b))
            if s != 0.0:
                r1, r2 = s / a, c / s
            else:
                r1 = 0.0
    if not 0.0 < r1 < h:
        r1 = math.nan
    if not 0.0 < r2 < h:
        r2 = math.nan
    if math.isnan(r1) or (not math.isnan(r2) and r2 < r1):
        r1, r2 = r2, r1
    return r1, r2


def _above(c0, c1, c2, c3, c4, lo, hi, floor):
    """Whether every value of the quartic (powers of x - lo) that :func:`_lowest` can
    compute on [lo, hi] exceeds ``floor``: the candidates are evaluated at
    t = (lo + u) - lo for u in [0, hi - lo], so t lies in [-d, H] with
    d = 2 eps (|lo| + |hi|) and H = hi - lo + 2 d; there each term c_i t^i is at least
    min(0, c_i) H^i, less a Lipschitz allowance for t < 0, and Horner's rule errs by
    less than 16 eps times the sum of the terms' sizes (64 eps taken, with the
    rounding of the bound itself). NaN coefficients give False."""
    d = 2.0 * EPS * (abs(lo) + abs(hi))
    H = (hi - lo) + 2.0 * d
    H2 = H * H
    t0, t1, t2, t3 = c0 * (H2 * H2), c1 * (H2 * H), c2 * H2, c3 * H
    low = c4 + min(t0, 0.0) + min(t1, 0.0) + min(t2, 0.0) + min(t3, 0.0)
    size = abs(c4) + abs(t0) + abs(t1) + abs(t2) + abs(t3)
    slope = abs(c3) + 2.0 * abs(c2) * H + 3.0 * abs(c1) * H2 + 4.0 * abs(c0) * H2 * H
    return low - 64.0 * EPS * size - slope * d > floor


def _lowest(breaks, coef, search_all=False):
    """(x, y) of the lowest point of the piecewise quartic ``coef`` (scipy PPoly layout,
    shape (5, n), highest power first, in powers of x - breaks[k]) on [breaks[0],
    breaks[-1]]. The critical points come first, the breakpoints after, and the first
    of equal lowest values wins (as ``np.nanargmin`` over PPoly's candidates). Pieces
    bounded below by more than the lowest breakpoint are skipped unless
    ``search_all`` (module docstring: the same answer)."""
    n = coef.shape[1]
    floor = math.inf
    if not search_all:
        for k in range(n + 1):  # the breakpoints' values, as the last loop computes them
            j = min(k, n - 1)
            y = _horner(coef[0, j], coef[1, j], coef[2, j], coef[3, j], coef[4, j],
                        breaks[k] - breaks[j])
            if y < floor:
                floor = y
    best_x, best_y = math.nan, math.inf
    for k in range(n):
        c0, c1, c2, c3, c4 = coef[0, k], coef[1, k], coef[2, k], coef[3, k], coef[4, k]
        h = breaks[k + 1] - breaks[k]
        if c0 == 0.0 and c1 == 0.0 and c2 == 0.0 and c3 == 0.0:
            continue  # constant: its value is the breakpoint's
        if floor < math.inf and _above(c0, c1, c2, c3, c4, breaks[k], breaks[k + 1], floor):
            continue  # nothing here comes down to the lowest breakpoint
        r1, r2 = _curvature_roots(c0, c1, c2, h)
        # the stretches' ends 0, r1, r2, h (the roots that exist: r1 before r2, NaN last)
        stretches = 1 + (not math.isnan(r1)) + (not math.isnan(r2))
        du = _slope(c0, c1, c2, c3, 0.0)
        for j in range(stretches):
            u = 0.0 if j == 0 else (r1 if j == 1 else r2)
            v = h if j == stretches - 1 else (r1 if j == 0 else r2)
            dv = _slope(c0, c1, c2, c3, v)
            t = math.nan
            if du == 0.0 and j > 0:
                t = u  # a root of y' at a root of y'' (a double root of y - c)
            elif (du < 0.0 < dv) or (dv < 0.0 < du):
                t = _root_in(c0, c1, c2, c3, u, v, du)
            if not math.isnan(t):
                # evaluated as PPoly does: at x, in powers of x - breaks[k]
                x = breaks[k] + t
                y = _horner(c0, c1, c2, c3, c4, x - breaks[k])
                if y < best_y:
                    best_x, best_y = x, y
            du = dv
    for k in range(n + 1):
        j = min(k, n - 1)
        t = breaks[k] - breaks[j]
        y = _horner(coef[0, j], coef[1, j], coef[2, j], coef[3, j], coef[4, j], t)
        if y < best_y:
            best_x, best_y = breaks[k], y
    return best_x, best_y


try:  # numba is optional: without it the kernel runs as Python
    import numba

    _horner = numba.njit(cache=True)(_horner)
    _slope = numba.njit(cache=True)(_slope)
    _root_in = numba.njit(cache=True)(_root_in)
    _curvature_roots = numba.njit(cache=True)(_curvature_roots)
    _above = numba.njit(cache=True)(_above)
    _compiled = numba.njit(cache=True)(_lowest)
    COMPILED = True
except ImportError:  # pragma: no cover - numba is installed with the package
    _compiled = _lowest
    COMPILED = False
"""Whether :func:`lowest_of_quartics` runs compiled (numba)."""
lowest_kernel = _compiled
"""The kernel itself, ``(breaks, coef) -> (x, y)`` on float64 arrays, for kernels that
call it from compiled code (``piezocrawl._warm``)."""


def lowest_of_quartics(breaks: np.ndarray, coef: np.ndarray) -> tuple[float, float]:
    """(x, y) of the lowest point of a piecewise polynomial of degree <= 4 given as
    PPoly's ``x`` and ``c`` (module docstring; compiled if numba is installed)."""
    coef = np.asarray(coef, dtype=np.float64)
    if coef.shape[0] < 5:  # a lower degree: zero leading coefficients
        coef = np.vstack([np.zeros((5 - coef.shape[0], coef.shape[1])), coef])
    x, y = _compiled(np.ascontiguousarray(breaks, dtype=np.float64), np.ascontiguousarray(coef))
    return float(x), float(y)
