"""One time step's contact solve (numba): the normal LCP and the 1-D Coulomb minimiser.

Normal problem. On the active contacts the post-step normal velocities are
``u = D P + b`` (``D = H W^-1 H^T``, the Delassus matrix, a principal submatrix of the
inverse iteration matrix, symmetric positive definite; ``b`` the free velocities plus
``e`` times the pre-step ones, Newton's impact law); Signorini at velocity level asks
``u >= 0, P >= 0, u . P = 0``, a linear complementarity problem with a P-matrix. It is
solved exactly (to round-off) by block principal pivoting (J. J. Judice & F. M. Pires,
"A block principal pivoting algorithm for large-scale strictly monotone linear
complementarity problems", Computers & Operations Research 21, 1994): all infeasible
indices exchanged at once while their number falls, else one exchange by Murty's
single-index rule, which is finite for every P-matrix from any start (K. G. Murty,
Opsearch 11, 1974; Cottle, Pang & Stone, "The Linear Complementarity Problem", 1992,
Sec. 4.2). The time loop starts it from the previous step's loaded set plus every
newly active contact, so a resting strip needs one factorisation per step.

Tangential problem. With the friction's O(slope) feedback on the shape lagged by one
step, the horizontal velocity ``V`` of the centre of mass is the minimiser of the
convex piecewise quadratic ``M (V - V_free)^2 / 2 + sum_k a_k |V - b_k|`` (``a_k = mu_k
P_k``, ``b_k`` = minus the shape's slip velocity at contact ``k``): the maximum
dissipation principle of Coulomb friction for one rigid degree of freedom (Moreau
1988), the dynamic counterpart of the quasi-static weighted median of
:func:`piezocrawl.friction.coulomb_shift`. It is solved exactly by sorting the
breakpoints and scanning the subgradient; contacts at the minimiser's breakpoint
stick and share what the others leave in proportion to their ``a_k`` (each within its
cone, since the subgradient condition bounds their sum).
"""

from __future__ import annotations

import numpy as np
from numba import njit

LCP_OK = 0
LCP_MAX_PIVOTS = 1
"""Murty's pivoting did not finish within its budget (round-off cycling)."""
BLOCK_PATIENCE = 3
"""Block exchanges allowed without fewer infeasibilities before a single one."""
LCP_TOLERANCE = 1e-9
"""Relative tolerance of the LCP's sign decisions (of the largest |b|)."""


@njit(cache=True)
def _solve_basic(D, b, basic, z):
    """z on the basic set solves D_SS z_S = -b_S; zero elsewhere."""
    n = b.size
    idx = np.flatnonzero(basic)
    m = idx.size
    z[:] = 0.0
    if m == 0:
        return
    sub = np.empty((m, m))
    rhs = np.empty(m)
    for i in range(m):
        rhs[i] = -b[idx[i]]
        for j in range(m):
            sub[i, j] = D[idx[i], idx[j]]
    sol = np.linalg.solve(sub, rhs)
    for i in range(m):
        z[idx[i]] = sol[i]
    _ = n


@njit(cache=True)
def lcp_murty(D, b, basic, max_pivots):
    """Solve w = D z + b, z >= 0, w >= 0, z . w = 0 (D a P-matrix) from the start set
    ``basic`` (boolean, modified in place: the final loaded set).

    Returns (z, status, pivots)."""
    n = b.size
    z = np.zeros(n)
    scale = 0.0
    for i in range(n):
        scale = max(scale, abs(b[i]))
    dmax = 0.0
    for i in range(n):
        dmax = max(dmax, D[i, i])
    # the Delassus matrix of a long flat contact is ill-conditioned (adjacent nodes'
    # flexibilities nearly equal: cond ~1e8 at 60 nodes and h = 1 ms), so a basic
    # solution's w carries errors ~1e-8 of the velocity scale: decisions below
    # these tolerances are round-off and would make the pivoting cycle
    tol_w = LCP_TOLERANCE * scale
    tol_z = tol_w / max(dmax, 1e-300)
    best = n + 1
    patience = BLOCK_PATIENCE
    for pivots in range(max_pivots):
        _solve_basic(D, b, basic, z)
        w = D @ z + b
        solved, best, patience = pivot(basic, z, w, tol_z, tol_w, best, patience)
        if solved:
            return z, LCP_OK, pivots
    return z, LCP_MAX_PIVOTS, max_pivots


@njit(cache=True)
def pivot(basic, z, w, tol_z, tol_w, best, patience):
    """One round of the pivoting rule on a basic solution (z, w = D z + b): whether it
    is solved (then z's round-off negatives are set to 0), else the basic set changed
    in place; returns (solved, best, patience), the rule's state for the next round.

    Judice & Pires: exchange every infeasible index while their number falls (or for
    :data:`BLOCK_PATIENCE` tries), else one exchange by Murty's rule (the least
    index)."""
    n = z.size
    infeasible = np.zeros(n, dtype=np.bool_)
    count = 0
    first = -1
    for i in range(n):
        if (basic[i] and z[i] < -tol_z) or (not basic[i] and w[i] < -tol_w):
            infeasible[i] = True
            count += 1
            if first < 0:
                first = i
    if count == 0:
        for i in range(n):
            if z[i] < 0.0:
                z[i] = 0.0
        return True, best, patience
    if count < best:
        best = count
        patience = BLOCK_PATIENCE
        block = True
    elif patience > 0:
        patience -= 1
        block = True
    else:
        block = False
    if block:
        for i in range(n):
            if infeasible[i]:
                basic[i] = not basic[i]
    else:
        basic[first] = not basic[first]
    return False, best, patience


@njit(cache=True)
def friction_1d(mass, v_free, b, a, tie=0.0):
    """Minimise mass (V - v_free)^2 / 2 + sum a_k |V - b_k| (a_k > 0).

    Breakpoints closer than ``tie`` to their left neighbour (in sorted order) are first
    moved onto it: contacts whose slip velocities differ by round-off or a transient
    creep act as one (a strip at rest on a slope keeps its whole static friction).

    Returns (V, impulses, stuck): the minimiser, the friction impulse on the body at
    each contact (their sum is mass (V - v_free)), and which contacts stick (V = b_k).
    """
    n = b.size
    if tie > 0.0 and n > 1:
        b = b.copy()
        order0 = np.argsort(b)
        for j in range(1, n):
            if b[order0[j]] - b[order0[j - 1]] <= tie:
                b[order0[j]] = b[order0[j - 1]]
    lam = np.zeros(n)
    stuck = np.zeros(n, dtype=np.bool_)
    if n == 0:
        return v_free, lam, stuck
    order = np.argsort(b)
    total = 0.0
    for k in range(n):
        total += a[k]
    below = 0.0  # sum of a over the breakpoints left of the current region
    i = 0
    V = v_free
    at_break = False
    bk = 0.0
    while True:
        # the open region left of breakpoint i: slope terms sum to below - (total - below)
        cand = v_free - (2.0 * below - total) / mass
        if i == n or cand < b[order[i]]:
            if i == 0 or cand > b[order[i - 1]]:
                V = cand
                break
        if i == n:
            V = cand  # unreachable for a convex function; kept for safety
            break
        # the breakpoint group at b[order[i]] (equal breakpoints at once)
        bk = b[order[i]]
        j = i
        group = 0.0
        while j < n and b[order[j]] == bk:
            group += a[order[j]]
            j += 1
        lo = mass * (bk - v_free) + 2.0 * below - total
        hi = lo + 2.0 * group
        if lo <= 0.0 <= hi:
            V = bk
            at_break = True
            break
        below += group
        i = j
    share = mass * (V - v_free)
    group_a = 0.0
    for k in range(n):
        if at_break and b[k] == bk:
            stuck[k] = True
            group_a += a[k]
        elif V > b[k]:
            lam[k] = -a[k]
        else:
            lam[k] = a[k]
        if not stuck[k]:
            share -= lam[k]
    if at_break and group_a > 0.0:
        for k in range(n):
            if stuck[k]:
                lam[k] = share * a[k] / group_a
    return V, lam, stuck
