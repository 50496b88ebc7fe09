"""The coarse contact QP solved on its own banded structure (a small compiled kernel).

Private module. The solver's first QP (:func:`piezocrawl._qp.solve_qp` on the coarse
mesh) is small and structured: Hermite cubic elements, so the stiffness P couples only
the four dofs (y_i, y'_i, y_i+1, y'_i+1) of an element (half-bandwidth 3), and every
constraint row is local too (a node's height, or an element midpoint's height
(y_i + y_i+1) / 2 + l (y'_i - y'_i+1) / 8). The problem is

    min 1/2 u'Pu + q'u   subject to   s = B u >= 0,

with clamped dofs held at 0. :func:`solve_obstacle` solves it by Mehrotra's
predictor-corrector primal-dual interior-point method for convex QPs (Nocedal &
Wright, *Numerical Optimization*, 2nd ed., Sec. 16.6, Algorithm 16.4, with their
starting-point heuristic): each iteration is one banded LDL' factorisation of
P + B'(Z/S)B (half-bandwidth 3; P's band and the midpoint rows' products built once
per solve, :func:`_stiffness_band`) and two pairs of banded triangular solves.
:func:`coarse_qp` is the solver's whole first QP in one call: the linear term from
the piece data, the scaling, the solve and the nodal heights and forces in metres
and newtons, so that no numpy call of a few microseconds runs between the steps.

Where an iteration's time goes (the coarse mesh: 102 dofs, 101 bounds; 12 iterations
median, max 16, on bench_solve.py's sets): the factorisation and the four
triangular solves are chains of dependent operations, 102 steps each, which no
compiler overlaps (~2.5 and ~1.7 us each, measured alone on the loaded 2 cores, as
loops over the band); the residuals, the rows' products and the steps are a few
hundred nanoseconds each. Unrolled for the half-bandwidth 3, the values each step
needs from the last three carried in locals instead of read back from the band (the
same operations in the same order, so the same bits), they take ~0.4 of that
(factorisation 5.19 -> 2.13 us with a 0.34 us copy of the band in both, solve 2.47 ->
1.09 us: numba loops of 20,000 calls on one band), and the first QP's banded solve
~0.71 (bench/bench_cold.py's "banded qp median", 6 interleaved rounds at load 11).
Pivots kept as reciprocals (LDL', no square root, one division per column) and the
assembly from the precomputed band took the kernel alone to ~0.93 of the former
Cholesky kernel per call, same iterations; the fused call took the first QP
(solve_qp, its glue included) to ~0.6 (bench/bench_cold.py). The tolerance
buys little: ~1 iteration per decade (12 at 1e-9, 10 at 1e-6).

Why not a primal-dual active-set (semismooth Newton) method (Hintermueller, Ito &
Kunisch 2002): measured by the draft of this module on 289 of bench/bench_qp.py's
random configurations, the plain active-set iteration on this fourth-order problem
alternates between releasing every other node and re-adding them (the stiffness is
not an M-matrix, the condition under which that method converges globally). The
interior-point method needs no start that pins the rigid-body modes: with every
constraint weighted (Z/S > 0) the matrix P + B'(Z/S)B is positive definite whenever
two distinct constraint points exist, which a free strip always has; a clamp
removes the modes itself.

The finer meshes (length / 200, / 800; ``piezocrawl._qp.FINE_BANDED``, on) take the
same kernel with two more bounds (2026-12-24): the gap s'z apart from the residuals,
and a floor on the stationarity residual, ``rel_tol`` times max_i sum_j |P_ij| |u_j|
(:func:`_product_scale`), whose rounding eps times that carries (1e-8 to 5e-7 at
length / 800, past an absolute 1e-9: the kernel failed 228 of 289 bench_qp QPs
there without it, none with it). The coarse QP passes gap = tol and rel_tol = 0: the
same stopping decisions, the same bits.

numba compiles the kernels on their first use and caches them on disk.

Why this module is long: one kernel in small typed functions (the band's assembly,
factorisation and solves, the residuals, the Newton direction, the start, the
iteration, the fused first QP), each a few dozen lines, with their pure-Python twin
made from the same code below; split over modules, the twin's namespace and numba's
calls between the functions would need wiring in each.

A failed solve is reported, never returned as a solution: an LDL' pivot that is
not positive (:data:`NOT_POSITIVE`), a non-finite value or a division by zero
(:data:`NON_FINITE`), or the iteration limit (:data:`MAX_ITERATIONS`); the caller
then falls back to Clarabel. The kernels are compiled with numba (``cache=True``, no
``fastmath``, numba's default Python error model, so a division by zero raises in
both paths) unless ``piezocrawl._beam``'s switch (``set_compiled``,
``PIEZOCRAWL_PURE_PYTHON``) selects the reference: the same functions run as plain
Python, the same operations in the same order, so both give the same bits
(tests/test_obstacle.py checks it).
"""

from __future__ import annotations

import math
import types
from dataclasses import dataclass

import numpy as np

from . import _beam

__all__ = [
    "CONVERGED",
    "MAX_ITERATIONS",
    "NON_FINITE",
    "NOT_POSITIVE",
    "CoarseResult",
    "ObstacleResult",
    "coarse_qp",
    "constraint_rows",
    "element_stiffness",
    "solve_obstacle",
    "stiffness_band",
]

CONVERGED = 0
"""The residuals (stationarity, feasibility) and the gap s'z below the tolerance."""
MAX_ITERATIONS = 1
"""The iteration limit ran out first."""
NOT_POSITIVE = 2
"""A Cholesky pivot of the Newton matrix was not positive: singular (or worse)."""
NON_FINITE = 3
"""An iterate that is not finite, or a division by zero."""
STATUS_NAMES = ("Solved", "MaxIterations", "NotPositiveDefinite", "NonFinite")
"""The status codes' names, as :class:`ObstacleResult` reports them ("Solved" is
Clarabel's name of the same outcome, which the solver's messages read)."""

BANDWIDTH = 3
"""Half-bandwidth of P + B'WB in the dofs (y_0, y'_0, y_1, ...): one element's four."""
STEP_TO_BOUNDARY = 0.99
"""Fraction of the largest step that keeps s and z positive (Nocedal & Wright's tau)."""
PIVOT_FLOOR = 1e-300
"""A Cholesky pivot at or below this (absolute, in the scaled units) is not positive."""


@dataclass(frozen=True)
class ObstacleResult:
    """The kernel's answer: dofs ``u`` (y_0, y'_0, y_1, ...), constraint values ``s``
    (heights, B u), multipliers ``z`` (the constraints' ground forces), all in the
    caller's scaled units; ``status`` (a code above) and the iterations taken."""

    u: np.ndarray
    s: np.ndarray
    z: np.ndarray
    status: int
    iterations: int

    @property
    def converged(self) -> bool:
        """Whether the tolerances were met (only then are u, s, z a solution)."""
        return self.status == CONVERGED

    @property
    def status_name(self) -> str:
        return STATUS_NAMES[self.status]


def element_stiffness(ell: np.ndarray, EI: np.ndarray) -> np.ndarray:
    """The Hermite element stiffnesses EI/l^3 [[12, 6l, -12, 6l], [6l, 4l^2, -6l, 2l^2],
    [-12, -6l, 12, -6l], [6l, 2l^2, -6l, 4l^2]], shape (elements, 4, 4)."""
    l1, l2 = ell, ell * ell
    one = np.ones_like(ell)
    K = np.stack(
        [
            np.stack([12 * one, 6 * l1, -12 * one, 6 * l1], axis=1),
            np.stack([6 * l1, 4 * l2, -6 * l1, 2 * l2], axis=1),
            np.stack([-12 * one, -6 * l1, 12 * one, -6 * l1], axis=1),
            np.stack([6 * l1, 2 * l2, -6 * l1, 4 * l2], axis=1),
        ],
        axis=1,
    )
    return K * (EI / ell**3)[:, None, None]


def constraint_rows(nodes: np.ndarray, bounded: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """B in two parts: the bounded nodes (row r < len(bounded) is the height y of node
    ``bounded[r]``), then every element's midpoint height, whose four weights on the
    element's dofs (y_i, y'_i, y_i+1, y'_i+1) are (1/2, l/8, 1/2, -l/8): the Hermite
    cubic at the element's centre. The rows of ``_qp``'s Clarabel constraints, in the
    same order, with the opposite sign (there A u + s = 0)."""
    ell = np.diff(nodes)
    mid = np.stack([0.5 + 0 * ell, ell / 8, 0.5 + 0 * ell, -ell / 8], axis=1)
    return np.ascontiguousarray(bounded, dtype=np.int64), mid


def _stiffness_band(K, fixed, mid, pband, outer):
    """Once per solve, what every iteration's matrix shares: ``pband``, the lower band
    of P (pband[k, j] = P[j + k, j]) with every fixed dof's row and column the
    identity's, and ``outer``, each midpoint row's ten products mid[e, a] mid[e, b]
    (b <= a, row by row) with those on a fixed dof zero."""
    n = pband.shape[1]
    for k in range(BANDWIDTH + 1):
        for j in range(n):
            pband[k, j] = 0.0
    for e in range(K.shape[0]):
        for a in range(4):
            for b in range(a + 1):
                i, j = 2 * e + a, 2 * e + b
                if not (fixed[i] or fixed[j]):
                    pband[i - j, j] += K[e, a, b]
    for e in range(mid.shape[0]):
        t = 0
        for a in range(4):
            for b in range(a + 1):
                on = not (fixed[2 * e + a] or fixed[2 * e + b])
                outer[e, t] = mid[e, a] * mid[e, b] if on else 0.0
                t += 1
    for j in range(n):
        if fixed[j]:
            pband[0, j] = 1.0


def _assemble(pband, outer, fixed, nodes_b, weight, band):
    """The lower band of M = P + B' diag(weight) B, fixed dofs' rows and columns the
    identity's, from :func:`_stiffness_band`'s parts."""
    n, nb = band.shape[1], nodes_b.shape[0]
    for k in range(BANDWIDTH + 1):
        for j in range(n):
            band[k, j] = pband[k, j]
    for e in range(outer.shape[0]):
        we = weight[nb + e]
        t = 0
        for a in range(4):
            for b in range(a + 1):
                band[a - b, 2 * e + b] += we * outer[e, t]
                t += 1
    for r in range(nb):
        if not fixed[2 * nodes_b[r]]:
            band[0, 2 * nodes_b[r]] += weight[r]


def _cholesky(band, pivot):
    """In place: the banded LDL' factorisation M = L D L' (L unit lower triangular,
    lower band as in :func:`_assemble`: band[k, j] = L[j + k, j] for k >= 1), band[0]
    the pivots' reciprocals 1 / D, ``pivot`` the pivots D (scratch of the caller's).
    No square roots and one division per column, so the dependent chain of the
    factorisation and of :func:`_solve_factored` is multiplications and additions.
    False if a pivot is not positive (M not positive definite).

    Column j is M[., j] less sum_k L[., k] L[j, k] D[k] over k = j - 3 .. j - 1 in
    that order; the factors those sums need (rows j .. j + 2 of the last three columns,
    their pivots) are carried from column to column in locals, so that the chain from
    one column to the next does not pass through memory (~0.5 of the looped form's time
    per call, bench/bench_cold.py). A term of a column before the first is 0 * 0 * 0,
    which leaves every sum's bits as they are."""
    n = band.shape[1]
    a3 = a2 = a1 = b2 = b1 = c1 = 0.0  # L[j, j-3..j-1], L[j+1, j-2..j-1], L[j+2, j-1]
    p3 = p2 = p1 = 0.0  # D[j-3], D[j-2], D[j-1]
    for j in range(n):
        d = band[0, j]
        d -= a3 * a3 * p3
        d -= a2 * a2 * p2
        d -= a1 * a1 * p1
        if not d > PIVOT_FLOOR:
            return False
        pivot[j] = d
        inv = 1.0 / d
        band[0, j] = inv
        l1 = l2 = l3 = 0.0
        if j + 1 < n:
            v = band[1, j]
            v -= b2 * a2 * p2
            v -= b1 * a1 * p1
            l1 = v * inv
            band[1, j] = l1
        if j + 2 < n:
            v = band[2, j]
            v -= c1 * a1 * p1
            l2 = v * inv
            band[2, j] = l2
        if j + 3 < n:
            l3 = band[3, j] * inv
            band[3, j] = l3
        a3, a2, a1 = b2, b1, l1
        b2, b1 = c1, l2
        c1 = l3
        p3, p2, p1 = p2, p1, d
    return True


def _solve_factored(band, rhs, x):
    """x = M^-1 rhs from the factors of :func:`_cholesky` (L, then D, then L'): each
    sum over the band in the looped order (k ascending), the last three values of x
    carried in locals; a term outside the matrix is 0 * 0, which changes no bits."""
    n = band.shape[1]
    x3 = x2 = x1 = 0.0  # x[i-3], x[i-2], x[i-1]
    for i in range(n):
        l3 = band[3, i - 3] if i >= 3 else 0.0
        l2 = band[2, i - 2] if i >= 2 else 0.0
        l1 = band[1, i - 1] if i >= 1 else 0.0
        v = rhs[i]
        v -= l3 * x3
        v -= l2 * x2
        v -= l1 * x1
        x[i] = v
        x3, x2, x1 = x2, x1, v
    x3 = x2 = x1 = 0.0  # x[i+3], x[i+2], x[i+1]
    for i in range(n - 1, -1, -1):
        l1 = band[1, i] if i + 1 < n else 0.0
        l2 = band[2, i] if i + 2 < n else 0.0
        l3 = band[3, i] if i + 3 < n else 0.0
        v = x[i] * band[0, i]
        v -= l1 * x1
        v -= l2 * x2
        v -= l3 * x3
        x[i] = v
        x3, x2, x1 = x2, x1, v


def _rows_times(nodes_b, mid, u, out):
    """out = B u."""
    nb = nodes_b.shape[0]
    for r in range(nb):
        out[r] = u[2 * nodes_b[r]]
    for e in range(mid.shape[0]):
        k = 2 * e
        out[nb + e] = (
            mid[e, 0] * u[k] + mid[e, 1] * u[k + 1] + mid[e, 2] * u[k + 2] + mid[e, 3] * u[k + 3]
        )


def _rows_transpose_times(nodes_b, mid, z, fixed, out):
    """out = B' z (fixed dofs 0)."""
    nb = nodes_b.shape[0]
    for i in range(out.shape[0]):
        out[i] = 0.0
    for r in range(nb):
        out[2 * nodes_b[r]] += z[r]
    for e in range(mid.shape[0]):
        for a in range(4):
            out[2 * e + a] += mid[e, a] * z[nb + e]
    for i in range(out.shape[0]):
        if fixed[i]:
            out[i] = 0.0


def _max_step(v, dv):
    """The largest alpha in (0, 1] with v + alpha dv >= 0 (v > 0)."""
    alpha = 1.0
    for i in range(v.shape[0]):
        if dv[i] < 0.0:
            alpha = min(alpha, -v[i] / dv[i])
    return alpha


def _residuals(pband, fixed, nodes_b, mid, q, u, s, z, rd, rp):
    """The dual residual rd = P u + q - B'z (0 at fixed dofs, where u is 0 too) and the
    primal one rp = B u - s, in place, P from its lower band ``pband``; returns
    (max |rd|, max |rp|, s'z: the duality gap)."""
    n, m = u.shape[0], s.shape[0]
    _rows_transpose_times(nodes_b, mid, z, fixed, rd)
    for i in range(n):
        rd[i] = q[i] - rd[i] + pband[0, i] * u[i]
    for k in range(1, BANDWIDTH + 1):
        for j in range(n - k):
            rd[j + k] += pband[k, j] * u[j]
            rd[j] += pband[k, j] * u[j + k]
    rd_max = 0.0
    for i in range(n):
        if fixed[i]:
            rd[i] = 0.0
        rd_max = max(rd_max, abs(rd[i]))
    _rows_times(nodes_b, mid, u, rp)
    rp_max, gap = 0.0, 0.0
    for r in range(m):
        rp[r] -= s[r]
        rp_max = max(rp_max, abs(rp[r]))
        gap += s[r] * z[r]
    return rd_max, rp_max, gap


def _product_scale(pband, fixed, u):
    """max over the free dofs i of sum_j |P_ij| |u_j|: the size of the terms whose
    rounding the stationarity residual P u + q - B'z carries (about eps times this, which
    on the finer meshes exceeds an absolute tolerance: P grows as the element length^-3)."""
    n = u.shape[0]
    top = 0.0
    for i in range(n):
        if fixed[i]:
            continue
        acc = abs(pband[0, i] * u[i])
        for k in range(1, BANDWIDTH + 1):
            if i - k >= 0:
                acc += abs(pband[k, i - k] * u[i - k])
            if i + k < n:
                acc += abs(pband[k, i] * u[i + k])
        top = max(top, acc)
    return top


def _newton_direction(fixed, nodes_b, mid, s, z, rd, rp, comp, band, du, ds, dz, tmp_n, tmp_m):
    """One Newton direction of the perturbed KKT system: P du - B'dz = -rd,
    B du - ds = -rp, Z ds + S dz = comp. Eliminating ds and dz leaves
    (P + B'(Z/S)B) du = -rd + B'((comp - Z rp) / S), whose factor ``band`` holds
    (assembled and factored by the caller); tmp_n and tmp_m are scratch."""
    n, m = du.shape[0], s.shape[0]
    for r in range(m):
        tmp_m[r] = (comp[r] - z[r] * rp[r]) / s[r]
    _rows_transpose_times(nodes_b, mid, tmp_m, fixed, tmp_n)
    for i in range(n):
        tmp_n[i] -= rd[i]
    _solve_factored(band, tmp_n, du)
    _rows_times(nodes_b, mid, du, ds)
    for r in range(m):
        ds[r] += rp[r]
        dz[r] = (comp[r] - z[r] * ds[r]) / s[r]


def _start(pband, outer, fixed, nodes_b, mid, q, u, s, z, band, pivot, rhs):
    """Mehrotra's heuristic start: u minimising 1/2 u'Pu + q'u + 1/2 |Bu|^2, s = B u and
    z = 1 shifted into the positive orthant and balanced (Nocedal & Wright Sec. 16.6).
    False if the matrix is not positive definite or s is not positive after all."""
    n, m = u.shape[0], s.shape[0]
    for r in range(m):
        z[r] = 1.0
    _assemble(pband, outer, fixed, nodes_b, z, band)
    if not _cholesky(band, pivot):
        return False
    for i in range(n):
        rhs[i] = 0.0 if fixed[i] else -q[i]
    _solve_factored(band, rhs, u)
    _rows_times(nodes_b, mid, u, s)
    lo = 0.0
    for r in range(m):
        lo = min(lo, s[r])
    for r in range(m):
        s[r] += -1.5 * lo
    sz, ssum, zsum = 0.0, 0.0, 0.0
    for r in range(m):
        sz += s[r] * z[r]
        ssum += s[r]
        zsum += z[r]
    if not (sz > 0.0 and ssum > 0.0):
        return False
    for r in range(m):
        s[r] += 0.5 * sz / zsum
        z[r] += 0.5 * sz / ssum
        if not s[r] > 0.0:
            return False
    return True


def _interior_point(pband, outer, fixed, nodes_b, mid, q, tol, gap_tol, rel_tol, max_iter, u, s,
                    z):  # fmt: skip
    """Mehrotra's predictor-corrector (module docstring) from :func:`_start`, P and the
    rows' products given as :func:`_stiffness_band` makes them; (status, iterations).
    Stops when max |P u + q - B'z|, max |B u - s| and the gap s'z are all below ``tol``
    (absolute, in the caller's scaled units)."""
    n, m = u.shape[0], s.shape[0]
    work_n = np.empty((4 + BANDWIDTH + 1, n))
    band = work_n[4:]
    du, rd, tmp_n, pivot = work_n[0], work_n[1], work_n[2], work_n[3]
    work_m = np.empty((7, m))
    ds, dz, comp, rp, tmp_m, ds_a, dz_a = (
        work_m[0], work_m[1], work_m[2], work_m[3], work_m[4], work_m[5], work_m[6]
    )  # fmt: skip
    if not _start(pband, outer, fixed, nodes_b, mid, q, u, s, z, band, pivot, tmp_n):
        return NOT_POSITIVE, 0
    for it in range(max_iter):
        rd_max, rp_max, gap = _residuals(pband, fixed, nodes_b, mid, q, u, s, z, rd, rp)
        if not (math.isfinite(rd_max) and math.isfinite(rp_max) and math.isfinite(gap)):
            return NON_FINITE, it
        if rel_tol > 0.0 and rd_max > tol:  # the floor only where it matters
            rd_tol = tol + rel_tol * _product_scale(pband, fixed, u)
        else:
            rd_tol = tol
        if rd_max <= rd_tol and rp_max <= tol and gap <= gap_tol:
            return CONVERGED, it
        mu = gap / m
        for r in range(m):
            tmp_m[r] = z[r] / s[r]
        _assemble(pband, outer, fixed, nodes_b, tmp_m, band)
        if not _cholesky(band, pivot):
            return NOT_POSITIVE, it
        # predictor (affine scaling): comp = -S Z e
        for r in range(m):
            comp[r] = -s[r] * z[r]
        _newton_direction(
            fixed, nodes_b, mid, s, z, rd, rp, comp, band, du, ds_a, dz_a, tmp_n, tmp_m
        )
        alpha = min(_max_step(s, ds_a), _max_step(z, dz_a))
        mu_aff = 0.0
        for r in range(m):
            mu_aff += (s[r] + alpha * ds_a[r]) * (z[r] + alpha * dz_a[r])
        mu_aff /= m
        ratio_aff = mu_aff / mu
        sigma = ratio_aff * ratio_aff * ratio_aff  # not ** 3: libm's pow and numba's differ
        # corrector: centring sigma mu and Mehrotra's second-order term
        for r in range(m):
            comp[r] = -s[r] * z[r] + sigma * mu - ds_a[r] * dz_a[r]
        _newton_direction(fixed, nodes_b, mid, s, z, rd, rp, comp, band, du, ds, dz, tmp_n, tmp_m)
        alpha = min(1.0, STEP_TO_BOUNDARY * min(_max_step(s, ds), _max_step(z, dz)))
        for i in range(n):
            u[i] += alpha * du[i]
        for r in range(m):
            s[r] += alpha * ds[r]
            z[r] += alpha * dz[r]
    return MAX_ITERATIONS, max_iter


def _linear_term(piece, ell, mass_nodes, q_piece, ek_piece, mass, g, c):
    """c of the energy (``piezocrawl._qp.QPStructure.linear_term``, the same sums in
    the same order, so the same bits): per element the consistent gravity load
    w l / 2 on each node's y and w l^2 / 12 + EI kappa0 on its y' (opposite signs at
    the two ends), then the point masses' weights."""
    for i in range(c.shape[0]):
        c[i] = 0.0
    ne = ell.shape[0]
    for e in range(ne):  # the left element's share onto 0.0 first, as numpy adds them
        wl = g * q_piece[piece[e]] * ell[e]
        c[2 * e + 2] += wl / 2
        c[2 * e + 3] -= wl * ell[e] / 12 + ek_piece[piece[e]]
    for e in range(ne):
        wl = g * q_piece[piece[e]] * ell[e]
        c[2 * e] += wl / 2
        c[2 * e + 1] += wl * ell[e] / 12 + ek_piece[piece[e]]
    loaded = False
    for k in range(mass.shape[0]):
        loaded = loaded or mass[k] != 0.0
    if loaded:
        for k in range(mass.shape[0]):
            c[2 * mass_nodes[k]] += g * mass[k]


def _coarse_qp(pband0, outer, fixed, nodes_b, mid, piece, ell, table, mass_nodes, mm, tol,
               gap_tol, rel_tol, max_iter, out):  # fmt: skip
    """The solver's first QP from the piece data to the nodal answer, in one call:
    the linear term (:func:`_linear_term`, from ``piece``, the piece of each element,
    the element lengths ``ell`` and the piece table packed as
    ``piezocrawl._kernel.pack_table`` packs it: [n_pieces, x, EI, kappa, q, mass, g]),
    its scaling to millimetres and units of the largest load (``mm``), the
    interior-point solve with the stiffness band ``pband0`` (unscaled,
    :func:`_stiffness_band`) scaled alike, and the answer in metres and newtons in
    ``out`` = [nodal heights, nodal forces (a node's bound's multiplier plus half of
    each neighbouring midpoint's), the dofs u, the linear term c]. Returns (status,
    iterations, largest |c|, highest node in m); a zero load is status CONVERGED with
    0 iterations and nothing solved."""
    n, nb = pband0.shape[1], nodes_b.shape[0]
    y, force, u, c = out[: n // 2], out[n // 2 : n], out[n : 2 * n], out[2 * n :]
    p = int(table[0])  # the table's views, as _kernel.unpack_table takes them
    EI, kappa = table[p + 2 : 2 * p + 2], table[2 * p + 2 : 3 * p + 2]
    q_piece, mass, g = table[3 * p + 2 : 4 * p + 2], table[4 * p + 2 : 5 * p + 3], table[5 * p + 3]
    ek_piece = np.empty(p)
    for j in range(p):
        ek_piece[j] = EI[j] * kappa[j]
    _linear_term(piece, ell, mass_nodes, q_piece, ek_piece, mass, g, c)
    load = 0.0
    for i in range(c.shape[0]):
        load = max(load, abs(c[i]))
    if load == 0.0:
        return CONVERGED, 0, load, 0.0
    obj = 1.0 / (load * mm)
    scale, q_scale = mm * mm * obj, mm * obj
    m = nb + mid.shape[0]
    pband = np.empty_like(pband0)
    for k in range(BANDWIDTH + 1):
        for j in range(n):
            pband[k, j] = pband0[k, j] * scale if k > 0 or not fixed[j] else 1.0
    q = np.empty(n)
    for i in range(n):
        q[i] = c[i] * q_scale
    s, z = np.zeros(m), np.zeros(m)
    for i in range(n):
        u[i] = 0.0
    status, it = _interior_point(
        pband, outer, fixed, nodes_b, mid, q, tol, gap_tol, rel_tol, max_iter, u, s, z
    )
    top = -math.inf
    for i in range(y.shape[0]):
        u[i * 2] *= mm
        u[i * 2 + 1] *= mm
        y[i] = u[2 * i]
        top = max(top, y[i])
        force[i] = 0.0
    for r in range(nb):
        force[nodes_b[r]] = z[r] / q_scale
    # a midpoint's force is shared by the element's two nodes: the left ones first
    for e in range(mid.shape[0]):
        force[e] += 0.5 * (z[nb + e] / q_scale)
    for e in range(mid.shape[0]):
        force[e + 1] += 0.5 * (z[nb + e] / q_scale)
    return status, it, load, top


_KERNEL_NAMES = (
    "_stiffness_band",
    "_assemble",
    "_cholesky",
    "_solve_factored",
    "_rows_times",
    "_rows_transpose_times",
    "_max_step",
    "_product_scale",
    "_newton_direction",
    "_residuals",
    "_start",
    "_interior_point",
    "_linear_term",
    "_coarse_qp",
)
# the reference: the same functions as plain Python, bound to a namespace of their own
# so that they call one another uncompiled whatever numba does to this module's names
_REFERENCE = dict(globals())
for _name in _KERNEL_NAMES:
    _f = globals()[_name]
    _REFERENCE[_name] = types.FunctionType(_f.__code__, _REFERENCE, _f.__name__, _f.__defaults__)
try:  # numba is optional: without it the kernel runs as Python
    import numba

    for _name in _KERNEL_NAMES:
        # compiled on the first call, cached on disk; each calls the others compiled,
        # by this module's names
        globals()[_name] = numba.njit(cache=True)(globals()[_name])
    COMPILED = True
except ImportError:  # pragma: no cover - numba is installed with the package
    COMPILED = False
"""Whether the compiled kernel exists (numba installed and importable)."""


def solve_obstacle(K, fixed, nodes_b, mid, q, tol: float, max_iter: int, gap_tol=None,
                   rel_tol=0.0) -> ObstacleResult:  # fmt: skip
    """Solve min 1/2 u'Pu + q'u subject to B u >= 0 (module docstring): P assembled from
    the element stiffnesses ``K`` (:func:`element_stiffness`, in the caller's scaled
    units), B the rows (``nodes_b``, ``mid``) of :func:`constraint_rows`, the dofs flagged
    in ``fixed`` held at 0. Compiled unless numba is missing or ``_beam``'s switch chose
    the reference; both give the same bits and the same status. ``gap_tol`` (default
    ``tol``) and ``rel_tol`` as :func:`coarse_qp` takes them."""
    n, m = q.shape[0], nodes_b.shape[0] + mid.shape[0]
    u, s, z = np.zeros(n), np.zeros(m), np.zeros(m)
    pband, outer = stiffness_band(K, fixed, mid)
    run = _interior_point if COMPILED and _beam.compiled() else _REFERENCE["_interior_point"]
    try:
        gap = tol if gap_tol is None else gap_tol
        status, it = run(pband, outer, fixed, nodes_b, mid, q, tol, gap, rel_tol, max_iter, u, s, z)
    except ZeroDivisionError:  # a zero slack or a zero pivot: raised by both paths
        status, it = NON_FINITE, -1
    return ObstacleResult(u, s, z, int(status), int(it))


def stiffness_band(K, fixed, mid) -> tuple[np.ndarray, np.ndarray]:
    """The lower band of P assembled from the element stiffnesses ``K`` and the
    midpoint rows' products, as the kernel takes them (:func:`_stiffness_band`, fixed
    dofs the identity's); built once per mesh by ``piezocrawl._qp``."""
    n = 2 * K.shape[0] + 2
    pband, outer = np.empty((BANDWIDTH + 1, n)), np.empty((mid.shape[0], 10))
    run = _stiffness_band if COMPILED and _beam.compiled() else _REFERENCE["_stiffness_band"]
    run(K, fixed, mid, pband, outer)
    return pband, outer


@dataclass(frozen=True)
class CoarseResult:
    """:func:`coarse_qp`'s answer, in metres and newtons: nodal heights ``y`` and
    ground forces ``force`` (a node's bound's multiplier plus half of each neighbouring
    midpoint's), the dofs ``u`` (y_0, y'_0, ...), the linear term ``c`` (N and N m, as
    ``piezocrawl._qp.QPStructure.linear_term`` gives it), the largest ``load`` |c|
    (0: nothing loads the strip, nothing was solved), the kernel's ``status`` and
    ``iterations``, and the highest node ``top``, m."""

    y: np.ndarray
    force: np.ndarray
    u: np.ndarray
    c: np.ndarray
    load: float
    status: int
    iterations: int
    top: float

    @property
    def converged(self) -> bool:
        return self.status == CONVERGED


def coarse_qp(pband0, outer, fixed, nodes_b, mid, piece, ell, table, mass_nodes, mm, tol,
              max_iter, gap_tol=None, rel_tol=0.0):  # fmt: skip
    """The solver's first QP in one kernel call (:func:`_coarse_qp`): ``pband0`` and
    ``outer`` from :func:`stiffness_band` of the unscaled element stiffnesses, the piece
    of each element and the element lengths, the piece table packed
    (``PieceTable.kernel_table``), the node of each piece boundary's point mass, the
    QP's unit of length in m. Flat arguments and one array out: numba's dispatcher
    types every argument of every call, and tuples of arrays cost most (the former
    tuples' call ~4 us, beside ~2 us for ten flat arrays)."""
    n = pband0.shape[1]
    out = np.empty(3 * n)
    run = _coarse_qp if COMPILED and _beam.compiled() else _REFERENCE["_coarse_qp"]
    gap_tol = tol if gap_tol is None else gap_tol
    args = (pband0, outer, fixed, nodes_b, mid, piece, ell, table, mass_nodes, mm, tol, gap_tol,
            rel_tol, max_iter)  # fmt: skip
    y, force, u, c = out[: n // 2], out[n // 2 : n], out[n : 2 * n], out[2 * n :]
    try:
        status, it, load, top = run(*args, out)
    except ZeroDivisionError:  # a zero slack or a zero pivot: raised by both paths
        status, it, load, top = NON_FINITE, -1, float(np.max(np.abs(c))), math.nan
    return CoarseResult(y, force, u, c, float(load), int(status), int(it), float(top))
