"""The certificate of a solved topology, compiled: the complementarity checks, the
contacts' forces, the ground's point forces and the balance errors, from what
:func:`piezocrawl._warm.solve_checked` reads off the solution.

Private module, numba only (:func:`piezocrawl._warm.solve_certified` calls
:func:`certify`). Its pure-Python twin is ``_topology.check_solved``,
``equilibrium.ground_contacts``, ``equilibrium.point_forces`` and
``equilibrium._load_sums``: the same operations in the same order, so the same bits
(tests/test_lean.py compares them over the regression set). Python's ``max(a, b)``
returns ``a`` unless ``b > a`` and a dict's ``get`` sums forces in their order from
0.0: both are spelled out here.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._kernel import K_CLAMP, K_FLAT, K_POINT, K_TIP, OK, REFERENCE

__all__ = ["CERT_HEADER", "CONTACT_ROW", "certify"]


CERT_HEADER = 7
"""Leading entries of :func:`certify`'s result: status (:data:`OK`, or
:data:`REFERENCE` where the kernel does not mirror the Python check), the number of
violations found, the smallest point force (NaN: none), the force and moment balance
errors, the contacts and the ground point forces that follow."""

CONTACT_ROW = 8
"""Entries per contact in :func:`certify`'s result: kind, start, end, force,
distributed force, the two edge forces, force per width."""


@njit(cache=True)
def _force_at(forces, x):
    # the kernel's point forces at exactly x, summed in their order from 0.0 (the dict
    # of ``equilibrium.ground_contacts``)
    s = 0.0
    for j in range(forces.shape[0]):
        if forces[j, 0] == x:
            s = s + forces[j, 1]
    return s


@njit(cache=True)
def _violations(tab, kinds, fa, fb, y_low, forces, cert, clamped):
    # ``_topology.check_solved``'s checks, counted; -1 where Python would raise
    px, EI, kappa, _, _, _ = tab
    below, close, pull, mtol = cert[0], cert[1], cert[2], cert[3]
    x0, x1 = px[0], px[-1]
    count = 1 if y_low < -below else 0
    prev = -1
    for i in range(kinds.shape[0]):
        if kinds[i] == K_TIP or kinds[i] == K_CLAMP:
            continue
        if prev >= 0 and fa[i] - fb[prev] < close:
            count += 1
        prev = i
    for e in range(kinds.shape[0]):  # a contact a hair short of a clamp
        if kinds[e] != K_CLAMP:
            continue
        for i in range(kinds.shape[0]):
            if kinds[i] == K_TIP or kinds[i] == K_CLAMP:
                continue
            gap = fa[i] - fa[e] if fa[i] >= fa[e] else fa[e] - fb[i]
            if 0.0 < gap < close:
                count += 1
    for end in range(2):  # a contact a hair short of a free end (``_short_of_free_end``)
        if clamped[end]:
            continue
        x_end = x0 if end == 0 else x1
        p = 0 if end == 0 else EI.shape[0] - 1
        m_end = -EI[p] * kappa[p]
        for i in range(kinds.shape[0]):
            if kinds[i] == K_TIP or kinds[i] == K_CLAMP:
                continue
            gap = fa[i] - x_end if end == 0 else x_end - fb[i]
            if 0.0 < gap < close and (kinds[i] != K_FLAT or abs(m_end) <= mtol):
                count += 1
    for j in range(forces.shape[0]):
        if forces[j, 1] < -pull:
            count += 1
    for i in range(kinds.shape[0]):
        if kinds[i] != K_FLAT:
            continue
        first = last = -1
        junction = False
        for k in range(EI.shape[0]):
            if px[k] < fb[i] and px[k + 1] > fa[i]:
                if first < 0:
                    first = k
                elif abs(EI[k] * kappa[k] - EI[k - 1] * kappa[k - 1]) > mtol:
                    junction = True  # (the reference stops at the first)
                last = k
        if first < 0:
            return -1  # no piece under the flat: the reference's moments[0] fails
        count += 1 if junction else 0
        if fa[i] <= x0 and not clamped[0] and abs(-EI[first] * kappa[first]) > mtol:
            count += 1
        if fb[i] >= x1 and not clamped[1] and abs(-EI[last] * kappa[last]) > mtol:
            count += 1
    return count


@njit(cache=True)
def _strip_weight(seg, g, lo, hi):
    # ``equilibrium.strip_weight``: max and min as Python's (the first of equals)
    total = 0.0
    for s in range(seg.shape[0]):
        a = seg[s, 1] if seg[s, 1] > lo else lo
        b = seg[s, 2] if seg[s, 2] < hi else hi
        if b > a:
            total += (g * seg[s, 0]) * (b - a)
    return total


@njit(cache=True)
def _contact_rows(tab, kinds, fa, fb, forces, seg, width, clamped):
    # ``equilibrium.ground_contacts`` and ``flat_contact``, their operations in order
    px, _, _, _, mass, g = tab
    x0, x1 = px[0], px[-1]
    rows = np.zeros((kinds.shape[0], CONTACT_ROW))
    n = 0
    for i in range(kinds.shape[0]):
        kind, a, b = kinds[i], fa[i], fb[i]
        if kind == K_FLAT:
            dist = _strip_weight(seg, g, a, b)
            inside = 0.0
            for k in range(px.shape[0]):
                if a < px[k] < b:
                    inside = inside + g * mass[k]
            dist += inside
            left = _force_at(forces, a) if a > x0 else 0.0
            right = _force_at(forces, b) if b < x1 else 0.0
            if a <= x0 and not clamped[0]:
                dist += g * mass[0]
            if b >= x1 and not clamped[1]:
                dist += g * mass[-1]
            total = dist + left + right
            rows[n, 4], rows[n, 5], rows[n, 6] = dist, left, right
        elif kind == K_POINT or kind == K_TIP:
            b = a
            total = _force_at(forces, a)
        else:
            continue
        rows[n, 0], rows[n, 1], rows[n, 2], rows[n, 3] = kind, a, b, total
        rows[n, 7] = total / width
        n += 1
    return rows[:n]


@njit(cache=True)
def _ground_forces(rows, clamps, payloads, g, lo, hi):
    # ``equilibrium.point_forces``: every concentrated ground force, zeros left out
    out = np.empty((3 * rows.shape[0] + rows.shape[0] * payloads.shape[0], 2))
    lo_free = hi_free = True
    for r in range(clamps.shape[0]):
        lo_free &= clamps[r, 1] != lo
        hi_free &= clamps[r, 1] != hi
    n = 0
    for c in range(rows.shape[0]):
        xs, xe = rows[c, 1], rows[c, 2]
        if rows[c, 0] == K_FLAT:
            out[n, 0], out[n, 1], out[n + 1, 0], out[n + 1, 1] = xs, rows[c, 5], xe, rows[c, 6]
            n += 2
            for k in range(payloads.shape[0]):
                p = payloads[k, 0]
                free = (p == lo and lo_free) or (p == hi and hi_free)
                if xs < p < xe or (free and xs <= p <= xe):
                    out[n, 0], out[n, 1] = p, payloads[k, 1] * g
                    n += 1
        else:
            out[n, 0], out[n, 1] = xs, rows[c, 3]
            n += 1
    keep = 0
    for j in range(n):
        if out[j, 1] != 0.0:
            out[keep, 0], out[keep, 1] = out[j, 0], out[j, 1]
            keep += 1
    return out[:keep]


@njit(cache=True)
def _balance(rows, ground, clamps, seg, g, lo, hi, weights):
    # ``equilibrium._load_sums`` then ``balance_errors``, the same sums in order
    force, moment, magnitude = weights[0], weights[1], weights[2]
    couples = 0.0
    for c in range(rows.shape[0]):
        if rows[c, 0] == K_FLAT:
            for s in range(seg.shape[0]):
                w = g * seg[s, 0]
                a = seg[s, 1] if seg[s, 1] > rows[c, 1] else rows[c, 1]
                b = seg[s, 2] if seg[s, 2] < rows[c, 2] else rows[c, 2]
                if b > a:
                    force += w * (b - a)
                    moment += w * 0.5 * (b * b - a * a)
                    magnitude += abs(w) * (b - a)
    for j in range(ground.shape[0]):
        x, f = ground[j, 0], ground[j, 1]
        force += f
        moment += f * x
        magnitude += abs(f)
    for r in range(clamps.shape[0]):
        force += clamps[r, 2]
        moment += clamps[r, 2] * clamps[r, 1] + clamps[r, 3]
        magnitude += abs(clamps[r, 2])
        couples += abs(clamps[r, 3])
    moment_scale = magnitude * (hi - lo) + couples
    f_err = abs(force) / magnitude if magnitude > 0 else 0.0
    m_err = abs(moment) / moment_scale if moment_scale > 0 else 0.0
    return f_err, m_err


@njit(cache=True)
def certify(tab, kinds, fa, fb, y_low, forces, clamps, lo, hi, cert):
    """The certificate of a solution from what :func:`solve_checked` reads off it: the
    complementarity checks of ``_topology.check_solved`` (counted), the contacts with
    their forces (``equilibrium.ground_contacts``), the ground point forces
    (``equilibrium.point_forces``) and the balance errors (``equilibrium._load_sums``),
    the same operations in the same order, so the same bits.

    ``cert`` (:func:`piezocrawl._problem.certificate_data`): the tolerances below,
    close, pull and moment, the width, the weights' sums (force, moment, magnitude),
    the segments (q, start, end) and the payloads (position, mass). Returns one float array: the
    :data:`CERT_HEADER` entries, the contacts (:data:`CONTACT_ROW` each), the ground
    point forces (x, F)."""
    px, g = tab[0], tab[5]
    n_seg = int(cert[8])
    seg = cert[9 : 9 + 3 * n_seg].reshape(n_seg, 3)
    n_pay = int(cert[9 + 3 * n_seg])
    payloads = cert[10 + 3 * n_seg : 10 + 3 * n_seg + 2 * n_pay].reshape(n_pay, 2)
    clamped = np.zeros(2, dtype=np.bool_)
    for i in range(kinds.shape[0]):
        if kinds[i] == K_CLAMP and fa[i] == px[0]:
            clamped[0] = True
        if kinds[i] == K_CLAMP and fa[i] == px[-1]:
            clamped[1] = True
    count = _violations(tab, kinds, fa, fb, y_low, forces, cert, clamped)
    if count != 0:  # not certified (or the reference's to say): nothing more to build
        out = np.zeros(CERT_HEADER)
        out[0] = REFERENCE if count < 0 else OK
        out[1] = count
        return out
    rows = _contact_rows(tab, kinds, fa, fb, forces, seg, cert[4], clamped)
    ground = _ground_forces(rows, clamps, payloads, g, lo, hi)
    f_err, m_err = _balance(rows, ground, clamps, seg, g, lo, hi, cert[5:8])
    out = np.empty(CERT_HEADER + rows.size + ground.size)
    out[0], out[1], out[2], out[3], out[4] = OK, 0.0, np.nan, f_err, m_err
    for j in range(forces.shape[0]):  # the first of equals, as the reference
        if j == 0 or forces[j, 1] < out[2]:
            out[2] = forces[j, 1]
    out[5], out[6] = rows.shape[0], ground.shape[0]
    out[CERT_HEADER : CERT_HEADER + rows.size] = rows.ravel()
    out[CERT_HEADER + rows.size :] = ground.ravel()
    return out
