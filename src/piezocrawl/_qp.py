"""Discretised contact problem: finds the contact topology for the exact solver.

Private module. Hermite cubic beam elements on a mesh that contains every
piece boundary; nodal heights bounded below by the ground (y_i >= 0); the
quadratic energy 1/2 int EI (y'' - kappa0)^2 + int q g y + sum m g y minimised
with the Clarabel interior-point QP solver. The duals of the bounds are the
nodal contact forces. The result is only a first guess of *where* the strip
touches: the exact piecewise-quartic solution is found afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass

import clarabel
import numpy as np
from scipy import sparse

from ._beam import PieceTable

QP_SOLVED = "Solved"
"""Clarabel's status of a QP solved to its tolerances."""
QP_INACCURATE = ("AlmostSolved",)
"""Clarabel's statuses of a QP solved to its reduced ("almost") tolerances."""


@dataclass(frozen=True)
class QPResult:
    """The discretised solution: nodal heights and contact forces, and Clarabel's
    status (read it: an inaccurate or failed QP still returns its last iterate)."""

    nodes: np.ndarray
    y: np.ndarray
    force: np.ndarray
    """Nodal contact force, N (0 at clamped nodes)."""
    status: str
    """Clarabel's solver status, e.g. 'Solved', 'AlmostSolved', 'NumericalError'."""

    @property
    def solved(self) -> bool:
        """Whether Clarabel met its full tolerances."""
        return self.status == QP_SOLVED

    @property
    def inaccurate(self) -> bool:
        """Solved only to Clarabel's reduced tolerances."""
        return self.status in QP_INACCURATE

    @property
    def failed(self) -> bool:
        """Neither solved nor almost solved (numerical error, iteration limit, ...):
        the nodal values are the last iterate, a guess at best."""
        return not (self.solved or self.inaccurate)


def mesh(tab: PieceTable, h_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes (including every piece boundary) and the piece index of each element."""
    nodes, piece = [tab.x[0]], []
    for j in range(len(tab.EI)):
        lo, hi = tab.x[j], tab.x[j + 1]
        n = max(1, int(np.ceil((hi - lo) / h_max - 1e-9)))
        nodes.extend(np.linspace(lo, hi, n + 1)[1:])
        piece.extend([j] * n)
    return np.array(nodes), np.array(piece)


def solve_qp(tab: PieceTable, clamp_left: bool, clamp_right: bool, h_max: float) -> QPResult:
    """Minimise the discretised energy on a mesh of elements at most ``h_max`` long
    with every node and element midpoint on or above the ground (and the clamped ends
    held at y = y' = 0). Read :attr:`QPResult.status`: Clarabel returns its last
    iterate also when it fails."""
    nodes, piece = mesh(tab, h_max)
    n = nodes.size
    ndof = 2 * n
    rows, cols, vals, c = _energy(tab, nodes, piece)
    # work in millimetres and in units of the largest load: O(1) numbers for the
    # interior-point method, whose tolerances are absolute
    s = 1e-3
    load = max(float(np.max(np.abs(c))), 1e-300)
    obj = 1.0 / (load * s)
    P = sparse.csc_matrix((vals * s * s * obj, (rows, cols)), shape=(ndof, ndof))
    A, n_eq, bounded = _constraints(nodes, clamp_left, clamp_right)
    cones = []
    if n_eq:
        cones.append(clarabel.ZeroConeT(n_eq))
    cones.append(clarabel.NonnegativeConeT(len(bounded) + n - 1))
    sol = _clarabel(P, c * s * obj, A, cones)
    u = np.array(sol.x) * s
    z = np.array(sol.z)[n_eq:] / (s * obj)  # duals of the scaled problem -> newtons
    force = np.zeros(n)
    force[bounded] = z[: len(bounded)]
    mid = z[len(bounded) :]
    # a midpoint force is shared by the element's two nodes
    force[:-1] += 0.5 * mid
    force[1:] += 0.5 * mid
    return QPResult(nodes, u[0::2], force, str(sol.status))


def _energy(tab: PieceTable, nodes: np.ndarray, piece: np.ndarray):
    """Upper triangle of the stiffness (rows, cols, values) and the linear term c of
    the energy 1/2 u^T K u + c^T u, u = (y_0, y'_0, y_1, y'_1, ...)."""
    n = nodes.size
    c = np.zeros(2 * n)
    EI = np.asarray(tab.EI)[piece]
    kap = np.asarray(tab.kappa)[piece]
    wq = tab.g * np.asarray(tab.q)[piece]
    ell = np.diff(nodes)
    ne = n - 1
    # element stiffness EI/l^3 [[12, 6l, -12, 6l], [., 4l^2, -6l, 2l^2], [., ., 12, -6l],
    # [., ., ., 4l^2]]: its upper triangle for every element at once
    pairs = [(0, 0), (0, 1), (0, 2), (0, 3), (1, 1), (1, 2), (1, 3), (2, 2), (2, 3), (3, 3)]
    l1, l2 = ell, ell * ell
    ones = 1 + 0 * l1
    entries = (
        np.stack(
            [12 * ones, 6 * l1, -12 * ones, 6 * l1, 4 * l2, -6 * l1, 2 * l2, 12 * ones]
            + [-6 * l1, 4 * l2],
            axis=1,
        )
        * (EI / ell**3)[:, None]
    )
    base = 2 * np.arange(ne)[:, None]
    rows = (base + np.array([a for a, _ in pairs])[None, :]).ravel()
    cols = (base + np.array([b for _, b in pairs])[None, :]).ravel()
    # consistent gravity load, and the natural curvature's -EI kappa0 (theta2 - theta1)
    load = np.stack(
        [wq * ell / 2, wq * l2 / 12 + EI * kap, wq * ell / 2, -wq * l2 / 12 - EI * kap], axis=1
    )
    np.add.at(c, (base + np.arange(4)[None, :]).ravel(), load.ravel())
    for k, m in enumerate(tab.mass):
        if m:
            c[2 * int(np.argmin(np.abs(nodes - tab.x[k])))] += tab.g * m
    return rows, cols, entries.ravel(), c


def _constraints(nodes: np.ndarray, clamp_left: bool, clamp_right: bool):
    """The constraint matrix (clamp equalities first, then -y_i <= 0 at every free node
    and at every element midpoint), the number of equalities, the bounded nodes."""
    n = nodes.size
    ndof = 2 * n
    ne = n - 1
    ell = np.diff(nodes)
    bounded = [i for i in range(n) if not ((i == 0 and clamp_left) or (i == n - 1 and clamp_right))]
    eq = []
    if clamp_left:
        eq += [0, 1]
    if clamp_right:
        eq += [ndof - 2, ndof - 1]
    a_rows = [*range(len(eq)), *range(len(eq), len(eq) + len(bounded))]
    a_cols = [*eq, *[2 * i for i in bounded]]
    a_vals = [1.0] * len(eq) + [-1.0] * len(bounded)
    # the ground also bounds every element's midpoint: without it a strongly curved
    # element can pass below the ground between two nodes that touch it
    r0 = len(eq) + len(bounded)
    mid_rows = np.repeat(r0 + np.arange(ne), 4)
    mid_cols = (2 * np.arange(ne)[:, None] + np.arange(4)[None, :]).ravel()
    mid_vals = np.stack([-0.5 + 0 * ell, -ell / 8, -0.5 + 0 * ell, ell / 8], axis=1).ravel()
    a_rows = np.concatenate([a_rows, mid_rows])
    a_cols = np.concatenate([a_cols, mid_cols])
    a_vals = np.concatenate([a_vals, mid_vals])
    A = sparse.csc_matrix((a_vals, (a_rows, a_cols)), shape=(r0 + ne, ndof))
    return A, len(eq), bounded


def _clarabel(P, q, A, cones):
    """Clarabel's solution of min 1/2 x^T P x + q^T x subject to A x + s = 0, s in cones."""
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = 1e-11
    settings.tol_gap_rel = 1e-11
    settings.tol_feas = 1e-11
    settings.max_iter = 400
    solver = clarabel.DefaultSolver(P, q, A, np.zeros(A.shape[0]), cones, settings)
    return solver.solve()
