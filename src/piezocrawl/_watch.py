"""The lean warm path's Newton with a merge watch: ``_kernel.newton`` iterate for
iterate, stopped where a gap between contacts (or between a contact and an end of the
strip) halves under full steps while the residual quarters, the signature of a double
root: the solution is the merged layout, which Newton only creeps to (issue #10).

Private module, numba only (``_warm.solve_lean`` calls :func:`watched_newton` for the
lean warm path, :mod:`piezocrawl._lean` builds the merged layout). Measured 2026-12-24
on bench/warm_start.py --n 600's lone near starts (the pure-Python reference's
iterates, the same bits): 151 of its 599 lean Newtons converged in 19-21 iterations,
each a gap halving at every full step from the first iterations on (a flat's edge to
the strip's end, 113 of them then fitting 45 nm short of it, 30 then merged by the
check's repair; two points merging into a flat between them, 8), and none of the
other 448 shows :data:`WATCH_ITERATIONS` such steps in a row; stopped there, the
merged layout's Newton takes 0-2 iterations instead of the 16 left. A second stop
(:data:`CROSSING_STEPS`): two damped steps in a row whose full step would put a point
past an end or a flat's length below zero; of those near starts, 43 Newtons failed
(35 stalled after 8 iterations, 8 rejected a step), 40 of them showing it, none of the
fits: the point is then a tip, the flat a point (20 of the 43 then certify at once).
bench/warm_start.py --n 600, the 139 sets whose layout changed at 38a190c: near start /
cold median 0.93-0.94 against 1.13-1.17 there (docs/speed.md, 2026-12-24).

The loop is ``_kernel.newton``'s, line for line and kernel for kernel (the same
Jacobian, linear solve, damped step and stall test: the same bits up to the stop,
tests/test_watch.py), its helpers ``_kernel``'s own. Its own module: numba keeps the
compiled cache per source file.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._kernel import (
    BUDGET,
    K_FLAT,
    K_POINT,
    K_TIP,
    NO_SPAN_AT_CONTACT,
    OK,
    REFERENCE,
    STALL_FROM,
    STALL_WINDOW,
    STALLED,
    damped_step,
    jacobian_reusing,
    keep_spans,
    max_abs,
    newton_direction,
    residuals,
    set_positions,
    span_work,
    spans_of,
)

__all__ = ["CREEP_STEP", "CREEP_STEPS", "CREPT", "MERGING", "WATCH_ITERATIONS", "gaps",
           "watched_newton"]

MERGING = 11
"""The watch's stop (after ``_kernel``'s statuses): gaps closing as at a double root;
the mask of which (:func:`watched_newton`)."""
WATCH_ITERATIONS = 3
"""Full steps in a row over which a gap must halve (each ratio within
:data:`GAP_RATIO`) and the residual quarter (:data:`RESIDUAL_RATIO`)."""
GAP_RATIO = (0.45, 0.55)
"""A watched gap's ratio to the one before, each step (0.5 at a double root)."""
RESIDUAL_RATIO = (0.15, 0.35)
"""The residual's ratio to the one before, each step (0.25: it goes as the gap squared)."""
CROSSING_STEPS = 2
"""Damped steps in a row whose full step would put a point past an end or make a flat's
length negative: the point is a tip there, the flat a point (mask bits nf + 1 + i)."""
CREPT = 12
"""The watch's other stop: :data:`CREEP_STEPS` damped steps in a row of at most
:data:`CREEP_STEP` of Newton's step (a Newton failure, as ``_kernel.STALLED``)."""
CREEP_STEPS, CREEP_STEP = 2, 1.0 / 32.0
"""Where a watched Newton creeps (2026-12-25, issue #10). Traced on the pure-Python
reference's iterates (the same bits, unwatched) over the lean tries of
bench/warm_start.py's near, two-near and unrelated starts (--n 600, seeds 1-2, both
presets), of tests/test_relayout.py's random walks (both presets, with and without end
masses, 4 step sizes, 300 steps) and of the 8 regression gaits, 13,608 in all: of the
1,940 that failed (a merge creeping past the lean budget among them, which the watch
stops first), 1,184 take two such steps, as a rule at the 3rd-6th iteration (the stall
test stops at the 8th): 64-67 % of their line search's residuals are not computed. Of the
11,668 that converged, 13 do (0.1 %: a step or two of t = 1/1024 before full steps;
7 of the walks' 12 would have fitted, and take the QP's start instead). solve_many over
those walks: 158-193 us a solve against 223-233 (interleaved)."""


@njit(cache=True)
def gaps(kinds, fa, fb, x0, x1, out):
    """``out[k] = fa[k] - fb[k - 1]``, the gap before feature k (``fb[-1] = x0``), and
    ``out[nf] = x1 - fb[nf - 1]``: every gap between neighbours and to the ends (a tip
    at an end is a feature there: its own gap is zero, the next the one to the end)."""
    prev = x0
    for k in range(kinds.shape[0]):
        out[k] = fa[k] - prev
        prev = fb[k]
    out[kinds.shape[0]] = x1 - prev


@njit(cache=True)
def _crossing(kinds, fa, fb, x0, x1, run):
    # at the full step's positions fa, fb: count in run (per gap k, then per feature
    # nf + 1 + i) the steps in a row a point's gap to an end (a tip there or none) or a
    # flat's length would be crossed (<= 0); a count not crossed goes back to zero
    nf = kinds.shape[0]
    for k in range(run.shape[0]):  # 2 nf + 1 counts
        hit = False
        if k <= nf:
            left, right = k - 1, k  # the features beside gap k (-1, nf: the ends)
            end_l = left < 0 or kinds[left] == K_TIP
            end_r = right >= nf or kinds[right] == K_TIP
            if end_l and right < nf and kinds[right] == K_POINT:
                hit = fa[right] <= x0
            elif end_r and left >= 0 and kinds[left] == K_POINT:
                hit = fb[left] >= x1
        elif kinds[k - nf - 1] == K_FLAT:
            hit = fb[k - nf - 1] <= fa[k - nf - 1]
        run[k] = run[k] + 1 if hit else 0


@njit(cache=True)
def _closing(hist, it, k):
    # gap k halved at each of the last WATCH_ITERATIONS steps (ring of them in hist)
    w = hist.shape[0]
    for j in range(WATCH_ITERATIONS):
        cur, prev = hist[(it - j) % w, k], hist[(it - j - 1) % w, k]
        if not (prev > 0.0 and GAP_RATIO[0] * prev <= cur <= GAP_RATIO[1] * prev):
            return False
    return True


@njit(cache=True)
def watched_newton(tab, topo, fa, fb, z, scale, rtol, max_iter, gap, h, rules, colour):
    """``_kernel.newton`` (its arguments and answers), watched: returns (status,
    iterations, z_fail, n_spans, work, mask), ``mask`` the sum of 2**k over the gaps k
    (:func:`gaps`) that closed as at a double root where the status is
    :data:`MERGING` (``z`` holds that iterate), else 0."""
    n = z.shape[0]
    kinds = topo[0]
    px = tab[0]
    m_max = kinds.shape[0] + 1
    work = span_work(m_max)
    z_fail = z.copy()
    r = np.empty(n)
    set_positions(topo[1], topo[2], kinds, z, fa, fb)
    status, m, n_spans = residuals(tab, kinds, fa, fb, work, r)
    if status != OK:
        return status, 0, z_fail, n_spans, work, 0.0
    if m != n:
        return REFERENCE, 0, z_fail, n_spans, work, 0.0
    for i in range(n):
        r[i] = r[i] / scale
    norm = max_abs(r, n)
    if norm < rtol:
        return OK, 0, z_fail, n_spans, work, 0.0
    base = span_work(m_max)
    n_base = keep_spans(tab, kinds, fa, fb, work, base)
    J = np.empty((n, n))
    step, zt, rt = np.empty(n), np.empty(n), np.empty(n)
    seen = np.empty(max_iter + 1)
    seen[0] = norm
    hist = np.empty((WATCH_ITERATIONS + 1, m_max))
    gaps(kinds, fa, fb, px[0], px[-1], hist[0])
    run = 0  # full steps in a row with the residual quartering
    creep = 0  # damped steps in a row of at most CREEP_STEP
    crossed = np.zeros(2 * m_max - 1)  # damped steps in a row whose full step crossed
    fa_full, fb_full = fa.copy(), fb.copy()
    have_jacobian = False
    for it in range(1, max_iter + 1):
        if not have_jacobian:
            status = jacobian_reusing(
                tab, topo, fa, fb, z, r, scale, h, work, base, n_base, J, z_fail, colour
            )
            if status != OK:
                return status, it, z_fail if status == NO_SPAN_AT_CONTACT else z, 0, work, 0.0
            have_jacobian = True
        status = newton_direction(J, r, step)
        if status == OK:
            status, t, new = damped_step(
                tab, topo, fa, fb, z, step, norm, scale, gap, rules, work, zt, rt
            )
        if status != OK:
            return status, it, zt if status == NO_SPAN_AT_CONTACT else z, 0, work, 0.0
        if t < 1.0:  # the full step's positions (z is still the step's start)
            for i in range(n):
                zt[i] = z[i] + step[i]
            set_positions(topo[1], topo[2], kinds, zt, fa_full, fb_full)
            _crossing(kinds, fa_full, fb_full, px[0], px[-1], crossed)
            for i in range(n):  # zt back to the accepted iterate (its bits)
                zt[i] = z[i] + t * step[i]
        else:
            crossed[:] = 0.0
        z[:] = zt
        r[:] = rt
        if new < rtol:
            n_spans = spans_of(kinds, fa, fb, px[0], px[-1], work[0], work[1], work[2])
            return OK, it, z_fail, n_spans, work, 0.0
        seen[it] = new
        if it >= STALL_FROM and new > rules[3] * seen[it - STALL_WINDOW]:
            return STALLED, it, z, 0, work, 0.0
        # the watch (fa, fb hold the accepted iterate: damped_step set it last)
        quarter = t == 1.0 and RESIDUAL_RATIO[0] * norm <= new <= RESIDUAL_RATIO[1] * norm
        run = run + 1 if quarter else 0
        gaps(kinds, fa, fb, px[0], px[-1], hist[it % (WATCH_ITERATIONS + 1)])
        mask = 0.0
        if run >= WATCH_ITERATIONS:
            for k in range(m_max):
                if _closing(hist, it, k):
                    mask += 2.0**k
        for k in range(crossed.shape[0]):
            if crossed[k] >= CROSSING_STEPS:
                mask += 2.0**k
        if mask > 0.0:
            return MERGING, it, z, 0, work, mask
        creep = creep + 1 if t <= CREEP_STEP else 0
        if creep >= CREEP_STEPS:
            return CREPT, it, z, 0, work, 0.0
        if not (t == 1.0 and new < 0.1 * norm):
            have_jacobian = False
            n_base = keep_spans(tab, kinds, fa, fb, work, base)
        norm = new
    return BUDGET, max_iter, z, 0, work, 0.0
