"""The discretised Winkler-foundation problem: a Hermite-cubic mesh, the foundation's
energy integrated exactly on each element's pressed part, and the damped Newton that
minimises it (private; :mod:`piezocrawl._foundation` is the driver and documents the
method, its error bound and its limits).

The discrete energy of the nodal heights and slopes u is

    E(u) = 1/2 u'Ku + c'u + 1/2 k_w sum_e l_e int_0^1 (y_e(t)^-)^2 dt,

K the Hermite bending stiffness, c the consistent loads (weights, payloads and the
natural curvature's -EI kappa0 [theta]), y_e the element's cubic in t in [0, 1]. An
element's Bernstein coefficients bound its cubic: all negative, it is fully pressed;
all >= 0, lifted; otherwise its roots (a safeguarded Newton on each monotone stretch,
to a few ulps) cut it into pressed and lifted stretches, on which the monomial moments
of t^0..t^6 give the element's energy, gradient and Hessian exactly (the integrand
vanishes at a root, so a moving root adds nothing to either). Everything is numpy on
arrays, plain floats only for the few elements a root cuts: no compiled code.

Why this module is long: it is one idea, the discrete problem and its solver, whose
parts (the mesh data, the exact pressed moments, the energy and its derivatives, the
banded step, the Newton with its line search and stopping rules, and the pressure field
of a solution) are read together; the driver and the result live in
:mod:`piezocrawl._foundation`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.linalg.lapack import dpbsv

__all__ = [
    "FULL",
    "MAX_NEWTON",
    "MeshSolution",
    "PressureField",
    "WinklerMesh",
    "bonded_solution",
    "build_mesh",
    "coefficients",
    "cubic",
    "full_gradient",
    "newton",
    "pressed_moments",
    "pressed_stretches",
    "refined",
    "residual",
]

MAX_NEWTON = 400
"""Newton steps allowed per mesh; past it the solve fails (status 3)."""
STEP_TOLERANCE = 1e-10
"""Newton stops after a full step that moves no height by more than this fraction of
the height scale (the largest |y|, at least the uniform sink q g / k_w)."""
ROUND_OFF_STEP = 1e-7
"""A step below this fraction of the heights that is no longer contracting
(:data:`STAGNATION`) is round-off: Newton has converged (:func:`_newton`)."""
STAGNATION = 0.9
"""A step at least this fraction of the one before is no longer contracting."""
RIGID_CONDITION = 1e-9
"""A free strip's pressed set pins its rigid-body modes when the determinant of its
second-moment matrix exceeds this fraction of the whole strip's scale (length^4)."""
LINE_STEPS = 30
"""Regula-falsi steps of the line search (:func:`_line_search`)."""
ROOT_STEPS = 80
# Hermite basis on t in [0, 1], dofs (y_i, l y'_i, y_i+1, l y'_i+1): rows are the
# monomial coefficients (1, t, t^2, t^3) of each basis function
_BASIS = np.array(
    [[1.0, 0.0, -3.0, 2.0], [0.0, 1.0, -2.0, 1.0], [0.0, 0.0, 3.0, -2.0], [0.0, 0.0, -1.0, 1.0]]
)
_HANKEL = np.add.outer(np.arange(4), np.arange(4))  # M[i, j] = moment of t^(i+j)
_MOMENT_FORMS = np.einsum(
    "jp,spq,kq->sjk", _BASIS, (_HANKEL == np.arange(7)[:, None, None]).astype(float), _BASIS
).reshape(7, 16)
"""B H_p B' for p = 0..6 (H_p[i, j] = 1 where i + j = p), flattened: the foundation's
element Hessian per unit pressed moment of t^p, before the dofs' scaling."""


@dataclass(frozen=True)
class WinklerMesh:
    """One mesh's data: nodes, element lengths, EI and kappa0 per element, the linear
    term c of E = 1/2 u'Ku + c'u + foundation, the element stiffnesses, fixed dofs."""

    nodes: np.ndarray
    ell: np.ndarray
    EI: np.ndarray
    kappa: np.ndarray
    load: np.ndarray
    stiffness: np.ndarray
    fixed: np.ndarray
    kw: float
    dof_scale: np.ndarray
    """(ne, 4): (1, l, 1, l): the element's dofs (y_i, y'_i, y_i+1, y'_i+1) times this
    are those of the basis :data:`_BASIS` in t."""
    outer_scale: np.ndarray
    """(ne, 4, 4): k_w l dof_scale_j dof_scale_k, the foundation blocks' scale."""
    reference: np.ndarray | None
    """The stress-free shape (y'' = kappa0, in the cubics' space) held by a single
    clamp, or None: bending is computed as K (u - reference), and :attr:`load` then
    leaves out the natural curvature's part, since K reference + that part is 0 in
    exact arithmetic. The large cancelling terms of a curled strip (EI y / h^3 against
    loads of EI kappa0 / h) never meet in floats: a clamped strip's forces keep their
    digits however small they are."""

    @property
    def n_dof(self) -> int:
        return 2 * self.nodes.size


def build_mesh(tab, nodes, piece, clamp_left, clamp_right, kw) -> WinklerMesh:
    """The mesh ``nodes`` (element ``piece`` indices into the table ``tab``)."""
    ell = np.diff(nodes)
    EI = np.asarray(tab.EI)[piece]
    kappa = np.asarray(tab.kappa)[piece]
    w = tab.g * np.asarray(tab.q)[piece] * ell  # each element's weight
    ek = EI * kappa
    c = np.zeros(2 * nodes.size)
    c[0:-2:2] += w / 2
    c[2::2] += w / 2
    reference = _stress_free(nodes, kappa, clamp_left, clamp_right)
    if reference is not None:
        ek = 0.0 * ek  # K reference cancels it (the reference's docstring)
    c[1:-2:2] += w * ell / 12 + ek  # -int EI kappa0 N'' for the slope dofs
    c[3::2] -= w * ell / 12 + ek
    mass_nodes = np.searchsorted(nodes, np.asarray(tab.x))
    np.add.at(c, 2 * mass_nodes, tab.g * np.asarray(tab.mass))
    l1, l2 = ell, ell * ell
    one = np.ones_like(ell)
    K = (
        np.stack(
            [
                np.stack([12 * one, 6 * l1, -12 * one, 6 * l1], axis=1),
                np.stack([6 * l1, 4 * l2, -6 * l1, 2 * l2], axis=1),
                np.stack([-12 * one, -6 * l1, 12 * one, -6 * l1], axis=1),
                np.stack([6 * l1, 2 * l2, -6 * l1, 4 * l2], axis=1),
            ],
            axis=1,
        )
        * (EI / ell**3)[:, None, None]
    )
    fixed = np.zeros(2 * nodes.size, dtype=bool)
    fixed[:2] = clamp_left
    fixed[-2:] = clamp_right
    scale = np.stack([one, ell, one, ell], axis=1)
    outer = (kw * ell)[:, None, None] * scale[:, :, None] * scale[:, None, :]
    return WinklerMesh(nodes, ell, EI, kappa, c, K, fixed, kw, scale, outer, reference)


def _stress_free(nodes, kappa, clamp_left: bool, clamp_right: bool) -> np.ndarray:
    """The dofs of y'' = kappa0 with y = y' = 0 at the one clamped end (None without a
    clamp or with two: no stress-free shape then satisfies the clamps, and a free
    strip's rigid position is unknown)."""
    if clamp_left == clamp_right:
        return None
    ell = np.diff(nodes)
    theta = np.concatenate([[0.0], np.cumsum(kappa * ell)])
    y = np.concatenate([[0.0], np.cumsum(theta[:-1] * ell + 0.5 * kappa * ell * ell)])
    if clamp_right:  # the same shape moved rigidly onto the right clamp
        y = y - y[-1] - theta[-1] * (nodes - nodes[-1])
        theta = theta - theta[-1]
        y[-1] = theta[-1] = 0.0
    out = np.empty(2 * nodes.size)
    out[0::2], out[1::2] = y, theta
    return out


def coefficients(m: WinklerMesh, u: np.ndarray) -> np.ndarray:
    """Each element's cubic y(t) = a0 + a1 t + a2 t^2 + a3 t^3, t in [0, 1], (ne, 4)."""
    return (element_dofs(u) * m.dof_scale) @ _BASIS


def element_dofs(u: np.ndarray) -> np.ndarray:
    """(ne, 4): every element's dofs (y_i, y'_i, y_i+1, y'_i+1)."""
    return np.stack([u[0:-2:2], u[1:-2:2], u[2::2], u[3::2]], axis=1)


def _foundation_blocks(m: WinklerMesh, mom: np.ndarray) -> np.ndarray:
    """The foundation's element Hessians k_w l D M D' (D = diag(dof_scale) _BASIS, M the
    pressed moments of t^(i+j)), as sum_p mom_p (k_w l S B H_p B' S): one product with
    the constant :data:`_MOMENT_FORMS`."""
    return (mom @ _MOMENT_FORMS).reshape(-1, 4, 4) * m.outer_scale


def cubic(a: np.ndarray, t: np.ndarray) -> np.ndarray:
    return ((a[..., 3] * t + a[..., 2]) * t + a[..., 1]) * t + a[..., 0]


def _element_stretches(c0: float, c1: float, c2: float, c3: float) -> list:
    """The stretches [t0, t1] of [0, 1] where the cubic c0 + c1 t + c2 t^2 + c3 t^3 is
    below 0, in order: its stationary points split [0, 1] into monotone stretches,
    each sign change there is a root (:func:`_root`), and y keeps its sign between
    neighbouring cuts. Plain floats: only the few elements a root may cut ask."""

    def y(t):
        return ((c3 * t + c2) * t + c1) * t + c0

    A, B, C = 3 * c3, 2 * c2, c1  # y' = A t^2 + B t + C
    stat = []
    if A != 0.0:
        disc = B * B - 4 * A * C
        if disc > 0:
            q = -0.5 * (B + math.copysign(math.sqrt(disc), B))
            stat = [q / A] + ([C / q] if q != 0.0 else [])
    elif B != 0.0:
        stat = [-C / B]
    ends = [0.0, *sorted(t for t in stat if 0.0 < t < 1.0), 1.0]
    cuts = [0.0]
    for lo, hi in zip(ends[:-1], ends[1:], strict=True):
        flo, fhi = y(lo), y(hi)
        if (flo < 0) != (fhi < 0):
            cuts.append(_root(y, (c1, 2 * c2, 3 * c3), lo, hi, flo < 0))
    cuts.append(1.0)
    out = []
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        if b > a and y(0.5 * (a + b)) < 0:
            if out and out[-1][1] == a:  # a root at a zero of y' (y touches 0): one stretch
                a = out.pop()[0]
            out.append((a, b))
    return out


def _root(y, d, lo: float, hi: float, neg_lo: bool) -> float:
    """The root of ``y`` (a cubic, monotone on [lo, hi], its sign there changing;
    ``d``: y' = d0 + d1 t + d2 t^2): Newton inside the bracket, bisection when a step
    leaves it, until a step is a few ulps (3-6 Newton steps)."""
    t = 0.5 * (lo + hi)
    for _ in range(ROOT_STEPS):
        f = y(t)
        if f == 0.0:
            return t
        if (f < 0) == neg_lo:
            lo = t
        else:
            hi = t
        df = (d[2] * t + d[1]) * t + d[0]
        step = t - f / df if df != 0.0 else math.nan
        new = step if lo < step < hi else 0.5 * (lo + hi)
        if abs(new - t) <= 4e-16 or hi - lo <= 4e-16:
            return new
        t = new
    return t


FULL = 1.0 / np.arange(1.0, 8.0)
"""int_0^1 t^p dt, p = 0..6: a fully pressed element's moments."""
_BERNSTEIN = np.array(
    [[1.0, 1.0, 1.0, 1.0], [0.0, 1 / 3, 2 / 3, 1.0], [0.0, 0.0, 1 / 3, 1.0], [0.0, 0.0, 0.0, 1.0]]
)
"""Monomial (rows) to Bernstein coefficients (columns) of a cubic on [0, 1]."""


def pressed_moments(a: np.ndarray) -> np.ndarray:
    """int over the pressed part of [0, 1] of t^p, p = 0..6, per element (ne, 7). The
    cubic lies in the hull of its Bernstein coefficients: all < 0, the element is fully
    pressed; all >= 0, lifted; only the others are cut at their roots
    (:func:`_element_stretches`)."""
    b = a @ _BERNSTEIN
    neg = b < 0
    full = neg.all(axis=1)
    mom = np.where(full[:, None], FULL[None, :], 0.0)
    for e in np.flatnonzero(neg.any(axis=1) & ~full).tolist():
        row = [0.0] * 7
        for t0, t1 in _element_stretches(*a[e].tolist()):
            p0 = p1 = 1.0
            for p in range(7):
                p0, p1 = p0 * t0, p1 * t1
                row[p] += (p1 - p0) / (p + 1)
        mom[e] = row
    return mom


def pressed_stretches(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every pressed stretch of the mesh: (element, t0, t1) arrays, left to right."""
    neg = (a @ _BERNSTEIN) < 0
    full = neg.all(axis=1)
    rows = [(e, 0.0, 1.0) for e in np.flatnonzero(full).tolist()]
    for e in np.flatnonzero(neg.any(axis=1) & ~full).tolist():
        rows += [(e, t0, t1) for t0, t1 in _element_stretches(*a[e].tolist())]
    if not rows:
        return np.zeros(0, dtype=int), np.zeros(0), np.zeros(0)
    rows.sort()
    arr = np.array(rows)
    return arr[:, 0].astype(int), arr[:, 1].copy(), arr[:, 2].copy()


def _state(m: WinklerMesh, u: np.ndarray):
    """E(u), its gradient (0 at fixed dofs), the Hessian's element blocks (ne, 4, 4)
    (bending plus the foundation on the pressed part of each element) and the pressed
    moments (:func:`pressed_moments`). The foundation's element energy 1/2 k_w l a'Ma (a the
    cubic's coefficients, M the pressed moments of t^(i+j)) is 1/2 u_e' H_e u_e with
    H_e = k_w l D M D' = sum_p mom_p G_p (:func:`_foundation_blocks`), and so are its
    gradient H_e u_e and Hessian H_e: the integrand vanishes where a root moves."""
    ue = element_dofs(u)
    mom = pressed_moments((ue * m.dof_scale) @ _BASIS)
    found = _foundation_blocks(m, mom)
    blocks = m.stiffness + found
    if m.reference is None:
        fe = np.matmul(blocks, ue[:, :, None])[:, :, 0]
        energy = 0.5 * float(np.sum(ue * fe)) + float(m.load @ u)
    else:
        we = element_dofs(u - m.reference)
        bend = np.matmul(m.stiffness, we[:, :, None])[:, :, 0]
        press = np.matmul(found, ue[:, :, None])[:, :, 0]
        fe = bend + press
        energy = 0.5 * float(np.sum(we * bend) + np.sum(ue * press)) + float(m.load @ u)
    grad = _scatter(m, fe) + m.load
    grad[m.fixed] = 0.0
    return energy, grad, blocks, mom


def _scatter(m: WinklerMesh, fe: np.ndarray) -> np.ndarray:
    """Element vectors (ne, 4) summed into the global dof vector."""
    out = np.zeros(m.n_dof)
    for j in range(4):
        out[j : m.n_dof - 2 + j : 2] += fe[:, j]
    return out


_UPPER_P = np.array([0, 0, 1, 0, 1, 2, 0, 1, 2, 3])
_UPPER_Q = np.array([0, 1, 1, 2, 2, 2, 3, 3, 3, 3])
"""The upper triangle's (row, column) pairs of an element block."""


@functools.lru_cache(maxsize=64)
def _band_index(ne: int) -> np.ndarray:
    """Where every upper entry of every element block goes in the flattened upper
    banded storage (4, n_dof): row 3 + p - q, column 2 e + q."""
    n_dof = 2 * (ne + 1)
    e = np.arange(ne)[:, None]
    return ((3 + _UPPER_P - _UPPER_Q)[None, :] * n_dof + 2 * e + _UPPER_Q[None, :]).ravel()


def _banded(m: WinklerMesh, blocks: np.ndarray) -> np.ndarray:
    """The element blocks assembled in LAPACK's upper banded storage (4, n_dof), the
    fixed dofs' rows and columns replaced by the identity."""
    n = m.n_dof
    entries = blocks[:, _UPPER_P, _UPPER_Q].ravel()
    ab = np.bincount(_band_index(m.ell.size), weights=entries, minlength=4 * n).reshape(4, n)
    for i in np.flatnonzero(m.fixed).tolist():
        ab[:3, i] = 0.0
        ab[3, i] = 1.0
        for d in range(1, 4):
            if i + d < n:
                ab[3 - d, i + d] = 0.0
    return ab


def _solve(ab: np.ndarray, rhs: np.ndarray) -> np.ndarray | None:
    """The banded Cholesky solve (LAPACK dpbsv); None if the matrix is not positive
    definite."""
    _, x, info = dpbsv(ab, rhs, lower=0)
    return x if info == 0 else None


def _bonded_blocks(m: WinklerMesh) -> np.ndarray:
    """Hessian blocks with every element fully pressed (positive definite)."""
    return m.stiffness + _foundation_blocks(m, np.broadcast_to(FULL, (m.ell.size, 7)))


def _step(m: WinklerMesh, mom: np.ndarray, blocks: np.ndarray, grad: np.ndarray) -> np.ndarray:
    """The Newton step -H^-1 grad; the fully bonded H where the pressed set does not
    pin the rigid-body modes of a free strip (:func:`_pins_rigid_modes`), or H is not
    positive definite: still a descent direction."""
    x = None
    if m.fixed.any() or _pins_rigid_modes(m, mom):
        x = _solve(_banded(m, blocks), grad)
    if x is None:
        x = _solve(_banded(m, _bonded_blocks(m)), grad)
    return -x


def _pins_rigid_modes(m: WinklerMesh, mom: np.ndarray) -> bool:
    """Whether the foundation's stiffness on the pressed set holds the rigid-body modes
    y = 1 and y = x - xc of a free strip: the 2x2 matrix int_pressed [1, s; s, s^2] dx
    (s about the mid-point) is well conditioned against the whole strip's."""
    x0, xc = m.nodes[:-1], 0.5 * (m.nodes[0] + m.nodes[-1])
    s0 = x0 - xc
    i0 = m.ell * mom[:, 0]
    i1 = m.ell * (s0 * mom[:, 0] + m.ell * mom[:, 1])
    i2 = m.ell * (s0 * s0 * mom[:, 0] + 2 * s0 * m.ell * mom[:, 1] + m.ell**2 * mom[:, 2])
    a, b, c = i0.sum(), i1.sum(), i2.sum()
    length = m.nodes[-1] - m.nodes[0]
    det = a * c - b * b
    return bool(det > RIGID_CONDITION * length**4 and a > 0)


def newton(m: WinklerMesh, u: np.ndarray, scale: float) -> tuple[np.ndarray, int, bool]:
    """Damped Newton from ``u``: (solution, steps, converged). ``scale``: the height
    scale of :data:`STEP_TOLERANCE`. Converged after a full step below
    STEP_TOLERANCE of the heights, or below :data:`ROUND_OFF_STEP` of them that is no
    smaller than :data:`STAGNATION` times the step before: the round-off floor of a
    fine mesh (its stiffness grows as h^-3), where Newton stops contracting. Fails at
    once (not converged) if the line search finds no descent."""
    state = _state(m, u)
    previous = math.inf
    for it in range(1, MAX_NEWTON + 1):
        _, grad, blocks, mom = state
        d = _step(m, mom, blocks, grad)
        size = float(np.max(np.abs(d[0::2])))
        height = max(scale, float(np.max(np.abs(u[0::2]))))
        small = size <= STEP_TOLERANCE * height or (
            size <= ROUND_OFF_STEP * height and size >= STAGNATION * previous
        )
        previous = size
        found = _line_search(m, u, d, state, small)
        if found is None:
            return u, it, False
        u, state, s = found
        if small and s == 1.0:
            return u, it, True
    return u, MAX_NEWTON, False


def _line_search(m: WinklerMesh, u, d, state, small: bool):
    """A step along ``d`` from ``u`` (``state``: :func:`_state` there) that decreases E:
    (new u, its state, step), or None if there is none. E is convex, so its slope
    along d, phi'(s) = grad E(u + s d) . d, increases with s: the whole step is taken
    where phi'(1) <= 0 (E falls all along it), else the step where phi' has come
    within a half of 0 from below, by regula falsi (Illinois) on [0, 1]. Slopes, not
    energies: they keep their digits where E's differences are round-off."""
    slope = float(state[1] @ d)
    whole = _state(m, u + d)
    if small or float(whole[1] @ d) <= 0.0:
        return u + d, whole, 1.0
    if not slope < 0.0:
        return None  # no descent: round-off
    lo, f_lo, hi, f_hi = 0.0, slope, 1.0, float(whole[1] @ d)
    best, side = None, 0
    for _ in range(LINE_STEPS):
        s = hi - f_hi * (hi - lo) / (f_hi - f_lo)
        if not lo < s < hi:
            s = 0.5 * (lo + hi)
        new = _state(m, u + s * d)
        f = float(new[1] @ d)
        if f <= 0.0:
            best = (u + s * d, new, s)
            if f >= 0.5 * slope:
                return best
            lo, f_lo = s, f
            f_hi = 0.5 * f_hi if side == -1 else f_hi  # Illinois: the stale end halves
            side = -1
        else:
            hi, f_hi = s, f
            f_lo = 0.5 * f_lo if side == 1 else f_lo
            side = 1
    return best


def bonded_solution(m: WinklerMesh, near: np.ndarray) -> np.ndarray:
    """The linear solution with the foundation bonded (pressing and pulling) on the
    elements ``near`` and nowhere else; bonded everywhere where that leaves a free
    strip's rigid-body modes unpinned (the matrix is then not positive definite)."""
    mom = np.where(near[:, None], FULL[None, :], 0.0)
    blocks = m.stiffness + _foundation_blocks(m, mom)
    rhs = -m.load
    if m.reference is not None:
        ref = element_dofs(m.reference)[:, :, None]
        rhs = rhs + _scatter(m, np.matmul(m.stiffness, ref)[:, :, 0])
    rhs[m.fixed] = 0.0  # a clamp holds its dofs at 0
    x = _solve(_banded(m, blocks), rhs)
    if x is None:
        x = _solve(_banded(m, _bonded_blocks(m)), rhs)
    return x


@dataclass(frozen=True)
class MeshSolution:
    mesh: WinklerMesh
    u: np.ndarray
    steps: int
    converged: bool

    @cached_property
    def coefficients(self) -> np.ndarray:
        return coefficients(self.mesh, self.u)

    @cached_property
    def moments(self) -> np.ndarray:
        """The pressed moments of the solution (:func:`pressed_moments`)."""
        return pressed_moments(self.coefficients)

    @cached_property
    def pressure(self) -> PressureField:
        e, t0, t1 = pressed_stretches(self.coefficients)
        return PressureField(self.mesh.nodes, self.coefficients, e, t0, t1, self.mesh.kw)


@dataclass(frozen=True)
class PressureField:
    """The foundation's pressure on a solution, N/m (whole width): k_w (-y)^+, y the
    mesh's cubics, and the pressed stretches ``t0..t1`` of ``element`` (local t in
    [0, 1]) on which it is not zero. Integrals are exact (polynomials)."""

    nodes: np.ndarray
    coefficients: np.ndarray
    """(ne, 4): y = a0 + a1 t + a2 t^2 + a3 t^3 on each element, t = (x - x_e) / l."""
    element: np.ndarray
    t0: np.ndarray
    t1: np.ndarray
    kw: float

    def _integrals(self, edges, weight_x: bool) -> np.ndarray:
        """int of the pressure (times x if ``weight_x``) over every stretch [edges[i],
        edges[i + 1]], N (N m): each pressed stretch's part there, each cubic's moments
        of t^0..t^4 on it, exact; all stretches and intervals at once."""
        edges = np.asarray(edges, dtype=float)
        lo, hi = edges[:-1], edges[1:]
        if self.element.size == 0:
            return np.zeros(lo.size)
        e = self.element
        x0 = self.nodes[e][:, None]
        ell = self.nodes[e + 1][:, None] - x0
        t0 = np.maximum(self.t0[:, None], (lo[None, :] - x0) / ell)
        t1 = np.maximum(np.minimum(self.t1[:, None], (hi[None, :] - x0) / ell), t0)
        xa, xb = self.spans  # a stretch that only meets an interval's end adds nothing
        t1 = np.where((xb[:, None] > lo[None, :]) & (xa[:, None] < hi[None, :]), t1, t0)
        a = self.coefficients[e][:, :, None]
        p0, p1 = t0.copy(), t1.copy()
        y_int = np.zeros(t0.shape)
        xy_int = np.zeros(t0.shape)
        for p in range(5):  # int t^p = (t1^(p+1) - t0^(p+1)) / (p + 1)
            mom = (p1 - p0) / (p + 1)
            if p < 4:
                y_int += a[:, p] * mom
            if p > 0:
                xy_int += a[:, p - 1] * mom
            p0 *= t0
            p1 *= t1
        if weight_x:
            y_int = x0 * y_int + ell * xy_int
        return -self.kw * np.sum(ell * y_int, axis=0)

    def forces_on(self, edges) -> np.ndarray:
        """int of the pressure over every stretch [edges[i], edges[i + 1]], N."""
        return self._integrals(edges, False)

    @cached_property
    def spans(self) -> tuple[np.ndarray, np.ndarray]:
        """Where each pressed stretch starts and ends, m."""
        x0 = self.nodes[self.element]
        ell = self.nodes[self.element + 1] - x0
        return x0 + ell * self.t0, x0 + ell * self.t1

    def force_between(self, lo: float, hi: float) -> float:
        """int_lo^hi of the pressure, N."""
        return float(self._integrals([lo, hi], False)[0]) if hi > lo else 0.0

    def moment_between(self, lo: float, hi: float) -> float:
        """int_lo^hi x times the pressure (about the centre), N m."""
        return float(self._integrals([lo, hi], True)[0]) if hi > lo else 0.0

    def regions(self) -> list[tuple[float, float]]:
        """The connected pressed intervals (x_start, x_end), m, left to right: stretches
        that meet at a node (one ends at t = 1, the next element's starts at t = 0)
        are one interval."""
        e = self.element
        if e.size == 0:
            return []
        nodes = self.nodes
        ell = nodes[e + 1] - nodes[e]
        a = np.where(self.t0 == 0.0, nodes[e], nodes[e] + ell * self.t0)
        b = np.where(self.t1 == 1.0, nodes[e + 1], nodes[e] + ell * self.t1)
        joins = (self.t1[:-1] == 1.0) & (self.t0[1:] == 0.0) & (e[1:] == e[:-1] + 1)
        starts = np.flatnonzero(np.concatenate([[True], ~joins]))
        ends = np.append(starts[1:] - 1, e.size - 1)
        return list(zip(a[starts].tolist(), b[ends].tolist(), strict=True))


def refined(coarse: MeshSolution) -> np.ndarray:
    """The coarse solution on its bisected mesh (Hermite: exact at the midpoints)."""
    a, u, ell = coarse.coefficients, coarse.u, coarse.mesh.ell
    out = np.empty(2 * (2 * ell.size + 1))
    out[0::4], out[1::4] = u[0::2], u[1::2]
    out[2::4] = a[:, 0] + 0.5 * a[:, 1] + 0.25 * a[:, 2] + 0.125 * a[:, 3]
    out[3::4] = (a[:, 1] + a[:, 2] + 0.75 * a[:, 3]) / ell
    return out


def _bending_dofs(sol: MeshSolution) -> np.ndarray:
    """The element dofs bending acts on: of u - reference (:attr:`WinklerMesh.reference`)."""
    ref = sol.mesh.reference
    return element_dofs(sol.u if ref is None else sol.u - ref)


def full_gradient(sol: MeshSolution) -> np.ndarray:
    """The discrete energy's gradient at every dof (the clamps' rows included)."""
    m, ue, we = sol.mesh, element_dofs(sol.u), _bending_dofs(sol)
    found = _foundation_blocks(m, sol.moments)
    bend = np.matmul(m.stiffness, we[:, :, None])[:, :, 0]
    return _scatter(m, bend + np.matmul(found, ue[:, :, None])[:, :, 0]) + m.load


def residual(sol: MeshSolution) -> float:
    """Largest |gradient| at a free dof over the magnitudes of the terms it sums there
    (bending, foundation, loads): 0 at the exact discrete minimiser, round-off
    (~1e-16 x the stiffness's condition) in practice."""
    m, ue, we = sol.mesh, element_dofs(sol.u), _bending_dofs(sol)
    found = _foundation_blocks(m, sol.moments)
    grad = full_gradient(sol)
    terms = _scatter(m, np.matmul(np.abs(m.stiffness), np.abs(we)[:, :, None])[:, :, 0])
    terms += _scatter(m, np.matmul(np.abs(found), np.abs(ue)[:, :, None])[:, :, 0])
    terms += np.abs(m.load)
    free = ~m.fixed & (terms > 0)
    return float(np.max(np.abs(grad[free]) / terms[free], initial=0.0))
