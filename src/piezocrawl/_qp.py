"""Discretised contact problem: finds the contact topology for the exact solver.

Private module. Hermite cubic beam elements on a mesh that contains every
piece boundary; nodal heights bounded below by the ground (y_i >= 0); the
quadratic energy 1/2 int EI (y'' - kappa0)^2 + int q g y + sum m g y minimised
by an interior-point QP solver (the banded kernel of :mod:`piezocrawl._obstacle` or
Clarabel). The duals of the bounds are the nodal contact forces. The result is only
a first guess of *where* the strip touches: the exact solution is found afterwards.

For speed (issue #10) everything but the linear term is built once per robot,
payload layout, clamp and mesh (:func:`qp_structure`, cached) with one Clarabel
solver that takes each call's data. Which Clarabel settings, chosen by measuring
the whole cold solve: the solver's first, coarse QP uses lean ones
(:data:`QP_TOLERANCE`, no equilibration, no iterative refinement: about a quarter
of the time, the same proposals); the finer fallback meshes, the zero-gravity QPs
and the reference path keep Clarabel's full settings (:data:`QP_TIGHT_TOLERANCE`),
for the hard cases and for contact lists that follow the QP's last digits. (Since
2026-12-25 the first zero-gravity QP is the banded kernel's too: :func:`solve_qp`.)

The first QP is now solved by the banded kernel instead, Clarabel's lean settings
its fallback: a failed banded solve is never read as a solution, and a nearly flat
one keeps Clarabel's answer at hand for the proposals that read its last digits
(:data:`NEAR_FLAT_HEIGHT`, :class:`NearFlatQP`). bench/bench_qp.py compares them.
The banded path is one kernel call from the piece data to nodal heights and forces
(:meth:`QPStructure.solve_coarse`); the linear term's numpy assembly below is the
Clarabel paths' and the kernel's check (the same bits).

The finer meshes go to the kernel too (:data:`FINE_BANDED`, 2026-12-24: 0.3 and 1.6
ms a call against Clarabel's 5 and 43 ms at length / 200 and / 800, bench/bench_qp.py
--fine), :meth:`QPStructure.solve_fine`. Their proposals read the banded answer alone
(2026-12-24, issue #10): Clarabel's answer, kept at hand until then for the touch
points placed by the forces' weights, was 25-53 ms of every solve over 50 ms in the
10^5 stress run, and no search needs it any more (:data:`FINE_BANDED`).

Why this module is long: the three ways one QP is solved (the banded kernel,
Clarabel lean on a kept solver, Clarabel with full settings) share one cached
structure, whose assembly (mesh, stiffness, constraints, loads) is here beside them.
"""

from __future__ import annotations

import functools
import threading
from dataclasses import dataclass

import clarabel
import numpy as np
from scipy import sparse

from . import _obstacle
from ._beam import PieceTable

QP_SOLVED = "Solved"
"""Clarabel's status of a QP solved to its tolerances."""
QP_INACCURATE = ("AlmostSolved",)
"""Clarabel's statuses of a QP solved to its reduced ("almost") tolerances."""
QP_TOLERANCE = 1e-9
"""Clarabel's absolute and relative gap and feasibility tolerance on the scaled QP
(heights in mm, loads in units of the largest): the QP only proposes a topology."""
QP_MAX_ITER = 100
"""Clarabel's iteration limit (it needs 8-12 on the solver's meshes)."""
LEAN_MAX_ELEMENTS = 100
"""The finest mesh (elements over the length) solved with the lean settings first.
The solver's first QP (length / 50) is; its fallbacks (length / 200, / 800) meet
the hard cases, where the full settings resolve the picometre-high shapes of sub-volt
voltage sets better (measured on 1,500 stress configurations: 1 failure with them,
7 with the lean settings)."""
QP_TIGHT_TOLERANCE = 1e-11
"""The tolerance of the zero-gravity QPs (:meth:`QPStructure.solve_tight`)."""
QP_TIGHT_MAX_ITER = 400
"""Clarabel's iteration limit at :data:`QP_TIGHT_TOLERANCE`."""
MM = 1e-3
"""The QP's unit of length, m: heights of O(1) for the interior-point method."""
STRUCTURE_CACHE_SIZE = 32
"""How many QP structures (robot, payload layout, clamps, mesh) are kept."""
BANDED_TOLERANCE = 1e-9
"""The banded kernel's (:mod:`piezocrawl._obstacle`) absolute bound on its largest
stationarity and feasibility residuals and on the gap s'z, in the scaled QP's units."""
NEAR_FLAT_HEIGHT = 1e-6
"""m: a banded solution lower than this everywhere keeps Clarabel's lean QP at hand
(:class:`NearFlatQP`). Such a strip lies within the QP's noise of the ground, a touch
point read as two nodes' force-weighted mean follows the solver's last digits, and
the certified digits follow it (regression set configuration 222, 75 nm high: 5.7e-13
N off the record from the banded proposal, past the set's tolerance; all higher ones
within it). 21 % of bench_solve's sets; none of those needs Clarabel's answer."""
BANDED_MAX_ITER = 60
"""The banded method's iteration limit (it needs 10-25 on the solver's first mesh);
past it Clarabel solves the QP."""
FINE_BANDED = True
"""Whether the finer meshes (more than :data:`LEAN_MAX_ELEMENTS` elements) at gravity go
to the banded kernel too (:meth:`QPStructure.solve_fine`), Clarabel's full settings its
fallback where the kernel reports a failure. Measured 2026-12-24 (docs/speed.md): 0.3-2
ms a call against Clarabel's 5-60 ms. Where Clarabel solves them (not AlmostSolved) the
proposals' contact kinds and flats agree in all but 5 of 250 (bench_qp --fine --n 300);
a touch point's force-weighted position follows each solver's own split of the
redundant node and midpoint multipliers, and so does the path of the hardest searches.
So for a day (2026-12-24) such a proposal read Clarabel's full settings' answer,
kept at hand (at most 200 iterations): 25-53 ms of each of the 8 solves over 50 ms in
the 10^5 stress run. No search needs it any more (the second search without the stall
test, its remembered proposals, CLOSE at a free end): read off the banded answer alone,
the 122 hard stress cases all certify, in 1429 ms against 2554 (docs/speed.md). A
converged finer banded answer is a plain :class:`QPResult`, near flat or not;
:class:`NearFlatQP` is the first mesh's."""
FINE_BANDED_TOLERANCE = 1e-9
"""The banded kernel's bound on the finer meshes' feasibility residual, and on their
stationarity residual beside :data:`FINE_BANDED_ROUNDING`'s floor (scaled units)."""
FINE_BANDED_GAP_TOLERANCE = 1e-12
"""The banded kernel's bound on the gap s'z on the finer meshes: at 1e-9 the nodes
next to a contact keep multipliers above the proposal's force noise and a flat's
proposed end moves by a node (#61005 at length / 200); from 1e-11 down the flats are
Clarabel's."""
FINE_BANDED_ROUNDING = 1e-13
"""Relative: the finer meshes' stationarity bound is :data:`FINE_BANDED_TOLERANCE` plus
this times max_i sum_j |P_ij| |u_j|, about 450 eps times the terms whose rounding the
residual carries (P grows as the element length^-3: at length / 800 eps times them is
1e-8 to 5e-7, past any absolute bound of 1e-9, and the kernel failed on 228 of 289
bench_qp QPs without it)."""
FINE_BANDED_MAX_ITER = 80
"""The banded method's iteration limit on the finer meshes (it needs 13-31); past it
Clarabel's full settings solve the QP, as with :data:`FINE_BANDED` off."""


@dataclass(frozen=True)
class QPResult:
    """The discretised solution: nodal heights and contact forces, and Clarabel's
    status (read it: an inaccurate or failed QP still returns its last iterate)."""

    nodes: np.ndarray
    y: np.ndarray
    force: np.ndarray
    """Nodal contact force, N (0 at clamped nodes)."""
    status: str
    """Clarabel's solver status, e.g. 'Solved', 'AlmostSolved', 'NumericalError'
    ('Solved' also when the banded solver solved it)."""
    method: str = "clarabel"
    """Which solver's answer this is: 'banded' (:mod:`piezocrawl._obstacle`) or
    'clarabel'."""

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


class NearFlatQP:
    """The first QP's answer where the banded kernel converged on a strip lower than
    :data:`NEAR_FLAT_HEIGHT`: the banded heights and forces (``banded_y``,
    ``banded_force``) for the proposal, and Clarabel's lean answer of the same QP (its
    full settings at g = 0: the former answer there), solved only when first asked
    for, as :attr:`y`, :attr:`force` and :attr:`clarabel`.

    Why both: near the ground the two solvers' answers differ in their last digits,
    and a proposal that reads them (a touch point at two nodes' force-weighted mean)
    hands Newton a start a few nm off, whose certified digits then differ past the
    regression set's 1e-12 (configurations 222, 238, 261, 277, 279, 296 and 314).
    Every other proposal is the same from either: the contact flags and the flats'
    node ends agreed on all 43 near-flat QPs of the regression set and on 159 of
    bench_solve.py's sets (seeds 0 and 1); :func:`piezocrawl._proposal.topology_from_qp`
    reads the banded answer and asks for Clarabel's only where a point needs the
    weights. A caller that reads :attr:`y` or :attr:`force` (the foundation's start)
    gets Clarabel's answer, as before. ``status`` is the banded kernel's ('Solved'),
    which is what the solver labels its start with before the proposal is read.
    The finer meshes' converged banded answers are plain :class:`QPResult` (no search
    needs Clarabel's there: :data:`FINE_BANDED`).
    """

    status = QP_SOLVED
    solved, inaccurate, failed = True, False, False

    def __init__(self, nodes: np.ndarray, y: np.ndarray, force: np.ndarray, lean_qp):
        self.nodes, self.banded_y, self.banded_force = nodes, y, force
        self._lean_qp = lean_qp
        self._clarabel: QPResult | None = None

    @property
    def clarabel(self) -> QPResult:
        """Clarabel's lean answer of the same QP (its full settings at g = 0), solved
        on first access, then kept."""
        if self._clarabel is None:
            self._clarabel = self._lean_qp()
        return self._clarabel

    @property
    def y(self) -> np.ndarray:
        """Clarabel's nodal heights, m."""
        return self.clarabel.y

    @property
    def force(self) -> np.ndarray:
        """Clarabel's nodal contact forces, N."""
        return self.clarabel.force

    @property
    def method(self) -> str:
        """'banded' until Clarabel's answer was asked for, then that answer's."""
        return "banded" if self._clarabel is None else self._clarabel.method


def mesh(tab: PieceTable, h_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes (including every piece boundary) and the piece index of each element."""
    return _mesh(tab.x, h_max)


def _mesh(x, h_max: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`mesh` of the piece boundaries ``x``."""
    # np.linspace(lo, hi, n + 1)[1:] of every piece at once, bit for bit: k (hi - lo) / n
    # + lo for k = 1 .. n, the last node hi itself
    lo, hi = np.asarray(x[:-1], dtype=float), np.asarray(x[1:], dtype=float)
    n = np.maximum(1, np.ceil((hi - lo) / h_max - 1e-9).astype(int))
    piece = np.repeat(np.arange(lo.size), n)
    first = np.cumsum(n) - n  # each piece's first element
    k = np.arange(piece.size) - first[piece] + 1
    inner = k * ((hi - lo) / n)[piece] + lo[piece]
    inner[np.cumsum(n) - 1] = hi
    return np.concatenate([[float(x[0])], inner]), piece


def solve_qp(
    tab: PieceTable,
    clamp_left: bool,
    clamp_right: bool,
    h_max: float,
    *,
    reference=False,
    banded=True,
) -> QPResult:
    """Minimise the discretised energy on a mesh of elements at most ``h_max`` long
    with every node and element midpoint on or above the ground (and the clamped ends
    held at y = y' = 0). Read :attr:`QPResult.status`: Clarabel returns its last
    iterate also when it fails.

    Everything but the linear term (the stiffness, the constraints, Clarabel's solver
    and its KKT factorisation's symbolic part) depends only on the piece boundaries,
    EI, the clamps and the mesh size, and is reused from :func:`qp_structure`.
    Meshes of at most :data:`LEAN_MAX_ELEMENTS` elements (the solver's first QP) are
    solved by the banded interior-point kernel (:meth:`QPStructure.solve_coarse`,
    :mod:`piezocrawl._obstacle`), and by Clarabel with the lean settings when that
    reports a failure (or with ``banded=False``: the benchmark's comparison); where
    the strip lies lower than :data:`NEAR_FLAT_HEIGHT` the result is a
    :class:`NearFlatQP`, Clarabel's lean answer (its full settings at g = 0) solved
    when it is read; finer ones at zero gravity by Clarabel with the full settings
    (:meth:`QPStructure.solve_tight`; a fine QP those fail is retried lean), and, with
    :data:`FINE_BANDED` on, the finer ones at gravity by the kernel first
    (:meth:`QPStructure.solve_fine`), its converged answer read alone (Clarabel's full
    settings where it reports a failure). The first QP at zero gravity is the kernel's
    as well (2026-12-25), Clarabel's full settings where it fails: stress cases that
    lie on the ground carrying no force made Clarabel creep to its limit there (400
    iterations, 25-50 ms; the kernel: 12-19 iterations, ~0.1 ms).
    ``reference=True`` builds everything afresh and solves with the full settings:
    the QP as it was before the cache, the reference the benchmark
    (bench/bench_qp.py) measures against.
    """
    fine = finer_mesh(tab, h_max)
    h_max = h_max if reference else element_size(tab, h_max)
    if reference:
        st = QPStructure(tab.x, tab.EI, clamp_left, clamp_right, h_max)
    else:
        st = qp_structure(tab.x, tab.EI, clamp_left, clamp_right, h_max)
    lean = not (reference or tab.g == 0.0 or fine)
    if banded and not (reference or (tab.g == 0.0 and fine)) and (FINE_BANDED or not fine):
        # the whole QP in one kernel call, the linear term included
        ip = st.solve_fine(tab) if fine else st.solve_coarse(tab)
        if ip.load == 0.0:
            return _lying_flat(st)
        if ip.converged and (fine or ip.top >= NEAR_FLAT_HEIGHT):
            return QPResult(st.nodes, ip.y, ip.force, QP_SOLVED, "banded")
        if ip.converged:  # nearly flat: Clarabel's answer kept at hand, on demand
            lean_qp = functools.partial(_clarabel_result, st, ip.c, ip.load, lean, False)
            return NearFlatQP(st.nodes, ip.y, ip.force, lean_qp)
        c, load = ip.c, ip.load  # never a failed solve as a solution
    else:
        c = st.linear_term(tab)
        load = float(np.max(np.abs(c)))
    if load == 0.0:
        return _lying_flat(st)
    return _clarabel_result(st, c, load, lean, fine and not reference)


def finer_mesh(tab: PieceTable, h_max: float) -> bool:
    """Whether the QP of elements at most ``h_max`` long is one of the finer (fallback)
    meshes: more than :data:`LEAN_MAX_ELEMENTS` of that size over the strip. (Its
    elements can be smaller, :func:`element_size`: a 40-actuator strip's first mesh,
    length / 50, has 200 elements and is still the first.)"""
    return (tab.x[-1] - tab.x[0]) / h_max > LEAN_MAX_ELEMENTS


def _clarabel_result(st: QPStructure, c: np.ndarray, load: float, lean: bool, retry: bool):
    """Clarabel's solution of the QP of ``st`` with the linear term ``c`` (its largest
    magnitude ``load`` > 0): the lean settings on the kept solver if ``lean``, else
    the full ones (:meth:`QPStructure.solve_tight`), retried lean if ``retry`` and
    they fail."""
    # work in millimetres and in units of the largest load: O(1) numbers for the
    # interior-point method, whose tolerances are absolute
    obj = 1.0 / (load * MM)
    if lean:
        u, z, status = _lean_clarabel(st, obj, c)
    else:
        u, z, status = _clarabel(st.solve_tight(obj, c * MM * obj), st.n_eq)
        if retry and status not in (QP_SOLVED, *QP_INACCURATE):
            # equilibration fails the badly scaled fine QPs of large voltages
            # (InsufficientProgress at length/800): the lean settings solve them
            u, z, status = _lean_clarabel(st, obj, c)
    return _answer(st, obj, u, z, status)


def _answer(st: QPStructure, obj: float, u: np.ndarray, z: np.ndarray, status: str):
    """The :class:`QPResult` of Clarabel's scaled solution (dofs ``u``, the bounds'
    duals ``z``) of the QP of ``st`` scaled by ``obj``."""
    u = u * MM
    z = z / (MM * obj)  # duals of the scaled problem -> newtons
    n = st.nodes.size
    force = np.zeros(n)
    force[st.bounded] = z[: st.bounded.size]
    mid = z[st.bounded.size :]
    # a midpoint force is shared by the element's two nodes
    force[:-1] += 0.5 * mid
    force[1:] += 0.5 * mid
    return QPResult(st.nodes, u[0::2], force, status)


ELEMENTS_PER_STRETCH = 5
"""Elements the QP puts at least on the strip's longest stretch of uniform pieces (EI,
kappa0, q alike: an actuator, or neighbours at one voltage). Length / 50 puts two on
each 10 cm actuator of a 40-actuator strip: flats narrower than three elements read as
touch points, each widened by a Newton solve of its own (6.6 topologies per cold
solve; 3.3 with five elements per actuator, bench_actuators.py). A strip of at most
ten such stretches keeps length / 50 (the presets, the regression set)."""


def element_size(tab: PieceTable, h_max: float) -> float:
    """The QP's element size: ``h_max``, or the longest uniform stretch of ``tab``
    over :data:`ELEMENTS_PER_STRETCH` where that is smaller (on the banded kernel
    still, where ``h_max`` is coarse: :data:`LEAN_MAX_ELEMENTS`)."""
    x, ei, ka, q = tab.x, tab.EI, tab.kappa, tab.q
    if (x[-1] - x[0]) / len(ei) >= ELEMENTS_PER_STRETCH * h_max:
        return h_max  # the longest stretch is at least the mean piece: the common case
    longest, start = 0.0, x[0]
    for k in range(1, len(ei)):
        if ei[k] != ei[k - 1] or ka[k] != ka[k - 1] or q[k] != q[k - 1]:
            longest, start = max(longest, x[k] - start), x[k]
    longest = max(longest, x[-1] - start)
    return min(h_max, longest / ELEMENTS_PER_STRETCH)


def _lying_flat(st: QPStructure) -> QPResult:
    """No load at all (no gravity, no natural curvature): the energy is
    1/2 int EI y''^2 >= 0, and the straight strip on the ground, y = 0, reaches its
    minimum with no ground force; Clarabel would see a QP scaled by 1/0."""
    zero = np.zeros(st.nodes.size)
    return QPResult(st.nodes, zero, zero.copy(), QP_SOLVED)


def _clarabel(sol, n_eq: int):
    """Clarabel's solution as (dofs, the bounds' duals, status)."""
    return np.array(sol.x), np.array(sol.z)[n_eq:], str(sol.status)


def _lean_clarabel(st: QPStructure, obj: float, c: np.ndarray):
    """:func:`_clarabel` of the structure's kept solver (the lean settings)."""
    return _clarabel(st.solve(st.stiffness * (MM * MM * obj), c * (MM * obj)), st.n_eq)


class QPStructure:
    """What the QP of one mesh keeps from call to call: the mesh, the stiffness's
    upper triangle (unscaled, in CSC order), the constraints, the linear term's
    assembly, and one Clarabel solver whose data :meth:`solve` updates.

    Built by :func:`qp_structure`, which caches it by everything it depends on.
    """

    def __init__(self, x, EI, clamp_left: bool, clamp_right: bool, h_max: float):
        self.nodes, self.piece = _mesh(x, h_max)
        n = self.nodes.size
        self._EI = np.array(EI, dtype=float)[self.piece]  # per element, a copy
        self._clamps = bool(clamp_left), bool(clamp_right)
        self.n_eq = 2 * (int(clamp_left) + int(clamp_right))
        """The clamps' equalities, the first rows of :attr:`A`."""
        self.bounded = np.arange(int(clamp_left), n - int(clamp_right))
        """The nodes the ground bounds (every node a clamp does not hold)."""
        self._ell = np.diff(self.nodes)
        self._mass_nodes = np.argmin(np.abs(self.nodes[None, :] - np.asarray(x)[:, None]), axis=1)
        # the banded solver's view of the same QP, built apart from the sparse one
        self.element_stiffness = _obstacle.element_stiffness(np.diff(self.nodes), self._EI)
        """The Hermite element stiffnesses, N m per dof^2, shape (elements, 4, 4)."""
        self.fixed = np.zeros(2 * n, dtype=bool)
        """The dofs a clamp holds at 0."""
        self.fixed[:2] = clamp_left
        self.fixed[-2:] = clamp_right
        self.rows = _obstacle.constraint_rows(self.nodes, self.bounded)
        """The ground bounds as :func:`piezocrawl._obstacle.constraint_rows` gives them."""
        self._band = _obstacle.stiffness_band(self.element_stiffness, self.fixed, self.rows[1])
        self._piece = np.ascontiguousarray(self.piece, dtype=np.int64)
        self._mass_nodes = np.ascontiguousarray(self._mass_nodes, dtype=np.int64)
        self._solver = None
        self._lock = threading.Lock()

    @functools.cached_property
    def _sparse(self) -> tuple:
        """Clarabel's view of the QP, built on its first use (2026-12-25, issue #10: the
        banded kernel solves the first QP, so most structures never need it; a structure
        with it took 0.32 ms to build, 0.074 without): the stiffness's upper triangle
        as triplets and as a CSC pattern, the constraint matrix and the cones."""
        rows, cols, vals = stiffness(self._EI, self.nodes)
        n = self.nodes.size
        P = sparse.csc_matrix((vals, (rows, cols)), shape=(2 * n, 2 * n))
        P.sum_duplicates()
        P.sort_indices()
        P.data.setflags(write=False)  # read by :attr:`stiffness`, copied by _with_values
        A, n_eq, _ = _constraints(self.nodes, *self._clamps)
        cones = [clarabel.ZeroConeT(n_eq)] if n_eq else []
        cones.append(clarabel.NonnegativeConeT(A.shape[0] - n_eq))
        return (rows, cols, vals), P, A, cones

    @property
    def stiffness(self) -> np.ndarray:
        """The stiffness's values in Clarabel's (CSC) order, N m per dof^2."""
        return self._sparse[1].data

    @property
    def A(self) -> sparse.csc_matrix:
        """The constraint matrix (:func:`_constraints`)."""
        return self._sparse[2]

    @property
    def cones(self) -> list:
        """Clarabel's cones of :attr:`A`'s rows."""
        return self._sparse[3]

    def linear_term(self, tab: PieceTable) -> np.ndarray:
        """c of the energy 1/2 u^T K u + c^T u: the consistent gravity load, the
        natural curvature's -EI kappa0 (theta2 - theta1) and the point masses' weights."""
        wq = (tab.g * np.array(tab.q))[self.piece]
        ek = (np.array(tab.EI) * np.array(tab.kappa))[self.piece]
        wl = wq * self._ell
        shear, moment = wl / 2, wl * self._ell / 12 + ek
        # each node's two elements in the order a bincount over the elements' entries
        # adds them (the left one first, onto 0.0): the bits of the former assembly
        c = np.zeros(2 * self.nodes.size)
        cy, ct = c[0::2], c[1::2]
        cy[1:] += shear
        cy[:-1] += shear
        ct[1:] -= moment
        ct[:-1] += moment
        if any(tab.mass):
            np.add.at(c, 2 * self._mass_nodes, tab.g * np.array(tab.mass))
        return c

    def solve(self, P_values: np.ndarray, q: np.ndarray):
        """Clarabel's solution of min 1/2 x^T P x + q^T x, A x + s = 0, s in the cones,
        P with this structure's pattern. The kept solver takes the new data (its
        symbolic factorisation reused); a call while another thread holds it gets a
        solver of its own."""
        if not self._lock.acquire(blocking=False):
            return _new_solver(self._with_values(P_values), q, self.A, self.cones).solve()
        try:
            if self._solver is None:
                self._solver = _new_solver(self._with_values(P_values), q, self.A, self.cones)
            else:
                self._solver.update(P=P_values, q=q)
            return self._solver.solve()
        finally:
            self._lock.release()

    def solve_banded(self, scale: float, q: np.ndarray) -> _obstacle.ObstacleResult:
        """The banded interior-point solution (:mod:`piezocrawl._obstacle`) of
        min 1/2 u^T (``scale`` K) u + q^T u subject to the ground bounds and the clamps;
        read its status: only a converged one is a solution."""
        nodes_b, mid = self.rows
        return _obstacle.solve_obstacle(
            self.element_stiffness * scale,
            self.fixed,
            nodes_b,
            mid,
            q,
            BANDED_TOLERANCE,
            BANDED_MAX_ITER,
        )

    def solve_coarse(
        self,
        tab: PieceTable,
        tol: float | None = None,
        max_iter: int | None = None,
        gap_tol: float | None = None,
        rel_tol: float = 0.0,
    ) -> _obstacle.CoarseResult:
        """The banded interior-point solution of the QP of ``tab``'s loads in one kernel
        call (:func:`piezocrawl._obstacle.coarse_qp`: the linear term, the scaling of
        :func:`solve_qp` and the answer in metres and newtons); read its status and
        ``load`` (0: nothing loads the strip, nothing was solved)."""
        tol = BANDED_TOLERANCE if tol is None else tol
        max_iter = BANDED_MAX_ITER if max_iter is None else max_iter
        nodes_b, mid = self.rows
        pband, outer = self._band
        return _obstacle.coarse_qp(
            pband, outer, self.fixed, nodes_b, mid, self._piece, self._ell, tab.kernel_table,
            self._mass_nodes, MM, tol, max_iter, gap_tol, rel_tol,
        )  # fmt: skip

    def solve_fine(self, tab: PieceTable) -> _obstacle.CoarseResult:
        """:meth:`solve_coarse` at the finer meshes' tolerances (:data:`FINE_BANDED_TOLERANCE`,
        :data:`FINE_BANDED_GAP_TOLERANCE`, :data:`FINE_BANDED_ROUNDING`,
        :data:`FINE_BANDED_MAX_ITER`)."""
        return self.solve_coarse(tab, FINE_BANDED_TOLERANCE, FINE_BANDED_MAX_ITER,
                                 FINE_BANDED_GAP_TOLERANCE, FINE_BANDED_ROUNDING)  # fmt: skip

    def solve_tight(self, obj: float, q: np.ndarray):
        """:meth:`solve` with Clarabel's full settings (:data:`QP_TIGHT_TOLERANCE`,
        equilibration, iterative refinement) on a solver of its own, the stiffness
        times MM^2 ``obj`` assembled element by element, for the finer QPs at zero
        gravity, the first one where the banded kernel fails, and a zero-gravity
        search's second try (``solver._clarabel_search``).

        Without gravity the strip's contacts are tangential: the parts of it that lie
        on the ground carry no force, so a zero-force flat region and none at all are
        the same equilibrium, and which one the search reports follows the QP's last
        digits. Until 2026-12-25 every zero-gravity QP was this one, and the regression
        set's contact lists (tests/data/regression.json) followed its digits; since the
        first QP is the banded kernel's, five of them were amended (a flat where the
        strip lies on the ground without force, where none was reported; heights,
        forces and clamp reactions unchanged, the header says so)."""
        (rows, cols, vals), pattern = self._sparse[:2]
        P = sparse.csc_matrix((vals * MM * MM * obj, (rows, cols)), shape=pattern.shape)
        return _new_solver(P, q, self.A, self.cones, tight=True).solve()

    def _with_values(self, values: np.ndarray) -> sparse.csc_matrix:
        P = self._sparse[1].copy()
        P.data = np.array(values, dtype=float)
        return P


@functools.lru_cache(maxsize=STRUCTURE_CACHE_SIZE)
def qp_structure(x: tuple, EI: tuple, clamp_left: bool, clamp_right: bool, h_max: float):
    """The :class:`QPStructure` of a mesh, cached by everything it depends on (the piece
    boundaries, which include every point mass's position, EI, the clamps and the
    element size), so a different robot, payload layout, clamp or mesh never reuses
    another's. At most :data:`STRUCTURE_CACHE_SIZE` are kept, least recently used
    dropped."""
    return QPStructure(x, EI, clamp_left, clamp_right, h_max)


def stiffness(EI: np.ndarray, nodes: np.ndarray):
    """Upper triangle (rows, cols, values) of the stiffness of u = (y_0, y'_0, y_1, ...),
    EI given per element."""
    ell = np.diff(nodes)
    ne = ell.size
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
    return rows, cols, entries.ravel()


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


def _new_solver(P, q, A, cones, tight: bool = False):
    """A Clarabel solver of min 1/2 x^T P x + q^T x subject to A x + s = 0, s in cones,
    with the QP's settings (:data:`QP_TOLERANCE`, no equilibration, no iterative
    refinement) or, if ``tight``, Clarabel's defaults at :data:`QP_TIGHT_TOLERANCE`."""
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    tol = QP_TIGHT_TOLERANCE if tight else QP_TOLERANCE
    settings.tol_gap_abs = tol
    settings.tol_gap_rel = tol
    settings.tol_feas = tol
    settings.max_iter = QP_TIGHT_MAX_ITER if tight else QP_MAX_ITER
    # the kept solver takes new data (QPStructure.solve): Clarabel refuses updates once
    # its presolve has changed a problem (it would only drop infinite bounds: none here)
    settings.presolve_enable = False
    if not tight:
        # measured on the solver's meshes: equilibration costs iterations and spoils
        # the fine meshes (InsufficientProgress at length/800); iterative refinement
        # costs a third of each iteration and changes no proposal
        settings.equilibrate_enable = False
        settings.iterative_refinement_enable = False
    return clarabel.DefaultSolver(P, q, A, np.zeros(A.shape[0]), cones, settings)
