"""The warm solve's one compiled call: Newton on a predicted topology, then what the
complementarity check decides on (the solution's polynomials, their lowest point, its
point forces), from the packed piece table to one packed result.

Private module, numba only (``_beam.solve_checked`` calls it; its pure-Python twin is
``_beam.newton``, ``_beam.shape_pieces``, ``_lowest.lowest_of_quartics`` and
``_beam.point_forces`` in turn, the same bits). The kernels are those of
:mod:`piezocrawl._kernel` and :mod:`piezocrawl._lowest`, called in that order on the
same arrays; only the point forces are new here, the same operations in the same order
as ``_beam.point_forces``. Its own module: the compiled cache of ``_kernel`` is kept
per source file, and this one is small.

:func:`solve_certified` goes on to the certificate (:mod:`piezocrawl._certify`): the
lean warm path's one call from a topology to a certified result's numbers.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._certify import CERT_HEADER, CONTACT_ROW, certify
from ._kernel import (
    K_CLAMP,
    K_FLAT,
    K_POINT,
    K_TIP,
    OK,
    REFERENCE,
    newton,
    piece_at,
    set_positions,
    shape_pieces,
    unpack_table,
)

# the compiled lowest point, called from inside the kernel: _lowest names no public
# compiled function (lowest_of_quartics is its Python wrapper)
from ._lowest import lowest_kernel as _lowest_kernel

__all__ = ["CERT_HEADER", "CONTACT_ROW", "WARM_HEADER", "point_forces", "solve_certified",
           "solve_checked"]


@njit(cache=True)
def _span_at(ends, n, x):
    # the last span whose end (or start) is x, as the reference's dict keeps the last
    for s in range(n - 1, -1, -1):
        if ends[s] == x:
            return s
    return -1


@njit(cache=True)
def _mass_at(px, mass, x):
    # exactly at a boundary (``PieceTable.mass_at`` with no tolerance)
    k = np.searchsorted(px, x, side="right") - 1
    if k >= 0 and px[k] == x:
        return mass[k]
    return 0.0


@njit(cache=True)
def point_forces(tab, kinds, fa, fb, work, n_spans, forces, clamps):
    """The point forces (x, F) and clamp rows (left, position, force, couple, bending
    moment) of a solution (``_beam.point_forces``, the same operations in its order).
    Returns (status, forces, clamps): :data:`REFERENCE` where the reference's lookup of
    a span at a contact would fail (it raises there)."""
    px, EI, kappa, q, mass, g = tab
    sa, sb, _, values = work
    x0, x1 = px[0], px[-1]
    nf = nc = 0
    for i in range(kinds.shape[0]):
        kind, a, b = kinds[i], fa[i], fb[i]
        if kind == K_POINT:
            s, e = _span_at(sa, n_spans, a), _span_at(sb, n_spans, a)
            if s < 0 or e < 0:
                return REFERENCE, nf, nc
            F = values[s, 1] - values[e, 3] + g * _mass_at(px, mass, a)
            forces[nf, 0], forces[nf, 1] = a, F
            nf += 1
        elif kind == K_TIP:
            s = _span_at(sa, n_spans, a) if a == x0 else _span_at(sb, n_spans, a)
            if s < 0:
                return REFERENCE, nf, nc
            F = values[s, 1] + g * mass[0] if a == x0 else g * mass[-1] - values[s, 3]
            forces[nf, 0], forces[nf, 1] = a, F
            nf += 1
        elif kind == K_CLAMP:
            left = a == x0
            s = _span_at(sa, n_spans, a) if left else _span_at(sb, n_spans, a)
            p = piece_at(px, 0.5 * (a + a))
            V, M = 0.0, -EI[p] * kappa[p]
            if s >= 0:
                V, M = (values[s, 1], values[s, 0]) if left else (values[s, 3], values[s, 2])
            clamps[nc, 0], clamps[nc, 1] = 1.0 if left else 0.0, x0 if left else x1
            clamps[nc, 2] = V + g * mass[0] if left else g * mass[-1] - V
            clamps[nc, 3], clamps[nc, 4] = -M if left else M, M
            nc += 1
        elif kind == K_FLAT:
            e = _span_at(sb, n_spans, a)
            if a > x0 and e >= 0:
                forces[nf, 0], forces[nf, 1] = a, -values[e, 3] + g * _mass_at(px, mass, a)
                nf += 1
            s = _span_at(sa, n_spans, b)
            if b < x1 and s >= 0:
                forces[nf, 0], forces[nf, 1] = b, values[s, 1] + g * _mass_at(px, mass, b)
                nf += 1
    return OK, nf, nc


WARM_HEADER = 8
"""Leading entries of :func:`solve_checked`'s result: status, iterations, breakpoints,
point forces, clamps, x and y of the lowest point, and the unknowns n."""


@njit(cache=True)
def _solution_parts(table, kinds, fa, fb, work, n_spans):
    # the polynomials of a converged solution, their lowest point and its point forces
    sa, sb, _, values = work
    spans = np.empty((n_spans, 6))
    for s in range(n_spans):
        spans[s, 0], spans[s, 1] = sa[s], sb[s]
        spans[s, 2], spans[s, 3], spans[s, 4], spans[s, 5] = (
            values[s, 0], values[s, 1], values[s, 4], values[s, 5]
        )
    n_flats = 0
    for i in range(kinds.shape[0]):
        n_flats += kinds[i] == K_FLAT
    flats = np.empty((n_flats, 2))
    k = 0
    for i in range(kinds.shape[0]):
        if kinds[i] == K_FLAT:
            flats[k, 0], flats[k, 1] = fa[i], fb[i]
            k += 1
    breaks, yc, mc = shape_pieces(table, spans, flats)
    forces, clamps = np.empty((2 * kinds.shape[0], 2)), np.empty((2, 5))
    status, nf, nc = point_forces(unpack_table(table), kinds, fa, fb, work, n_spans, forces, clamps)
    return status, breaks, yc, mc, forces[:nf], clamps[:nc]


@njit(cache=True)
def solve_checked(table, ints, floats, params):
    """:func:`newton_packed`, then on convergence the solution's polynomials
    (:func:`shape_pieces`), their lowest point (``_lowest``) and its point forces
    (:func:`point_forces`): one call from a topology to what the check decides on.

    Arguments as :func:`newton_packed`'s. Returns one float array: the
    :data:`WARM_HEADER` entries, the last iterate z (n) and z_fail (n), then on
    success the breakpoints (nb), ycoef (5 x (nb - 1)), mcoef (3 x (nb - 1)), the
    point forces (x, F) and the clamp rows. A failed Newton returns its status
    (nothing after z_fail); a point-force lookup the reference would fail on,
    :data:`REFERENCE`."""
    return _checked(table, ints, floats, params)[0]


@njit(cache=True)
def _checked(table, ints, floats, params):
    # solve_checked's result, with the solved topology's ends and the point forces
    nf, n, max_iter, colour = ints[0], ints[1], ints[2], ints[3] != 0
    kinds = ints[4 : 4 + nf]
    topo = (kinds, ints[4 + nf : 4 + nf + n], ints[4 + nf + n : 4 + nf + 2 * n])
    fa, fb, z = floats[:nf].copy(), floats[nf : 2 * nf].copy(), floats[2 * nf :].copy()
    rules = (params[4], params[5], params[6])
    tab = unpack_table(table)
    status, it, z_fail, n_spans, work = newton(
        tab, topo, fa, fb, z, params[0], params[1], max_iter, params[2], params[3], rules, colour
    )
    head = WARM_HEADER + 2 * n
    forces, clamps = np.empty((0, 2)), np.empty((0, 5))
    if status != OK:
        out = np.empty(head)
    else:
        set_positions(topo[1], topo[2], kinds, z, fa, fb)
        parts = _solution_parts(table, kinds, fa, fb, work, n_spans)
        status, breaks, yc, mc, forces, clamps = parts
        nb = breaks.shape[0]
        out = np.empty(head + nb + 8 * (nb - 1) + forces.size + clamps.size)
        out[2], out[3], out[4] = nb, forces.shape[0], clamps.shape[0]
        out[5], out[6] = _lowest_kernel(breaks, yc)
        k = head
        for part in (breaks, yc.ravel(), mc.ravel(), forces.ravel(), clamps.ravel()):
            out[k : k + part.size] = part
            k += part.size
    out[0], out[1], out[7] = status, it, n
    out[WARM_HEADER : WARM_HEADER + n] = z
    out[WARM_HEADER + n : head] = z_fail
    return out, kinds, fa, fb, forces, clamps


@njit(cache=True)
def solve_certified(table, ints, floats, params, cert):
    """:func:`solve_checked`, then on success its :func:`certify`: one call from a
    topology to the certified result's numbers. Returns (``solve_checked``'s array,
    ``certify``'s array; empty unless Newton converged and the point forces were found
    as the reference finds them)."""
    out, kinds, fa, fb, forces, clamps = _checked(table, ints, floats, params)
    if out[0] != OK:
        return out, np.empty(0)
    nb = int(out[2])
    head = WARM_HEADER + 2 * ints[1]
    lo, hi = out[head], out[head + nb - 1]
    return out, certify(unpack_table(table), kinds, fa, fb, out[6], forces, clamps, lo, hi, cert)
