"""One Coulomb friction increment of a gait in one compiled call (numba).

:func:`increment` is :meth:`piezocrawl.friction_rules.CoulombStickSlip.increment` for a
body that has moved (``at_rest`` False), one friction coefficient per kind (kinetic,
static) and the rigid ground: the contact samples of the new shape
(:func:`piezocrawl._friction_kernel.samples`), their shape slips between the two shapes'
projection tables (:func:`piezocrawl._projection_kernel.slips`; both tables built in the
call from the shapes' pieces, :func:`piezocrawl._projection_kernel.table`, which costs
~1 us against ~20 us of Python to build one and keep it on its shape), the points
standing for the contacts that stuck before (``friction_rules.held_point``), the
stick-slip decision
(:func:`piezocrawl._stick_slip_kernel.decide`) and what the gait keeps of it: the
sticking group's positions (``friction_rules._sticking_positions``), whether the held
contact lets go and the shift had it kept holding. It calls the kernels the separate
calls run, in the same order, so it gives their bits; ``tests/test_increment_kernel.py``
compares it with the reference path (``friction_rules.set_fused_increment(False)``) on
the increments of the regression gaits and on random pairs of shapes.

Why one call: a gait's increment is a dozen points, where each of the five Python
stages and their numpy calls cost several times the arithmetic (about 0.25 ms of
Python against ~10 us compiled); it reads the contact rows where a lean result keeps
them and hands back one array. Numba's on-disk cache does not see changes in the
kernels this one calls from the other modules: delete ``__pycache__/*.nbi, *.nbc``
after editing them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._friction_kernel import FLAT_CODE, sample_count, samples
from ._projection_kernel import slips, table
from ._stick_slip_kernel import MAX_POINTS, decide

TOO_MANY = -2
"""``status`` of an increment with more than :data:`MAX_POINTS` contact points: nothing
is decided (the caller takes the reference path)."""
HEAD = 10
"""Leading entries of :func:`increment`'s array (status, points, shift, held row, tie,
lets go, kept shift, chosen, sticking positions, contacts)."""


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
def _contact_rows(packed, rows_at, n_contacts, width, ground_at, n_ground):
    """The samples' columns of the contact rows in ``packed`` (kind code, x_start, x_end,
    force, left and right edge forces: columns 0-3, 5, 6 of each ``width``-long row from
    ``rows_at``) and the point forces (x, F) from ``ground_at``, as (n, 6) and (k, 2)."""
    contacts = np.empty((n_contacts, 6))
    for c in range(n_contacts):
        base = rows_at + width * c
        for j in range(4):
            contacts[c, j] = packed[base + j]
        contacts[c, 4], contacts[c, 5] = packed[base + 5], packed[base + 6]
    forces = np.empty((n_ground, 2))
    for k in range(n_ground):
        forces[k, 0], forces[k, 1] = packed[ground_at + 2 * k], packed[ground_at + 2 * k + 1]
    return contacts, forces


@njit(cache=True)
def increment(new_breaks, new_quartics, old_breaks, old_quartics, packed, rows_at, n_contacts,
              width, ground_at, n_ground, spans, g, eps, per_flat, nodes, weights, mu_kinetic,
              mu_static, push, held_at, grouped, named, same_distance, tie_tolerance):
    """One friction increment from the old shape to the new shape's contacts.

    ``new_breaks``, ``new_quartics`` and ``old_*``: the two shapes' breakpoints and
    quartics ((5, n), highest power first: ``Equilibrium.pieces``), whose projection
    tables are built here (:func:`~piezocrawl._projection_kernel.table`, as
    ``Equilibrium.projection_table`` builds them); ``packed``: the new shape's contact
    rows (``width`` entries each from ``rows_at``: kind code, x_start, x_end, force,
    distributed force, left and right edge forces, force per width;
    :func:`piezocrawl.friction.packed_contacts`) and point forces (x, F) from
    ``ground_at``; ``spans``, ``g``, ``eps``, ``per_flat``: as
    :func:`~piezocrawl._friction_kernel.samples` takes them, the strip's ends the new
    shape's outer breakpoints; ``nodes``, ``weights``: the Gauss rule on [0, 1].
    ``held_at``: the remembered positions of the contacts that stuck (empty: none;
    ``grouped``: a group, ``named`` False if its representative was named by order).

    Returns one array (each array handed back to Python costs numba a dtype unpickled):
    :data:`HEAD` entries (status, m points, shift, held row or -1, tie, lets go, kept
    shift, chosen, p sticking positions, k contacts), then the p sticking positions,
    then the points' s, n, shape slips, owner and inner (m each), then what the contact
    tracks take (:func:`_track_slips`: 2 k + 2). Status 0, or :data:`TOO_MANY` (then
    nothing after the head).
    """
    new_slope, new_deficit = table(new_breaks, new_quartics, nodes, weights)
    old_slope, old_deficit = table(old_breaks, old_quartics, nodes, weights)
    contacts, forces = _contact_rows(packed, rows_at, n_contacts, width, ground_at, n_ground)
    m = sample_count(contacts, per_flat)
    if m > MAX_POINTS:
        out = np.zeros(HEAD)
        out[0], out[1] = TOO_MANY, m
        return out
    s, n = np.empty(m), np.empty(m)
    owner, inner = np.empty(m, dtype=np.int64), np.empty(m, dtype=np.bool_)
    samples(contacts, forces, spans, g, new_breaks[0], new_breaks[-1], eps, per_flat, s, n,
            owner, inner)
    d = slips(s, new_breaks, new_slope, new_deficit, old_breaks, old_slope, old_deficit,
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
    p, n_contacts = positions.shape[0], contacts.shape[0]
    out = np.empty(HEAD + p + 5 * m + 2 * n_contacts + 2)
    out[0], out[1], out[2], out[3] = 0.0, m, shift, row
    out[4], out[5], out[6], out[7], out[8] = tie, lets_go, kept_shift, chosen, p
    out[9] = n_contacts
    out[HEAD : HEAD + p] = positions
    at = HEAD + p
    for j in range(m):
        out[at + j], out[at + m + j], out[at + 2 * m + j] = s[j], n[j], d[j]
        out[at + 3 * m + j], out[at + 4 * m + j] = owner[j], inner[j]
    _track_slips(contacts, s, d, owner, shift, out[at + 5 * m :])
    return out


@njit(cache=True)
def _track_slips(contacts, s, d, owner, shift, out):
    """What the step table's contact tracks take of an increment (``_ramp._record_slips``,
    ``_motion.update_tracks``), into ``out``: each contact's middle ``0.5 (x_start +
    x_end)``, then each one's largest slip ``shift + d`` (the first of equal sizes), then
    the slips of the first outermost points on the left and on the right (NaN: none)."""
    n_contacts, m = contacts.shape[0], s.shape[0]
    for c in range(n_contacts):
        out[c] = 0.5 * (contacts[c, 1] + contacts[c, 2])
    seen = np.zeros(n_contacts, dtype=np.bool_)
    for j in range(m):
        v, c = shift + d[j], owner[j]
        if not seen[c] or abs(v) > abs(out[n_contacts + c]):
            out[n_contacts + c] = v
            seen[c] = True
    left = right = 0
    for j in range(1, m):
        if s[j] < s[left]:
            left = j
        if s[j] > s[right]:
            right = j
    foot = 2 * n_contacts
    out[foot] = shift + d[left] if m > 0 else np.nan
    out[foot + 1] = shift + d[right] if m > 0 else np.nan


__all__ = ["FLAT_CODE", "HEAD", "TOO_MANY", "increment"]
