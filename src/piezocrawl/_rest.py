"""Zero-gravity rest position: the free shape on its supporting line.

Private module. Without gravity and without a clamp nothing presses the strip into
the ground, so :func:`piezocrawl.solve` takes the rest position as the limit of
vanishing gravity (:func:`rest_position`).
"""

from __future__ import annotations

from bisect import bisect_right

import numpy as np
from scipy.interpolate import PPoly
from scipy.optimize import brentq

from ._beam import POINT, TIP, Feature, PieceTable


def centre_of_mass(table, point_masses, total_mass: float) -> float:
    """Centre of mass of strip (segment ``table``) and ``point_masses``, m from the centre."""
    strip = float(np.sum(table.mass_per_length * 0.5 * np.diff(table.edges**2)))
    return (strip + sum(m * p for p, m in point_masses)) / total_mass


def rest_features(tab: PieceTable, points) -> list[Feature]:
    """Contact features of the zero-gravity rest position: tips at the ends, else points."""
    return [Feature(TIP, p, p) if p in (tab.x0, tab.x1) else Feature(POINT, p, p) for p in points]


def rest_position(tab: PieceTable, com: float):
    """Zero gravity: the free shape resting on the ground as g -> 0.

    As g -> 0 the elastic sag vanishes and the strip keeps its free shape
    y'' = kappa0; it rests on the supporting line of that shape's lower convex
    hull that passes under the centre of mass (the placement of least potential
    energy). Returns (poly, contact positions).

    The line's slope is the root of :func:`_FreeShape.gap` (Brent's method); the
    shape is evaluated in Python floats with the operations of ``PPoly`` (:class:
    `_FreeShape`), the same bits, since the ~95 evaluations of ``gap`` a root can take
    cost ~30 ms through ``PPoly`` calls and ~2 ms so (the zero-gravity stress cases).
    """
    shape = _FreeShape(tab)
    free = PPoly(np.array(shape.coef).T, np.array(shape.breaks))
    dfree = free.derivative()
    x0, x1 = tab.x0, tab.x1
    smax = float(np.max(np.abs(dfree(np.linspace(x0, x1, 201))))) + 1.0

    def gap(s: float) -> float:
        return shape.best(s, x0, com)[1] - shape.best(s, com, x1)[1]

    if gap(-smax) * gap(smax) < 0:
        s = brentq(gap, -smax, smax, xtol=1e-15, rtol=1e-15, maxiter=200)
        p1, p2 = shape.best(s, x0, com)[0], shape.best(s, com, x1)[0]
    else:  # the centre of mass sits over a single touch point: the tangent there
        s = float(dfree(com))
        p1 = p2 = com
    line_c = float(free(p1)) - s * p1
    c = np.array(shape.coef).T.copy()
    # subtract the line a + s x, expressed in each piece's local coordinate
    for j in range(len(tab.EI)):
        c[4, j] -= line_c + s * tab.x[j]
        c[3, j] -= s
    poly = PPoly(c, np.array(shape.breaks))
    contacts = sorted({p1, p2})
    return poly, contacts


class _FreeShape:
    """The free shape y'' = kappa0 with y = y' = 0 at the left end, piecewise quadratic,
    evaluated in Python floats as ``scipy.interpolate.PPoly`` evaluates it (the same
    bits: its interval search, right-continuous but for the last break, and its sum of
    coefficient times power, ``(y + y' t) + (k/2) t^2`` plus the zero terms)."""

    __slots__ = ("breaks", "coef", "convex", "kappa", "n")

    def __init__(self, tab: PieceTable):
        self.breaks = [float(x) for x in tab.x]
        self.kappa = [float(k) for k in tab.kappa]
        self.n = len(tab.EI)
        coef = []
        y = yp = 0.0
        for j in range(self.n):
            h = self.breaks[j + 1] - self.breaks[j]
            k = self.kappa[j]
            coef.append((0.0, 0.0, k / 2, yp, y))
            y += yp * h + k * h * h / 2
            yp += k * h
        self.coef = coef
        # the pieces with a stationary point of y - s x: (a, b, kappa, slope at a)
        self.convex = [(self.breaks[j], self.breaks[j + 1], self.kappa[j], coef[j][3] + 0.0)
                       for j in range(self.n) if self.kappa[j] > 0]

    def value(self, x: float) -> float:
        """y(x), PPoly's bits (x within the breaks): its sum c_k t^k, constant first,
        the powers by repeated products, the zero cubic and quartic terms added too."""
        j = bisect_right(self.breaks, x) - 1
        j = 0 if j < 0 else (self.n - 1 if j >= self.n else j)
        t = x - self.breaks[j]
        _, _, k2, slope, y = self.coef[j]
        t2 = t * t
        t3 = t2 * t
        return (((0.0 + y * 1.0) + slope * t) + k2 * t2) + 0.0 * t3 + 0.0 * (t3 * t)

    def best(self, s: float, lo: float, hi: float) -> tuple[float, float]:
        """argmin and min of y(x) - s x on [lo, hi] (the first of equal minima, in the
        order: lo, hi, then the pieces' stationary points left to right)."""
        x_best, v_best = lo, self.value(lo) - s * lo
        v = self.value(hi) - s * hi
        if v < v_best:
            x_best, v_best = hi, v
        for a, b, k, slope in self.convex:
            if b > lo and a < hi:
                # PPoly's derivative at a break: the slope coefficient plus zero terms
                x = a + (s - slope) / k
                if (a if a > lo else lo) <= x <= (b if b < hi else hi):
                    v = self.value(x) - s * x
                    if v < v_best:
                        x_best, v_best = x, v
        return x_best, v_best
