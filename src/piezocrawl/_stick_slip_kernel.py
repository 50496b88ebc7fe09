"""The compiled decision of one Coulomb stick-slip increment (numba).

:func:`decide` is :func:`piezocrawl.friction.stick_slip_shift` for a body that has moved
(``at_rest`` False) on arrays: the held group's need and capacity, the tie rule, the
kinetic weighted median and its sticking group, with the same operations in the same
order, so the same bits: Python's running sums as running sums, numpy's ``sum`` as its
pairwise sum (:func:`_numpy_sum`, up to :data:`MAX_POINTS` points), Python's stable
``sorted`` as a stable insertion sort (``tests/test_friction_decide.py`` compares the two
on every increment of the paper gaits and on random ties). A gait asks it at every
substep, where the Python of the rule, for a dozen contact points, costs several times
its arithmetic; :class:`piezocrawl.friction_rules.CoulombStickSlip` calls it where the
solver runs compiled (:func:`piezocrawl._beam.compiled`), else the Python function.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

MAX_POINTS = 128
"""The most contact points :func:`decide` takes: up to this many, numpy's pairwise sum
is one block (:func:`_numpy_sum`); beyond, it halves recursively, which a cached numba
function should not (a gait meets ~10-40 points; the Python function takes more)."""


@njit(cache=True)
def _numpy_sum(a, n):
    """``np.sum(a[:n])`` bit for bit for ``n <= MAX_POINTS``: numpy's pairwise summation
    (a running sum below 8 terms, else 8 running sums, combined pairwise, and the rest
    added in order)."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[i]
        return res
    r = np.empty(8)
    for j in range(8):
        r[j] = a[j]
    i = 8
    while i < n - (n % 8):
        for j in range(8):
            r[j] += a[i + j]
        i += 8
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        res += a[i]
        i += 1
    return res


@njit(cache=True)
def _largest_abs(d):
    scale = 0.0
    for x in d:
        if abs(x) > scale:
            scale = abs(x)
    return scale


@njit(cache=True)
def _still_sticking(d, wk, ws, held, push, mask):
    """``friction._still_sticking``: the group of ``held`` into ``mask``; (need,
    capacity)."""
    scale = 1e-15 + 1e-9 * _largest_abs(d)
    ref = d[held]
    total, count = 0.0, 0
    for i in range(d.shape[0]):
        mask[i] = abs(d[i] - ref) <= scale
        if mask[i]:
            total += d[i]
            count += 1
    u = -total / count
    need, capacity = push, 0.0
    for i in range(d.shape[0]):
        if mask[i]:
            capacity += ws[i]
        else:
            slip = u + d[i]
            need += wk[i] * ((slip > 0) - (slip < 0))
    return need, capacity


@njit(cache=True)
def _kept_part(d, wk, ws, rows, push, representative, tie_tolerance, masks):
    """``friction._kept_part``: (row or -1, tie); the row's group in ``masks[0]`` or in
    the part's row of ``masks``."""
    ws_total = 0.0
    for c in ws:
        ws_total += c
    tol = tie_tolerance * ws_total
    margins = np.empty(rows.shape[0])
    part_rows = np.empty(rows.shape[0], dtype=np.int64)
    n_parts = 0
    need0, capacity0 = 0.0, 0.0
    for r in rows:
        taken = False
        for p in range(n_parts):
            taken = taken or masks[p, r]
        if taken:
            continue
        need, capacity = _still_sticking(d, wk, ws, r, push, masks[n_parts])
        if n_parts == 0:
            need0, capacity0 = need, capacity
        margins[n_parts] = capacity - abs(need)
        part_rows[n_parts] = r
        n_parts += 1
    if not (abs(need0) <= capacity0 * (1 + 1e-12) or abs(need0) <= capacity0 + tol):
        return -1, False
    for p in range(1, n_parts):
        if abs(margins[p] - margins[0]) <= tol:
            return (part_rows[0] if representative else -1), True
    return part_rows[0], abs(margins[0]) <= tol


@njit(cache=True)
def _kinetic_median(d, w, push, tie_tolerance):
    """``friction._kinetic_median``: (shift, decided by the tie rule)."""
    m = d.shape[0]
    total = _numpy_sum(w, m)
    if total <= abs(push):
        return (-math.inf if push > 0 else math.inf), False
    order = np.empty(m, dtype=np.int64)
    a = np.empty(m)
    for i in range(m):  # a stable insertion sort of -d: Python's sorted
        x = -d[i]
        j = i
        while j > 0 and a[j - 1] > x:
            a[j] = a[j - 1]
            order[j] = order[j - 1]
            j -= 1
        a[j] = x
        order[j] = i
    half = 0.5 * (total - push)
    target = half - 1e-12 * total
    cum, k = 0.0, m - 1
    for i in range(m):  # bisect_left on the running sums (they never decrease)
        cum = w[order[i]] if i == 0 else cum + w[order[i]]
        if cum >= target:
            k = i
            break
    if abs(cum - half) <= tie_tolerance * total and k + 1 < m:
        apart = abs(a[k + 1] - a[k]) > 1e-15 + 1e-9 * _largest_abs(a)
        return 0.5 * (a[k] + a[k + 1]), apart
    return a[k], False


@njit(cache=True)
def decide(d, normal, mu_kinetic, mu_static, push, rows, representative, tie_tolerance):
    """``friction.stick_slip_shift(d, normal, mu_kinetic, mu_static, push, held=rows,
    at_rest=False, representative=representative)`` (``rows`` empty: ``held=None``) for
    at most :data:`MAX_POINTS` points: (shift, sticking mask, held or -1, kept, tie,
    chosen)."""
    m = d.shape[0]
    wk = mu_kinetic * normal
    ws = mu_static * normal
    split_tie = False
    if rows.shape[0] > 0:
        masks = np.zeros((rows.shape[0], m), dtype=np.bool_)
        row, tie = _kept_part(d, wk, ws, rows, push, representative, tie_tolerance, masks)
        if row >= 0:
            return -d[row], masks[0].copy(), row, True, tie, representative
        split_tie = tie
    u, median_tie = _kinetic_median(d, wk, push, tie_tolerance)
    tie = split_tie or median_tie
    stick = np.zeros(m, dtype=np.bool_)
    if not math.isfinite(u):
        return u, stick, -1, False, tie, True
    scale = 1e-15 + 1e-9 * _largest_abs(d)
    k = -1
    first, second = -math.inf, -math.inf  # the two largest of the forces below
    n_total = 0.0
    for i in range(m):
        n_total += normal[i]
        stick[i] = abs(u + d[i]) <= scale
        f = normal[i] if stick[i] else -1.0
        if stick[i] and (k < 0 or f > normal[k]):
            k = i
        if f > first:
            first, second = f, first
        elif f > second:
            second = f
    chosen = not (m >= 2 and second >= first - tie_tolerance * n_total)
    return u, stick, k, False, tie, chosen
