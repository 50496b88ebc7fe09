"""Exact piecewise-polynomial kernel of the quasi-static beam-on-ground problem.

Private module: the hot numerics behind :func:`piezocrawl.solve`.

The strip is cut into *pieces* with constant EI, natural curvature kappa0 and
mass per length q (segment junctions and payload positions are piece
boundaries; payloads are point loads there). Between two contact features the
beam is a *span* whose bending moment is

    M(x) = M_a + V_a (x - a) + P(x),   P(x) = -g int_a^x (x - s) q(s) ds - g sum m_k (x - x_k)_+

and whose curvature is y'' = kappa0 + M / EI. Each span's two unknowns (M_a, V_a)
follow from its end conditions (free: M = 0 and V = the end load; clamp: y = y' = 0;
pin, i.e. a tip on the ground: y = 0 and M = 0) through the compatibility
integrals J0 = int y'' dx and J1 = int (x - a) y'' dx, all evaluated exactly.
What is left are one scalar equation per unknown contact position (moment
continuity at a point contact, M = -EI kappa0 at the edge of a flat region),
solved by Newton.

Sign conventions: y up, M = EI (y'' - kappa0), M' = V, M'' = -q g + f with f the
ground force density (>= 0); a point force F up makes V jump by +F.

The code here is the pure-Python reference. :func:`newton` and :func:`shape_pieces`
run compiled (:mod:`piezocrawl._kernel`, numba) with the same operations and the same
results bit for bit, and so does the bounded fallback of :func:`solve_bounded` (scipy's
trust-region least squares, ported into the kernels, on the compiled residuals),
unless :func:`set_compiled` or :data:`PURE_PYTHON_ENV` chose the reference.

Why this module is long: it is one idea, the exact solution of a given topology,
and its parts share the piece walk and the sign conventions above: the piece table,
the span integrals and end conditions, the residuals, Newton on them (with its
typed failures and the bounded fallback) and the polynomials and point forces of
the solution. Topology editing lives in :mod:`piezocrawl._topology`. Splitting
Newton off would put the residual's conventions in two files.
"""

from __future__ import annotations

import contextlib
import math
import os
import warnings
from bisect import bisect_left, bisect_right
from dataclasses import dataclass
from enum import StrEnum
from importlib.util import find_spec

import numpy as np

FREE, CLAMP, PIN = "free", "clamp", "pin"
"""End conditions of a span (plain strings: :func:`solve_span` takes them as given)."""

PURE_PYTHON_ENV = "PIEZOCRAWL_PURE_PYTHON"
"""Environment variable: ``1`` (read at import) makes :func:`newton` run the pure-Python
reference instead of the compiled kernels of :mod:`piezocrawl._kernel`."""


BOUNDARY_MERGE = 1e-9
"""Relative to the strip length: :meth:`PieceTable.build` puts a payload within this of
a segment edge on that edge (under a nanometre on the paper robot): a piece that
short only makes the contact search ill-conditioned."""

SIDE_NUDGE = 1e-12
"""Absolute, m: the step that picks the piece on one side of a boundary. Far below any
piece (:meth:`PieceTable.build` merges boundaries closer than :data:`BOUNDARY_MERGE`) and
far above the round-off of positions of order 0.1 m (~1e-17 m)."""

# --- Newton (:func:`newton`, :func:`_damped_step`, :func:`_jacobian`)
NEWTON_RTOL = 1e-14
"""Relative to the moment scale: Newton has converged when every moment residual
divided by ``scale`` is below this (round-off of the span integrals is ~1e-16)."""
NEWTON_MAX_ITER = 40
"""Newton iterations per topology before :class:`NoConvergence`."""
NEWTON_GAP = 1e-9
"""Relative to the strip length: damped iterates must keep contacts this far apart
(and from the ends); closer than that, two contacts are one."""
JACOBIAN_STEP = 1e-8
"""Relative to the strip length: the forward-difference step of a Jacobian column
(about sqrt of the machine epsilon, for positions of order the length)."""
ARMIJO = 1e-4
"""Sufficient decrease: a step t is taken when the residual falls to (1 - ARMIJO t)
of its old value."""
ACCEPT_BELOW = 1e-3
"""Step fraction t below which the line search takes any ordered step, decreasing or
not (a last small move rather than rejecting the topology)."""
REJECT_BELOW = 1e-6
"""Step fraction t below which no ordered step was found: :class:`StepRejected`."""
STALL_WINDOW = 6
"""Newton stops (:class:`Stalled`) after an iteration ``it >= STALL_FROM`` whose residual
is above :data:`STALL_FACTOR` times the residual ``STALL_WINDOW`` iterations before: it
did not halve in six iterations (2026-12-24, issue #10; ``_kernel.STALLED``). Traced on
this reference (the compiled path's iterates): of 360 converged Newtons of the stress
set's 25 slowest solves and 2,900 of bench/warm_start.py --n 600, three are stopped
(two crept at one residual for 24-30 steps of t < 1e-3, then converged), while the 317
that ran out their 40 iterations in those solves had crept so from the 5th-10th on
(10,000 of their 16,000 iterations). A Newton that converges slowly but surely goes
on: t = 1/2 for twenty steps (the residual 0.55 x an iteration, 30 x in six) in those
traces, a flat driven to the strip's ends (4 x an iteration, tests/test_kernel_stall.py)."""
STALL_FROM = 8
"""The first iteration the stall test (:data:`STALL_WINDOW`) is made at."""
STALL_FACTOR = 0.5
"""The fall over :data:`STALL_WINDOW` iterations below which Newton has stalled."""
_STALL = [STALL_FACTOR]
"""The stall factor Newton runs with now: :data:`STALL_FACTOR`, or infinite (no stall
test) inside :func:`without_stall`; the kernels take it in their parameters."""


@contextlib.contextmanager
def without_stall():
    """Newton without the stall test (:data:`STALL_WINDOW`) inside the ``with`` block:
    the solver's second search of a solve the first one could not certify
    (``solver._search_twice``). The stall test stops Newtons that would not converge
    (all but 3 of 3,300 converged ones traced go on, :data:`STALL_WINDOW`), but the
    search goes on from where a Newton stopped, and a stall stops it at
    another iterate than the step rejection or run-out budget it saves: stress #88317
    of seed 0 (clamped both ends, three voltages above 30 V, one at -0.22 V) certified
    in 58 topologies without it and ran into repair cycles from every start with it."""
    before = _STALL[0]
    _STALL[0] = math.inf
    try:
        yield
    finally:
        _STALL[0] = before

# --- the bounded fallback (:func:`solve_bounded`)
BOUND_END_MARGIN = 1e-9
"""Absolute, m: the fallback's bounds stay this far inside the strip's ends."""
BOUND_START_MARGIN = 1e-12
"""Absolute, m: the start is clipped this far inside its bounds (scipy wants it
strictly inside)."""
ON_BOUND = 1e-9
"""Relative to each position's bound interval: a solution this close to a bound
ended on it (two contacts want to merge)."""
FALLBACK_RESIDUAL = 1e-6
"""Relative to the moment scale: a fallback solution with a larger scaled residual
did not converge (Newton then polishes one below :data:`NEWTON_RTOL`)."""
FALLBACK_TOL = 1e-15
"""scipy's xtol, ftol and gtol (relative): far below :data:`FALLBACK_RESIDUAL`, so the
evaluation budget or the bounds end the fallback, not an early stop."""
FALLBACK_X_SCALE = 1e-3
"""Relative to the strip length: the position scale of the trust region."""
FALLBACK_MAX_NFEV = 200
"""Residual evaluations of the fallback before it gives up."""
SCIPY_REL_STEP = float(np.finfo(np.float64).eps ** 0.5)
"""The relative step of scipy's "2-point" differences, which the compiled fallback
Jacobian reproduces (about 1.5e-8)."""
FALLBACK_BAD_RESIDUAL = 1e6
"""Scaled residual reported for a degenerate iterate, so the trust region shrinks."""
SCIPY_LAST_RESORT = True
"""On the compiled path, run scipy's least squares where the kernel's
(:func:`piezocrawl._kernel.bounded_trf`) could not go on (an SVD that did not converge,
a trust-region step with no intersection: none in 532 calls, 800 random sets of
bench_solve.py and 2000 stress configurations). Where the
kernel ends on a bound, stalls or its solution fails Newton's polish, scipy is not
run: it is the same computation and ends on the same bits (measured on 383 fallbacks
of 2000 stress configurations and 88 of the bench's random sets: no outcome changed,
and running it cost 4.6 ms per failed fallback, 25 % of all solve time)."""


class FeatureKind(StrEnum):
    """Kinds of contact feature; a ``str``, so ``kind == "flat"`` and JSON keep working."""

    POINT = "point"
    """An isolated touch point strictly inside the strip (a == b)."""
    FLAT = "flat"
    """An interval lying flat on the ground (a < b)."""
    TIP = "tip"
    """An end of the strip touching the ground (a pin: y = 0, M = 0)."""
    CLAMP = "clamp"
    """An end held at y = y' = 0."""


POINT, FLAT, TIP, CLAMPED = (kind.value for kind in FeatureKind)
"""The kinds as plain strings: :attr:`Feature.kind` holds these. A ``str`` subclass
compares half as fast as a ``str`` (no fast path for it in the interpreter), and
the kernel compares kinds in every residual: members cost 4 % of a solve."""
END_KINDS = (TIP, CLAMPED)
"""Features that sit at an end of the strip and have no free position."""


class lazy_attribute:
    """A method computed on first access and then stored as an instance attribute:
    :func:`functools.cached_property` without its per-instance lock (Python 3.11 takes
    an ``RLock`` on every first access, a few microseconds each; a solve builds a
    piece table and reads three of these once). Two threads may both compute the
    value; both get the same one (a pure function of a frozen table)."""

    def __init__(self, func):
        self.func = func
        self.name = func.__name__
        self.__doc__ = func.__doc__

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, instance, owner=None):
        if instance is None:
            return self
        # a non-data descriptor: once stored, the instance's __dict__ is read first
        value = instance.__dict__[self.name] = self.func(instance)
        return value


@dataclass(frozen=True)
class PieceTable:
    """Piecewise-constant beam data, left to right (whole width, SI)."""

    x: tuple[float, ...]
    """Piece boundaries (n_pieces + 1)."""
    EI: tuple[float, ...]
    kappa: tuple[float, ...]
    q: tuple[float, ...]
    mass: tuple[float, ...]
    """Point mass at each boundary (n_pieces + 1), kg."""
    g: float

    @classmethod
    def build(cls, edges, EI, kappa, q, point_masses, g: float) -> PieceTable:
        """From segment data and (position, mass) pairs; masses at the same place add up.

        "The same place" is within :data:`BOUNDARY_MERGE` of the length.
        """
        xs = [float(e) for e in edges]
        tol = BOUNDARY_MERGE * (xs[-1] - xs[0])
        for pos, _ in point_masses:
            if not any(abs(pos - e) <= tol for e in xs):
                xs.append(float(pos))
        xs.sort()
        # bisect and min on lists, not numpy per piece: this runs in every solve, and
        # numpy's per-call overhead made it a tenth of a warm-started one
        seg_edges = [float(e) for e in edges]
        last = len(EI) - 1
        ei, ka, qq = [], [], []
        for lo, hi in zip(xs[:-1], xs[1:], strict=True):
            s = min(max(bisect_left(seg_edges, 0.5 * (lo + hi)) - 1, 0), last)
            ei.append(float(EI[s]))
            ka.append(float(kappa[s]))
            qq.append(float(q[s]))
        mass = [0.0] * len(xs)
        for pos, m in point_masses:
            # the nearest boundary, the first of equally near ones (as numpy's argmin)
            k = min(range(len(xs)), key=lambda i, pos=pos: abs(pos - xs[i]))
            mass[k] += float(m)
        return cls(tuple(xs), tuple(ei), tuple(ka), tuple(qq), tuple(mass), float(g))

    @lazy_attribute
    def flat_moments(self) -> tuple[float, ...]:
        """-EI kappa0 of every piece, N m: the bending moment a flat region there has."""
        return tuple(-ei * k for ei, k in zip(self.EI, self.kappa, strict=True))

    @lazy_attribute
    def flat_moment_magnitudes(self) -> tuple[float, ...]:
        """|EI kappa0| of every piece, N m (the natural-curvature moment scale)."""
        return tuple(abs(ei * k) for ei, k in zip(self.EI, self.kappa, strict=True))

    @lazy_attribute
    def moment_jumps(self) -> tuple[float, ...]:
        """|jump of EI kappa0| at every piece boundary (n_pieces + 1; 0 at the ends), N m.

        Where it is not zero the boundary is a *junction*: a flat region cannot
        contain it, since the ground cannot apply a point moment."""
        ek = [ei * k for ei, k in zip(self.EI, self.kappa, strict=True)]
        inner = [abs(ek[k] - ek[k - 1]) for k in range(1, len(ek))]
        return (0.0, *inner, 0.0)

    @lazy_attribute
    def kernel_arrays(self) -> tuple:
        """(x, EI, kappa, q, mass, g) as float arrays: the table as the kernels take it."""
        arrays = (self.x, self.EI, self.kappa, self.q, self.mass)
        return (*(np.array(v, dtype=float) for v in arrays), float(self.g))

    @lazy_attribute
    def kernel_table(self) -> np.ndarray:
        """The table packed in one array (:func:`piezocrawl._kernel.pack_table`)."""
        # from the tuples, not kernel_arrays: five arrays fewer per solve (~10 us of a
        # warm-started one), the same float64 values; the loaded module, not an import
        # statement per table (~1.5 us)
        kernel = _KERNEL or _kernel_module()
        return kernel.pack_table(self.x, self.EI, self.kappa, self.q, self.mass, self.g)

    # the strip's ends, stored on first read (then a plain attribute of the instance),
    # not properties: a cold solve reads them ~27 times (~8,000 per 300 solves), and a
    # property is a Python call each time
    @lazy_attribute
    def x0(self) -> float:
        """The strip's left end, m (``x[0]``)."""
        return self.x[0]

    @lazy_attribute
    def x1(self) -> float:
        """The strip's right end, m (``x[-1]``)."""
        return self.x[-1]

    def piece_at(self, x: float) -> int:
        return min(max(bisect_right(self.x, x) - 1, 0), len(self.EI) - 1)

    def piece_left_of(self, x: float) -> int:
        """The piece that ends at (or contains) ``x``: the one just left of a boundary."""
        return self.piece_at(x - SIDE_NUDGE)

    def piece_right_of(self, x: float) -> int:
        """The piece that starts at (or contains) ``x``: the one just right of a boundary."""
        return self.piece_at(x + SIDE_NUDGE)

    def end_mass(self, side: int) -> float:
        return self.mass[0] if side == 0 else self.mass[-1]

    def mass_at(self, x: float, tol: float = 0.0) -> float:
        """Point mass exactly at ``x``. Exactly: a span [a, b] carries the masses at the
        boundaries strictly inside it, so a contact a hair beside a mass has that mass
        in its neighbouring span already (counting it again broke the force balance)."""
        k = bisect_right(self.x, x + tol) - 1
        if k >= 0 and abs(self.x[k] - x) <= tol:
            return self.mass[k]
        return 0.0


@dataclass
class Span:
    """The solved moment of one span [a, b] and its starting height and slope."""

    a: float
    b: float
    left: str
    right: str
    Ma: float
    Va: float
    Mb: float
    Vb: float
    ya: float
    ypa: float


def _integrals(tab: PieceTable, a: float, b: float):
    """Compatibility integrals of the span with (M_a, V_a) = (0, 0) plus their coefficients.

    Returns (A0, B0, B1, c0, c1, Pv, Ps): J0 = c0 + A0 Ma + B0 Va and
    J1 = c1 + B0 Ma + B1 Va; Pv, Ps are the particular moment and shear at b.
    """
    xs, EIs, ks, qs, ms, g = tab.x, tab.EI, tab.kappa, tab.q, tab.mass, tab.g
    j = tab.piece_at(a)
    A0 = B0 = B1 = c0 = c1 = 0.0
    Pv = Ps = 0.0
    x = a
    last = len(EIs) - 1
    while True:
        xe = xs[j + 1] if j < last else xs[-1]
        if xe > b:
            xe = b
        h = xe - x
        if h > 0.0:
            t0 = x - a
            inv = 1.0 / EIs[j]
            k = ks[j]
            gq = g * qs[j]
            h2 = h * h
            h3 = h2 * h
            m1 = t0 * h + 0.5 * h2
            m2 = t0 * t0 * h + t0 * h2 + h3 / 3.0
            ip0 = Pv * h + Ps * h2 * 0.5 - gq * h3 / 6.0
            ipu = Pv * h2 * 0.5 + Ps * h3 / 3.0 - gq * h2 * h2 / 8.0
            A0 += h * inv
            B0 += m1 * inv
            B1 += m2 * inv
            c0 += k * h + ip0 * inv
            c1 += k * m1 + (t0 * ip0 + ipu) * inv
            Pv += Ps * h - 0.5 * gq * h2
            Ps -= gq * h
        if xe >= b or j >= last:
            break
        j += 1
        x = xe
        Ps -= g * ms[j]  # payload at the boundary crossed (strictly inside the span)
    return A0, B0, B1, c0, c1, Pv, Ps


def span_integrals(tab: PieceTable, a: float, b: float):
    """The compatibility integrals of a span and their coefficients (A0, B0, B1, c0, c1,
    Pv, Ps; :func:`solve_span`'s), for the spans of a ground whose ends are held at
    heights and slopes other than 0 (:mod:`piezocrawl._grounded`)."""
    return _integrals(tab, a, b)


def solve_span(tab: PieceTable, a: float, b: float, left: str, right: str) -> Span:
    """Solve one span for its moment and starting height/slope given its end conditions.

    Raises :class:`DegenerateTopology` (a ``ValueError``) for ends that cannot hold a
    span in equilibrium (free at both ends, a free end beside a pin) and for a span
    too short to solve (a zero determinant).
    """
    try:
        L = b - a
        A0, B0, B1, c0, c1, Pv, Ps = _integrals(tab, a, b)
        g = tab.g
        ya = ypa = 0.0
        if left == CLAMP and right == CLAMP:
            det = A0 * B1 - B0 * B0
            Ma = (-c0 * B1 + c1 * B0) / det
            Va = (-A0 * c1 + B0 * c0) / det
        elif left == CLAMP and right == FREE:
            Va = g * tab.end_mass(1) - Ps
            Ma = -Va * L - Pv
        elif left == FREE and right == CLAMP:
            Ma = 0.0
            Va = -g * tab.end_mass(0)
            J0 = c0 + B0 * Va
            J1 = c1 + B1 * Va
            ypa = -J0
            ya = J1
        elif left == PIN and right == CLAMP:
            Ma = 0.0
            Va = -c1 / B1
            ypa = -(c0 + B0 * Va)
        elif left == CLAMP and right == PIN:
            # Ma + L Va = -Pv ;  (L A0 - B0) Ma + (L B0 - B1) Va = c1 - L c0
            a11, a12, r1 = 1.0, L, -Pv
            a21, a22, r2 = L * A0 - B0, L * B0 - B1, c1 - L * c0
            det = a11 * a22 - a12 * a21
            Ma = (r1 * a22 - a12 * r2) / det
            Va = (a11 * r2 - a21 * r1) / det
        elif left == PIN and right == PIN:
            Ma = 0.0
            Va = -Pv / L
            J0 = c0 + B0 * Va
            J1 = c1 + B1 * Va
            ypa = -(L * J0 - J1) / L
        else:
            raise DegenerateTopology(
                f"span [{a}, {b}] with ends {left}/{right} cannot be in equilibrium"
            )
        return Span(a, b, left, right, Ma, Va, Ma + Va * L + Pv, Va + Ps, ya, ypa)
    except ZeroDivisionError:  # a zero determinant: the span has no length
        raise DegenerateTopology(f"span [{a}, {b}] is degenerate (zero length?)") from None


# --------------------------------------------------------------------------- topology
@dataclass(frozen=True)
class Feature:
    """A contact feature, the kernel's input: a list of them, left to right, is a
    contact topology. ``kind`` is a :class:`FeatureKind` value, held as the plain
    string (``POINT``, ``FLAT``, ``TIP``, ``CLAMPED``; members compare equal)."""

    kind: str
    a: float
    b: float

    def moved(self, a: float, b: float) -> Feature:
        """The same feature at new positions."""
        # through __init__: filling a new instance's __dict__ directly was faster to
        # build, but a materialised __dict__ makes every later read of kind, a and b
        # ~3x slower (CPython 3.11's inline attribute values are lost), and the search
        # reads them far more often than Newton builds features: 40-actuator cold
        # solves 3-10 % slower, interleaved with main
        return Feature(self.kind, a, b)


def flat_moment(tab: PieceTable, a: float, b: float) -> float:
    """-EI kappa0 of the piece at the middle of [a, b] (:attr:`PieceTable.flat_moments`)."""
    return tab.flat_moments[tab.piece_at(0.5 * (a + b))]


def unknowns(tab: PieceTable, features: list[Feature]) -> list[tuple[int, int]]:
    """(feature index, 0 for a / 1 for b) of every free contact position."""
    out = []
    for i, f in enumerate(features):
        if f.kind == POINT:
            out.append((i, 0))
        elif f.kind == FLAT:
            if f.a > tab.x0:
                out.append((i, 0))
            if f.b < tab.x1:
                out.append((i, 1))
    return out


def spans_of(tab: PieceTable, features: list[Feature]) -> list[tuple[float, float, str, str]]:
    """The spans between consecutive features (and the overhangs to the free ends)."""
    spans = []
    x0, x1 = tab.x[0], tab.x[-1]  # locals: this runs for every Newton residual
    cur_x, cur_bc = x0, FREE
    for f in features:
        if f.kind in END_KINDS:
            bc = PIN if f.kind == TIP else CLAMP
            if f.a == x0:
                cur_bc = bc
                continue
            if cur_x is not None and cur_x < x1:  # the right end
                spans.append((cur_x, x1, cur_bc, bc))
            cur_x = None
            break
        if f.a > cur_x:
            spans.append((cur_x, f.a, cur_bc, CLAMP))
        cur_x, cur_bc = f.b, CLAMP
    if cur_x is not None and cur_x < x1:
        spans.append((cur_x, x1, cur_bc, FREE))
    return spans


def residuals(tab: PieceTable, features: list[Feature], cache: dict | None = None):
    """Solve every span and return (residual vector, spans) for the feature positions.

    ``cache`` memoises span solutions by (a, b, ends): a finite-difference column of the
    Jacobian moves one position and so re-solves only the one or two spans it bounds.
    """
    if cache is None:
        spans = [solve_span(tab, *s) for s in spans_of(tab, features)]
    else:
        spans = []
        for s in spans_of(tab, features):
            sp = cache.get(s)
            if sp is None:
                sp = cache[s] = solve_span(tab, *s)
            spans.append(sp)
    by_end = {s.b: s for s in spans}
    by_start = {s.a: s for s in spans}
    res = []
    x0, x1 = tab.x[0], tab.x[-1]
    try:
        for f in features:
            if f.kind == POINT:
                res.append(by_end[f.a].Mb - by_start[f.a].Ma)
            elif f.kind == FLAT:
                mf = flat_moment(tab, f.a, f.b)
                if f.a > x0:
                    res.append(by_end[f.a].Mb - mf)
                if f.b < x1:
                    res.append(by_start[f.b].Ma - mf)
    except KeyError:  # no span ends (or starts) at a contact: it sits on an end or
        # on another feature, where no span has positive length
        raise DegenerateTopology(
            "a contact sits on an end or on another feature", features
        ) from None
    return res, spans


def set_positions(features: list[Feature], slots, z) -> list[Feature]:
    out = list(features)
    # Python floats, not numpy scalars: every span integral downstream does scalar
    # arithmetic on these positions, several times slower on numpy scalars
    # (a list, as the compiled path passes, holds Python floats already)
    values = z if isinstance(z, list) else np.asarray(z, dtype=float).tolist()
    for (i, side), value in zip(slots, values, strict=True):
        f = out[i]
        if f.kind == POINT:
            out[i] = f.moved(value, value)
        elif side == 0:
            out[i] = f.moved(value, f.b)
        else:
            out[i] = f.moved(f.a, value)
    return out


def ordered(tab: PieceTable, features: list[Feature], gap: float) -> bool:
    """Positions strictly inside the strip and in order, flats of positive length."""
    prev = -math.inf
    x0, x1 = tab.x[0], tab.x[-1]
    for f in features:
        if f.kind in END_KINDS:
            continue
        if f.a < x0 or f.b > x1:
            return False
        if f.kind == POINT and not (x0 + gap < f.a < x1 - gap):
            return False
        if f.kind == FLAT and not f.b - f.a > gap:
            return False
        if not f.a > prev + gap:
            return False
        prev = f.b
    return True


class NewtonFailure(Exception):
    """The exact conditions of a topology could not be solved; ``features`` is the last
    iterate (if any). The subclasses say why; the search decides from the type."""

    def __init__(self, message: str, features: list[Feature] | None = None):
        super().__init__(message)
        self.features = features


class DegenerateTopology(NewtonFailure, ValueError):
    """The topology has no span solution: a contact sits on an end or on another
    feature, a span's ends cannot hold it in equilibrium, or a span has zero length."""


class ContactsCollide(NewtonFailure):
    """A difference step of the Jacobian cannot move a position either way without
    crossing a neighbour: two contacts are (numerically) one."""


class StepRejected(NewtonFailure):
    """No damped Newton step keeps the positions ordered and lowers the residual:
    usually two contacts running together."""


class BoundReached(NewtonFailure):
    """The bounded least-squares fallback ended on a bound: two contacts want to merge."""


class NoConvergence(NewtonFailure):
    """The iteration budget ran out, the Jacobian was singular or a step not finite."""


class Stalled(StepRejected):
    """The residual stalled: it did not halve in :data:`STALL_WINDOW` iterations (in
    the traces, damped steps creeping at t < 1e-3; the test reads the residuals only):
    as a rule two contacts running together, which a
    longer run ends in :class:`StepRejected` (every hand-built one of
    tests/test_kernel_stall.py) or in the budget run out. Each one made counts in
    :data:`STALLS`."""

    def __init__(self, *args):
        STALLS[0] += 1
        super().__init__(*args)


STALLS = [0]
"""How many :class:`Stalled` failures this process has made (the compiled Newton's
``STALLED`` becomes one in the search; the lean warm path's becomes a plain
``NewtonFailure`` and is not counted, but it runs before the search): a search in
which none stalled takes the same path without the stall test
(``solver._search_twice`` reads it). Process-wide, as :data:`_STALL` is: a thread's
second search would turn the test off for solves of other threads (the package's
parallel paths are processes)."""


def _equations_changed(features) -> DegenerateTopology:
    # a step put a flat region's edge exactly on an end of the strip, where it is no
    # longer an unknown: the equations of this topology no longer match its positions
    return DegenerateTopology("a flat edge reached an end of the strip", features)


def _jacobian(tab, features, slots, z, r, scale, cache):
    """Forward-difference Jacobian; a column moves one position (re-solving its spans)."""
    n = len(z)
    length = tab.x1 - tab.x0
    J = np.empty((n, n))
    for k in range(n):
        h = JACOBIAN_STEP * length
        zk = z.copy()
        zk[k] += h
        fk = set_positions(features, slots, zk)
        if not ordered(tab, fk, 0.0):
            h = -h
            zk[k] = z[k] + h
            fk = set_positions(features, slots, zk)
            if not ordered(tab, fk, 0.0):
                raise ContactsCollide("a difference step crosses a neighbouring contact", features)
        rk, _ = residuals(tab, fk, cache)
        if len(rk) != n or len(r) != n:
            raise _equations_changed(features)
        J[:, k] = (np.asarray(rk) / scale - r) / h
    return J


def newton(
    tab: PieceTable,
    features: list[Feature],
    *,
    rtol: float = NEWTON_RTOL,
    max_iter: int = NEWTON_MAX_ITER,
    scale: float = 1.0,
):
    """Solve the position equations of a topology. Returns (features, spans, iterations).

    Damped Newton with a finite-difference Jacobian that is kept while it keeps the
    residual falling fast (a chord step costs one residual instead of n + 1).
    Converged when the residual (moments divided by ``scale``) is below ``rtol``.
    Raises a :class:`NewtonFailure` subclass saying why it failed.

    Runs the compiled kernels (:mod:`piezocrawl._kernel`) unless :func:`set_compiled`
    or :data:`PURE_PYTHON_ENV` chose the pure-Python reference; both give the same
    numbers and the same failures.
    """
    if _use_compiled():
        return _newton_compiled(tab, features, rtol, max_iter, scale)
    return _newton_reference(tab, features, rtol, max_iter, scale)


def _newton_reference(tab, features, rtol, max_iter, scale):
    """The pure-Python :func:`newton`: the reference the kernels reproduce."""
    slots = unknowns(tab, features)
    z = np.array([features[i].a if s == 0 else features[i].b for i, s in slots], dtype=float)
    length = tab.x1 - tab.x0
    gap = NEWTON_GAP * length
    cache: dict = {}
    if not slots:
        r, spans = residuals(tab, features)
        return features, spans, 0
    r, spans = residuals(tab, features, cache)
    r = np.asarray(r) / scale
    norm = float(np.max(np.abs(r)))
    if norm < rtol:
        return features, spans, 0
    J = None
    seen = [norm]  # the residual after each iteration (_kernel.STALL_WINDOW)
    for it in range(1, max_iter + 1):
        if J is None:
            J = _jacobian(tab, features, slots, z, r, scale, cache)
        if len(r) != len(z):
            raise _equations_changed(features)
        try:
            step = -np.linalg.solve(J, r)
        except np.linalg.LinAlgError:
            raise NoConvergence("singular Jacobian", features) from None
        if not np.all(np.isfinite(step)):
            raise NoConvergence("non-finite step", features)
        # a failed line search ends this topology (StepRejected): a refreshed Jacobian
        # after a stale one never helped on the regression set or 400 stress solves
        t, z, r, spans, features, new = _damped_step(
            tab, features, slots, z, step, norm, scale, gap, cache
        )
        if new < rtol:
            return features, spans, it
        seen.append(new)
        if it >= STALL_FROM and new > _STALL[0] * seen[it - STALL_WINDOW]:
            raise Stalled(f"the residual stalled ({STALL_WINDOW} iterations)", features)
        # keep the Jacobian only while it gives fast (near-quadratic) progress
        if not (t == 1.0 and new < 0.1 * norm):
            J = None
        norm = new
    raise NoConvergence(f"no convergence in {max_iter} iterations", features)


def _damped_step(tab, features, slots, z, step, norm, scale, gap, cache):
    """The longest step ``t step`` (t = 1, 1/2, ...) that keeps the positions ordered and
    lowers the residual (Armijo); returns (t, z, r, spans, features, norm) there."""
    t = 1.0
    while True:
        zt = z + t * step
        ft = set_positions(features, slots, zt)
        if ordered(tab, ft, gap):
            if len(cache) > 4096:
                cache.clear()
            rt, st = residuals(tab, ft, cache)
            if len(rt) != len(z):  # the step put a flat edge on an end of the strip
                raise _equations_changed(features)
            rt = np.asarray(rt) / scale
            new = float(np.max(np.abs(rt)))
            if new <= (1 - ARMIJO * t) * norm or t < ACCEPT_BELOW:
                return t, zt, rt, st, ft, new
        t *= 0.5
        if t < REJECT_BELOW:
            raise StepRejected("no damped step keeps the contacts apart", features)


# --------------------------------------------------------------------------- compiled path
_KIND_CODES = {POINT: 0, FLAT: 1, TIP: 2, CLAMPED: 3}
"""Feature kinds as the kernels number them (:data:`piezocrawl._kernel.K_POINT`, ...)."""
_DEGENERATE_STATUSES = (1, 2, 3)
"""The kernels' statuses of a topology with no span solution
(:data:`piezocrawl._kernel.BAD_ENDS`, ``ZERO_DETERMINANT``, ``NO_SPAN_AT_CONTACT``; as
numbers: the kernel module is imported on the first compiled solve only)."""
_END_NAMES = (FREE, CLAMP, PIN)
"""Span end conditions by the kernels' number (:data:`piezocrawl._kernel.E_FREE`, ...)."""
_KERNEL = None
_WARM = None
"""The warm solve's kernel module (:mod:`piezocrawl._warm`), imported with _kernel."""
# the compiled path needs numba (a dependency; without it, the reference runs)
_compiled = os.environ.get(PURE_PYTHON_ENV, "") != "1" and find_spec("numba") is not None
_coloured = True
_trf_kernel = True


def _kernel_module():
    # numba is imported on the first compiled solve, not with the package: importing it
    # costs a good part of a second that a pure-Python run or the CLI's help need not pay
    global _KERNEL, _WARM
    if _KERNEL is None:
        from . import _kernel, _warm

        _KERNEL, _WARM = _kernel, _warm
    return _KERNEL


def _use_compiled() -> bool:
    """Whether to run the compiled kernels: as set, unless numba is installed but cannot
    be imported (a broken install), which falls back to the reference, once, with a
    warning."""
    global _compiled
    if _compiled and _KERNEL is None:
        try:
            _kernel_module()
        except ImportError as exc:
            _compiled = False
            warnings.warn(
                f"numba could not be imported ({exc}); piezocrawl runs its pure-Python "
                "kernels (same results, slower)",
                RuntimeWarning,
                stacklevel=3,
            )
    return _compiled


def set_compiled(enabled: bool) -> bool:
    """Run :func:`newton` through the compiled kernels (True) or the pure-Python
    reference (False); returns the previous setting. The environment variable
    :data:`PURE_PYTHON_ENV` set to ``1`` at import starts with the reference."""
    global _compiled
    previous = _compiled
    _compiled = bool(enabled)
    return previous


def compiled() -> bool:
    """True when :func:`newton` runs the compiled kernels."""
    return _compiled


def set_compiled_fallback(enabled: bool) -> bool:
    """On the compiled path, run the bounded fallback's least squares in the kernel
    (True, the default; scipy only as :data:`SCIPY_LAST_RESORT`) or in scipy on the
    compiled residuals (False, as before the kernel); returns the previous setting."""
    global _trf_kernel
    previous = _trf_kernel
    _trf_kernel = bool(enabled)
    return previous


def coloured_jacobian() -> bool:
    """True when the compiled path reads the banded Jacobian off three residual
    evaluations (:func:`set_coloured_jacobian`); :func:`packed_topology`'s integer
    arrays carry it, so a caller that keeps one between solves can check it."""
    return _coloured


def set_coloured_jacobian(enabled: bool) -> bool:
    """Let the compiled path read the banded Jacobian off three residual evaluations
    (True, the default) or build it one column at a time (False, as the reference);
    returns the previous setting. Both give the same bits; False is there to show it."""
    global _coloured
    previous = _coloured
    _coloured = bool(enabled)
    return previous


def _newton_compiled(tab, features, rtol, max_iter, scale):
    """:func:`newton` through :func:`piezocrawl._kernel.newton`, failures mapped to the
    reference's exceptions with the same last iterate."""
    slots = unknowns(tab, features)
    if not slots:
        return _newton_reference(tab, features, rtol, max_iter, scale)
    kernel = _kernel_module()
    n = len(slots)
    ints = [len(features), n, max_iter, int(_coloured)]
    ints += [_KIND_CODES[f.kind] for f in features]
    ints += [i for i, _ in slots] + [side for _, side in slots]
    z = [features[i].a if s == 0 else features[i].b for i, s in slots]
    floats = [f.a for f in features] + [f.b for f in features] + z
    length = tab.x1 - tab.x0
    params = (scale, rtol, NEWTON_GAP * length, JACOBIAN_STEP * length)
    out = kernel.newton_packed(
        tab.kernel_table,
        np.array(ints, dtype=np.int64),
        np.array(floats, dtype=np.float64),
        np.array(params + (ARMIJO, ACCEPT_BELOW, REJECT_BELOW, _STALL[0]), dtype=np.float64),
    ).tolist()
    status, it, n_spans = (int(v) for v in out[: kernel.N_HEADER])
    z, z_fail = out[kernel.N_HEADER : kernel.N_HEADER + n], out[kernel.N_HEADER + n :][:n]
    if status == kernel.OK:
        feats = set_positions(features, slots, z) if it else features
        return feats, _spans_from(out[kernel.N_HEADER + 2 * n :], n_spans), it
    if status == kernel.REFERENCE:
        return _newton_reference(tab, features, rtol, max_iter, scale)
    # the positions whose residuals failed matter only to a degenerate failure: built
    # there alone (a feature list costs a few microseconds per failed Newton)
    evaluated = (features, slots, z_fail) if status in _DEGENERATE_STATUSES else None
    raise _kernel_failure(
        kernel, status, tab, set_positions(features, slots, z), evaluated, max_iter
    )


def _spans_from(rows: list[float], n_spans: int) -> list[Span]:
    # rows: per span a, b, left, right (the kernels' end numbers), then its six values;
    # one pass over ten-tuples (slicing and int() per span cost as much as the Span)
    if not n_spans:
        return []
    ends = _END_BY_CODE
    tuples = zip(*[iter(rows)] * _SPAN_ROW, strict=True)
    return [
        Span(a, b, ends[left], ends[right], Ma, Va, Mb, Vb, ya, ypa)
        for a, b, left, right, Ma, Va, Mb, Vb, ya, ypa in tuples
    ]


_SPAN_ROW = 10
"""Entries per span in the kernels' output: a, b, left, right and the six values."""
_END_BY_CODE = {float(code): name for code, name in enumerate(_END_NAMES)}
"""Span end conditions by the kernels' number as it comes back, a float."""


def _kernel_failure(kernel, status, tab, iterate, evaluated, max_iter) -> NewtonFailure:
    """The reference's exception for a kernel status; ``iterate`` the last Newton iterate,
    ``evaluated`` (features, slots, positions) whose residuals failed, for the
    degenerate statuses."""
    if status in _DEGENERATE_STATUSES:
        # the reference's residuals raise the same DegenerateTopology, message and all
        try:
            residuals(tab, set_positions(*evaluated))
        except DegenerateTopology as exc:
            return exc
        return NoConvergence("the kernel's residuals failed where the reference's do not", iterate)
    messages = {
        kernel.COLLIDE: (ContactsCollide, "a difference step crosses a neighbouring contact"),
        kernel.STEP_REJECTED: (StepRejected, "no damped step keeps the contacts apart"),
        kernel.SINGULAR: (NoConvergence, "singular Jacobian"),
        kernel.NON_FINITE: (NoConvergence, "non-finite step"),
        kernel.BUDGET: (NoConvergence, f"no convergence in {max_iter} iterations"),
        kernel.STALLED: (Stalled, f"the residual stalled ({STALL_WINDOW} iterations)"),
    }
    kind, message = messages[status]
    return kind(message, iterate)


def solve_bounded(tab: PieceTable, features: list[Feature], *, scale: float = 1.0):
    """Robust fallback of :func:`newton`: trust-region reflective least squares (scipy's
    TRF) with every position confined between the midpoints to its starting neighbours,
    so the order cannot change. Ends on a bound mean two contacts want to merge
    (:class:`BoundReached`); a solution is polished by :func:`newton`.

    On the compiled path the least squares run in one kernel
    (:func:`piezocrawl._kernel.bounded_trf`: scipy's algorithm step for step on the
    compiled residuals, the same iterates bit for bit), and scipy itself only where
    the kernel cannot go on (:data:`SCIPY_LAST_RESORT`); on the reference path scipy
    runs on the Python residuals."""
    slots = unknowns(tab, features)
    if not slots:
        return newton(tab, features, scale=scale)
    z0, lo, hi = _bounded_box(tab, features, slots)
    bad = np.full(len(z0), FALLBACK_BAD_RESIDUAL)

    def reference_fun(z):
        try:
            r, _ = residuals(tab, set_positions(features, slots, z))
        except DegenerateTopology:
            return bad
        return np.asarray(r) / scale

    # scipy refuses empty bounds (two starting positions a hair apart) and a start whose
    # residual is not finite: no bounded solution from this start. Checked here, not by
    # catching scipy's ValueError, which would also swallow a bug raised in residuals
    # (the start on the reference residuals, so such a bug shows on either path)
    if not (np.all(lo < hi) and np.all((lo <= z0) & (z0 <= hi))):
        raise NoConvergence("least squares cannot start: empty bounds", features)
    if not np.all(np.isfinite(reference_fun(z0))):
        raise NoConvergence("least squares cannot start: residuals not finite", features)
    fun, jac = reference_fun, "2-point"
    if _use_compiled():
        if _trf_kernel:
            end = _bounded_kernel(tab, features, slots, scale, z0, lo, hi)
            if end is not None:
                return _bounded_outcome(tab, features, slots, *end, lo, hi, scale)
            if not SCIPY_LAST_RESORT:
                raise NoConvergence("least squares failed (kernel)", features)
        fun, jac = _compiled_residuals(tab, features, slots, scale, bad, lo, hi)
    x, r = _bounded_scipy(tab, fun, jac, z0, lo, hi)
    return _bounded_outcome(tab, features, slots, x, r, lo, hi, scale)


def _bounded_box(tab, features, slots):
    """(start, lower, upper) of the bounded fallback: each position between the
    midpoints to its starting neighbours (the strip's ends, :data:`BOUND_END_MARGIN`
    inside, for the outermost), the start clipped :data:`BOUND_START_MARGIN` inside."""
    z0 = np.array([features[i].a if s == 0 else features[i].b for i, s in slots], dtype=float)
    zs = np.concatenate([[tab.x0], z0, [tab.x1]])
    lo = 0.5 * (zs[:-2] + zs[1:-1])
    hi = 0.5 * (zs[1:-1] + zs[2:])
    # features with a fixed end (flats at the strip ends) keep their own extent
    lo = np.maximum(lo, tab.x0 + BOUND_END_MARGIN)
    hi = np.minimum(hi, tab.x1 - BOUND_END_MARGIN)
    return np.clip(z0, lo + BOUND_START_MARGIN, hi - BOUND_START_MARGIN), lo, hi


def _bounded_scipy(tab, fun, jac, z0, lo, hi):
    """scipy's TRF on ``fun``: (solution, its scaled residuals)."""
    from scipy.optimize import least_squares

    sol = least_squares(
        fun,
        z0,
        jac=jac,
        bounds=(lo, hi),
        method="trf",
        xtol=FALLBACK_TOL,
        ftol=FALLBACK_TOL,
        gtol=FALLBACK_TOL,
        x_scale=FALLBACK_X_SCALE * (tab.x1 - tab.x0),
        max_nfev=FALLBACK_MAX_NFEV,
    )
    return sol.x, sol.fun


def _bounded_kernel(tab, features, slots, scale, z0, lo, hi):
    """:func:`piezocrawl._kernel.bounded_trf` with :func:`_bounded_scipy`'s settings:
    (solution, its scaled residuals), or None where the kernel could not go on
    (:data:`piezocrawl._kernel.TRF_FAILED`)."""
    kernel = _kernel_module()
    ints = [len(features), len(slots), 0, 0]
    ints += [_KIND_CODES[f.kind] for f in features]
    ints += [i for i, _ in slots] + [side for _, side in slots]
    ends = [f.a for f in features] + [f.b for f in features]
    params = (scale, FALLBACK_X_SCALE * (tab.x1 - tab.x0), FALLBACK_TOL, FALLBACK_TOL)
    params += (FALLBACK_TOL, SCIPY_REL_STEP, FALLBACK_BAD_RESIDUAL)
    status, x, r, _ = kernel.bounded_trf(
        tab.kernel_table,
        np.array(ints, dtype=np.int64),
        np.concatenate([np.array(ends, dtype=np.float64), z0]),
        lo,
        hi,
        np.array(params, dtype=np.float64),
        FALLBACK_MAX_NFEV,
    )
    return None if status == kernel.TRF_FAILED else (x, r)


def _bounded_outcome(tab, features, slots, x, r, lo, hi, scale):
    """What the bounded least squares ended on: :class:`BoundReached` on a bound,
    :class:`NoConvergence` above :data:`FALLBACK_RESIDUAL`, else Newton's polish."""
    feats = set_positions(features, slots, x)
    span = hi - lo
    if np.any((x - lo < ON_BOUND * span) | (hi - x < ON_BOUND * span)):
        raise BoundReached("least squares ended on a bound: two contacts merge", feats)
    if float(np.max(np.abs(r))) > FALLBACK_RESIDUAL:
        raise NoConvergence("least squares did not converge", feats)
    return newton(tab, feats, scale=scale)


def _compiled_residuals(tab, features, slots, scale, bad, lo, hi):
    """The fallback's residual function and Jacobian on the kernels: the same values as
    the reference ``fun`` of :func:`solve_bounded` (``bad`` where the span solution
    fails) and as scipy's ``"2-point"`` differences of it
    (:func:`piezocrawl._kernel.fallback_jacobian`), the topology packed once."""
    from scipy.optimize._numdiff import approx_derivative

    kernel = _kernel_module()
    ints = [len(features), len(slots), 0, 0]
    ints += [_KIND_CODES[f.kind] for f in features]
    ints += [i for i, _ in slots] + [side for _, side in slots]
    ints = np.array(ints, dtype=np.int64)
    ends = np.array([f.a for f in features] + [f.b for f in features], dtype=np.float64)
    table = tab.kernel_table

    def fun(z):
        out = kernel.residuals_packed(table, ints, np.concatenate([ends, z]))
        if out[0] != kernel.OK:  # the reference raises DegenerateTopology there
            return bad
        return out[2:] / scale

    def jac(z):
        ok, transposed = kernel.fallback_jacobian(
            table, ints, np.concatenate([ends, z]), lo, hi, float(scale), SCIPY_REL_STEP
        )
        if ok:
            return transposed.T
        # a failed evaluation near z: scipy's own differences, as on the reference path
        return approx_derivative(fun, z, method="2-point", bounds=(lo, hi))

    return fun, jac


def solve_checked(tab: PieceTable, features: list[Feature], *, max_iter: int = NEWTON_MAX_ITER,
                  scale: float = 1.0):
    """:func:`newton`, then what the complementarity check decides on: the solution's
    polynomials (:func:`shape_pieces`), their lowest point
    (:func:`~piezocrawl._lowest.lowest_of_quartics`) and its point forces
    (:func:`point_forces`). Returns (features, iterations, pieces, (x, y) of the lowest
    point, forces, clamps); raises what :func:`newton` raises.

    Compiled, one kernel call (:func:`piezocrawl._warm.solve_checked`); the reference
    (:func:`set_compiled`) calls those four in turn: the same bits either way."""
    slots = unknowns(tab, features) if _use_compiled() else ()
    if not slots:  # the reference, or nothing to solve (newton's reference then too)
        return _checked_reference(tab, features, max_iter, scale)
    kernel, warm = _kernel_module(), _WARM
    n = len(slots)
    ints = [len(features), n, max_iter, int(_coloured)]
    ints += [_KIND_CODES[f.kind] for f in features]
    ints += [i for i, _ in slots] + [side for _, side in slots]
    z = [features[i].a if s == 0 else features[i].b for i, s in slots]
    out = warm.solve_checked(
        tab.kernel_table,
        np.array(ints, dtype=np.int64),
        np.array([f.a for f in features] + [f.b for f in features] + z, dtype=np.float64),
        _newton_params(scale, tab.x1 - tab.x0),
    )
    head = out[: warm.WARM_HEADER].tolist()
    status, it = int(head[0]), int(head[1])
    if status != kernel.OK:
        if status == kernel.REFERENCE:
            return _checked_reference(tab, features, max_iter, scale)
        z_all = out[warm.WARM_HEADER : warm.WARM_HEADER + 2 * n].tolist()
        evaluated = (features, slots, z_all[n:]) if status in _DEGENERATE_STATUSES else None
        raise _kernel_failure(
            kernel, status, tab, set_positions(features, slots, z_all[:n]), evaluated, max_iter
        )
    if it:
        z = out[warm.WARM_HEADER : warm.WARM_HEADER + n].tolist()
        features = set_positions(features, slots, z)
    return (features, it, *_checked_parts(out, warm.WARM_HEADER + 2 * n, head))


NOT_FITTED = False
"""What :func:`solve_certified` returns where the start does not fit: Newton failed,
a complementarity check or the balance failed."""


def solve_certified(tab: PieceTable, features: list[Feature], cert: np.ndarray, *,
                    max_iter: int, scale: float, balance: float):
    """:func:`solve_checked` and the certificate of its solution in one compiled call
    (:func:`piezocrawl._warm.solve_certified`), for the lean warm path: returns
    (features, iterations, the parts :func:`~piezocrawl.equilibrium.certified_result`
    reads) of a certified solution,
    :data:`NOT_FITTED` where Newton fails or the solution is not certified (balance
    errors above ``balance``), an :class:`Unchecked` (what :func:`solve_checked` gives)
    where the kernel leaves the check to the reference, or None on the pure-Python path
    or with nothing to solve (then :func:`solve_checked`): the Python check and
    ``checked_result`` give the same bits. No second kernel is called (nor loaded)."""
    if not _use_compiled():
        return None
    out = certified_packed(tab.kernel_table, tab.x0, tab.x1, features, cert,
                           max_iter=max_iter, scale=scale, balance=balance)
    if out is NEEDS_REFERENCE:  # as solve_checked: the four reference calls
        return Unchecked(_checked_reference(tab, features, max_iter, scale))
    return out


NEEDS_REFERENCE = ()
"""What :func:`certified_packed` returns where the kernel leaves Newton to the
reference (which needs the :class:`PieceTable` itself: :func:`solve_certified`)."""


def certified_packed(table: np.ndarray, x0: float, x1: float, features: list[Feature],
                     cert: np.ndarray, *, max_iter: int, scale: float, balance: float):
    """:func:`solve_certified` on the packed piece table ``table`` (``kernel_table``)
    whose ends are ``x0`` and ``x1``, on the compiled path: its answers, and
    :data:`NEEDS_REFERENCE` where it would call the reference; None on the pure-Python
    path too."""
    packed = packed_topology(features, x0, x1, max_iter, scale)
    if packed is None:
        return None
    ints, floats, params, slots = packed
    out, certified = _WARM.solve_certified(table, ints, floats, params, cert)
    return certified_answer(out, certified, features, slots, balance)


def packed_topology(features: list[Feature], x0: float, x1: float, max_iter: int,
                    scale: float):
    """(ints, floats, params, slots) of the compiled warm solve's arguments for
    ``features`` on a strip from ``x0`` to ``x1`` (``slots``: (feature, side) of each
    unknown, as ``unknowns``), or None: the pure-Python path, or no unknown.

    The integer array and the slots depend only on the features' kinds and on which
    flat edges lie on an end of the strip, so they are kept per such key
    (:func:`_packed_ints`) and shared between calls: they are only read (the kernels
    never write ``ints``). A warm solve then builds only the positions' array."""
    if not (_compiled and _KERNEL is not None) and not _use_compiled():
        return None
    # one pass over the features: their positions, the unknowns, and the key
    fa, fb, z, key = [], [], [], []
    for f in features:
        kind, a, b = f.kind, f.a, f.b
        fa.append(a)
        fb.append(b)
        if kind == POINT:
            z.append(a)
            key.append(0)
        elif kind == FLAT:
            lower, upper = a > x0, b < x1
            if lower:
                z.append(a)
            if upper:
                z.append(b)
            key.append(4 + lower + 2 * upper)
        else:
            key.append(_KIND_CODES[kind])
    if not z:
        return None
    key.append(max_iter)
    key.append(_coloured)
    packed = _PACKED.get(tuple(key))
    if packed is None:
        packed = _packed_ints(tuple(key))
    floats = np.array(fa + fb + z, dtype=np.float64)
    return packed[0], floats, _newton_params(scale, x1 - x0), packed[1]


_PACKED: dict = {}
""":func:`_packed_ints` by key: a gait or a sweep meets a few dozen topologies' kinds."""


def _packed_ints(key: tuple):
    """(ints, slots) of :func:`packed_topology` for its key: per feature 0 a point, 2 a
    tip, 3 a clamp, 4 + (a > x0) + 2 (b < x1) a flat; then max_iter and the colouring."""
    *codes, max_iter, colour = key
    kinds, where, sides = [], [], []
    for i, code in enumerate(codes):
        kinds.append(_KIND_CODES[FLAT] if code >= 4 else code)
        if code == 0 or code in (5, 7):
            where.append(i)
            sides.append(0)
        if code in (6, 7):
            where.append(i)
            sides.append(1)
    ints = np.array([len(codes), len(where), max_iter, int(colour), *kinds, *where, *sides],
                    dtype=np.int64)
    slots = tuple(zip(where, sides, strict=True))
    if len(_PACKED) >= 1024:
        _PACKED.clear()
    _PACKED[key] = ints, slots
    return ints, slots


def warm_kernels():
    """The compiled warm solve's module (:mod:`piezocrawl._warm`), once
    :func:`packed_topology` answered (the compiled path is on)."""
    return _WARM


def certified_answer(out: np.ndarray, certified: np.ndarray, features, slots, balance: float):
    """:func:`certified_packed`'s answer from the kernel's two arrays (``slots``:
    :func:`packed_topology`'s)."""
    warm = _WARM
    head = out[: warm.WARM_HEADER].tolist()
    status, it = int(head[0]), int(head[1])
    if status != 0:  # the kernel's OK
        return NEEDS_REFERENCE if status == _KERNEL.REFERENCE else NOT_FITTED
    verdict = certified[: warm.CERT_HEADER].tolist()
    if verdict[0] == 0 and (verdict[1] or not max(verdict[3], verdict[4]) <= balance):
        return NOT_FITTED
    n = len(slots)
    if it:
        z = out[warm.WARM_HEADER : warm.WARM_HEADER + n].tolist()
        features = set_positions(features, slots, z)
    k = warm.WARM_HEADER + 2 * n
    if verdict[0] != 0:  # the Python check decides: solve_checked's answer, unpacked
        return Unchecked((features, it, *_checked_parts(out, k, head)))
    return features, it, _certified_parts(out, k, head, certified, verdict)


class Unchecked(tuple):
    """:func:`solve_checked`'s answer, from :func:`solve_certified` where the Python
    check must decide (the compiled certificate left it to the reference)."""

    __slots__ = ()


def _certified_parts(out, k, head, certified, verdict) -> tuple:
    """(pieces, lowest height, smallest point force or None, the balance errors, what
    the contacts, clamp reactions and ground point forces are read from on first
    access) from the kernel's arrays (:func:`certified_rows` reads the last)."""
    nb, n_forces = int(head[2]), int(head[3])
    m = nb - 1
    y_at, m_at, rest_at = k + nb, k + nb + 5 * m, k + nb + 8 * m
    pieces = (out[k:y_at], out[y_at:m_at].reshape(5, m), out[m_at:rest_at].reshape(3, m))
    rows = (out, rest_at + 2 * n_forces, int(head[4]), certified, int(verdict[5]),
            int(verdict[6]))
    min_force = None if n_forces == 0 else verdict[2]
    return pieces, head[6], min_force, verdict[3], verdict[4], rows


def certified_rows(out, clamps_at, n_clamps, certified, n_contacts, n_ground) -> tuple:
    """(contact rows, clamp rows, ground point forces) of :func:`solve_certified`'s
    arrays, as views (the rows: :func:`piezocrawl._warm.solve_checked` for the clamps,
    :func:`piezocrawl._certify.certify` for the rest)."""
    clamps = out[clamps_at : clamps_at + 5 * n_clamps].reshape(n_clamps, 5)
    row = _WARM.CERT_HEADER + _WARM.CONTACT_ROW * n_contacts
    contacts = certified[_WARM.CERT_HEADER : row].reshape(n_contacts, _WARM.CONTACT_ROW)
    return contacts, clamps, certified[row:].reshape(n_ground, 2)


_PARAMS: dict = {}
"""Newton's packed parameters by (scale, length, stall factor): a continuation's solves
share them."""


def _newton_params(scale: float, length: float) -> np.ndarray:
    """[scale, rtol, gap, step h, Armijo, accept below, reject below, stall factor] as
    the kernels take them (:func:`piezocrawl._kernel.newton_packed`), kept (the array
    is only read)."""
    key = (scale, length, _STALL[0])
    params = _PARAMS.get(key)
    if params is None:
        if len(_PARAMS) >= 256:
            _PARAMS.clear()
        params = _PARAMS[key] = np.array(
            [scale, NEWTON_RTOL, NEWTON_GAP * length, JACOBIAN_STEP * length, ARMIJO,
             ACCEPT_BELOW, REJECT_BELOW, _STALL[0]], dtype=np.float64,
        )
    return params


def _checked_parts(out: np.ndarray, k: int, head: list) -> tuple:
    """(pieces, lowest point, forces, clamps) from the kernel's packed result, from
    entry ``k`` on (``head``: its header as floats)."""
    nb, n_forces, n_clamps = int(head[2]), int(head[3]), int(head[4])
    m = nb - 1
    y_at, m_at, rest_at = k + nb, k + nb + 5 * m, k + nb + 8 * m
    pieces = (out[k:y_at], out[y_at:m_at].reshape(5, m), out[m_at:rest_at].reshape(3, m))
    rest = out[rest_at:].tolist()  # the forces' (x, F), then the clamps' rows
    forces = list(zip(rest[: 2 * n_forces : 2], rest[1 : 2 * n_forces : 2], strict=True))
    clamps = []
    for c in range(n_clamps):
        left, x, force, couple, moment = rest[2 * n_forces + 5 * c : 2 * n_forces + 5 * c + 5]
        clamps.append(ClampForces(left == 1.0, x, force, couple, moment))
    return pieces, (head[5], head[6]), forces, clamps


def _checked_reference(tab, features, max_iter, scale):
    """:func:`solve_checked` as its four parts, one after the other."""
    from ._lowest import lowest_of_quartics

    features, spans, it = newton(tab, features, max_iter=max_iter, scale=scale)
    pieces = shape_pieces(tab, features, spans)
    low = lowest_of_quartics(pieces[0], pieces[1])
    return (features, it, pieces, low, *point_forces(tab, features, spans))


# --------------------------------------------------------------------------- polynomials
def shape_pieces(tab: PieceTable, features: list[Feature], spans: list[Span]):
    """Piecewise quartic y and quadratic M on a common set of breakpoints.

    Returns (breaks, ycoef, mcoef): ycoef[k] = (c4, c3, c2, c1, c0) of y in powers of
    (x - breaks[k]) (scipy PPoly order, highest first); mcoef[k] = (m2, m1, m0).
    Compiled (:func:`piezocrawl._kernel.shape_pieces`, the same numbers) unless
    :func:`set_compiled` chose the reference.
    """
    if _use_compiled():
        rows = [(s.a, s.b, s.Ma, s.Va, s.ya, s.ypa) for s in spans]
        flats = [(f.a, f.b) for f in features if f.kind == FLAT]
        return _kernel_module().shape_pieces(
            tab.kernel_table,
            np.array(rows, dtype=np.float64).reshape(len(rows), 6),
            np.array(flats, dtype=np.float64).reshape(len(flats), 2),
        )
    g = tab.g
    pieces = []  # (x_lo, x_hi, ycoefs, mcoefs)
    for s in spans:
        x = s.a
        y, yp, M, V = s.ya, s.ypa, s.Ma, s.Va
        j = tab.piece_at(s.a)
        last = len(tab.EI) - 1
        while True:
            xe = min(tab.x[j + 1] if j < last else tab.x[-1], s.b)
            h = xe - x
            if h > 0:
                EI, k, gq = tab.EI[j], tab.kappa[j], g * tab.q[j]
                c2 = k + M / EI
                c3 = V / EI
                c4 = -gq / EI
                pieces.append((x, xe, (c4 / 24, c3 / 6, c2 / 2, yp, y), (-gq / 2, V, M)))
                y += yp * h + c2 * h * h / 2 + c3 * h**3 / 6 + c4 * h**4 / 24
                yp += c2 * h + c3 * h * h / 2 + c4 * h**3 / 6
                M += V * h - gq * h * h / 2
                V -= gq * h
            if xe >= s.b or j >= last:
                break
            j += 1
            x = xe
            V -= g * tab.mass[j]
    for f in features:
        if f.kind == FLAT:
            # inside a flat region M is constant; split at piece boundaries
            mf = flat_moment(tab, f.a, f.b)
            cuts = [f.a] + [xb for xb in tab.x if f.a < xb < f.b] + [f.b]
            for lo, hi in zip(cuts[:-1], cuts[1:], strict=True):
                pieces.append((lo, hi, (0.0, 0.0, 0.0, 0.0, 0.0), (0.0, 0.0, mf)))
    pieces.sort(key=lambda p: p[0])
    breaks = np.array([p[0] for p in pieces] + [pieces[-1][1]])
    ycoef = np.array([p[2] for p in pieces]).T
    mcoef = np.array([p[3] for p in pieces]).T
    return breaks, ycoef, mcoef


@dataclass(frozen=True, slots=True)
class ClampForces:
    """What a clamp does to the strip, as the kernel finds it (signs: :func:`point_forces`)."""

    left: bool
    """True at the left end x0, False at the right end x1."""
    position: float
    """The clamped end, m."""
    force: float
    """Vertical force on the strip, N, up > 0."""
    couple: float
    """Moment applied to the strip, N m, counterclockwise > 0."""
    bending_moment: float
    """Bending moment in the strip at the clamp, N m."""


def point_forces(tab: PieceTable, features: list[Feature], spans: list[Span]):
    """Point forces (x, F) at point contacts, tips and flat edges; clamp reactions apart.

    Returns (list of (x, F) of ground contacts, list of :class:`ClampForces`, left
    first): F the clamp's vertical force on the strip (up > 0), couple the moment it
    applies to the strip (counterclockwise > 0), M the bending moment in the strip at
    the clamp. Nothing lies beyond an end, so a point force F there makes
    the shear V jump from 0 and a counterclockwise couple C makes M jump by -C:
    left F = V(x0+) + g m0, C = -M(x0+); right F = g m1 - V(x1-), C = M(x1-). When a flat
    region reaches the clamp, V = 0 and M = -EI kappa0 there: the clamp holds the
    couple and any payload on it, the ground the rest.
    """
    g = tab.g
    by_end = {s.b: s for s in spans}
    by_start = {s.a: s for s in spans}
    forces, clamps = [], []
    for f in features:
        if f.kind == POINT:
            m = tab.mass_at(f.a)
            forces.append((f.a, by_start[f.a].Va - by_end[f.a].Vb + g * m))
        elif f.kind == TIP:
            if f.a == tab.x0:
                forces.append((f.a, by_start[f.a].Va + g * tab.end_mass(0)))
            else:
                forces.append((f.a, g * tab.end_mass(1) - by_end[f.a].Vb))
        elif f.kind == CLAMPED:
            if f.a == tab.x0:
                s = by_start.get(f.a)
                V, M = (s.Va, s.Ma) if s is not None else (0.0, flat_moment(tab, f.a, f.a))
                clamps.append(ClampForces(True, tab.x0, V + g * tab.end_mass(0), -M, M))
            else:
                s = by_end.get(f.a)
                V, M = (s.Vb, s.Mb) if s is not None else (0.0, flat_moment(tab, f.a, f.a))
                clamps.append(ClampForces(False, tab.x1, g * tab.end_mass(1) - V, M, M))
        elif f.kind == FLAT:
            if f.a > tab.x0 and f.a in by_end:
                forces.append((f.a, -by_end[f.a].Vb + g * tab.mass_at(f.a)))
            if f.b < tab.x1 and f.b in by_start:
                forces.append((f.b, by_start[f.b].Va + g * tab.mass_at(f.b)))
    return forces, clamps
