"""Many equilibria read out at once: the numbers a sweep keeps, as column arrays.

Private module. A sweep keeps of each certified
:class:`~piezocrawl.equilibrium.Equilibrium` its highest point, the heights of its
ends and the ground force on stretches of the strip (each segment, each half). The
result's properties compute them one at a time in Python floats, about 150 us a
result, as much as the warm solve itself. :class:`Readout` gathers, row by row, only
the fields they are computed from (the shape's breakpoints and coefficients, the
contacts' kinds and ends, the point forces) into flat lists, and one compiled call
per chunk (:func:`read_out`) computes every row's numbers with the same arithmetic in
the same order as :attr:`~piezocrawl.equilibrium.Equilibrium.max_height`,
:attr:`~piezocrawl.equilibrium.Equilibrium.end_clearance`,
:meth:`~piezocrawl.equilibrium.Equilibrium.forces_on` and
:attr:`~piezocrawl.equilibrium.Equilibrium.half_contact_force`: the same bits
(tests/test_readout.py compares them on solved sweeps, and the highest point with
dense sampling).

Only results of the rigid flat ground take this path (:meth:`Readout.fits`): on
platforms or a profile the end clearance needs the ground's height, and a foundation's
result computes its forces from its pressure field; those rows are read from the
result's properties as before.

The kernel is compiled with numba (lazily, on the first call, and cached on disk);
without numba it runs as Python (:data:`COMPILED` says which), giving the same bits.
"""

from __future__ import annotations

import math

import numpy as np

from .equilibrium import ON_BOUNDARY, PRUNE_MARGIN, ContactKind, Equilibrium

__all__ = ["COMPILED", "Readout", "read_out"]

ROOT_STEPS = 200
"""Most steps of the root search of y' on one stretch (as ``Equilibrium``'s)."""
TIP, FLAT = 1, 2
"""Codes of the contact kinds the kernel tells apart (a touch point is 0)."""
KIND_CODES = {ContactKind.TIP: TIP, ContactKind.FLAT: FLAT}


def _ulp(x):
    """``math.ulp(x)`` for finite x (numba has no ``math.ulp``)."""
    a = abs(x)
    return np.nextafter(a, np.inf) - a


def _height_at(br, coef, b0, p0, nb, x):
    """y(x) as ``Equilibrium``'s ``_height_at``: the piece whose left breakpoint is at
    or below x (bisect_right, clipped), powers of x - breaks[k] summed from the lowest.
    The row's breakpoints start at ``b0``, its pieces (columns of ``coef``, PPoly's
    layout: highest power first) at ``p0``."""
    lo, hi = b0, b0 + nb
    while lo < hi:  # bisect_right
        mid = (lo + hi) // 2
        if x < br[mid]:
            hi = mid
        else:
            lo = mid + 1
    k = min(max(lo - b0 - 1, 0), nb - 2)
    s = x - br[b0 + k]
    out, z = 0.0, 1.0
    for j in range(5):
        out += coef[4 - j, p0 + k] * z
        z *= s
    return out


def _falling_root(d0, d1, d2, d3, lo, hi):
    """The root of the cubic y', decreasing on [lo, hi] (``Equilibrium``'s)."""
    t = 0.5 * (lo + hi)
    for _ in range(ROOT_STEPS):
        v = d0 + t * (d1 + t * (d2 + t * d3))
        if v == 0.0:
            return t
        if v > 0:
            lo = t
        else:
            hi = t
        if hi - lo <= 4 * _ulp(max(abs(lo), abs(hi))):
            break
        slope = d1 + t * (2 * d2 + 3 * d3 * t)
        step = t - v / slope if slope < 0 else math.nan
        if lo < step < hi:
            if abs(step - t) <= 2 * _ulp(t):
                return step
            t = step
        else:
            t = 0.5 * (lo + hi)
    return t


def _highest(br, coef, b0, p0, nb, work):
    """Max y over the row's pieces (``Equilibrium``'s ``_highest``, its value): the
    breakpoints, and the interior maxima of the pieces that can reach them. ``work``
    holds at least ``nb`` floats (the heights at the breakpoints)."""
    top = -math.inf
    for j in range(nb):
        work[j] = _height_at(br, coef, b0, p0, nb, br[b0 + j])
        if j == 0 or work[j] > top:
            top = work[j]
    best = -math.inf
    found = False
    for k in range(nb - 1):
        p = p0 + k
        c1, c2, c3, c4 = coef[3, p], coef[2, p], coef[1, p], coef[0, p]
        w = br[b0 + k + 1] - br[b0 + k]
        slope_bound = abs(c1) + w * (2 * abs(c2) + w * (3 * abs(c3) + w * 4 * abs(c4)))
        reach = 0.5 * (work[k] + work[k + 1] + slope_bound * w)
        if reach < top - PRUNE_MARGIN * (abs(top) + slope_bound * w):
            continue
        d0, d1, d2, d3 = c1, 2 * c2, 3 * c3, 4 * c4
        cuts = np.empty(4)
        cuts[0] = 0.0
        nc = 1
        if d3 != 0.0:
            disc = d2 * d2 - 3 * d3 * d1
            if disc > 0:
                q = -(d2 + math.copysign(math.sqrt(disc), d2))
                t1, t2 = q / (3 * d3), d1 / q
                if t2 < t1:
                    t1, t2 = t2, t1
                if 0 < t1 < w:
                    cuts[nc] = t1
                    nc += 1
                if 0 < t2 < w:
                    cuts[nc] = t2
                    nc += 1
        elif d2 != 0.0 and 0 < -d1 / (2 * d2) < w:
            cuts[nc] = -d1 / (2 * d2)
            nc += 1
        cuts[nc] = w
        nc += 1
        lo, v_lo = 0.0, d0
        for j in range(1, nc):
            hi = cuts[j]
            v_hi = d0 + hi * (d1 + hi * (d2 + hi * d3))
            if v_lo > 0 > v_hi:
                x = br[b0 + k] + _falling_root(d0, d1, d2, d3, lo, hi)
                y = _height_at(br, coef, b0, p0, nb, x)
                if not found or y > best:  # the first of equal maxima
                    best, found = y, True
            lo, v_lo = hi, v_hi
    for j in range(nb):  # the breakpoints come after the interior maxima
        if not found or work[j] > best:
            best, found = work[j], True
    return best


def _forces_on(edges, out, flat_a, flat_b, f0, f1, pt_x, pt_f, p0, p1, spans, g, x0, x1):
    """``Equilibrium.forces_on(edges)`` into ``out``: the flats' strip weight on each
    stretch, then the point forces (on a boundary: half, all of it at an end)."""
    m = len(edges) - 1
    for k in range(m):
        out[k] = 0.0
    for c in range(f0, f1):
        for k in range(m):
            a, b = max(edges[k], flat_a[c]), min(edges[k + 1], flat_b[c])
            if b > a:
                total = 0.0
                for s in range(spans.shape[0]):
                    sa, sb = max(a, spans[s, 1]), min(b, spans[s, 2])
                    if sb > sa:
                        total += (g * spans[s, 0]) * (sb - sa)
                out[k] += total
    eps = ON_BOUNDARY
    for i in range(p0, p1):
        x, f = pt_x[i], pt_f[i]
        at_end = abs(x - x0) <= eps or abs(x - x1) <= eps
        for k in range(m):
            lo, hi = edges[k], edges[k + 1]
            if lo + eps < x < hi - eps:
                out[k] += f
            elif abs(x - lo) <= eps or abs(x - hi) <= eps:
                out[k] += f if at_end else 0.5 * f


def _read_out(br_off, br, coef, c_off, kind, xs, xe, p_off, pt_x, pt_f, g, spans, edges,
              heights, forces, height, clearance, segment, half):
    """Every row's end clearances, and its highest point (``heights``), segment and
    half forces (``forces``)."""
    n = len(br_off) - 1
    work = np.empty(max(np.max(np.diff(br_off)) if n else 1, 1))
    halves = np.empty(3)
    flat_a, flat_b = np.empty(len(kind)), np.empty(len(kind))
    for i in range(n):
        b0, nb = br_off[i], br_off[i + 1] - br_off[i]
        p0 = b0 - i  # one piece fewer than breakpoints per row
        x0, x1 = br[b0], br[b0 + nb - 1]
        if heights:
            height[i] = _highest(br, coef, b0, p0, nb, work)
        nf = 0
        on0 = on1 = False
        for c in range(c_off[i], c_off[i + 1]):
            if kind[c] == TIP or kind[c] == FLAT:
                on0 = on0 or xs[c] == x0 or (kind[c] == FLAT and xe[c] == x0)
                on1 = on1 or xs[c] == x1 or (kind[c] == FLAT and xe[c] == x1)
            if kind[c] == FLAT:
                flat_a[nf], flat_b[nf] = xs[c], xe[c]
                nf += 1
        clearance[i, 0] = 0.0 if on0 else _height_at(br, coef, b0, p0, nb, x0) - 0.0
        clearance[i, 1] = 0.0 if on1 else _height_at(br, coef, b0, p0, nb, x1) - 0.0
        if forces:
            _forces_on(edges, segment[i], flat_a, flat_b, 0, nf, pt_x, pt_f, p_off[i],
                       p_off[i + 1], spans, g[i], x0, x1)
            halves[0], halves[1], halves[2] = x0, 0.0, x1
            _forces_on(halves, half[i], flat_a, flat_b, 0, nf, pt_x, pt_f, p_off[i],
                       p_off[i + 1], spans, g[i], x0, x1)


try:  # numba is a dependency; without it the kernel runs as Python (the same bits)
    import numba

    _ulp = numba.njit(cache=True)(_ulp)
    _height_at = numba.njit(cache=True)(_height_at)
    _falling_root = numba.njit(cache=True)(_falling_root)
    _highest = numba.njit(cache=True)(_highest)
    _forces_on = numba.njit(cache=True)(_forces_on)
    _compiled = numba.njit(cache=True)(_read_out)
    COMPILED = True
except ImportError:  # pragma: no cover - numba is installed with the package
    _compiled = _read_out
    COMPILED = False
"""Whether :func:`read_out` runs compiled (numba)."""


class Readout:
    """Equilibria of one robot gathered row by row (:meth:`add`), read out at once
    (:meth:`finish`): see the module docstring. ``heights``: compute the highest
    point; ``forces``: the segment and half forces (else those columns are NaN and the
    point forces are not asked for)."""

    def __init__(self, robot, *, heights: bool = True, forces: bool = True):
        self.heights, self.forces = bool(heights), bool(forces)
        table = robot.table
        self.spans = np.array(table.piece_spans, dtype=np.float64).reshape(-1, 3)
        self.edges = np.ascontiguousarray(table.segment_edges, dtype=np.float64)
        self.br_off, self.c_off, self.p_off = [0], [0], [0]
        self.breaks, self.coefs = [], []
        self.kind, self.xs, self.xe, self.pt_x, self.pt_f, self.g = [], [], [], [], [], []

    def __len__(self) -> int:
        return len(self.br_off) - 1

    @staticmethod
    def fits(eq) -> bool:
        """Whether ``eq`` can be read out here: a result of the rigid flat ground."""
        return type(eq) is Equilibrium and eq.ground is None

    def add(self, eq) -> None:
        """Gather one certified result of the rigid flat ground (:meth:`fits`)."""
        br, yc, _ = eq.pieces
        if yc.shape[0] < 5:  # a lower degree: zero leading coefficients
            yc = np.vstack([np.zeros((5 - yc.shape[0], yc.shape[1])), yc])
        self.breaks.append(br)
        self.coefs.append(yc)
        self.br_off.append(self.br_off[-1] + len(br))
        kind, xs, xe = self.kind, self.xs, self.xe
        for c in eq.contacts:
            kind.append(KIND_CODES.get(c.kind, 0))
            xs.append(c.x_start)
            xe.append(c.x_end)
        self.c_off.append(len(self.kind))
        if self.forces:
            for x, f in eq.point_forces():
                self.pt_x.append(x)
                self.pt_f.append(f)
        self.p_off.append(len(self.pt_x))
        self.g.append(eq.g)

    def finish(self) -> dict[str, np.ndarray]:
        """The gathered rows' numbers, in the order added: ``max_height`` (n,),
        ``end_clearance`` (n, 2), ``segment_force`` (n, segments), ``half_force``
        (n, 2)."""
        n = len(self)
        i64 = np.int64
        breaks = np.concatenate(self.breaks) if n else np.empty(0)
        coef = np.concatenate(self.coefs, axis=1) if n else np.empty((5, 0))
        out = {"max_height": np.full(n, np.nan), "end_clearance": np.empty((n, 2)),
               "segment_force": np.full((n, len(self.edges) - 1), np.nan),
               "half_force": np.full((n, 2), np.nan)}
        _compiled(np.array(self.br_off, dtype=i64), breaks, coef,
                  np.array(self.c_off, dtype=i64), np.array(self.kind, dtype=i64),
                  np.array(self.xs, dtype=float), np.array(self.xe, dtype=float),
                  np.array(self.p_off, dtype=i64), np.array(self.pt_x, dtype=float),
                  np.array(self.pt_f, dtype=float), np.array(self.g, dtype=float),
                  self.spans, self.edges, self.heights, self.forces,
                  out["max_height"], out["end_clearance"],
                  out["segment_force"], out["half_force"])
        return out


def read_out(robot, equilibria) -> dict[str, np.ndarray]:
    """:meth:`Readout.finish` of ``equilibria`` (certified, of ``robot``, on the rigid
    flat ground)."""
    readout = Readout(robot)
    for eq in equilibria:
        readout.add(eq)
    return readout.finish()
