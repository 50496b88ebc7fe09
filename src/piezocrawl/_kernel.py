"""Compiled Newton for a known contact topology: the numba kernels behind ``_beam.newton``
and ``_beam.solve_bounded``.

Private module. The same algorithm as the pure-Python reference in
:mod:`piezocrawl._beam` (span integrals, span end conditions, the moment residuals,
the forward-difference Jacobian, the damped Newton with its Armijo rule and chord
reuse), written on arrays so numba can compile it. Every kernel does the same IEEE
operations in the same order as the reference (``cache=True``, no ``fastmath``), and
the linear solve is LAPACK's, as numpy's is, so both paths give the same bits.

Data layout (all float64 unless said):

- the piece table: boundaries ``px`` (n_pieces + 1), ``EI``, ``kappa``, ``q`` (n_pieces),
  ``mass`` (n_pieces + 1) and the gravity ``g``;
- a topology: int ``kinds`` (:data:`K_POINT`, :data:`K_FLAT`, :data:`K_TIP`,
  :data:`K_CLAMP`) and the feature ends ``fa``, ``fb``;
- the unknowns: int ``slot_feature`` and ``slot_side`` (0 for a, 1 for b), as
  ``_beam.unknowns`` lists them;
- spans: their ends ``(a, b)``, int end conditions (:data:`E_FREE`, :data:`E_CLAMP`,
  :data:`E_PIN`) and solved values ``(Ma, Va, Mb, Vb, ya, ypa)``.

A kernel does not raise: it returns a status code (:data:`OK` and the failures below)
that ``_beam.newton`` maps to the reference path's typed failures. Since 2026-12-24
Newton also stops where its residual did not halve in six iterations (:data:`STALLED`,
``_beam.Stalled``; issue #10: the stress set's slowest solves spent most of their
iterations creeping so, docs/speed.md). Cases the kernel
does not reproduce (a step that puts a flat edge exactly on an end, which changes the
number of equations) return :data:`REFERENCE`, and ``_beam`` re-runs the reference.

The bounded fallback (:func:`bounded_trf`) is scipy's trust-region reflective least
squares (``scipy.optimize._lsq.trf.trf_bounds`` with the exact trust-region solve and
the helpers of ``scipy.optimize._lsq.common`` it calls) ported step for step onto the
same residuals and banded Jacobian; its sums are BLAS's (``np.dot``) and its SVD
LAPACK's, as scipy's are, so it ends where scipy ends, bit for bit, without a Python
call per evaluation. Its reference is scipy itself on the pure-Python residuals.

Why this module is long: it is one algorithm, solving one topology's position
equations, and mirrors its references function by function: the pure-Python Newton
of :mod:`piezocrawl._beam` (span integrals, span ends, residuals, the Jacobian, the
damped step, the iteration) and scipy's bounded least squares (scaling, the
trust-region step, the reflected and cut steps, the radius update), on the one data
layout and the one table of status codes above; split, a reader would compare each
part with its reference through a second file and the shared residuals through a
third.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

K_POINT, K_FLAT, K_TIP, K_CLAMP = 0, 1, 2, 3
"""Feature kinds (``_beam.POINT``, ``FLAT``, ``TIP``, ``CLAMPED``)."""
E_FREE, E_CLAMP, E_PIN = 0, 1, 2
"""Span end conditions (``_beam.FREE``, ``CLAMP``, ``PIN``)."""

OK = 0
"""Converged (or nothing to solve)."""
BAD_ENDS = 1
"""A span's end conditions cannot hold it in equilibrium (``DegenerateTopology``)."""
ZERO_DETERMINANT = 2
"""A span's end-condition system is singular: it has no length (``DegenerateTopology``)."""
NO_SPAN_AT_CONTACT = 3
"""No span ends or starts at a contact (``DegenerateTopology`` with the iterate)."""
COLLIDE = 4
"""A difference step crosses a neighbour either way (``ContactsCollide``)."""
STEP_REJECTED = 5
"""No damped step keeps the contacts apart (``StepRejected``)."""
SINGULAR = 6
"""Singular Jacobian (``NoConvergence``)."""
NON_FINITE = 7
"""A Newton step that is not finite (``NoConvergence``)."""
BUDGET = 8
"""The iteration budget ran out (``NoConvergence``)."""
REFERENCE = 9
"""The number of equations changed under a step: ``_beam`` runs the reference path."""
STALLED = 10
"""The residual stalled (``_beam.STALL_WINDOW``; ``_beam.Stalled``, a ``StepRejected``)."""

STALL_WINDOW, STALL_FROM, STALL_FACTOR = 6, 8, 0.5
"""The stall test, ``_beam.STALL_WINDOW``, ``STALL_FROM`` and ``STALL_FACTOR`` (the same
numbers, tests/test_kernel_stall.py: ``_beam`` does not import numba's module). The
factor :func:`newton` uses is its caller's, the last of ``rules`` (``params[7]``):
``STALL_FACTOR``, or infinite inside ``_beam.without_stall`` (no stall test)."""

N_SPAN_VALUES = 6
"""Ma, Va, Mb, Vb, ya, ypa of a solved span."""


@njit(cache=True)
def piece_at(px, x):
    """Index of the piece containing ``x`` (``PieceTable.piece_at``)."""
    k = np.searchsorted(px, x, side="right") - 1
    last = px.shape[0] - 2
    return min(max(k, 0), last)


@njit(cache=True)
def span_integrals(px, EI, kappa, q, mass, g, a, b):
    """(A0, B0, B1, c0, c1, Pv, Ps) of the span [a, b] (``_beam._integrals``)."""
    j = piece_at(px, a)
    A0 = B0 = B1 = c0 = c1 = 0.0
    Pv = Ps = 0.0
    x = a
    last = EI.shape[0] - 1
    while True:
        xe = px[j + 1] if j < last else px[-1]
        if xe > b:
            xe = b
        h = xe - x
        if h > 0.0:
            t0 = x - a
            inv = 1.0 / EI[j]
            k = kappa[j]
            gq = g * q[j]
            h2 = h * h
            h3 = h2 * h
            m1 = t0 * h + 0.5 * h2
            m2 = t0 * t0 * h + t0 * h2 + h3 / 3.0
            ip0 = Pv * h + Ps * h2 * 0.5 - gq * h3 / 6.0
            ipu = Pv * h2 * 0.5 + Ps * h3 / 3.0 - gq * h2 * h2 / 8.0
            A0 += h * inv
            B0 += m1 * inv
            B1 += m2 * inv
            c0 += k * h + ip0 * inv
            c1 += k * m1 + (t0 * ip0 + ipu) * inv
            Pv += Ps * h - 0.5 * gq * h2
            Ps -= gq * h
        if xe >= b or j >= last:
            break
        j += 1
        x = xe
        Ps -= g * mass[j]
    return A0, B0, B1, c0, c1, Pv, Ps


@njit(cache=True)
def solve_span(px, EI, kappa, q, mass, g, a, b, left, right, out):
    """Solve one span into ``out`` (Ma, Va, Mb, Vb, ya, ypa); returns a status
    (:data:`OK`, :data:`BAD_ENDS`, :data:`ZERO_DETERMINANT`) as ``_beam.solve_span``
    raises. A zero divisor is tested, not divided by: the reference raises there."""
    L = b - a
    A0, B0, B1, c0, c1, Pv, Ps = span_integrals(px, EI, kappa, q, mass, g, a, b)
    ya = ypa = 0.0
    if left == E_CLAMP and right == E_CLAMP:
        det = A0 * B1 - B0 * B0
        if det == 0.0:
            return ZERO_DETERMINANT
        Ma = (-c0 * B1 + c1 * B0) / det
        Va = (-A0 * c1 + B0 * c0) / det
    elif left == E_CLAMP and right == E_FREE:
        Va = g * mass[-1] - Ps
        Ma = -Va * L - Pv
    elif left == E_FREE and right == E_CLAMP:
        Ma = 0.0
        Va = -g * mass[0]
        ypa = -(c0 + B0 * Va)
        ya = c1 + B1 * Va
    elif left == E_PIN and right == E_CLAMP:
        if B1 == 0.0:
            return ZERO_DETERMINANT
        Ma = 0.0
        Va = -c1 / B1
        ypa = -(c0 + B0 * Va)
    elif left == E_CLAMP and right == E_PIN:
        a11, a12, r1 = 1.0, L, -Pv
        a21, a22, r2 = L * A0 - B0, L * B0 - B1, c1 - L * c0
        det = a11 * a22 - a12 * a21
        if det == 0.0:
            return ZERO_DETERMINANT
        Ma = (r1 * a22 - a12 * r2) / det
        Va = (a11 * r2 - a21 * r1) / det
    elif left == E_PIN and right == E_PIN:
        if L == 0.0:
            return ZERO_DETERMINANT
        Ma = 0.0
        Va = -Pv / L
        J0 = c0 + B0 * Va
        J1 = c1 + B1 * Va
        ypa = -(L * J0 - J1) / L
    else:
        return BAD_ENDS
    out[0] = Ma
    out[1] = Va
    out[2] = Ma + Va * L + Pv
    out[3] = Va + Ps
    out[4] = ya
    out[5] = ypa
    return OK


@njit(cache=True)
def spans_of(kinds, fa, fb, x0, x1, sa, sb, ends):
    """Fill the spans between consecutive features (``_beam.spans_of``); returns their count."""
    n = 0
    cur_x, cur_bc, open_end = x0, E_FREE, True
    for i in range(kinds.shape[0]):
        kind = kinds[i]
        if kind == K_TIP or kind == K_CLAMP:
            bc = E_PIN if kind == K_TIP else E_CLAMP
            if fa[i] == x0:
                cur_bc = bc
                continue
            if cur_x < x1:
                sa[n], sb[n], ends[n, 0], ends[n, 1] = cur_x, x1, cur_bc, bc
                n += 1
            open_end = False
            break
        if fa[i] > cur_x:
            sa[n], sb[n], ends[n, 0], ends[n, 1] = cur_x, fa[i], cur_bc, E_CLAMP
            n += 1
        cur_x, cur_bc = fb[i], E_CLAMP
    if open_end and cur_x < x1:
        sa[n], sb[n], ends[n, 0], ends[n, 1] = cur_x, x1, cur_bc, E_FREE
        n += 1
    return n


@njit(cache=True)
def _ending_at(sb, n, x):
    # the last span ending at x, as a dict keyed by the span end keeps the last one
    for s in range(n - 1, -1, -1):
        if sb[s] == x:
            return s
    return -1


@njit(cache=True)
def residuals(tab, kinds, fa, fb, work, r):
    """Solve every span and fill the moment residuals ``r`` (``_beam.residuals``).

    ``tab`` is (px, EI, kappa, q, mass, g); ``work`` is (sa, sb, ends, values).
    Returns (status, number of residuals, number of spans).
    """
    return residuals_reusing(tab, kinds, fa, fb, work, r, work, 0)  # no span reused


@njit(cache=True)
def residuals_reusing(tab, kinds, fa, fb, work, r, base, n_base):
    """:func:`residuals`, with the spans that are those of ``base`` (the first
    ``n_base`` spans of an earlier evaluation, as ``work``) copied instead of solved.

    A span's solution is a function of its ends and end conditions alone, so a span
    with the same (a, b, left, right) as base's span of the same index has base's
    values, bit for bit: a Jacobian column moves one position, and only the one or two
    spans that end there are solved again. The status and counts are
    :func:`residuals`' (a copied span was solved without failure before, so the first
    span that fails is the same)."""
    px, EI, kappa, q, mass, g = tab
    sa, sb, ends, values = work
    ba, bb, bends, bvalues = base
    n_spans = spans_of(kinds, fa, fb, px[0], px[-1], sa, sb, ends)
    for s in range(n_spans):
        if (s < n_base and sa[s] == ba[s] and sb[s] == bb[s] and ends[s, 0] == bends[s, 0]
                and ends[s, 1] == bends[s, 1]):
            for k in range(N_SPAN_VALUES):
                values[s, k] = bvalues[s, k]
            continue
        status = solve_span(
            px, EI, kappa, q, mass, g, sa[s], sb[s], ends[s, 0], ends[s, 1], values[s]
        )
        if status != OK:
            return status, s, n_spans
    return _moments(tab, kinds, fa, fb, work, n_spans, r)


@njit(cache=True)
def _moments(tab, kinds, fa, fb, work, n_spans, r):
    # the moment residuals of solved spans (the second half of ``residuals``)
    px, EI, kappa = tab[0], tab[1], tab[2]
    sa, sb, values = work[0], work[1], work[3]
    x0, x1 = px[0], px[-1]
    m = 0
    for i in range(kinds.shape[0]):
        kind = kinds[i]
        if kind == K_POINT:
            e, s = _ending_at(sb, n_spans, fa[i]), _ending_at(sa, n_spans, fa[i])
            if e < 0 or s < 0:
                return NO_SPAN_AT_CONTACT, m, n_spans
            r[m] = values[e, 2] - values[s, 0]
            m += 1
        elif kind == K_FLAT:
            p = piece_at(px, 0.5 * (fa[i] + fb[i]))
            mf = -EI[p] * kappa[p]
            if fa[i] > x0:
                e = _ending_at(sb, n_spans, fa[i])
                if e < 0:
                    return NO_SPAN_AT_CONTACT, m, n_spans
                r[m] = values[e, 2] - mf
                m += 1
            if fb[i] < x1:
                s = _ending_at(sa, n_spans, fb[i])
                if s < 0:
                    return NO_SPAN_AT_CONTACT, m, n_spans
                r[m] = values[s, 0] - mf
                m += 1
    return OK, m, n_spans


@njit(cache=True)
def set_positions(slot_feature, slot_side, kinds, z, fa, fb):
    """Write the unknowns ``z`` into the feature ends (``_beam.set_positions``)."""
    for k in range(z.shape[0]):
        i = slot_feature[k]
        if kinds[i] == K_POINT:
            fa[i] = z[k]
            fb[i] = z[k]
        elif slot_side[k] == 0:
            fa[i] = z[k]
        else:
            fb[i] = z[k]


@njit(cache=True)
def ordered(kinds, fa, fb, x0, x1, gap):
    """Positions strictly inside the strip and in order (``_beam.ordered``)."""
    prev = -math.inf
    for i in range(kinds.shape[0]):
        kind = kinds[i]
        if kind == K_TIP or kind == K_CLAMP:
            continue
        if fa[i] < x0 or fb[i] > x1:
            return False
        if kind == K_POINT and not (x0 + gap < fa[i] < x1 - gap):
            return False
        if kind == K_FLAT and not fb[i] - fa[i] > gap:
            return False
        if not fa[i] > prev + gap:
            return False
        prev = fb[i]
    return True


@njit(cache=True)
def max_abs(r, n):
    """max |r[:n]|, NaN if any entry is NaN (as ``np.max(np.abs(r))``)."""
    out = 0.0
    for i in range(n):
        v = abs(r[i])
        if math.isnan(v):
            return math.nan
        if v > out:
            out = v
    return out


@njit(cache=True)
def _evaluate(tab, topo, fa, fb, z, work, r):
    # residuals at the unknowns z (the other feature ends stay as given)
    kinds, slot_feature, slot_side = topo
    set_positions(slot_feature, slot_side, kinds, z, fa, fb)
    return residuals(tab, kinds, fa, fb, work, r)


@njit(cache=True)
def _signed_step(tab, topo, fa, fb, z, zk, k, h):
    # the reference's column step: +h, else -h, else none (0.0) if both cross a neighbour
    kinds, slot_feature, slot_side = topo
    px = tab[0]
    for sign in (1.0, -1.0):
        zk[k] = z[k] + sign * h
        set_positions(slot_feature, slot_side, kinds, zk, fa, fb)
        if ordered(kinds, fa, fb, px[0], px[-1], 0.0):
            return sign * h
    zk[k] = z[k]
    return 0.0


@njit(cache=True)
def _evaluate_reusing(tab, topo, fa, fb, z, work, r, base, n_base):
    # _evaluate, copying the spans base has (residuals_reusing)
    kinds, slot_feature, slot_side = topo
    set_positions(slot_feature, slot_side, kinds, z, fa, fb)
    return residuals_reusing(tab, kinds, fa, fb, work, r, base, n_base)


@njit(cache=True)
def jacobian_dense(tab, topo, fa, fb, z, r, scale, h, work, J, z_out):
    """Forward-difference Jacobian one column at a time (``_beam._jacobian``).

    Returns a status; on :data:`NO_SPAN_AT_CONTACT` ``z_out`` holds the stepped positions.
    """
    return _dense(tab, topo, fa, fb, z, r, scale, h, work, work, 0, J, z_out)


@njit(cache=True)
def _dense(tab, topo, fa, fb, z, r, scale, h, work, base, n_base, J, z_out):
    # jacobian_dense, the spans of base's first n_base copied where a column keeps them
    n = z.shape[0]
    zk = z.copy()
    rk = np.empty(n)
    for k in range(n):
        hk = _signed_step(tab, topo, fa, fb, z, zk, k, h)
        if hk == 0.0:
            return COLLIDE
        status, m, _ = _evaluate_reusing(tab, topo, fa, fb, zk, work, rk, base, n_base)
        if status != OK:
            z_out[:] = zk
            return status
        if m != n:
            return REFERENCE
        for i in range(n):
            J[i, k] = (rk[i] / scale - r[i]) / hk
        zk[k] = z[k]
    return OK


@njit(cache=True)
def jacobian_coloured(tab, topo, fa, fb, z, r, scale, h, work, J, z_out):
    """The same Jacobian from three residual evaluations instead of n.

    Residual i (moment continuity at a contact, or the moment at a flat edge) depends
    only on the spans that end at its contact, i.e. on unknowns i - 1, i and i + 1
    (a flat's two edges are adjacent unknowns and its flat moment depends on both):
    the Jacobian is tridiagonal. Stepping every third unknown at once therefore
    changes each residual through one step only, and its column entries are the
    reference's, bit for bit; outside the band the reference's entry is
    (r_i - r_i) / h, kept as such. Any failure re-runs :func:`jacobian_dense`,
    which fails exactly as the reference does.
    """
    return jacobian_reusing(tab, topo, fa, fb, z, r, scale, h, work, work, 0, J, z_out, True)


@njit(cache=True)
def jacobian_reusing(tab, topo, fa, fb, z, r, scale, h, work, base, n_base, J, z_out, colour):
    """:func:`jacobian_coloured` (``colour``) or :func:`jacobian_dense`, each column's
    residuals by :func:`residuals_reusing`: ``base`` (as ``work``, its first ``n_base``
    spans) holds the spans at ``z``, and a column solves again only the spans its step
    moves. The same entries and statuses, bit for bit (``n_base = 0``: no reuse)."""
    n = z.shape[0]
    if n <= 3 or not colour:
        return _dense(tab, topo, fa, fb, z, r, scale, h, work, base, n_base, J, z_out)
    steps = np.empty(n)
    zk = z.copy()
    for k in range(n):
        steps[k] = _signed_step(tab, topo, fa, fb, z, zk, k, h)
        if steps[k] == 0.0:
            return _dense(tab, topo, fa, fb, z, r, scale, h, work, base, n_base, J, z_out)
        zk[k] = z[k]
    rk = np.empty(n)
    for c in range(3):
        for k in range(c, n, 3):
            zk[k] = z[k] + steps[k]
        status, m, _ = _evaluate_reusing(tab, topo, fa, fb, zk, work, rk, base, n_base)
        if status != OK or m != n:
            return _dense(tab, topo, fa, fb, z, r, scale, h, work, base, n_base, J, z_out)
        for k in range(c, n, 3):
            for i in range(n):
                if k - 1 <= i <= k + 1:
                    J[i, k] = (rk[i] / scale - r[i]) / steps[k]
                else:
                    J[i, k] = (r[i] - r[i]) / steps[k]
            zk[k] = z[k]
    return OK


@njit(cache=True)
def damped_step(tab, topo, fa, fb, z, step, norm, scale, gap, rules, work, zt, rt):
    """The longest step t * step (t = 1, 1/2, ...) that keeps the positions ordered and
    lowers the residual (``_beam._damped_step``); ``rules`` = (Armijo, accept below,
    reject below, stall factor: :func:`newton`'s). Returns (status, t, new norm);
    ``zt``, ``rt`` and ``work`` hold the accepted iterate, its scaled residual and its
    spans."""
    armijo, accept_below, reject_below = rules[0], rules[1], rules[2]
    kinds = topo[0]
    px = tab[0]
    n = z.shape[0]
    t = 1.0
    while True:
        for i in range(n):
            zt[i] = z[i] + t * step[i]
        set_positions(topo[1], topo[2], kinds, zt, fa, fb)
        if ordered(kinds, fa, fb, px[0], px[-1], gap):
            status, m, _ = residuals(tab, kinds, fa, fb, work, rt)
            if status != OK:
                return status, t, math.nan
            if m != n:
                return REFERENCE, t, math.nan
            for i in range(n):
                rt[i] = rt[i] / scale
            new = max_abs(rt, n)
            if new <= (1 - armijo * t) * norm or t < accept_below:
                return OK, t, new
        t *= 0.5
        if t < reject_below:
            return STEP_REJECTED, t, math.nan


@njit(cache=True)
def all_finite(values):
    for v in values.flat:
        if not math.isfinite(v):
            return False
    return True


@njit(cache=True)
def newton_direction(J, r, step):
    # -J^-1 r by LAPACK (as numpy's solve); the reference's non-finite step, before
    # numba's own check of the input can raise
    if not (all_finite(J) and all_finite(r)):
        return NON_FINITE
    try:
        x = np.linalg.solve(J, r)
    except Exception:  # numba raises LinAlgError, as numpy does, on a zero pivot
        return SINGULAR
    for i in range(x.shape[0]):
        step[i] = -x[i]
    return OK if all_finite(step) else NON_FINITE


@njit(cache=True)
def span_work(m_max):
    # (a, b, ends, values) of up to m_max spans
    return (
        np.empty(m_max),
        np.empty(m_max),
        np.empty((m_max, 2), np.int64),
        np.empty((m_max, N_SPAN_VALUES)),
    )


@njit(cache=True)
def keep_spans(tab, kinds, fa, fb, work, base):
    # base := the spans of the positions fa, fb, whose values work holds (its last
    # evaluation was there); returns their count
    px = tab[0]
    n = spans_of(kinds, fa, fb, px[0], px[-1], base[0], base[1], base[2])
    values, kept = work[3], base[3]
    for s in range(n):
        for k in range(N_SPAN_VALUES):
            kept[s, k] = values[s, k]
    return n


@njit(cache=True)
def newton(tab, topo, fa, fb, z, scale, rtol, max_iter, gap, h, rules, colour):
    """Damped Newton on the position equations of one topology (``_beam.newton``).

    ``z`` (the starting unknowns) is overwritten with the last iterate. Returns
    (status, iterations, z_fail, n_spans, work): ``z_fail`` the positions the failure
    refers to (see :data:`NO_SPAN_AT_CONTACT`), ``work`` = (a, b, ends, values) of the
    spans at the solution, the first ``n_spans`` valid. The spans of the current
    iterate are kept, so a Jacobian column solves only the spans its step moves
    (:func:`jacobian_reusing`: the same bits as the reference's).
    """
    n = z.shape[0]
    m_max = topo[0].shape[0] + 1
    work = span_work(m_max)
    z_fail = z.copy()
    r = np.empty(n)
    status, m, n_spans = _evaluate(tab, topo, fa, fb, z, work, r)
    if status != OK:
        return status, 0, z_fail, n_spans, work
    if m != n:
        return REFERENCE, 0, z_fail, n_spans, work
    for i in range(n):
        r[i] = r[i] / scale
    norm = max_abs(r, n)
    if norm < rtol:
        return OK, 0, z_fail, n_spans, work
    base = span_work(m_max)
    n_base = keep_spans(tab, topo[0], fa, fb, work, base)
    J = np.empty((n, n))
    step, zt, rt = np.empty(n), np.empty(n), np.empty(n)
    seen = np.empty(max_iter + 1)  # the residual after each iteration (STALL_WINDOW)
    seen[0] = norm
    have_jacobian = False
    for it in range(1, max_iter + 1):
        if not have_jacobian:
            status = jacobian_reusing(
                tab, topo, fa, fb, z, r, scale, h, work, base, n_base, J, z_fail, colour
            )
            if status != OK:
                return status, it, z_fail if status == NO_SPAN_AT_CONTACT else z, 0, work
            have_jacobian = True
        status = newton_direction(J, r, step)
        if status == OK:
            status, t, new = damped_step(
                tab, topo, fa, fb, z, step, norm, scale, gap, rules, work, zt, rt
            )
        if status != OK:
            return status, it, zt if status == NO_SPAN_AT_CONTACT else z, 0, work
        z[:] = zt
        r[:] = rt
        if new < rtol:
            n_spans = spans_of(topo[0], fa, fb, tab[0][0], tab[0][-1], work[0], work[1], work[2])
            return OK, it, z_fail, n_spans, work
        seen[it] = new
        if it >= STALL_FROM and new > rules[3] * seen[it - STALL_WINDOW]:
            return STALLED, it, z, 0, work
        if not (t == 1.0 and new < 0.1 * norm):
            have_jacobian = False
            n_base = keep_spans(tab, topo[0], fa, fb, work, base)
        norm = new
    return BUDGET, max_iter, z, 0, work


def pack_table(x, EI, kappa, q, mass, g) -> np.ndarray:
    """A piece table as one float array: [n_pieces, x, EI, kappa, q, mass, g].

    One array instead of six: numba's dispatcher types each argument of every call,
    and a call with a few flat arrays costs a fraction of one with tuples of arrays."""
    return np.array([len(EI), *x, *EI, *kappa, *q, *mass, g], dtype=np.float64)


@njit(cache=True)
def unpack_table(table):
    """(x, EI, kappa, q, mass, g), views of a :func:`pack_table` array."""
    n = int(table[0])
    px = table[1 : n + 2]
    EI = table[n + 2 : 2 * n + 2]
    kappa = table[2 * n + 2 : 3 * n + 2]
    q = table[3 * n + 2 : 4 * n + 2]
    mass = table[4 * n + 2 : 5 * n + 3]
    return px, EI, kappa, q, mass, table[5 * n + 3]


N_HEADER = 3
"""Leading entries of :func:`newton_packed`'s result: status, iterations, spans."""


@njit(cache=True)
def newton_packed(table, ints, floats, params):
    """:func:`newton` on packed arguments, for one cheap call from Python.

    ``ints`` = [n_features, n_unknowns, max_iter, coloured, kinds, slot_feature,
    slot_side]; ``floats`` = [fa, fb, z]; ``params`` = [scale, rtol, gap, step h,
    Armijo, accept below, reject below, stall factor] (an infinite stall factor: no
    stall test, ``_beam.without_stall``). Returns one float array: [status, iterations,
    n_spans, last iterate z (n), z_fail (n), then per span a, b, left, right, Ma, Va,
    Mb, Vb, ya, ypa].
    """
    nf, n, max_iter, colour = ints[0], ints[1], ints[2], ints[3] != 0
    kinds = ints[4 : 4 + nf]
    topo = (kinds, ints[4 + nf : 4 + nf + n], ints[4 + nf + n : 4 + nf + 2 * n])
    fa, fb, z = floats[:nf].copy(), floats[nf : 2 * nf].copy(), floats[2 * nf :].copy()
    rules = (params[4], params[5], params[6], params[7])
    status, it, z_fail, n_spans, work = newton(
        unpack_table(table),
        topo,
        fa,
        fb,
        z,
        params[0],
        params[1],
        max_iter,
        params[2],
        params[3],
        rules,
        colour,
    )
    width = 4 + N_SPAN_VALUES
    out = np.empty(N_HEADER + 2 * n + width * n_spans)
    out[0], out[1], out[2] = status, it, n_spans
    out[N_HEADER : N_HEADER + n] = z
    out[N_HEADER + n : N_HEADER + 2 * n] = z_fail
    base = N_HEADER + 2 * n
    sa, sb, ends, values = work
    for s in range(n_spans):
        row = base + width * s
        out[row], out[row + 1], out[row + 2], out[row + 3] = sa[s], sb[s], ends[s, 0], ends[s, 1]
        out[row + 4 : row + width] = values[s]
    return out


@njit(cache=True)
def residuals_packed(table, ints, floats):
    """:func:`residuals` at the unknowns, packed as for :func:`newton_packed` (``floats``
    = [fa, fb, z]). Returns [status, number of residuals, the residuals]."""
    nf, n = ints[0], ints[1]
    kinds = ints[4 : 4 + nf]
    topo = (kinds, ints[4 + nf : 4 + nf + n], ints[4 + nf + n : 4 + nf + 2 * n])
    fa, fb = floats[:nf].copy(), floats[nf : 2 * nf].copy()
    m_max = nf + 1
    work = (
        np.empty(m_max),
        np.empty(m_max),
        np.empty((m_max, 2), np.int64),
        np.empty((m_max, N_SPAN_VALUES)),
    )
    out = np.empty(2 + 2 * nf + 2)
    status, m, _ = _evaluate(unpack_table(table), topo, fa, fb, floats[2 * nf :], work, out[2:])
    out[0], out[1] = status, m
    return out[: 2 + m]


@njit(cache=True)
def _fallback_values(tab, topo, fa, fb, x, work, f, scale):
    # the fallback's residuals at x divided by the scale; False where the reference's
    # fun would differ from plain residuals (a failed span solution, fewer equations)
    status, m, _ = _evaluate(tab, topo, fa, fb, x, work, f)
    if status != OK or m != x.shape[0]:
        return False
    for i in range(m):
        f[i] = f[i] / scale
    return True


@njit(cache=True)
def _fallback_steps(x, lo, hi, rel_step, h, dx):
    """scipy's "2-point" steps in the box into ``h`` and the steps as taken, (x + h) - x,
    into ``dx``: h = rel_step * sign(x) * max(1, |x|), reversed if it leaves the box and
    fits the other way, else the longer side's distance."""
    for j in range(x.shape[0]):
        sign = 1.0 if x[j] >= 0 else -1.0
        step = rel_step * sign * max(1.0, abs(x[j]))
        lower, upper = x[j] - lo[j], hi[j] - x[j]
        fitting = abs(step) <= max(lower, upper)
        if fitting and (x[j] + step < lo[j] or x[j] + step > hi[j]):
            step = -step
        elif not fitting:
            step = upper if upper >= lower else -lower
        h[j] = step
        dx[j] = (x[j] + step) - x[j]


@njit(cache=True)
def fallback_jacobian(table, ints, floats, lo, hi, scale, rel_step):
    """The Jacobian scipy's ``least_squares(jac="2-point")`` builds for the bounded
    fallback, from three residual evaluations instead of n, returned transposed (as
    scipy's ``approx_derivative`` holds it).

    The steps are scipy's: h = rel_step * sign(x) * max(1, |x|), reversed if it leaves
    the box and fits the other way, else the longer side's distance; the column is
    (f(x + h e_j) - f(x)) / ((x + h) - x). The residuals are banded
    (:func:`jacobian_coloured`), so stepping every third position at once gives the same
    entries bit for bit. Returns (False, anything) where that argument does not hold
    (a residual evaluation fails): the caller then lets scipy difference as before.
    """
    nf, n = ints[0], ints[1]
    topo = (ints[4 : 4 + nf], ints[4 + nf : 4 + nf + n], ints[4 + nf + n : 4 + nf + 2 * n])
    fa, fb = floats[:nf].copy(), floats[nf : 2 * nf].copy()
    x = floats[2 * nf :]
    tab = unpack_table(table)
    m_max = nf + 1
    work = (
        np.empty(m_max),
        np.empty(m_max),
        np.empty((m_max, 2), np.int64),
        np.empty((m_max, N_SPAN_VALUES)),
    )
    JT = np.empty((n, n))
    f0, f1 = np.empty(n), np.empty(n)
    if not _fallback_values(tab, topo, fa, fb, x, work, f0, scale):
        return False, JT
    h, dx = np.empty(n), np.empty(n)
    _fallback_steps(x, lo, hi, rel_step, h, dx)
    x1 = x.copy()
    for colour in range(3):
        for j in range(colour, n, 3):
            x1[j] = x[j] + h[j]
        if not _fallback_values(tab, topo, fa, fb, x1, work, f1, scale):
            return False, JT
        for j in range(colour, n, 3):
            for i in range(n):
                if j - 1 <= i <= j + 1:
                    JT[j, i] = (f1[i] - f0[i]) / dx[j]
                else:
                    JT[j, i] = (f0[i] - f0[i]) / dx[j]
            x1[j] = x[j]
    return True, JT


# --------------------------------------------------------------------------- bounded fallback
# scipy's trust-region reflective least squares (scipy.optimize._lsq.trf.trf_bounds with
# tr_solver="exact", a linear loss and a fixed x_scale, and the helpers of
# scipy.optimize._lsq.common it calls), step for step on the kernels' residuals and
# banded Jacobian. Comments name the scipy function each kernel ports; the arithmetic is
# scipy's in scipy's order, so the iterates agree with scipy's to round-off (BLAS sums
# may round differently) and the outcomes are the same.
TRF_BUDGET = 0
"""scipy's status 0: the evaluation budget ran out."""
TRF_GTOL, TRF_FTOL, TRF_XTOL, TRF_FTOL_XTOL = 1, 2, 3, 4
"""scipy's statuses 1-4: a tolerance was met (gradient, cost, step, both of the last)."""
TRF_FAILED = -1
"""An SVD failed or a trust-region intersection had no root, where scipy would raise."""
MACHINE_EPS = float(np.finfo(np.float64).eps)
"""scipy's ``EPS`` (the rank threshold of the trust-region solve)."""
TR_RTOL, TR_MAX_ITER = 0.01, 10
"""scipy's ``solve_lsq_trust_region`` defaults: relative accuracy of the step's norm
against the radius, and Levenberg-Marquardt parameter iterations."""
STRICT_START = 1e-10
"""scipy's ``make_strictly_feasible`` default rstep: ``least_squares`` moves a start
closer than this (relative, at least absolute) to a bound inside by it."""
STEP_BACK = 0.995
"""scipy's least theta: a step to a bound is cut back to this fraction (or 1 - |g|)."""


@njit(cache=True, error_model="numpy")
def _dot(a, b):
    # np.dot of two vectors: BLAS, as numpy's
    return np.dot(np.ascontiguousarray(a), np.ascontiguousarray(b))


@njit(cache=True, error_model="numpy")
def _norm(a):
    # numpy's vector 2-norm: sqrt(x . x)
    return math.sqrt(_dot(a, a))


@njit(cache=True, error_model="numpy")
def _matvec(A, x):
    return np.dot(np.ascontiguousarray(A), np.ascontiguousarray(x))


@njit(cache=True, error_model="numpy")
def _strictly_feasible(x, lb, ub, rstep):
    """scipy's ``make_strictly_feasible`` (with its ``find_active_constraints``)."""
    out = x.copy()
    for i in range(x.shape[0]):
        if rstep == 0.0:
            active = 1 if x[i] >= ub[i] else (-1 if x[i] <= lb[i] else 0)
        else:
            lower, upper = x[i] - lb[i], ub[i] - x[i]
            active = 0
            if math.isfinite(lb[i]) and lower <= min(upper, rstep * max(1.0, abs(lb[i]))):
                active = -1
            if math.isfinite(ub[i]) and upper <= min(lower, rstep * max(1.0, abs(ub[i]))):
                active = 1
        if active == -1:
            out[i] = np.nextafter(lb[i], ub[i]) if rstep == 0.0 else (
                lb[i] + rstep * max(1.0, abs(lb[i]))
            )
        elif active == 1:
            out[i] = np.nextafter(ub[i], lb[i]) if rstep == 0.0 else (
                ub[i] - rstep * max(1.0, abs(ub[i]))
            )
        if out[i] < lb[i] or out[i] > ub[i]:
            out[i] = 0.5 * (lb[i] + ub[i])
    return out


@njit(cache=True, error_model="numpy")
def _scaling_vector(x, g, lb, ub, v, dv):
    """scipy's ``CL_scaling_vector`` (Coleman-Li) into ``v``, ``dv``."""
    for i in range(x.shape[0]):
        v[i], dv[i] = 1.0, 0.0
        if g[i] < 0 and math.isfinite(ub[i]):
            v[i], dv[i] = ub[i] - x[i], -1.0
        if g[i] > 0 and math.isfinite(lb[i]):
            v[i], dv[i] = x[i] - lb[i], 1.0


@njit(cache=True, error_model="numpy")
def _step_to_bound(x, s, lb, ub, hits):
    """scipy's ``step_size_to_bound``: the step t >= 0 to the first bound along s,
    ``hits`` -1/+1 where the lower/upper bound is reached, 0 elsewhere."""
    n = x.shape[0]
    steps = np.empty(n)
    for i in range(n):
        steps[i] = max((lb[i] - x[i]) / s[i], (ub[i] - x[i]) / s[i]) if s[i] != 0 else np.inf
    least = np.min(steps)
    for i in range(n):
        hits[i] = (1.0 if s[i] > 0 else (-1.0 if s[i] < 0 else 0.0)) if steps[i] == least else 0.0
    return least


@njit(cache=True, error_model="numpy")
def _trust_region_roots(x, s, delta):
    """scipy's ``intersect_trust_region``: (ok, t_neg, t_pos) with |x + t s| = delta;
    ok False where scipy raises (s zero, x outside the region)."""
    a = _dot(s, s)
    b = _dot(x, s)
    c = _dot(x, x) - delta**2
    if a == 0 or c > 0:
        return False, 0.0, 0.0
    d = math.sqrt(b * b - a * c)
    q = -(b + math.copysign(d, b))
    t1, t2 = q / a, c / q
    return True, min(t1, t2), max(t1, t2)


@njit(cache=True, error_model="numpy")
def _quadratic(J, g, s, diag):
    """scipy's ``evaluate_quadratic``: 1/2 |J s|^2 + 1/2 s diag s + g s."""
    Js = _matvec(J, s)
    return 0.5 * (_dot(Js, Js) + _dot(s * diag, s)) + _dot(s, g)


@njit(cache=True, error_model="numpy")
def _quadratic_1d(J, g, s, diag, s0):
    """scipy's ``build_quadratic_1d``: (a, b, c) of the model along s0 + t s."""
    v = _matvec(J, s)
    a = 0.5 * (_dot(v, v) + _dot(s * diag, s))
    u = _matvec(J, s0)
    b = _dot(g, s) + _dot(u, v)
    c = 0.5 * _dot(u, u) + _dot(g, s0)
    return a, b + _dot(s0 * diag, s), c + 0.5 * _dot(s0 * diag, s0)


@njit(cache=True, error_model="numpy")
def _minimize_1d(a, b, lb, ub, c):
    """scipy's ``minimize_quadratic_1d``: (t, value) of the least of t (a t + b) + c over
    [lb, ub] (the first of equal ones, as argmin: lb, ub, the extremum)."""
    best_t, best = lb, lb * (a * lb + b) + c
    y = ub * (a * ub + b) + c
    if y < best:
        best_t, best = ub, y
    if a != 0:
        extremum = -0.5 * b / a
        if lb < extremum < ub:
            y = extremum * (a * extremum + b) + c
            if y < best:
                best_t, best = extremum, y
    return best_t, best


@njit(cache=True, error_model="numpy")
def _phi(alpha, suf, s, delta):
    # scipy's phi_and_derivative of solve_lsq_trust_region
    denom = s * s + alpha
    p_norm = _norm(suf / denom)
    return p_norm - delta, -np.sum(suf * suf / denom**3) / p_norm


@njit(cache=True, error_model="numpy")
def _lsq_trust_region(m, uf, s, V, delta, initial_alpha):
    """scipy's ``solve_lsq_trust_region``: the step of the least-squares model within the
    radius delta from the SVD (s, V) of the augmented Jacobian; (step, alpha)."""
    n = s.shape[0]
    suf = s * uf
    full_rank = m >= n and s[-1] > MACHINE_EPS * m * s[0]
    if full_rank:
        p = -_matvec(V, uf / s)
        if _norm(p) <= delta:
            return p, 0.0
    alpha_upper = _norm(suf) / delta
    alpha_lower = 0.0
    if full_rank:
        phi, phi_prime = _phi(0.0, suf, s, delta)
        alpha_lower = -phi / phi_prime
    if not full_rank and initial_alpha == 0:
        alpha = max(0.001 * alpha_upper, (alpha_lower * alpha_upper) ** 0.5)
    else:
        alpha = initial_alpha
    for _ in range(TR_MAX_ITER):
        if alpha < alpha_lower or alpha > alpha_upper:
            alpha = max(0.001 * alpha_upper, (alpha_lower * alpha_upper) ** 0.5)
        phi, phi_prime = _phi(alpha, suf, s, delta)
        if phi < 0:
            alpha_upper = alpha
        ratio = phi / phi_prime
        alpha_lower = max(alpha_lower, alpha - ratio)
        alpha -= (phi + delta) * ratio / delta
        if abs(phi) < TR_RTOL * delta:
            break
    p = -_matvec(V, suf / (s * s + alpha))
    p *= delta / _norm(p)
    return p, alpha


@njit(cache=True, error_model="numpy")
def _select_step(x, J_h, diag_h, g_h, p, p_h, d, delta, lb, ub, theta):
    """scipy's ``select_step``: the trust-region step if it stays in the box, else the
    best of the step cut at the bound, its reflection, and the scaled gradient step.
    Returns (ok, step, step in scaled variables, predicted reduction)."""
    n = x.shape[0]
    inside = True
    for i in range(n):
        if not (lb[i] <= x[i] + p[i] <= ub[i]):
            inside = False
    if inside:
        return True, p, p_h, -_quadratic(J_h, g_h, p_h, diag_h)
    hits = np.empty(n)
    p_stride = _step_to_bound(x, p, lb, ub, hits)
    r_h = p_h.copy()
    for i in range(n):
        if hits[i] != 0:
            r_h[i] *= -1
    r = d * r_h
    p = p * p_stride
    p_h = p_h * p_stride
    ok, _, to_tr = _trust_region_roots(p_h, r_h, delta)
    if not ok:
        return False, p, p_h, 0.0
    to_bound = _step_to_bound(x + p, r, lb, ub, hits)
    r_stride = min(to_bound, to_tr)
    r_stride_l, r_stride_u = 0.0, -1.0
    if r_stride > 0:
        r_stride_l = (1 - theta) * p_stride / r_stride
        r_stride_u = theta * to_bound if r_stride == to_bound else to_tr
    r_value = np.inf
    if r_stride_l <= r_stride_u:
        a, b, c = _quadratic_1d(J_h, g_h, r_h, diag_h, p_h)
        r_stride, r_value = _minimize_1d(a, b, r_stride_l, r_stride_u, c)
        r_h = r_h * r_stride + p_h
        r = r_h * d
    p = p * theta
    p_h = p_h * theta
    p_value = _quadratic(J_h, g_h, p_h, diag_h)
    ag_h = -g_h
    ag = d * ag_h
    to_tr = delta / _norm(ag_h)
    to_bound = _step_to_bound(x, ag, lb, ub, hits)
    ag_stride = theta * to_bound if to_bound < to_tr else to_tr
    a, b, _ = _quadratic_1d(J_h, g_h, ag_h, diag_h, np.zeros(n))
    ag_stride, ag_value = _minimize_1d(a, b, 0.0, ag_stride, 0.0)
    if p_value < r_value and p_value < ag_value:
        return True, p, p_h, -p_value
    if r_value < p_value and r_value < ag_value:
        return True, r, r_h, -r_value
    return True, ag * ag_stride, ag_h * ag_stride, -ag_value


@njit(cache=True, error_model="numpy")
def _bounded_values(tab, topo, fa, fb, x, work, f, scale, bad):
    # the fallback's residual function: the residuals over the scale, ``bad`` in every
    # entry where the spans have no solution (``_beam.solve_bounded``'s reference fun)
    if not _fallback_values(tab, topo, fa, fb, x, work, f, scale):
        f[:] = bad


@njit(cache=True, error_model="numpy")
def _bounded_jacobian(tab, topo, fa, fb, x, f0, lo, hi, scale, rel_step, bad, work, J):
    """scipy's "2-point" Jacobian of the fallback's residuals at x (f0 = its residuals):
    three evaluations (:func:`fallback_jacobian`), or, where one of them fails, one
    column at a time with ``bad`` residuals, as scipy's ``approx_derivative``."""
    n = x.shape[0]
    h, dx = np.empty(n), np.empty(n)
    _fallback_steps(x, lo, hi, rel_step, h, dx)
    f1 = np.empty(n)
    x1 = x.copy()
    banded = True
    for colour in range(3):
        for j in range(colour, n, 3):
            x1[j] = x[j] + h[j]
        if not _fallback_values(tab, topo, fa, fb, x1, work, f1, scale):
            banded = False
            break
        for j in range(colour, n, 3):
            for i in range(n):
                if j - 1 <= i <= j + 1:
                    J[i, j] = (f1[i] - f0[i]) / dx[j]
                else:
                    J[i, j] = (f0[i] - f0[i]) / dx[j]
            x1[j] = x[j]
    if banded:
        return
    for j in range(n):
        x1[:] = x
        x1[j] = x[j] + h[j]
        _bounded_values(tab, topo, fa, fb, x1, work, f1, scale, bad)
        for i in range(n):
            J[i, j] = (f1[i] - f0[i]) / dx[j]


@njit(cache=True, error_model="numpy")
def bounded_trf(table, ints, floats, lo, hi, params, max_nfev):
    """scipy's ``least_squares(method="trf", jac="2-point", x_scale=...)`` on the fallback's
    residuals in the box [lo, hi], on packed arguments (as :func:`residuals_packed`).

    ``params`` = [scale, x_scale, ftol, xtol, gtol, rel_step, bad]. Returns (status,
    x, residuals at x, evaluations): status scipy's (:data:`TRF_BUDGET`,
    :data:`TRF_GTOL`, ...) or :data:`TRF_FAILED`.
    """
    nf, n = ints[0], ints[1]
    topo = (ints[4 : 4 + nf], ints[4 + nf : 4 + nf + n], ints[4 + nf + n : 4 + nf + 2 * n])
    fa, fb = floats[:nf].copy(), floats[nf : 2 * nf].copy()
    tab = unpack_table(table)
    scale, x_scale, ftol, xtol = params[0], params[1], params[2], params[3]
    gtol, rel_step, bad = params[4], params[5], params[6]
    m_max = nf + 1
    work = (
        np.empty(m_max),
        np.empty(m_max),
        np.empty((m_max, 2), np.int64),
        np.empty((m_max, N_SPAN_VALUES)),
    )
    x = _strictly_feasible(floats[2 * nf :], lo, hi, STRICT_START)
    f = np.empty(n)
    _bounded_values(tab, topo, fa, fb, x, work, f, scale, bad)
    J = np.empty((n, n))
    _bounded_jacobian(tab, topo, fa, fb, x, f, lo, hi, scale, rel_step, bad, work, J)
    nfev = 1
    cost = 0.5 * _dot(f, f)
    g = _matvec(J.T.copy(), f)
    v, dv = np.empty(n), np.empty(n)
    _scaling_vector(x, g, lo, hi, v, dv)
    for i in range(n):
        if dv[i] != 0:
            v[i] *= 1.0 / x_scale
    delta = _norm(x * (1.0 / x_scale) / np.sqrt(v))
    if delta == 0:
        delta = 1.0
    f_aug = np.zeros(2 * n)
    J_aug = np.zeros((2 * n, n))
    f_new = np.empty(n)
    alpha = 0.0
    status = -2  # none yet
    while True:
        _scaling_vector(x, g, lo, hi, v, dv)
        g_norm = np.max(np.abs(g * v))
        if g_norm < gtol:
            status = TRF_GTOL
        if status != -2 or nfev == max_nfev:
            break
        for i in range(n):
            if dv[i] != 0:
                v[i] *= 1.0 / x_scale
        d = np.sqrt(v) * x_scale
        diag_h = g * dv * x_scale
        g_h = d * g
        f_aug[:n] = f
        for i in range(n):
            for j in range(n):
                J_aug[i, j] = J[i, j] * d[j]
                J_aug[n + i, j] = 0.0
            J_aug[n + i, i] = math.sqrt(diag_h[i])
        J_h = J_aug[:n]
        try:
            U, s, Vt = np.linalg.svd(J_aug, full_matrices=False)
        except Exception:  # numba raises LinAlgError where LAPACK does not converge
            return TRF_FAILED, x, f, nfev
        V = Vt.T.copy()
        uf = _matvec(U.T.copy(), f_aug)
        theta = max(STEP_BACK, 1 - g_norm)
        actual_reduction = -1.0
        while actual_reduction <= 0 and nfev < max_nfev:
            p_h, alpha = _lsq_trust_region(n, uf, s, V, delta, alpha)
            p = d * p_h
            ok, step, step_h, predicted = _select_step(
                x, J_h, diag_h, g_h, p, p_h, d, delta, lo, hi, theta
            )
            if not ok:
                return TRF_FAILED, x, f, nfev
            x_new = _strictly_feasible(x + step, lo, hi, 0.0)
            _bounded_values(tab, topo, fa, fb, x_new, work, f_new, scale, bad)
            nfev += 1
            step_h_norm = _norm(step_h)
            if not all_finite(f_new):
                delta = 0.25 * step_h_norm
                continue
            cost_new = 0.5 * _dot(f_new, f_new)
            actual_reduction = cost - cost_new
            # scipy's update_tr_radius
            if predicted > 0:
                ratio = actual_reduction / predicted
            elif predicted == actual_reduction == 0:
                ratio = 1.0
            else:
                ratio = 0.0
            delta_new = delta
            if ratio < 0.25:
                delta_new = 0.25 * step_h_norm
            elif ratio > 0.75 and step_h_norm > 0.95 * delta:
                delta_new = 2.0 * delta
            # scipy's check_termination
            f_ok = actual_reduction < ftol * cost and ratio > 0.25
            x_ok = _norm(step) < xtol * (xtol + _norm(x))
            if f_ok or x_ok:
                status = TRF_FTOL_XTOL if f_ok and x_ok else (TRF_FTOL if f_ok else TRF_XTOL)
                break
            alpha *= delta / delta_new
            delta = delta_new
        if actual_reduction > 0:
            x = x_new
            f = f_new.copy()
            cost = cost_new
            _bounded_jacobian(tab, topo, fa, fb, x, f, lo, hi, scale, rel_step, bad, work, J)
            g = _matvec(J.T.copy(), f)
    return max(status, TRF_BUDGET), x, f, nfev


# --------------------------------------------------------------------------- polynomials
@njit(cache=True)
def shape_pieces(table, spans, flats):
    """The solution's piecewise quartic y and quadratic M (``_beam.shape_pieces``).

    ``spans`` rows are (a, b, Ma, Va, ya, ypa), ``flats`` rows (a, b) of the flat
    regions. Returns (breaks, ycoef, mcoef) as the reference does.
    """
    px, EI, kappa, q, mass, g = unpack_table(table)
    last = EI.shape[0] - 1
    cap = (spans.shape[0] + flats.shape[0]) * (px.shape[0] + 1) + 1
    starts, ends = np.empty(cap), np.empty(cap)
    yc, mc = np.zeros((cap, 5)), np.zeros((cap, 3))
    count = 0
    for s in range(spans.shape[0]):
        b = spans[s, 1]
        x = spans[s, 0]
        M, V, y, yp = spans[s, 2], spans[s, 3], spans[s, 4], spans[s, 5]
        j = piece_at(px, x)
        while True:
            xe = min(px[j + 1] if j < last else px[-1], b)
            h = xe - x
            if h > 0:
                ei, k, gq = EI[j], kappa[j], g * q[j]
                c2 = k + M / ei
                c3 = V / ei
                c4 = -gq / ei
                starts[count], ends[count] = x, xe
                yc[count, 0], yc[count, 1], yc[count, 2] = c4 / 24, c3 / 6, c2 / 2
                yc[count, 3], yc[count, 4] = yp, y
                mc[count, 0], mc[count, 1], mc[count, 2] = -gq / 2, V, M
                count += 1
                y += yp * h + c2 * h * h / 2 + c3 * h**3.0 / 6 + c4 * h**4.0 / 24
                yp += c2 * h + c3 * h * h / 2 + c4 * h**3.0 / 6
                M += V * h - gq * h * h / 2
                V -= gq * h
            if xe >= b or j >= last:
                break
            j += 1
            x = xe
            V -= g * mass[j]
    for f in range(flats.shape[0]):
        a, b = flats[f, 0], flats[f, 1]
        p = piece_at(px, 0.5 * (a + b))
        mf = -EI[p] * kappa[p]
        lo = a
        for i in range(px.shape[0] + 1):
            hi = px[i] if i < px.shape[0] else b
            if i < px.shape[0] and not (a < hi < b):
                continue
            starts[count], ends[count] = lo, hi
            mc[count, 2] = mf
            count += 1
            lo = hi
    order = np.argsort(starts[:count], kind="mergesort")
    breaks = np.empty(count + 1)
    breaks[:count] = starts[:count][order]
    breaks[count] = ends[order[-1]]
    return breaks, yc[:count][order].T.copy(), mc[:count][order].T.copy()
