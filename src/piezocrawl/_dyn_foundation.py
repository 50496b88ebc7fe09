"""The strip's dynamics on a Winkler foundation: the ground as springs and dashpots.

:class:`piezocrawl.ground.Foundation` (modulus ``k0``, N/m^3) as a compliant ground
for :func:`piezocrawl.dynamics.simulate_dynamics`: where the strip is below ``y = 0``
the ground pushes with ``k0 b (-y) - c' y'`` per length (``b`` the robot's width),
never pulls. The pressure is collocated on the slots of the rigid contact (the nodes,
then every element's middle) with Simpson's weights (``h/6, 4h/6, h/6`` per element:
exact on cubics), so each slot ``i`` is a point spring ``k_i = k0 b w_i`` with a
dashpot ``c_i = 2 zeta sqrt(k_i m_i)``, ``m_i = w_i m'`` its share of the strip's mass
(plus a point mass on a node): ``zeta`` is the damping ratio of the strip's own
bounce on the ground, from the run's restitution ``e``
(``zeta = -ln e / sqrt(pi^2 + ln^2 e)``, the linear spring-dashpot's, and 1, critical,
for ``e = 0``). A contact model of this kind is Kelvin-Voigt's (K. L. Johnson,
*Contact Mechanics*, CUP 1985, Sec. 11.4; the spring-dashpot ground of discrete
element and rod codes: PyElastica's rod-plane contact is one).

*The step.* The contact force is evaluated like the scheme's other forces, at the
theta point: ``y_th = y_n + theta h u_th``, ``u_th = theta u+ + (1 - theta) u_n``. With
the impulse ``lam_i = h f_i``, the tensionless law ``0 <= lam _|_ lam / h + k y_th +
c u_th >= 0``, divided by ``theta (k theta h + c)``, is the LCP

    0 <= lam _|_ (D + diag(1 / (h theta (k theta h + c)))) lam + b >= 0,
    b = k y_n / (theta (k theta h + c)) + u_free + (1 - theta) / theta u_n,

with ``D = H W^-1 H^T`` the rigid contact's Delassus matrix. Its matrix is positive
definite, so its solution is unique and Lipschitz in the data (no flicker between
equally good contact sets, as the rigid LCP has on a flat: cond ~1e8 there), and as
``k -> inf`` it becomes the end-of-step gap condition. At theta = 1/2 the spring's
work over a step with an unchanged contact set is exactly its energy change, so the
energy balance (the ground's elastic energy counted with the strip's) closes to the
dashpots' dissipation, booked as ``impact_loss``.

The candidates are the slots whose ``b`` is negative or that were loaded the step
before; a slot the solution pushes below zero without a force joins and the LCP is
solved again, until none is left (the set only grows: at most one round per slot).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._dyn_contact import BLOCK_PATIENCE, LCP_MAX_PIVOTS, LCP_OK, LCP_TOLERANCE, pivot
from ._dyn_points import shape_row

STATUS_OK, STATUS_LCP = 0, 1


def contact_damping_ratio(restitution: float) -> float:
    """The damping ratio of the spring-dashpot bounce whose restitution is ``e``.

    A linear oscillator released at the ground with speed ``u`` leaves it (after half
    a damped period) with ``e u``, ``e = exp(-zeta pi / sqrt(1 - zeta^2))``; inverted,
    ``zeta = -ln e / sqrt(pi^2 + ln^2 e)``; ``e = 0``: critical damping, 1.

    >>> round(contact_damping_ratio(0.5), 4)
    0.2155
    >>> contact_damping_ratio(0.0), contact_damping_ratio(1.0)
    (1.0, 0.0)
    """
    if restitution <= 0.0:
        return 1.0
    if restitution >= 1.0:
        return 0.0  # not -ln(1) = -0.0
    le = math.log(restitution)
    return -le / math.sqrt(math.pi**2 + le * le)


def foundation_points(model, mass_per_length, modulus: float, width: float,
                      restitution: float, contact_node: np.ndarray):
    """Per slot (the nodes, then every element's middle): (element, t, spring N/m,
    dashpot N s/m). ``mass_per_length`` per piece of the robot's table. A node that
    cannot touch (a clamp) gets no spring."""
    nodes = model.nodes
    n_nodes = nodes.size
    n_el = n_nodes - 1
    h = np.diff(nodes)
    m_line = np.asarray(mass_per_length, dtype=float)[model.piece_of]
    w = np.zeros(n_nodes + n_el)
    mass = np.zeros(n_nodes + n_el)
    w[:n_el] += h / 6
    w[1:n_nodes] += h / 6
    w[n_nodes:] = 4 * h / 6
    mass[:n_el] += m_line * h / 6
    mass[1:n_nodes] += m_line * h / 6
    mass[n_nodes:] = m_line * 4 * h / 6
    mass[:n_nodes] += model.node_mass
    e = np.concatenate([np.minimum(np.arange(n_nodes), n_el - 1), np.arange(n_el)])
    t = np.concatenate([np.zeros(n_nodes), np.full(n_el, 0.5)])
    t[n_nodes - 1] = 1.0
    k = modulus * width * w
    k[:n_nodes][~np.asarray(contact_node, dtype=bool)] = 0.0
    c = 2.0 * contact_damping_ratio(restitution) * np.sqrt(k * mass)
    return e.astype(np.int64), t, k, c


@njit(cache=True)
def foundation_candidates(q, nodes, fe, ft, fk, X, c_n, cbar, c_e, c_t, c_slot, c_gap, c_x):
    """The fixed slots as the step's candidates (the arrays :func:`piezocrawl._dyn_points.
    gather` fills for the rigid ground): (count, the lowest height of the strip)."""
    row = np.empty(4)
    low = 1e300
    m = 0
    for i in range(fe.size):
        if fk[i] <= 0.0:
            continue
        e = fe[i]
        he = nodes[e + 1] - nodes[e]
        shape_row(ft[i], he, row)
        y = (row[0] * q[2 * e] + row[1] * q[2 * e + 1] + row[2] * q[2 * e + 2]
             + row[3] * q[2 * e + 3])
        c_e[m] = e
        c_t[m] = ft[i]
        c_slot[m] = i
        c_gap[m] = y
        c_x[m] = X + nodes[e] + ft[i] * he - c_n[e] + cbar
        low = min(low, y)
        m += 1
    return m, low


@njit(cache=True)
def foundation_precompute(Winv, fe, ft, fk, fc, nodes, h, theta):
    """What every step of a run shares (the slots are fixed): per slot its row ``H_i``
    (the Hermite shape functions at its point), ``W^-1 H_i^T`` (as row i of an
    (n_slots, ndof) array), the Delassus matrix ``D = H W^-1 H^T`` of all the slots
    and the LCP's diagonal ``1 / (h theta (k theta h + c))`` (zero for a slot without a
    spring); and the factor cache of :func:`_lcp_spd` (the last basic set's Cholesky
    factor). Costs 8 n_slots ndof + 4 n_slots^2 flops, once."""
    n = fe.size
    ndof = Winv.shape[0]
    rows = np.zeros((n, 4))
    r = np.empty(4)
    for i in range(n):
        e = fe[i]
        shape_row(ft[i], nodes[e + 1] - nodes[e], r)
        rows[i, :] = r
    WHt = np.zeros((n, ndof))
    for i in range(n):
        d = 2 * fe[i]
        for a in range(4):
            f = rows[i, a]
            if f == 0.0:
                continue
            for k in range(ndof):
                WHt[i, k] += Winv[k, d + a] * f
    D = np.empty((n, n))
    for i in range(n):
        for j in range(i, n):
            dj = 2 * fe[j]
            s = 0.0
            for b in range(4):
                s += WHt[i, dj + b] * rows[j, b]
            D[i, j] = s
            D[j, i] = s
    reg = np.zeros(n)
    for i in range(n):
        if fk[i] > 0.0:
            reg[i] = 1.0 / (h * theta * (fk[i] * theta * h + fc[i]))
    key = np.zeros(n + 1, dtype=np.int64)  # key[0]: the factor's size, then its slots
    factor = np.zeros((n, n))
    return rows, WHt, D, reg, key, factor


@njit(cache=True)
def _factor(pre, slots):
    """The Cholesky factor of ``D + diag(reg)`` over ``slots`` (sorted): the cached one
    when the slots are those of the last factor, else computed and cached."""
    _, _, D, reg, key, factor = pre
    m = slots.size
    same = key[0] == m
    if same:
        for i in range(m):
            if key[1 + i] != slots[i]:
                same = False
                break
    if not same:
        # by rows (the inner sums run along contiguous rows), not LAPACK: its threaded
        # potrf cost 10x more on the shared 2-core machine
        for i in range(m):
            si = slots[i]
            for j in range(i + 1):
                s = D[si, slots[j]]
                for k in range(j):
                    s -= factor[i, k] * factor[j, k]
                if j < i:
                    factor[i, j] = s / factor[j, j]
                else:
                    factor[i, i] = math.sqrt(s + reg[si])
        key[0] = m
        key[1:m + 1] = slots
    return factor


@njit(cache=True)
def _solve_spd(pre, slots, b, basic, z):
    """z on the basic set solves (D + diag(reg))_SS z_S = -b_S by two triangular solves
    (:func:`_factor`); zero elsewhere."""
    idx = np.flatnonzero(basic)
    m = idx.size
    z[:] = 0.0
    if m == 0:
        return
    L = _factor(pre, slots[idx])
    y = np.empty(m)
    for i in range(m):
        s = -b[idx[i]]
        for j in range(i):
            s -= L[i, j] * y[j]
        y[i] = s / L[i, i]
    for i in range(m - 1, -1, -1):  # L^T x = y, column by column of L^T (rows of L)
        y[i] /= L[i, i]
        for j in range(i):
            y[j] -= L[i, j] * y[i]
    for i in range(m):
        z[idx[i]] = y[i]


@njit(cache=True)
def _lcp_spd(pre, slots, b, basic, max_pivots):
    """:func:`piezocrawl._dyn_contact.lcp_murty` on the matrix ``D + diag(reg)`` over
    ``slots`` (positive definite), its basic solves by :func:`_solve_spd`: the same
    pivoting rule and tolerances, so the same (unique) solution to round-off. A step
    whose start set is the last step's final one costs two triangular solves."""
    _, _, D, reg, _, _ = pre
    n = b.size
    z = np.zeros(n)
    w = np.empty(n)
    scale = 0.0
    dmax = 0.0
    for i in range(n):
        scale = max(scale, abs(b[i]))
        dmax = max(dmax, D[slots[i], slots[i]] + reg[slots[i]])
    tol_w = LCP_TOLERANCE * scale
    tol_z = tol_w / max(dmax, 1e-300)
    best = n + 1
    patience = BLOCK_PATIENCE
    for pivots in range(max_pivots):
        _solve_spd(pre, slots, b, basic, z)
        for i in range(n):
            s = b[i] + reg[slots[i]] * z[i]
            for j in range(n):
                if z[j] != 0.0:
                    s += D[slots[i], slots[j]] * z[j]
            w[i] = s
        solved, best, patience = pivot(basic, z, w, tol_z, tol_w, best, patience)
        if solved:
            return z, LCP_OK, pivots
    return z, LCP_MAX_PIVOTS, max_pivots


@njit(cache=True)
def foundation_impulses(pre, h, theta, fk, fc, v, v_free, cand, m, loaded, max_pivots):
    """Step 2 on the foundation: the LCP of the module docstring, ``v+``; ``pre`` is
    :func:`foundation_precompute`'s.

    Returns (v+, the selected candidates, their rows, their impulses, status, pivots),
    as :func:`piezocrawl._dyn_step._normal_impulses` does."""
    c_e, c_t, c_slot, c_gap, nodes = cand
    rows_all, WHt = pre[0], pre[1]
    ndof = v.size
    b_all = np.empty(m)
    want = np.zeros(m, dtype=np.bool_)
    for i in range(m):
        e = c_e[i]
        sl = c_slot[i]
        un = 0.0
        uf = 0.0
        for a in range(4):
            un += rows_all[sl, a] * v[2 * e + a]
            uf += rows_all[sl, a] * v_free[2 * e + a]
        s = fk[sl] * theta * h + fc[sl]
        b_all[i] = fk[sl] * c_gap[i] / (theta * s) + uf + (1.0 - theta) / theta * un
        want[i] = b_all[i] < 0.0 or loaded[sl]
    status = STATUS_OK
    piv = 0
    v_new = v_free.copy()
    sel = np.flatnonzero(want)
    z = np.zeros(sel.size)
    for _ in range(m + 1):  # each round adds a slot or ends: the last one solves the LCP
        n_act = sel.size
        v_new = v_free.copy()
        z = np.zeros(n_act)
        if n_act > 0:
            slots = c_slot[sel]
            bb = b_all[sel]
            # the start: the last step's loaded set (its factor is cached), or where the
            # gap closes on the first step
            basic = loaded[slots]
            if not basic.any():
                basic = bb < 0.0
            z, lstat, p = _lcp_spd(pre, slots, bb, basic, max_pivots)
            piv += p
            if lstat != LCP_OK:
                status = STATUS_LCP
            for i in range(n_act):
                if z[i] != 0.0:
                    sl = slots[i]
                    for k in range(ndof):
                        v_new[k] += WHt[sl, k] * z[i]
        # a slot left out that the impulses push below the ground joins
        grow = want.copy()
        added = False
        for i in range(m):
            if want[i]:
                continue
            e = c_e[i]
            sl = c_slot[i]
            dv = 0.0
            for a in range(4):
                dv += rows_all[sl, a] * (v_new[2 * e + a] - v_free[2 * e + a])
            if b_all[i] + dv < 0.0:
                grow[i] = True
                added = True
        if not added:
            break
        want = grow
        sel = np.flatnonzero(want)
    rows = np.empty((sel.size, 4))
    for i in range(sel.size):
        rows[i, :] = rows_all[c_slot[sel[i]], :]
    return v_new, sel, rows, z, status, piv


@njit(cache=True)
def ground_energy(fk, c_slot, c_gap, m):
    """The foundation's elastic energy, sum of k_i min(y_i, 0)^2 / 2 over the slots."""
    s = 0.0
    for i in range(m):
        y = c_gap[i]
        if y < 0.0:
            s += 0.5 * fk[c_slot[i]] * y * y
    return s
