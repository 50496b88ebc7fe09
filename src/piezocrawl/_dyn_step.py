"""The Moreau-Jean time loop of the strip on the ground (numba, ``cache=True``).

One step of length h from (q, v, X_G, V_G) at t_n (Jean 1999; Acary & Brogliato 2008,
ch. 10; Siconos' ``MoreauJeanOSI``):

1. free velocity: ``W v_free = (M - h (1-theta) C - h^2 theta (1-theta) K) v - h K q
   + h f_theta`` with ``W = M + h theta C + h^2 theta^2 K`` (its inverse is passed in,
   computed once) and ``f_theta`` the loads at ``t_n + theta h``;
2. the contact candidates at t_n (:func:`piezocrawl._dyn_points.gather`: the contact
   nodes and the lowest points inside the elements), active where the predicted gap
   ``g_k + h H_k v`` is <= :data:`ACTIVE_GAP`; the normal LCP
   (:func:`piezocrawl._dyn_contact.lcp_murty`) on their rows ``H_k`` (the Hermite
   shape functions at the point) gives the impulses ``P``, Newton's impact law with
   restitution ``e``; ``v+ = v_free + W^-1 H^T P``;
3. ``q+ = q + h (theta v+ + (1 - theta) v)``;
4. the horizontal velocity from the 1-D Coulomb minimiser
   (:func:`piezocrawl._dyn_contact.friction_1d`) with mu_static on the contacts that
   stuck in the previous step (or slipped slower than :data:`STICK_SPEED`) and mu on
   the others; ``X_G+ = X_G + h (V + V+) / 2``.

The energy terms are the work of each force over the step on the velocities the
scheme moves with (``(v + v+) / 2``): with theta = 1/2 they balance the energy change
to round-off; above 1/2 the imbalance is the scheme's numerical dissipation.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._dyn_contact import LCP_OK, friction_1d, lcp_murty
from ._dyn_foundation import (
    foundation_candidates,
    foundation_impulses,
    foundation_precompute,
    ground_energy,
)
from ._dyn_linalg import csr, csr_mv, dense_tmv
from ._dyn_points import add_impulses, delassus, gather, partial_forms, row_dot, shape_row

MAX_PIVOTS = 500
"""Budget of Murty's pivots per step."""

STATUS_OK, STATUS_LCP = 0, 1

ACTIVE_GAP = 1e-12
"""A contact is active when its predicted gap is at most this (m): a node resting on
the ground sits there to round-off (1e-20 m either side), and a strict ``<= 0`` would
drop half of a flat contact's nodes at random every step."""

STICK_SPEED = 1e-8
"""Slip velocities closer than this (m/s) are one for the friction solve (they stick
together), and a loaded contact slipping slower counts as stuck for the next step's
choice of mu_static. The exact minimiser pins only contacts at one slip velocity; a
strip at rest whose contacts creep apart at round-off or transient speeds (1e-13 ..
1e-10 m/s) would otherwise have its friction split in both directions and lose its
static friction. The slowest gait's slips (10 um over a 5 s step, 2e-6 m/s) are far
above it."""


FRICTION_ON_SHAPE = False
"""The friction impulses do not act back on the shape (``G_k^T lambda_k``, O(slope)):
lagged explicitly, that feedback is unstable at period two (the step's friction
kicks the shape's velocities, which flips the shape-induced slip velocities ``w_k``
seen by the next step's friction solve, and so on): on the paper robot held at
constant voltages it sustained phantom slips of +-40 um/s on both feet, alternating
every step, with the real feet creeping 2-3 um/s, so that no side could stick. The
quasi-static model leaves the feedback out as well (the shape does not feel friction
to first order in the slope). An implicit coupling (friction in the contact solve)
would be needed to keep it."""


@njit(cache=True)
def _element_forms(A_local, e, q, v):
    """Element e's q^T A_e q and q^T A_e v."""
    cc = 0.0
    av = 0.0
    for i in range(4):
        for j in range(4):
            a = A_local[e, i, j]
            cc += q[2 * e + i] * a * q[2 * e + j]
            av += q[2 * e + i] * a * v[2 * e + j]
    return cc, av


@njit(cache=True)
def _kinematics(A_local, centre, q, v, out_c, out_av):
    """Per node: c_k = q^T A_k q / 2 and (A_k q) . v, accumulated from the centre."""
    n_el = A_local.shape[0]
    out_c[centre] = 0.0
    out_av[centre] = 0.0
    for e in range(centre, n_el):
        cc, av = _element_forms(A_local, e, q, v)
        out_c[e + 1] = out_c[e] + 0.5 * cc
        out_av[e + 1] = out_av[e] + av
    for e in range(centre - 1, -1, -1):
        cc, av = _element_forms(A_local, e, q, v)
        out_c[e] = out_c[e + 1] - 0.5 * cc
        out_av[e] = out_av[e + 1] - av


@njit(cache=True)
def _normal_impulses(Winv, h, restitution, v, v_free, cand, m, P_slot, loaded, max_pivots):
    """Step 2: the candidates whose predicted gap closes, their LCP, ``v+``.

    A candidate is active where its gap predicted on the step's velocity, ``g + h H v``,
    is at most :data:`ACTIVE_GAP`.

    Returns (v+, the selected candidates, their rows, their impulses, status, pivots)."""
    c_e, c_t, c_slot, c_gap, nodes = cand
    sel = np.empty(m, dtype=np.int64)
    n_act = 0
    row = np.empty(4)
    for i in range(m):
        e = c_e[i]
        shape_row(c_t[i], nodes[e + 1] - nodes[e], row)
        vn = (row[0] * v[2 * e] + row[1] * v[2 * e + 1] + row[2] * v[2 * e + 2]
              + row[3] * v[2 * e + 3])
        if c_gap[i] + h * vn <= ACTIVE_GAP:
            sel[n_act] = i
            n_act += 1
    sel = sel[:n_act]
    v_new = v_free.copy()
    z = np.zeros(n_act)
    status = STATUS_OK
    piv = 0
    rows = np.zeros((n_act, 4))
    if n_act > 0:
        D = np.empty((n_act, n_act))
        rows = delassus(Winv, c_e, c_t, nodes, sel, D)
        bb = np.empty(n_act)
        basic = np.zeros(n_act, dtype=np.bool_)
        for i in range(n_act):
            e = c_e[sel[i]]
            bb[i] = row_dot(rows, i, e, v_free) + restitution * min(row_dot(rows, i, e, v), 0.0)
            sl = c_slot[sel[i]]
            # new contacts start loaded: most active ones are
            basic[i] = loaded[sl] or P_slot[sl] == 0.0
        z, lstat, piv = lcp_murty(D, bb, basic, max_pivots)
        if lstat != LCP_OK:
            status = STATUS_LCP
        add_impulses(Winv, rows, c_e, sel, z, v_new)
    return v_new, sel, rows, z, status, piv


@njit(cache=True)
def _slip_velocities(q, v, nodes, av_n, g1, c_e, c_t, sel, z):
    """The shape's slip velocity ``w = B q . v / M - (A(s) q) . v`` at each loaded
    selected candidate (zero where unloaded)."""
    u = np.empty(4)
    w = np.empty(4)
    out = np.zeros(sel.size)
    for i in range(sel.size):
        if z[i] <= 0.0:
            continue
        e = c_e[sel[i]]
        for a in range(4):
            u[a] = q[2 * e + a]
            w[a] = v[2 * e + a]
        _, cw = partial_forms(u, w, c_t[sel[i]], nodes[e + 1] - nodes[e])
        out[i] = g1 - (av_n[e] + cw)
    return out


@njit(cache=True)
def _frame_forces(n_nodes, P_slot, t_slot, nodes, slip_slot, j, fr_p, fr_slip, fr_pt_s,
                  fr_pt_p, h):
    """Frame j's contact forces: node contacts on their nodes, a point inside element e
    split (1 - t, t) between its nodes (the same resultant and moment), also kept on
    its own (``fr_pt_*``); slips of loaded nodes, or of the point that loads them."""
    for k in range(n_nodes):
        fr_p[j, k] = P_slot[k] / h
        if P_slot[k] > 0.0:
            fr_slip[j, k] = slip_slot[k]
    for e in range(n_nodes - 1):
        P = P_slot[n_nodes + e]
        if P <= 0.0:
            continue
        t = t_slot[n_nodes + e]
        fr_p[j, e] += (1.0 - t) * P / h
        fr_p[j, e + 1] += t * P / h
        fr_pt_s[j, e] = nodes[e] + t * (nodes[e + 1] - nodes[e])
        fr_pt_p[j, e] = P / h
        for k in (e, e + 1):
            if np.isnan(fr_slip[j, k]):
                fr_slip[j, k] = slip_slot[n_nodes + e]


@njit(cache=True)
def run_loop(
    Winv, M, C, K, theta, h, n_steps, f_grav, f_res, F_V, volts,
    A_local, B, centre, mass, s_nodes, contact_node, mu_k, mu_s, restitution, g_tan,
    gx, gh, q0, v0, X0, V0, stride, steps_per_cycle, fe, ft, fk, fc,
):
    """Run ``n_steps`` steps; see the module docstring. ``mu_k``, ``mu_s`` per contact
    slot (nodes, then element interiors). ``fe, ft, fk, fc``: a Winkler foundation's
    slots, springs and dashpots (:mod:`piezocrawl._dyn_foundation`), or empty for the
    rigid ground. Returns the frame arrays, the per-step records and a status (0 fine,
    1 an LCP that did not finish)."""
    n_nodes = s_nodes.size
    n_el = n_nodes - 1
    n_slots = n_nodes + n_el
    n_frames = n_steps // stride + 1
    fr_t = np.zeros(n_frames)
    fr_y = np.zeros((n_frames, n_nodes))
    fr_x = np.zeros((n_frames, n_nodes))
    fr_p = np.zeros((n_frames, n_nodes))
    fr_slip = np.full((n_frames, n_nodes), np.nan)
    fr_pt_s = np.full((n_frames, n_el), np.nan)
    fr_pt_p = np.zeros((n_frames, n_el))
    fr_xg = np.zeros(n_frames)
    # kinetic, elastic (without 1/2 int EI kappa0^2), gravity, then the cumulative works
    fr_e = np.zeros((n_frames, 7))
    st_contacts = np.zeros(n_steps + 1, dtype=np.int32)
    st_miny = np.zeros(n_steps + 1)
    st_maxy = np.zeros(n_steps + 1)
    st_mingap = np.zeros(n_steps + 1)
    n_cyc = n_steps // steps_per_cycle + 1
    cyc_xg = np.zeros(n_cyc)
    cyc_xc = np.zeros(n_cyc)
    q = q0.copy()
    v = v0.copy()
    X = X0
    V = V0
    P_slot = np.zeros(n_slots)
    t_slot = np.zeros(n_slots)
    slip_slot = np.zeros(n_slots)
    stuck = np.ones(n_slots, dtype=np.bool_)  # a strip starting at rest starts stuck
    loaded = np.zeros(n_slots, dtype=np.bool_)
    c_n = np.zeros(n_nodes)
    av_n = np.zeros(n_nodes)
    c_e = np.zeros(n_slots, dtype=np.int64)
    c_t = np.zeros(n_slots)
    c_slot = np.zeros(n_slots, dtype=np.int64)
    c_gap = np.zeros(n_slots)
    c_x = np.zeros(n_slots)
    w_act = 0.0
    w_damp = 0.0
    w_fric = 0.0
    w_imp = 0.0
    # on the foundation: the banded matrices in sparse rows, C v kept from the step
    # before (the damping's work needs C v+ anyway): two dense products a step, W^-1 r
    # and C v+. The rigid ground keeps its dense products (bit for bit: its 10 Hz motion
    # amplifies a round-off change 1e7-fold per gait step)
    Ms, Ks, Bs = csr(M), csr(K), csr(B)
    A1 = M - h * (1.0 - theta) * C - h * h * theta * (1.0 - theta) * K
    c_a = h * (1.0 - theta)
    c_b = h * h * theta * (1.0 - theta)
    CT = np.ascontiguousarray(C.T)
    Cv = dense_tmv(CT, v)
    f_const = f_grav + f_res
    f_old = f_const + F_V @ volts[0]
    status = STATUS_OK
    max_piv = 0
    compliant = fk.size > 0
    # the foundation's slots are fixed: their Delassus matrix once per run (empty when
    # rigid)
    pre = foundation_precompute(Winv, fe, ft, fk, fc, s_nodes, h, theta)
    eg0 = 0.0
    for n in range(n_steps + 1):
        # the state at t_n: its contact candidates and records
        _kinematics(A_local, centre, q, v, c_n, av_n)
        Bq = csr_mv(Bs, q) if compliant else B @ q
        cbar = 0.5 * (q @ Bq) / mass
        if compliant:
            m, low = foundation_candidates(q, s_nodes, fe, ft, fk, X, c_n, cbar, c_e, c_t,
                                           c_slot, c_gap, c_x)
        else:
            m, low = gather(q, s_nodes, contact_node, X, c_n, cbar, gx, gh, c_e, c_t,
                            c_slot, c_gap, c_x)
        cnt = 0
        for k in range(n_slots):
            if P_slot[k] > 0.0:
                cnt += 1
        st_contacts[n] = cnt
        st_miny[n] = np.min(q[0::2])
        st_maxy[n] = np.max(q[0::2])
        st_mingap[n] = low
        if n % steps_per_cycle == 0:
            cyc_xg[n // steps_per_cycle] = X
            cyc_xc[n // steps_per_cycle] = X + s_nodes[centre] - c_n[centre] + cbar
        if n % stride == 0:
            j = n // stride
            fr_t[j] = n * h
            fr_xg[j] = X
            for k in range(n_nodes):
                fr_y[j, k] = q[2 * k]
                fr_x[j, k] = X + s_nodes[k] - c_n[k] + cbar
            _frame_forces(n_nodes, P_slot, t_slot, s_nodes, slip_slot, j, fr_p, fr_slip,
                          fr_pt_s, fr_pt_p, h)
            fr_e[j, 0] = 0.5 * (v @ (M @ v)) + 0.5 * mass * V * V
            fr_e[j, 1] = 0.5 * (q @ (K @ q)) - (f_old - f_grav) @ q
            fr_e[j, 2] = -(f_grav @ q) + mass * g_tan * X
            fr_e[j, 3] = w_act
            fr_e[j, 4] = w_damp
            fr_e[j, 5] = w_fric
            fr_e[j, 6] = w_imp
            if compliant:
                # the springs' energy is stored, not lost: the strip's elastic energy
                # counts it, and the ground's loss is the contact work less it
                eg = ground_energy(fk, c_slot, c_gap, m)
                if n == 0:
                    eg0 = eg
                fr_e[j, 1] += eg
                fr_e[j, 6] = w_imp - (eg - eg0)
        if n == n_steps:
            break
        # 1. free velocity
        f_new = f_const + F_V @ volts[n + 1]
        f_th = theta * f_new + (1.0 - theta) * f_old
        if compliant:
            # W v_free = (M - h (1-theta) C - h^2 theta (1-theta) K) v - h K q + h f_th
            r = csr_mv(Ms, v) - c_a * Cv - c_b * csr_mv(Ks, v) - h * csr_mv(Ks, q) + h * f_th
            v_free = dense_tmv(Winv, r)  # W^-1 is symmetric (symmetrised in _dyn_setup)
        else:
            v_free = Winv @ (A1 @ v - h * (K @ q) + h * f_th)
        # 2. normal impulses on the candidates whose predicted gap closes
        if compliant:
            v_new, sel, rows, z, lstat, piv = foundation_impulses(
                pre, h, theta, fk, fc, v, v_free, (c_e, c_t, c_slot, c_gap, s_nodes), m,
                loaded, MAX_PIVOTS)
        else:
            v_new, sel, rows, z, lstat, piv = _normal_impulses(
                Winv, h, restitution, v, v_free, (c_e, c_t, c_slot, c_gap, s_nodes), m,
                P_slot, loaded, MAX_PIVOTS)
        max_piv = max(max_piv, piv)
        if lstat != STATUS_OK:
            status = lstat
        # 3. positions
        q_new = q + h * (theta * v_new + (1.0 - theta) * v)
        # 4. horizontal: the 1-D Coulomb minimiser on the loaded candidates
        _kinematics(A_local, centre, q_new, v_new, c_n, av_n)
        Bq = csr_mv(Bs, q_new) if compliant else B @ q_new
        w = _slip_velocities(q_new, v_new, s_nodes, av_n, (Bq @ v_new) / mass, c_e, c_t,
                             sel, z)
        nl = 0
        for i in range(sel.size):
            if z[i] > 0.0:
                nl += 1
        bk = np.empty(nl)
        ak = np.empty(nl)
        kk = np.empty(nl, dtype=np.int64)
        P_slot[:] = 0.0
        jj = 0
        for i in range(sel.size):
            if z[i] > 0.0:
                sl = c_slot[sel[i]]
                P_slot[sl] = z[i]
                t_slot[sl] = c_t[sel[i]]
                bk[jj] = -w[i]
                ak[jj] = (mu_s[sl] if stuck[sl] else mu_k[sl]) * z[i]
                kk[jj] = sl
                jj += 1
        V_new, lam, stk = friction_1d(mass, V - h * g_tan, bk, ak, STICK_SPEED)
        stuck[:] = False
        for i in range(nl):
            sl = kk[i]
            slip_slot[sl] = V_new - bk[i]
            stuck[sl] = stk[i] or abs(slip_slot[sl]) <= STICK_SPEED
        # energy: the work of each force on the velocities the scheme moves with
        v_mid = 0.5 * (v + v_new)
        v_th = theta * v_new + (1.0 - theta) * v
        V_mid = 0.5 * (V + V_new)
        w_act -= ((f_new - f_const) - (f_old - f_const)) @ (0.5 * (q + q_new))
        if compliant:
            Cv_new = dense_tmv(CT, v_new)
            w_damp += h * (v_th @ (0.5 * (Cv + Cv_new)))
            Cv = Cv_new
        else:
            w_damp += h * (v_th @ (C @ v_mid))
        for i in range(sel.size):
            if z[i] > 0.0:
                w_imp -= z[i] * row_dot(rows, i, c_e[sel[i]], v_mid)
        for i in range(nl):
            w_fric -= lam[i] * V_mid
        X = X + h * V_mid
        V = V_new
        q = q_new
        v = v_new
        f_old = f_new
        for k in range(n_slots):
            loaded[k] = P_slot[k] > 0.0
    return (fr_t, fr_y, fr_x, fr_p, fr_slip, fr_xg, fr_e, st_contacts, st_miny, st_maxy,
            st_mingap, cyc_xg, cyc_xc, fr_pt_s, fr_pt_p, q, v, max_piv, status)
