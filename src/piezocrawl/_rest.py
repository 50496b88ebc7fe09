"""Zero-gravity rest position: the free shape on its supporting line.

Private module. Without gravity and without a clamp nothing presses the strip into
the ground, so :func:`piezocrawl.solve` takes the rest position as the limit of
vanishing gravity (:func:`rest_position`).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import PPoly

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
    """
    # free shape with y = y' = 0 at the left end
    breaks = list(tab.x)
    coef = []
    y = yp = 0.0
    for j in range(len(tab.EI)):
        h = tab.x[j + 1] - tab.x[j]
        k = tab.kappa[j]
        coef.append((0.0, 0.0, k / 2, yp, y))
        y += yp * h + k * h * h / 2
        yp += k * h
    free = PPoly(np.array(coef).T, np.array(breaks))
    dfree = free.derivative()

    def best(s: float, lo: float, hi: float) -> tuple[float, float]:
        """argmin and min of y(x) - s x on [lo, hi]."""
        cand = [lo, hi]
        for j in range(len(tab.EI)):
            a, b = tab.x[j], tab.x[j + 1]
            if tab.kappa[j] > 0 and b > lo and a < hi:
                x = a + (s - float(dfree(a))) / tab.kappa[j]
                if max(a, lo) <= x <= min(b, hi):
                    cand.append(x)
        cand = np.array(cand)
        v = free(cand) - s * cand
        k = int(np.argmin(v))
        return float(cand[k]), float(v[k])

    x0, x1 = tab.x0, tab.x1
    smax = float(np.max(np.abs(dfree(np.linspace(x0, x1, 201))))) + 1.0

    def gap(s: float) -> float:
        return best(s, x0, com)[1] - best(s, com, x1)[1]

    from scipy.optimize import brentq

    if gap(-smax) * gap(smax) < 0:
        s = brentq(gap, -smax, smax, xtol=1e-15, rtol=1e-15, maxiter=200)
        p1, p2 = best(s, x0, com)[0], best(s, com, x1)[0]
    else:  # the centre of mass sits over a single touch point: the tangent there
        s = float(dfree(com))
        p1 = p2 = com
    line_c = float(free(p1)) - s * p1
    c = np.array(coef).T.copy()
    # subtract the line a + s x, expressed in each piece's local coordinate
    for j in range(len(tab.EI)):
        c[4, j] -= line_c + s * tab.x[j]
        c[3, j] -= s
    poly = PPoly(c, np.array(breaks))
    contacts = sorted({p1, p2})
    return poly, contacts
