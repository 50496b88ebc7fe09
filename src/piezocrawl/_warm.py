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

:func:`solve_certified` goes on to the certificate (:mod:`piezocrawl._certify`), from
a topology to a certified result's numbers; :func:`solve_lean` is the lean warm path's
one call (:mod:`piezocrawl._lean`), from the physical voltages: they are checked and
converted, the curvature moment and the start's normal form checked (the Python path's
``VoltageMap.convert``, ``Loads.problem``'s moment test and ``_problem.is_normal_on``,
the same operations) before :func:`solve_certified`. Numba's dispatch of its eight
arguments (six arrays, a flag) costs ~2.5 us (30.2 against 27.7 us through the
overload's entry point, ``bench_solve.py --stages``); one call instead of the Python
steps made the warm solve 0.71x (bench/bench_solve.py --base).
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
from ._watch import MERGING, watched_newton

__all__ = ["CERT_HEADER", "CONTACT_ROW", "LEAN_GO", "MERGING", "VOLTAGE_HEADER", "WARM_HEADER",
           "is_normal",
           "point_forces", "solve_certified", "solve_checked", "solve_lean"]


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
    return _checked(table, ints, floats, params, False)[0]


@njit(cache=True)
def _checked(table, ints, floats, params, watch):
    # solve_checked's result, with the solved topology's ends and the point forces;
    # ``watch``: Newton watched for a merge (_watch: MERGING, its mask in out[2])
    nf, n, max_iter, colour = ints[0], ints[1], ints[2], ints[3] != 0
    kinds = ints[4 : 4 + nf]
    topo = (kinds, ints[4 + nf : 4 + nf + n], ints[4 + nf + n : 4 + nf + 2 * n])
    fa, fb, z = floats[:nf].copy(), floats[nf : 2 * nf].copy(), floats[2 * nf :].copy()
    rules = (params[4], params[5], params[6], params[7])
    tab = unpack_table(table)
    mask = 0.0
    if watch:
        status, it, z_fail, n_spans, work, mask = watched_newton(
            tab, topo, fa, fb, z, params[0], params[1], max_iter, params[2], params[3], rules,
            colour
        )
    else:
        status, it, z_fail, n_spans, work = newton(
            tab, topo, fa, fb, z, params[0], params[1], max_iter, params[2], params[3], rules,
            colour
        )
    head = WARM_HEADER + 2 * n
    forces, clamps = np.empty((0, 2)), np.empty((0, 5))
    if status != OK:
        out = np.empty(head)
        out[2] = mask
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
    return _certified(table, ints, floats, params, cert, False)


@njit(cache=True)
def _certified(table, ints, floats, params, cert, watch):
    # solve_certified, Newton watched for a merge or not (_checked)
    out, kinds, fa, fb, forces, clamps = _checked(table, ints, floats, params, watch)
    if out[0] != OK:
        return out, np.empty(0)
    nb = int(out[2])
    head = WARM_HEADER + 2 * ints[1]
    lo, hi = out[head], out[head + nb - 1]
    return out, certify(unpack_table(table), kinds, fa, fb, out[6], forces, clamps, lo, hi, cert)


LEAN_GO, LEAN_VOLTAGES, LEAN_MOMENT, LEAN_NOT_NORMAL = 0, 1, 2, 3
""":func:`solve_lean`'s first answer: solved (Newton's status in its result), or why the
lean path does not apply (the full path decides): voltages not the common case, a
curvature moment above the weight's, a start that is not normal."""
VOLTAGE_HEADER = 6
"""Leading entries of :func:`solve_lean`'s voltage data: actuators, pieces, moment
scale, merge gap, NEWTON_GAP x length, residual curvature given (1.0) or not."""


@njit(cache=True)
def _lean_kappa(volts, vdata, allow, kappa):
    # VoltageMap.convert, then the layout's pieces (the same products and sums), and
    # the largest |EI kappa0|; -1.0 where the voltages are not the common case
    na, npc, has_residual = int(vdata[0]), int(vdata[1]), vdata[5] != 0.0
    lo, hi, gam = vdata[6 : 6 + na], vdata[6 + na : 6 + 2 * na], vdata[6 + 2 * na : 6 + 3 * na]
    k = 6 + 4 * na
    act, residual, EI = vdata[k : k + npc], vdata[k + npc : k + 2 * npc], vdata[k + 2 * npc :]
    if volts.shape[0] != na:
        return -1.0
    for a in range(na):
        v = volts[a]
        if allow:
            if not np.isfinite(v):
                return -1.0
        elif not (lo[a] <= v <= hi[a]):
            return -1.0
    worst = 0.0
    for p in range(npc):
        a = int(act[p])
        kap = gam[a] * volts[a] if a >= 0 else 0.0
        if has_residual:
            kap = kap + residual[p]
        kappa[p] = kap
        worst = max(worst, abs(EI[p] * kap))
    return worst


@njit(cache=True)
def is_normal(kinds, fa, fb, x0, x1, merge_gap, at_end):
    """``_problem.is_normal_on`` on the packed features (the same comparisons)."""
    first, last = 0, kinds.shape[0]
    if last and (kinds[0] == K_TIP or kinds[0] == K_CLAMP):
        first = 1
        if fa[0] != x0:
            return False
    if last > first and (kinds[last - 1] == K_TIP or kinds[last - 1] == K_CLAMP):
        last -= 1
        if fa[kinds.shape[0] - 1] != x1:
            return False
    left_end, right_end = first == 1, last < kinds.shape[0]
    prev_a = prev_b = -np.inf
    for i in range(first, last):
        a, b = fa[i], fb[i]
        kind = kinds[i]
        if kind == K_TIP or kind == K_CLAMP or not (a > prev_a and a - prev_b >= merge_gap):
            return False  # (written so that a NaN position fails)
        inside = (a == x0 or a - x0 >= at_end) and (b == x1 or x1 - b >= at_end)
        if kind == K_FLAT and not inside:
            return False
        if left_end and not (abs(a - x0) >= merge_gap and abs(b - x0) >= merge_gap):
            return False
        if right_end and not (abs(a - x1) >= merge_gap and abs(b - x1) >= merge_gap):
            return False
        prev_a, prev_b = a, b
    return True


@njit(cache=True)
def solve_lean(template, volts, vdata, allow, ints, floats, params, cert, watch=False):
    """The lean warm path's one call from the physical voltages ``volts`` and a
    predicted topology to :func:`solve_certified`'s answer: the voltages checked and
    converted, the curvature moment and the topology checked as the Python path does
    (``_lean``), the curvatures written into a copy of the packed ``template``, then
    :func:`solve_certified`. ``vdata``: the :data:`VOLTAGE_HEADER` entries, then
    the ratings (lo, hi), curvature per volt and reference one of every actuator, then
    per piece its actuator (-1: none), residual curvature and EI; ``watch``: Newton
    watched for a merge (:mod:`piezocrawl._watch`: Newton's status :data:`MERGING`, the
    mask of the closing gaps in the solve's array at 2; since 2026-12-25 also
    ``_watch.CREPT``, a Newton that creeps). Returns (status
    :data:`LEAN_GO` or why not, the model voltages, ``solve_certified``'s two arrays;
    empty unless LEAN_GO)."""
    na, npc = int(vdata[0]), int(vdata[1])
    empty = np.empty(0)
    table = template.copy()
    kappa = table[2 * npc + 2 : 3 * npc + 2]  # pack_table's kappa column, a view
    worst = _lean_kappa(volts, vdata, allow, kappa)
    if worst < 0.0:
        return LEAN_VOLTAGES, empty, empty, empty
    if worst > vdata[2]:
        return LEAN_MOMENT, empty, empty, empty
    nf = ints[0]
    x0, x1 = template[1], template[npc + 1]
    if not is_normal(ints[4 : 4 + nf], floats[:nf], floats[nf : 2 * nf], x0, x1, vdata[3],
                     vdata[4]):
        return LEAN_NOT_NORMAL, empty, empty, empty
    model = np.empty(na)
    ref = vdata[6 + 3 * na : 6 + 4 * na]
    for a in range(na):
        model[a] = volts[a] * vdata[6 + 2 * na + a] / ref[a]
    out, certified = _certified(table, ints, floats, params, cert, watch)
    return LEAN_GO, model, out, certified
