"""A ground's supports, and the discretised problem that proposes a topology on it.

Private module. :func:`supports` cuts :class:`~piezocrawl.ground.Platforms` (or a
:class:`~piezocrawl.ground.Profile`) into the straight supports of
:mod:`piezocrawl._grounded`, clipped to the strip. :func:`solve_qp` minimises the
discretised energy of :mod:`piezocrawl._qp` (Hermite cubic elements, a node at every
piece boundary and at every support's end) with the bounds ``y_i >= h(x_i)`` only at
the nodes and element midpoints over a support (nothing in the gaps), by Clarabel;
:func:`topology_from_qp` reads its active nodes as contacts (a node at a corner as a
corner contact). The QP only proposes: the exact search certifies.
"""

from __future__ import annotations

import math

import clarabel
import numpy as np
from scipy import sparse

from . import _qp
from ._beam import FLAT, POINT, TIP, PieceTable
from ._grounded import CORNER, Support, Touch
from .ground import Platforms, Profile

MM = 1e-3
"""The QP's unit of length, m (as :mod:`piezocrawl._qp`)."""
HEIGHT_NOISE = 1e-5
"""Relative to the QP's largest height above the ground: a node lower than this lies on
it."""
FORCE_NOISE = 1e-6
"""Relative to the weight: a smaller nodal force is noise."""
LOADED_SHARE = 0.1
"""A node on the ground is a contact if it carries more than this share of the weight
beside it (:func:`_tributary_weights`)."""
MERGE = 1e-9
"""Relative to the strip length: mesh cuts closer than this are one node."""
QP_TOLERANCE = 1e-10
"""Clarabel's gap and feasibility tolerances on the scaled QP (mm, loads in units of
the largest): it only proposes."""
SHORT_RUN = 3
"""Active nodes in a row read as one touch point (or corner) rather than a flat."""


def supports(ground, x0: float, x1: float, heights=None) -> tuple[Support, ...]:
    """The straight supports of ``ground`` under the strip ``[x0, x1]``, left to right.

    ``heights`` (Platforms only) replaces each platform's height (a sunk scale's)."""
    if isinstance(ground, Platforms):
        out = []
        for k, p in enumerate(ground):
            lo, hi = max(p.start, x0), min(p.end, x1)
            if hi <= lo:
                continue
            h = p.height if heights is None else float(heights[k])
            out.append(Support(lo, hi, h, 0.0, lo > x0, hi < x1))
        return tuple(out)
    if isinstance(ground, Profile):
        return _profile_supports(ground, x0, x1)
    raise TypeError(f"not a piecewise-linear ground: {ground!r}")


def platform_of(ground: Platforms, x0: float, x1: float) -> list[int]:
    """The platform index of each support :func:`supports` gives."""
    return [k for k, p in enumerate(ground) if min(p.end, x1) > max(p.start, x0)]


def _profile_supports(profile: Profile, x0: float, x1: float) -> tuple[Support, ...]:
    xs, hs = profile.x, profile.height
    segs = []
    for k in range(len(xs) - 1):
        if xs[k + 1] > xs[k]:
            slope = (hs[k + 1] - hs[k]) / (xs[k + 1] - xs[k])
            if segs and _continues(segs[-1], xs[k], hs[k], slope):
                # a vertex on a straight line, or a step of height 0: one support
                segs[-1] = (segs[-1][0], xs[k + 1], segs[-1][2], segs[-1][3])
                continue
            segs.append((xs[k], xs[k + 1], hs[k], slope))
    out = []
    for j, (lo, hi, h, slope) in enumerate(segs):
        if hi <= x0 or lo >= x1:
            continue
        a, b = max(lo, x0), min(hi, x1)
        corner_lo = corner_hi = False
        if j > 0 and a > x0:
            prev = segs[j - 1]
            h_prev = prev[2] + prev[3] * (prev[1] - prev[0])
            corner_lo = h > h_prev or (h == h_prev and prev[3] > slope)
        if j + 1 < len(segs) and b < x1:
            nxt = segs[j + 1]
            h_end = h + slope * (hi - lo)
            corner_hi = h_end > nxt[2]
        out.append(Support(a, b, h + slope * (a - lo), slope, corner_lo, corner_hi))
    return tuple(out)


def _continues(seg, x: float, h: float, slope: float) -> bool:
    """Whether the ground from ``x`` (height ``h``, ``slope``) goes on straight from
    ``seg``, to round-off (1e-12 of the heights and slopes involved)."""
    lo, hi, h0, s0 = seg
    end = h0 + s0 * (hi - lo)
    scale = max(abs(h0), abs(h), abs(s0) * (hi - lo), 1e-12)
    return hi == x and abs(end - h) <= 1e-12 * scale and abs(s0 - slope) <= 1e-12 * max(
        abs(s0), abs(slope), 1e-12
    )


def mesh(tab: PieceTable, sups, h_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes (every piece boundary, every support end) and each element's piece."""
    every = sorted(set(tab.x) | {s.lo for s in sups} | {s.hi for s in sups})
    # a support's end a hair from a piece boundary (a profile vertex on a junction, to
    # round-off) would make an element of no length, and the QP singular
    cuts = [every[0]]
    for x in every[1:]:
        if x - cuts[-1] > MERGE * (tab.x1 - tab.x0):
            cuts.append(x)
    cuts[-1] = every[-1]
    nodes = [cuts[0]]
    for lo, hi in zip(cuts[:-1], cuts[1:], strict=True):
        n = max(1, math.ceil((hi - lo) / h_max - 1e-9))
        nodes.extend(np.linspace(lo, hi, n + 1)[1:].tolist())
    nodes = np.array(nodes)
    mids = 0.5 * (nodes[:-1] + nodes[1:])
    piece = np.array([tab.piece_at(float(m)) for m in mids])
    return nodes, piece


def solve_qp(tab: PieceTable, sups, h_max: float):
    """(nodes, nodal heights, nodal ground forces, status) of the discretised problem."""
    nodes, piece = mesh(tab, sups, h_max)
    c = _linear_term(tab, nodes, piece)
    n = nodes.size
    rows, bounds, mids = [], [], []
    for i, x in enumerate(nodes):
        k = _support_at(sups, x)
        if k is not None:
            rows.append(i)
            bounds.append(_height_at(sups, k, x))
    for e in range(n - 1):
        k = _support_at(sups, 0.5 * (nodes[e] + nodes[e + 1]))
        if k is not None and sups[k].lo <= nodes[e] and nodes[e + 1] <= sups[k].hi:
            mids.append((e, sups[k].height(0.5 * (nodes[e] + nodes[e + 1]))))
    A, b = _bounds(n, nodes, rows, bounds, mids)
    load = float(np.max(np.abs(c))) or 1.0
    obj = 1.0 / (load * MM)
    rows_k, cols_k, vals = _qp.stiffness(np.asarray(tab.EI, dtype=float)[piece], nodes)
    P = sparse.csc_matrix((vals * (MM * MM * obj), (rows_k, cols_k)), shape=(2 * n, 2 * n))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    for name in ("tol_gap_abs", "tol_gap_rel", "tol_feas"):
        setattr(settings, name, QP_TOLERANCE)
    settings.max_iter = 400
    cones = [clarabel.NonnegativeConeT(A.shape[0])]
    sol = clarabel.DefaultSolver(P, c * (MM * obj), A, b / MM, cones, settings).solve()
    u = np.array(sol.x) * MM
    z = np.array(sol.z) / (MM * obj)
    force = np.zeros(n)
    force[rows] = z[: len(rows)]
    for (e, _), f in zip(mids, z[len(rows) :], strict=True):
        force[e] += 0.5 * f
        force[e + 1] += 0.5 * f
    return nodes, u[0::2], force, str(sol.status)


def _linear_term(tab: PieceTable, nodes: np.ndarray, piece: np.ndarray) -> np.ndarray:
    """The energy's linear term (:meth:`piezocrawl._qp.QPStructure.linear_term`)."""
    ell = np.diff(nodes)
    wq = (tab.g * np.array(tab.q))[piece]
    ek = (np.array(tab.EI) * np.array(tab.kappa))[piece]
    wl = wq * ell
    shear, moment = wl / 2, wl * ell / 12 + ek
    c = np.zeros(2 * nodes.size)
    c[2::2] += shear
    c[0:-2:2] += shear
    c[3::2] -= moment
    c[1:-2:2] += moment
    for xb, m in zip(tab.x, tab.mass, strict=True):
        if m:
            c[2 * int(np.argmin(np.abs(nodes - xb)))] += tab.g * m
    return c


def _bounds(n, nodes, rows, bounds, mids):
    """-y_i + s = -h_i at the bounded nodes, the same at the bounded midpoints."""
    r, cidx, v = [], [], []
    for j, i in enumerate(rows):
        r.append(j)
        cidx.append(2 * i)
        v.append(-1.0)
    b = [-h for h in bounds]
    for j, (e, h) in enumerate(mids):
        ell = nodes[e + 1] - nodes[e]
        row = len(rows) + j
        for col, val in zip(range(2 * e, 2 * e + 4), (-0.5, -ell / 8, -0.5, ell / 8),
                            strict=True):
            r.append(row)
            cidx.append(col)
            v.append(val)
        b.append(-h)
    m = len(rows) + len(mids)
    return sparse.csc_matrix((v, (r, cidx)), shape=(m, 2 * n)), np.array(b)


def _support_at(sups, x: float, tol: float = 1e-12) -> int | None:
    """The support under ``x`` (the higher one where two meet, as a step's top)."""
    best = None
    for k, s in enumerate(sups):
        if s.lo - tol <= x <= s.hi + tol:
            if best is None or s.height(x) > sups[best].height(x):
                best = k
    return best


def _height_at(sups, k: int, x: float) -> float:
    return sups[k].height(min(max(x, sups[k].lo), sups[k].hi))


def topology_from_qp(tab: PieceTable, sups, qp, weight: float) -> list[Touch]:
    """The QP's active nodes as contacts: runs of nodes on one support, a run's node at
    a corner a corner contact, a run of one node a touch point (a tip at an end)."""
    nodes, y, force, _ = qp
    active = []
    gaps = [y[i] - _height_at(sups, k, x) if (k := _support_at(sups, x)) is not None else
            np.inf for i, x in enumerate(nodes)]
    finite = [g for g in gaps if np.isfinite(g)]
    top = max([abs(g) for g in finite] + [1e-12])
    tributary = _tributary_weights(tab, nodes)
    for i in range(len(nodes)):
        on = gaps[i] < HEIGHT_NOISE * top or force[i] > FORCE_NOISE * weight
        # a node that touches but carries much less than the weight beside it is where
        # the strip is tangent to the support, not lying on it
        loaded = force[i] > LOADED_SHARE * tributary[i]
        active.append(on and loaded and np.isfinite(gaps[i]))
    out: list[Touch] = []
    i = 0
    while i < len(nodes):
        if not active[i]:
            i += 1
            continue
        k = _support_at(sups, nodes[i])
        j = i
        while j + 1 < len(nodes) and active[j + 1] and _support_at(sups, nodes[j + 1]) == k:
            j += 1
        out += _run(tab, sups, k, nodes[i : j + 1], force[i : j + 1])
        i = j + 1
    return out


def _tributary_weights(tab: PieceTable, nodes: np.ndarray) -> np.ndarray:
    """The strip's weight each node carries when the strip lies flat, N (half of each
    element beside it)."""
    mids = 0.5 * (nodes[:-1] + nodes[1:])
    w = np.array([tab.g * tab.q[tab.piece_at(float(m))] for m in mids]) * np.diff(nodes)
    out = np.zeros(nodes.size)
    out[:-1] += 0.5 * w
    out[1:] += 0.5 * w
    return out


def corner_owner(sups, x: float) -> int | None:
    """The support that has a corner at ``x`` (m), if any (a ridge's belongs to the
    support left of it)."""
    for k, s in enumerate(sups):
        if (s.corner_lo and s.lo == x) or (s.corner_hi and s.hi == x):
            return k
    return None


def _run(tab, sups, k, xs, forces) -> list[Touch]:
    """The contacts of one run of active nodes ``xs`` on support ``k`` (``forces`` their
    nodal forces): a short run inside the strip is one contact at its forces' centre
    (a corner contact if that is nearer a corner than to the run's next node)."""
    s = sups[k]
    if 1 < len(xs) <= SHORT_RUN and xs[0] > tab.x0 and xs[-1] < tab.x1:
        w = np.maximum(np.asarray(forces, dtype=float), 0.0)
        x = float(np.dot(w, xs) / w.sum()) if w.sum() > 0 else float(np.mean(xs))
        near = 0.5 * float(np.min(np.diff(xs)))
        for edge in (s.lo, s.hi):
            owner = corner_owner(sups, edge)
            if owner is not None and abs(x - edge) < near:
                return [Touch(CORNER, edge, edge, owner, sups[owner].slope)]
        x = min(max(x, s.lo + near), s.hi - near)
        return [Touch(POINT, x, x, k, s.slope)]
    lo_owner = corner_owner(sups, s.lo) if abs(xs[0] - s.lo) < 1e-12 else None
    hi_owner = corner_owner(sups, s.hi) if abs(xs[-1] - s.hi) < 1e-12 else None
    out = []
    if lo_owner is not None:
        out.append(Touch(CORNER, s.lo, s.lo, lo_owner, sups[lo_owner].slope))
        xs = xs[1:]
    tail = []
    if hi_owner is not None and len(xs):
        tail = [Touch(CORNER, s.hi, s.hi, hi_owner, sups[hi_owner].slope)]
        xs = xs[:-1]
    if len(xs) == 1:
        x = float(xs[0])
        at_end = x <= tab.x0 or x >= tab.x1
        out.append(Touch(TIP if at_end else POINT, x, x, k, s.slope))
    elif len(xs) >= 2:
        out.append(Touch(FLAT, float(xs[0]), float(xs[-1]), k, s.slope))
    return out + tail
