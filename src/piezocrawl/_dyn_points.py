"""Where the strip can touch the ground: contact points inside the elements (numba).

Node contacts locate a contact only to within an element (5 mm): a point contact
between two nodes is held at the nearer node and the strip dips below the ground
between them. Here every element also offers its *lowest point*: the minimum of its
cubic Hermite gap ``y(t) - h_ground`` on ``0 < t < 1`` (``t = (s - s_e) / h_e``), in
closed form from the roots of the derivative, a quadratic (the "lowest point"
detection of node-to-segment contact: P. Wriggers, *Computational Contact Mechanics*,
2nd ed., Springer 2006, Secs. 4.1 and 9.1, the closest-point projection of a node
onto a segment, here of the flat ground onto the strip's segments; in the nonsmooth
dynamics of Acary & Brogliato 2008, Sec. 10.1, one more unilateral constraint
``g(q) >= 0`` with its own gradient). Its constraint row is the Hermite shape
functions at that point (``H = N(t)`` on the element's four DOFs, the gap being
linear in ``q`` at fixed ``t``), its horizontal position that of the material point
by the exact contraction (``c(s) = c(s_e) + 1/2 int_{s_e}^s y'^2``). The point is
re-located every step, so it moves with the shape.

A candidate set per step (:func:`gather`): every contact node (slot ``k``), and the
lowest point of every element between contact nodes (slot ``n_nodes + e``) where it
lies at least :data:`DEPTH_MIN` below both of the element's ends and at least
:data:`T_MIN` of the element from them (nearer, it is the node's contact: the rows of
a point and of a node closer than that are near-parallel, and the Delassus matrix
ill-conditioned, for a position change below 0.01 h = 50 um on 5 mm elements). On a
ground profile the ground's slope at the element's middle enters the location (a
segment change inside the element is not resolved); the gap itself is evaluated on
the exact profile.
"""

from __future__ import annotations

import numpy as np
from numba import njit

DEPTH_MIN = 1e-10
"""An element's lowest point is a contact candidate only this far (m) below both of
its nodes: a strip lying flat (nodes and slopes at round-off, 1e-20 m; its vibration
on the ground, 1e-10 m) has no interior points, only its nodes. Where a node is on the
ground, that is this far below the ground: a flat's edge inside an element is caught
there."""

T_MIN = 0.01
"""... and this far (a fraction of the element) from both ends."""

_G3 = np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)])
_W3 = np.array([5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0])


@njit(cache=True)
def shape_row(t, h, out):
    """The Hermite cubics at t = (s - s_e) / h: y(s) = out . (y0, y0', y1, y1')."""
    t2 = t * t
    t3 = t2 * t
    out[0] = 1.0 - 3.0 * t2 + 2.0 * t3
    out[1] = h * (t - 2.0 * t2 + t3)
    out[2] = 3.0 * t2 - 2.0 * t3
    out[3] = h * (t3 - t2)


@njit(cache=True)
def _slope_at(u, t, h):
    """y'(s) from the element's DOFs u at t."""
    return ((-6.0 * t + 6.0 * t * t) / h * u[0] + (1.0 - 4.0 * t + 3.0 * t * t) * u[1]
            + (6.0 * t - 6.0 * t * t) / h * u[2] + (-2.0 * t + 3.0 * t * t) * u[3])


@njit(cache=True)
def lowest_interior(u, h, ground_slope):
    """t of the interior local minimum (0 < t < 1) of y(t) - ground_slope h t on one
    element (u its DOFs y0, y0', y1, y1'), or -1 when it has none.

    y(t) = a0 + a1 t + a2 t^2 + a3 t^3; y'(t) = 0 is a quadratic, and of its roots the
    minimum is the one where 2 a2 + 6 a3 t > 0 (a cubic has at most one)."""
    y0, p0, y1, p1 = u[0], u[1] * h, u[2], u[3] * h
    a1 = p0 - ground_slope * h
    a2 = -3.0 * y0 - 2.0 * p0 + 3.0 * y1 - p1
    a3 = 2.0 * y0 + p0 - 2.0 * y1 + p1
    # 3 a3 t^2 + 2 a2 t + a1 = 0
    A = 3.0 * a3
    Bq = 2.0 * a2
    scale = abs(A) + abs(Bq) + abs(a1)
    if scale == 0.0:
        return -1.0
    if abs(A) <= 1e-12 * scale:
        if Bq <= 0.0:
            return -1.0  # linear derivative falling: a maximum, or no extremum
        t = -a1 / Bq
        return t if 0.0 < t < 1.0 else -1.0
    disc = Bq * Bq - 4.0 * A * a1
    if disc <= 0.0:
        return -1.0  # monotone
    r = np.sqrt(disc)
    # the minimum's root: 2 A t + Bq = +r (second derivative positive)
    qq = -0.5 * (Bq + (r if Bq >= 0.0 else -r))
    t1 = qq / A
    t2 = a1 / qq if qq != 0.0 else t1
    t = t1 if 2.0 * A * t1 + Bq > 0.0 else t2
    return t if 0.0 < t < 1.0 else -1.0


@njit(cache=True)
def partial_forms(u, w, t, h):
    """int_{s_e}^{s} y'^2 and int y' w' from the element's start to t (u, w: the
    element's DOFs of the shape and of another field; Gauss 3 is exact, degree 4)."""
    cc = 0.0
    cw = 0.0
    half = 0.5 * t
    for i in range(3):
        tt = half * (_G3[i] + 1.0)
        a = _slope_at(u, tt, h)
        b = _slope_at(w, tt, h)
        cc += _W3[i] * a * a
        cw += _W3[i] * a * b
    return cc * half * h, cw * half * h


@njit(cache=True)
def ground_at(gx, gh, x):
    """Piecewise-linear ground through (gx, gh), constant beyond its ends (flat: one
    point); and its slope."""
    n = gx.size
    if n == 1 or x <= gx[0]:
        return gh[0], 0.0
    if x >= gx[n - 1]:
        return gh[n - 1], 0.0
    i = np.searchsorted(gx, x) - 1
    sl = (gh[i + 1] - gh[i]) / (gx[i + 1] - gx[i])
    return gh[i] + (x - gx[i]) * sl, sl


@njit(cache=True)
def _element_lowest(q, nodes, e, X, c_n, cbar, gx, gh, u, row):
    """(t, gap, x) of element e's interior lowest point, t = -1 when it has none."""
    h = nodes[e + 1] - nodes[e]
    for i in range(4):
        u[i] = q[2 * e + i]
    xm = X + 0.5 * (nodes[e] + nodes[e + 1]) - 0.5 * (c_n[e] + c_n[e + 1]) + cbar
    t = lowest_interior(u, h, ground_at(gx, gh, xm)[1])
    if t < 0.0:
        return -1.0, 0.0, 0.0
    shape_row(t, h, row)
    y = row[0] * u[0] + row[1] * u[1] + row[2] * u[2] + row[3] * u[3]
    cc, _ = partial_forms(u, u, t, h)
    xs = X + nodes[e] + t * h - (c_n[e] + 0.5 * cc) + cbar
    return t, y - ground_at(gx, gh, xs)[0], xs


@njit(cache=True)
def gather(q, nodes, contact_node, X, c_n, cbar, gx, gh, c_e, c_t, c_slot, c_gap, c_x):
    """The step's contact candidates (see the module docstring) at the state (q, X):
    their element, t, slot, gap and horizontal position in the output arrays (size
    n_nodes + n_el). A lowest point closer than :data:`T_MIN` to a node (and deeper
    than it) takes the node's slot. Returns (count, the lowest gap of the strip)."""
    n_nodes = nodes.size
    n_el = n_nodes - 1
    u = np.empty(4)
    row = np.empty(4)
    low = 1e300
    # the nodes' own candidates first
    for k in range(n_nodes):
        xk = X + nodes[k] - c_n[k] + cbar
        c_e[k] = k if k < n_el else n_el - 1
        c_t[k] = 0.0 if k < n_el else 1.0
        c_slot[k] = k
        c_gap[k] = q[2 * k] - ground_at(gx, gh, xk)[0]
        c_x[k] = xk
        if contact_node[k]:
            low = min(low, c_gap[k])
    m = n_nodes
    for e in range(n_el):
        if not (contact_node[e] or contact_node[e + 1]):
            continue
        t, gap, xs = _element_lowest(q, nodes, e, X, c_n, cbar, gx, gh, u, row)
        if t < 0.0:
            continue
        low = min(low, gap)
        if T_MIN <= t <= 1.0 - T_MIN:
            if gap < min(c_gap[e], c_gap[e + 1]) - DEPTH_MIN:
                c_e[m] = e
                c_t[m] = t
                c_slot[m] = n_nodes + e
                c_gap[m] = gap
                c_x[m] = xs
                m += 1
            continue
        k = e if t < T_MIN else e + 1
        if contact_node[k] and gap < c_gap[k] - DEPTH_MIN:
            c_e[k] = e
            c_t[k] = t
            c_gap[k] = gap
            c_x[k] = xs
    # the contact nodes packed in front of the interior points
    j = 0
    for i in range(m):
        if i < n_nodes and not contact_node[i]:
            continue
        c_e[j] = c_e[i]
        c_t[j] = c_t[i]
        c_slot[j] = c_slot[i]
        c_gap[j] = c_gap[i]
        c_x[j] = c_x[i]
        j += 1
    return j, low


@njit(cache=True)
def delassus(Winv, c_e, c_t, nodes, sel, D):
    """D = H W^-1 H^T over the selected candidates (their rows N(t) on 2e .. 2e+3)."""
    m = sel.size
    rows = np.empty((m, 4))
    r = np.empty(4)
    for i in range(m):
        e = c_e[sel[i]]
        shape_row(c_t[sel[i]], nodes[e + 1] - nodes[e], r)
        rows[i, :] = r
    for i in range(m):
        di = 2 * c_e[sel[i]]
        for j in range(i, m):
            dj = 2 * c_e[sel[j]]
            s = 0.0
            for a in range(4):
                if rows[i, a] == 0.0:
                    continue
                for b in range(4):
                    s += rows[i, a] * Winv[di + a, dj + b] * rows[j, b]
            D[i, j] = s
            D[j, i] = s
    return rows


@njit(cache=True)
def row_dot(rows, i, e, v):
    """H_i . v."""
    return (rows[i, 0] * v[2 * e] + rows[i, 1] * v[2 * e + 1] + rows[i, 2] * v[2 * e + 2]
            + rows[i, 3] * v[2 * e + 3])


@njit(cache=True)
def add_impulses(Winv, rows, c_e, sel, z, v):
    """v += W^-1 H^T z."""
    ndof = v.size
    for i in range(sel.size):
        if z[i] == 0.0:
            continue
        d = 2 * c_e[sel[i]]
        for a in range(4):
            f = rows[i, a] * z[i]
            if f == 0.0:
                continue
            for r in range(ndof):
                v[r] += Winv[r, d + a] * f
