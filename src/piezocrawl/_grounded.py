"""The exact solution of one contact topology on a piecewise-linear ground.

Private module: the kernel of :func:`piezocrawl.solve` with ``ground=`` platforms or a
profile (:mod:`piezocrawl.ground`). The ground is cut into *supports*, intervals where
it is one straight line ``h(x) = y_lo + slope (x - lo)``; between supports (the gaps
between platforms) there is none. Writing ``y = z + h`` keeps the beam's span
integrals of :mod:`piezocrawl._beam` unchanged (``z'' = y''`` on a straight ground):
only the values a span's ends are held at change, ``y = h(x)`` and ``y' = h'(x)`` at a
touch point or a flat edge instead of 0 and 0. These enter the compatibility
integrals J0, J1 as constants (:func:`solve_span`).

A contact here is a touch point, a flat region, a tip (a strip end on a support), or
a *corner*: a contact pinned at a support's end (a platform edge, the top of a step,
a ridge), at y = h there with its slope the unknown instead of its position, the
moment continuous across it and a point force >= 0. Whether the strip stays out of
the support beside it is the penetration check of :mod:`piezocrawl._ground_search`.

Everything here is pure Python (the spans go through :func:`piezocrawl._beam.
span_integrals`, the polynomials and point forces through the kernels of
:mod:`piezocrawl._beam`, compiled or not, the same bits): the compiled and the
reference paths agree because they are the same code.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _beam
from ._beam import CLAMP, FLAT, FREE, PIN, POINT, TIP, Feature, PieceTable, Span

CORNER = "corner"
"""A contact pinned at a support's end (its slope unknown)."""

NEWTON_RTOL = 1e-14
"""Relative to the moment scale: the residual at which Newton has converged."""
NEWTON_ACCEPT = 1e-12
"""Relative to the moment scale: a residual that stops falling below this is
converged too (round-off of the span integrals of a long topology)."""
NEWTON_MAX_ITER = 40
NEWTON_PATIENCE = 15
"""Iterations after which a residual still above :data:`NEWTON_STALLED` ends the
topology: converging solves were far below it by then (a stalled one took the whole
budget, 40 Jacobians, a third of the slow solves' time)."""
NEWTON_STALLED = 1e-6
GAP = 1e-9
"""Relative to the strip length: positions stay this far apart and inside supports."""
POSITION_STEP = 1e-8
"""Relative to the strip length: the difference step of a position."""
SLOPE_STEP = 1e-6
"""The difference step of a corner's slope (the residuals are linear in it)."""
CACHE_SIZE = 4096
"""Spans one Newton solve keeps (:func:`residuals`)."""
OUT_OF_SUPPORT = 5
"""Full Newton steps in a row that would take a contact off its support before the
topology is given up for the edge (:class:`EdgeReached`)."""


@dataclass(frozen=True)
class Support:
    """A straight stretch of ground: ``h(x) = y_lo + slope (x - lo)`` on ``[lo, hi]``."""

    lo: float
    hi: float
    y_lo: float
    slope: float
    corner_lo: bool
    """Whether ``lo`` is a corner (the strip may rest on it with any slope that keeps
    it above the support): a platform edge or a step's top inside the strip."""
    corner_hi: bool

    def height(self, x: float) -> float:
        return self.y_lo + self.slope * (x - self.lo)


@dataclass(frozen=True)
class Touch:
    """A contact on support ``support``: ``kind`` POINT, FLAT, TIP or CORNER; a corner's
    ``slope`` is the strip's slope there (an unknown), the others lie on the support."""

    kind: str
    a: float
    b: float
    support: int
    slope: float = 0.0


class GroundFailure(Exception):
    """Newton found no solution of a topology; ``touches`` is its last iterate."""

    def __init__(self, message: str, touches=None):
        super().__init__(message)
        self.touches = touches


class EdgeReached(GroundFailure):
    """Newton kept taking contact ``index`` off its support, across ``edge`` (m)."""

    def __init__(self, message, touches, index: int, edge: float):
        super().__init__(message, touches)
        self.index = index
        self.edge = edge


def solve_span(tab: PieceTable, a, b, left, right, ya, ta, yb, tb) -> Span:
    """One span's moment and start values with its ends held at heights ``ya``, ``yb``
    and (clamped ends) slopes ``ta``, ``tb``.

    With y'(b) - y'(a) = J0 and y(b) - y(a) - y'(a) L = L J0 - J1 (J0, J1 the
    compatibility integrals of :func:`piezocrawl._beam.solve_span`), held values only
    shift the right-hand sides; all zero, this is :func:`piezocrawl._beam.solve_span`.
    """
    L = b - a
    A0, B0, B1, c0, c1, Pv, Ps = _beam.span_integrals(tab, a, b)
    g = tab.g
    y0, t0 = ya, ta
    try:
        if left == CLAMP and right == CLAMP:
            d0 = c0 - (tb - ta)
            d1 = c1 - (L * tb + ya - yb)
            det = A0 * B1 - B0 * B0
            Ma = (-d0 * B1 + d1 * B0) / det
            Va = (-A0 * d1 + B0 * d0) / det
        elif left == CLAMP and right == FREE:
            Va = g * tab.end_mass(1) - Ps
            Ma = -Va * L - Pv
        elif left == FREE and right == CLAMP:
            Ma = 0.0
            Va = -g * tab.end_mass(0)
            J0, J1 = c0 + B0 * Va, c1 + B1 * Va
            t0 = tb - J0
            y0 = yb - tb * L + J1
        elif left == PIN and right == CLAMP:
            Ma = 0.0
            Va = (L * tb - yb + ya - c1) / B1
            t0 = tb - (c0 + B0 * Va)
        elif left == CLAMP and right == PIN:
            a11, a12, r1 = 1.0, L, -Pv
            a21, a22 = L * A0 - B0, L * B0 - B1
            r2 = c1 - L * c0 + (yb - ya - ta * L)
            det = a11 * a22 - a12 * a21
            Ma = (r1 * a22 - a12 * r2) / det
            Va = (a11 * r2 - a21 * r1) / det
        elif left == PIN and right == PIN:
            Ma = 0.0
            Va = -Pv / L
            J0, J1 = c0 + B0 * Va, c1 + B1 * Va
            t0 = (yb - ya - L * J0 + J1) / L
        else:
            raise GroundFailure(f"span [{a}, {b}] with ends {left}/{right} has no equilibrium")
    except ZeroDivisionError:
        raise GroundFailure(f"span [{a}, {b}] is degenerate") from None
    return Span(a, b, left, right, Ma, Va, Ma + Va * L + Pv, Va + Ps, y0, t0)


def held(sup: Support, t: Touch, x: float) -> tuple[float, float]:
    """(height, slope) the strip has at ``x`` on contact ``t``."""
    return sup.height(x), (t.slope if t.kind == CORNER else sup.slope)


def spans_of(tab: PieceTable, sups, touches) -> list[tuple]:
    """The spans between consecutive contacts and to the free ends, each as
    (a, b, left, right, ya, ta, yb, tb)."""
    x0, x1 = tab.x[0], tab.x[-1]
    spans = []
    cur = (x0, FREE, 0.0, 0.0)
    for t in touches:
        sup = sups[t.support]
        if t.kind == TIP:
            y = sup.height(t.a)
            if t.a == x0:
                cur = (x0, PIN, y, 0.0)
                continue
            if cur[0] < x1:
                spans.append((cur[0], x1, cur[1], PIN, cur[2], cur[3], y, 0.0))
            return spans
        ya, ta = held(sup, t, t.a)
        if t.a > cur[0]:
            spans.append((cur[0], t.a, cur[1], CLAMP, cur[2], cur[3], ya, ta))
        yb, tb = held(sup, t, t.b)
        cur = (t.b, CLAMP, yb, tb)
    if cur[0] < x1:
        spans.append((cur[0], x1, cur[1], FREE, cur[2], cur[3], 0.0, 0.0))
    return spans


def unknowns(tab: PieceTable, touches) -> list[tuple[int, int]]:
    """(contact index, 0: a / 1: b / 2: slope) of every unknown."""
    out = []
    for i, t in enumerate(touches):
        if t.kind == POINT:
            out.append((i, 0))
        elif t.kind == CORNER:
            out.append((i, 2))
        elif t.kind == FLAT:
            if t.a > tab.x0:
                out.append((i, 0))
            if t.b < tab.x1:
                out.append((i, 1))
    return out


def residuals(tab: PieceTable, sups, touches, cache: dict | None = None):
    """(moment residuals, spans): moment continuity at touch points and corners,
    M = -EI kappa0 at the inner edges of flat regions. ``cache`` memoises the spans
    by their ends (a difference column moves one unknown: one or two spans change)."""
    if cache is None:
        spans = [solve_span(tab, *s) for s in spans_of(tab, sups, touches)]
    else:
        if len(cache) > CACHE_SIZE:
            cache.clear()
        spans = []
        for s in spans_of(tab, sups, touches):
            sp = cache.get(s)
            if sp is None:
                sp = cache[s] = solve_span(tab, *s)
            spans.append(sp)
    by_end = {s.b: s for s in spans}
    by_start = {s.a: s for s in spans}
    res = []
    try:
        for t in touches:
            if t.kind in (POINT, CORNER):
                res.append(by_end[t.a].Mb - by_start[t.a].Ma)
            elif t.kind == FLAT:
                mf = _beam.flat_moment(tab, t.a, t.b)
                if t.a > tab.x0:
                    res.append(by_end[t.a].Mb - mf)
                if t.b < tab.x1:
                    res.append(by_start[t.b].Ma - mf)
    except KeyError:
        raise GroundFailure("a contact sits on an end or on another contact", touches) from None
    return res, spans


def values(touches, slots) -> list[float]:
    return [touches[i].slope if s == 2 else (touches[i].a if s == 0 else touches[i].b)
            for i, s in slots]


def with_values(touches, slots, z) -> list[Touch]:
    out = list(touches)
    for (i, s), v in zip(slots, z, strict=True):
        t = out[i]
        v = float(v)
        if s == 2:
            out[i] = Touch(t.kind, t.a, t.b, t.support, v)
        elif t.kind == POINT:
            out[i] = Touch(t.kind, v, v, t.support, t.slope)
        elif s == 0:
            out[i] = Touch(t.kind, v, t.b, t.support, t.slope)
        else:
            out[i] = Touch(t.kind, t.a, v, t.support, t.slope)
    return out


def off_support(tab: PieceTable, sups, touches, gap: float) -> tuple[int, float] | None:
    """(index, edge) of the first contact whose free position left its support."""
    for i, t in enumerate(touches):
        if t.kind not in (POINT, FLAT):
            continue
        sup = sups[t.support]
        lo = sup.lo if (sup.lo <= tab.x0 and t.kind == FLAT) else sup.lo + gap
        hi = sup.hi if (sup.hi >= tab.x1 and t.kind == FLAT) else sup.hi - gap
        if t.a < lo:
            return i, sup.lo
        if t.b > hi:
            return i, sup.hi
    return None


def ordered(tab: PieceTable, sups, touches, gap: float) -> bool:
    """Contacts on their supports, in order, apart, flats of positive length."""
    if off_support(tab, sups, touches, gap) is not None:
        return False
    prev = -np.inf
    for t in touches:
        if t.kind == TIP:
            continue
        if t.kind == FLAT and not t.b - t.a > gap:
            return False
        if t.kind == POINT and not (tab.x0 + gap < t.a < tab.x1 - gap):
            return False
        if not t.a > prev + gap:
            return False
        prev = t.b
    return True


def newton(tab: PieceTable, sups, touches, scale: float):
    """Solve a topology's equations; returns (touches, spans, iterations) or raises a
    :class:`GroundFailure` (an :class:`EdgeReached` when the solution lies off a
    contact's support)."""
    slots = unknowns(tab, touches)
    length = tab.x1 - tab.x0
    gap = GAP * length
    cache: dict = {}
    r, spans = residuals(tab, sups, touches, cache)
    if len(r) != len(slots):
        raise GroundFailure("the topology's equations do not match its unknowns", touches)
    if not slots:
        return touches, spans, 0
    steps = [SLOPE_STEP if s == 2 else POSITION_STEP * length for _, s in slots]
    z = np.array(values(touches, slots))
    r = np.asarray(r) / scale
    norm = float(np.max(np.abs(r)))
    outside = 0
    for it in range(1, NEWTON_MAX_ITER + 1):
        if norm < NEWTON_RTOL:
            return touches, spans, it - 1
        J = _jacobian(tab, sups, touches, slots, z, r, scale, steps, cache)
        try:
            step = -np.linalg.solve(J, r)
        except np.linalg.LinAlgError:
            raise GroundFailure("singular Jacobian", touches) from None
        if not np.all(np.isfinite(step)):
            raise GroundFailure("non-finite step", touches)
        full = with_values(touches, slots, z + step)
        away = off_support(tab, sups, full, gap)
        outside = outside + 1 if away is not None else 0
        if outside >= OUT_OF_SUPPORT:
            raise EdgeReached("a contact runs off its support", touches, *away)
        found = _damped(tab, sups, touches, slots, z, step, norm, scale, gap, cache)
        if found is None:
            if away is not None:
                raise EdgeReached("a contact runs off its support", touches, *away)
            raise GroundFailure("no damped step keeps the contacts apart", touches)
        t, z, r, spans, touches, new = found
        if new < NEWTON_ACCEPT and new >= 0.5 * norm:
            return touches, spans, it
        if it >= NEWTON_PATIENCE and new > NEWTON_STALLED:
            raise GroundFailure(f"no convergence in {it} iterations (stalled)", touches)
        norm = new
    if norm < NEWTON_ACCEPT:
        return touches, spans, NEWTON_MAX_ITER
    raise GroundFailure(f"no convergence in {NEWTON_MAX_ITER} iterations", touches)


def _jacobian(tab, sups, touches, slots, z, r, scale, steps, cache):
    n = len(z)
    J = np.empty((n, n))
    for k in range(n):
        h = steps[k]
        for sign in (1.0, -1.0):
            zk = z.copy()
            zk[k] += sign * h
            fk = with_values(touches, slots, zk)
            if slots[k][1] == 2 or ordered(tab, sups, fk, 0.0):
                break
        else:
            raise GroundFailure("a difference step crosses a neighbouring contact", touches)
        rk, _ = residuals(tab, sups, fk, cache)
        J[:, k] = (np.asarray(rk) / scale - r) / (sign * h)
    return J


def _damped(tab, sups, touches, slots, z, step, norm, scale, gap, cache):
    t = 1.0
    while t >= 1e-6:
        zt = z + t * step
        ft = with_values(touches, slots, zt)
        if ordered(tab, sups, ft, gap):
            try:
                rt, st = residuals(tab, sups, ft, cache)
            except GroundFailure:
                rt = None
            if rt is not None:
                rt = np.asarray(rt) / scale
                new = float(np.max(np.abs(rt)))
                if new <= (1 - 1e-4 * t) * norm or t < 1e-3:
                    return t, zt, rt, st, ft, new
        t *= 0.5
    return None


def beam_features(touches) -> list[Feature]:
    """The contacts as :mod:`piezocrawl._beam` features (a corner is a touch point
    there: the spans meet at it), for its polynomials and point forces."""
    kinds = {POINT: POINT, CORNER: POINT, FLAT: FLAT, TIP: TIP}
    return [Feature(kinds[t.kind], t.a, t.b) for t in touches]


def pieces(tab: PieceTable, sups, touches, spans):
    """(breaks, y coefficients, moment coefficients) of the solution (PPoly layout):
    :func:`piezocrawl._beam.shape_pieces`, with the flat regions lifted onto their
    supports (y = h there, not 0)."""
    breaks, yc, mc = _beam.shape_pieces(tab, beam_features(touches), spans)
    yc = np.array(yc, dtype=float)
    for t in touches:
        if t.kind != FLAT:
            continue
        sup = sups[t.support]
        for k in range(len(breaks) - 1):
            if t.a <= breaks[k] < t.b:
                yc[:, k] = (0.0, 0.0, 0.0, sup.slope, sup.height(breaks[k]))
    return breaks, yc, mc
