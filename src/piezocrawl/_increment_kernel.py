"""One Coulomb friction increment of a gait in one compiled call (numba).

:func:`increment` is :meth:`piezocrawl.friction_rules.CoulombStickSlip.increment` for a
body that has moved (``at_rest`` False), one friction coefficient per kind (kinetic,
static) and the rigid ground: the contact samples of the new shape
(:func:`piezocrawl._friction_kernel.samples`), their shape slips between the two shapes'
projection tables (:func:`piezocrawl._projection_kernel.slips`, the new table built
kept per shape by the caller), the points standing for the contacts that stuck before
(``friction_rules.held_point``), the stick-slip decision
(:func:`piezocrawl._stick_slip_kernel.decide`) and what the gait keeps of it: the
sticking group's positions (``friction_rules._sticking_positions``), whether the held
contact lets go and the shift had it kept holding. It calls the kernels the separate
calls run, in the same order, so it gives their bits; ``tests/test_increment_kernel.py``
compares it with the reference path (``friction_rules.set_fused_increment(False)``) on
the increments of the regression gaits and on random pairs of shapes.

Why one call: a gait's increment is a dozen points, where each of the five Python
stages and their numpy calls cost several times the arithmetic (about 0.25 ms of
Python against ~10 us compiled). Numba's on-disk cache does not see changes in the
kernels this one calls from the other modules: delete ``__pycache__/*.nbi, *.nbc``
after editing them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._friction_kernel import FLAT_CODE, sample_count, samples
from ._projection_kernel import slips
from ._stick_slip_kernel import MAX_POINTS, decide

TOO_MANY = -2
"""``status`` of an increment with more than :data:`MAX_POINTS` contact points: nothing
is decided (the caller takes the reference path)."""


@njit(cache=True)
def _held_point(s, owner, inner, x, same_distance):
    """``friction_rules.held_point`` of one remembered position ``x``: the inner point of
    the nearest point's contact nearest ``x`` (the first of equal distances), or -1 if
    no point lies within ``same_distance``."""
    m = s.shape[0]
    if m == 0:
        return -1
    i = 0
    for j in range(1, m):
        if abs(s[j] - x) < abs(s[i] - x):
            i = j
    if abs(s[i] - x) > same_distance:
        return -1
    best = -1
    for j in range(m):
        if inner[j] and owner[j] == owner[i]:
            if best < 0 or abs(s[j] - x) < abs(s[best] - x):
                best = j
    return best if best >= 0 else 0


@njit(cache=True)
def _sticking_positions(s, owner, inner, sticking, held, n_contacts):
    """``friction_rules._sticking_positions``' positions: the first inner sticking point
    of the representative's contact (``held``'s own if it has none), then that of each
    other contact with one, in their order along the strip."""
    first = np.full(n_contacts, -1, dtype=np.int64)
    for j in range(s.shape[0]):
        if inner[j] and sticking[j] and first[owner[j]] < 0:
            first[owner[j]] = j
    rep = owner[held]
    count = 1
    for c in range(n_contacts):
        if c != rep and first[c] >= 0:
            count += 1
    out = np.empty(count)
    out[0] = s[first[rep]] if first[rep] >= 0 else s[held]
    k = 1
    for c in range(n_contacts):  # a contact's samples follow its predecessor's
        if c != rep and first[c] >= 0:
            out[k] = s[first[c]]
            k += 1
    return out


@njit(cache=True)
def increment(contacts, forces, spans, g, lo, hi, eps, per_flat,
              new_breaks, new_slope, new_deficit, old_breaks, old_slope, old_deficit, nodes,
              weights, mu_kinetic, mu_static, push, held_at, grouped, named, same_distance,
              tie_tolerance):
    """One friction increment from the old shape's table to the new shape's contacts.

    ``contacts``: a lean result's contact rows (kind code, x_start, x_end, force,
    distributed force, left and right edge forces, force per width;
    :func:`piezocrawl.friction.contact_arrays`); ``forces``, ``spans``, ``g``, ``lo``,
    ``hi``, ``eps``, ``per_flat``: as
    :func:`~piezocrawl._friction_kernel.samples` takes them; the two shapes' projection
    tables (breaks, slope, deficit) and the Gauss rule as
    :func:`~piezocrawl._projection_kernel.slips` takes them. ``held_at``: the
    remembered positions of the contacts that stuck (empty: none;
    ``grouped``: a group, ``named`` False if its representative was named by order).

    Returns (status, points (3, m): s, n and the shape slips, owner, inner, shift, held
    row, tie, lets go, kept shift, sticking positions, chosen); status 0, or
    :data:`TOO_MANY` (then only s, n, owner and inner are filled). The samples' values
    share one array: each array handed back to Python costs numba a dtype unpickled.
    """
    rows6 = np.empty((contacts.shape[0], 6))  # the samples' columns of the lean rows
    for c in range(contacts.shape[0]):
        for j in range(4):
            rows6[c, j] = contacts[c, j]
        rows6[c, 4], rows6[c, 5] = contacts[c, 5], contacts[c, 6]
    contacts = rows6
    m = sample_count(contacts, per_flat)
    points = np.empty((3, m))
    s, n = points[0], points[1]
    owner, inner = np.empty(m, dtype=np.int64), np.empty(m, dtype=np.bool_)
    samples(contacts, forces, spans, g, lo, hi, eps, per_flat, s, n, owner, inner)
    if m > MAX_POINTS:
        return (TOO_MANY, points, owner, inner, 0.0, -1, False, False, 0.0, np.empty(0), True)
    d = points[2]
    d[:] = slips(s, new_breaks, new_slope, new_deficit, old_breaks, old_slope, old_deficit,
                 nodes, weights)
    # the points standing for the contacts that stuck before (friction_rules' increment)
    rows = np.empty(held_at.shape[0], dtype=np.int64)
    n_rows = 0
    for x in held_at:
        r = _held_point(s, owner, inner, x, same_distance)
        if r < 0:
            continue
        dup = False
        for q in range(n_rows):
            dup = dup or rows[q] == r
        if not dup:
            rows[n_rows] = r
            n_rows += 1
    held = rows[0] if n_rows > 0 else -1
    representative = named if grouped else True
    mu_k = np.full(m, mu_kinetic)
    mu_s = np.full(m, mu_static)
    shift, sticking, row, kept, tie, chosen = decide(d, n, mu_k, mu_s, push, rows[:n_rows],
                                                     representative, tie_tolerance)
    positions = np.empty(0)
    if row >= 0:
        positions = _sticking_positions(s, owner, inner, sticking, row, contacts.shape[0])
    moved_on = held < 0 or row < 0 or owner[row] != owner[held]
    lets_go = held_at.shape[0] > 0 and not kept and moved_on
    kept_shift = -d[held] if held >= 0 else shift
    return (0, points, owner, inner, shift, row, tie, lets_go, kept_shift, positions, chosen)


__all__ = ["FLAT_CODE", "TOO_MANY", "increment"]
