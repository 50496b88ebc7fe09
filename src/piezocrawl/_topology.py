"""Contact topologies: the complementarity checks of an exact solution and the edits.

Private module. A *topology* is a list of :class:`Feature` (touch points, flat
regions, tips, clamps), left to right. :func:`piezocrawl._proposal.topology_from_qp`
proposes one from the discretised solution (its tolerances are in
:mod:`piezocrawl._tolerances`); :func:`check` tests an exact solution of it
(:mod:`piezocrawl._beam`) for complementarity and returns typed
:class:`Violation` records; the edits here (:func:`normalize`,
:func:`detach_free_end`, :func:`merge_closest`, ...) are what the repairs
(:mod:`piezocrawl._repair`) and the search (:mod:`piezocrawl._search`) apply.
Every tolerance they use is a field of :class:`~piezocrawl._tolerances.Tolerances`,
scaled once per solve.

``__all__`` re-exports :class:`Feature`, :class:`FeatureKind` and :class:`Tolerances`
on purpose: with the checks' own types they are the vocabulary of a check (what it
takes and what it returns), so a reader of topologies finds them here; they are
defined in :mod:`piezocrawl._beam` and :mod:`piezocrawl._tolerances`.

Why this module is long: the checks and the edits that repair what they find share
one set of conventions (an end's features, flats' moments, the tolerances); the
free-end CLOSE check (2026-12-24) took it past 400 lines, and a split would put a
check apart from the edit (:func:`normalize`, :func:`merge_closest`) that its
repair applies.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from dataclasses import dataclass
from enum import StrEnum
from operator import attrgetter

import numpy as np
from scipy.interpolate import PPoly

from . import _beam
from ._beam import CLAMPED, END_KINDS, FLAT, POINT, TIP, Feature, FeatureKind, PieceTable
from ._lowest import lowest_of_quartics
from ._tolerances import Tolerances

__all__ = ["Feature", "FeatureKind", "Tolerances", "Violation", "ViolationKind", "check",
           "check_solved"]  # fmt: skip

BUMP_START_FRACTION = 0.25
"""Start half-width of a junction bump as a fraction of l = sqrt(2 dM / (q g)).

l is the length over which the weight alone builds up a moment jump dM (a
cantilever's lift-off length), the bump's only length scale. Between two flat
regions on a strip of one section the exact bump reaches 1.038 l into the side with
the smaller kappa0 and 0.278 l into the other (its three edge conditions,
tests/test_topology.py; the solver agrees to 1e-6). A quarter of l either side is a
start inside the bump on both sides, from which Newton moves the edges out; it is
the value the search was tuned with (a better start is a behaviour change)."""

BUMP_REACH_UNCURLED = 1.03795485
"""How far the exact junction bump reaches into the side with the smaller kappa0, in
units of l = sqrt(2 dM / (q g)) (dM the jump of -EI kappa0).

Between two flat regions of one section (same EI and q either side) the bump is the
same shape for every curvature once lengths are scaled by l: shifting kappa0 by the
smaller side's value leaves M'' = -q g and the edge conditions M = the flats' moments,
y = y' = 0 unchanged. Its three conditions (tests/test_topology.py, ``_bump_extent``)
give the two reaches: this one and :data:`BUMP_REACH_CURLED`. A bump started at its
exact edges needs one Newton step where a narrow symmetric start may not converge at
all: sub-volt bumps are a tenth of a millimetre wide and femtometres high."""

BUMP_REACH_CURLED = 0.27811916
"""How far the exact junction bump reaches into the side with the larger kappa0, in
units of l (:data:`BUMP_REACH_UNCURLED`)."""

DETACH_FLAT_FRACTION = 0.8
"""A free end lifting off over more than this fraction of the flat region it ends
leaves too short a flat (its two edges would start closer than a fifth of its
extent): a touch point at the flat's inner end is started instead."""

BUMP_FLAT_SHARE = 0.45
"""A junction bump cut out of a flat region takes at most this share of the flat's
length each side, so each remaining side keeps at least a tenth of it."""


class ViolationKind(StrEnum):
    """What a complementarity check found wrong with an exact solution."""

    BELOW = "below"
    """The strip passes below the ground (value: the lowest height, m)."""
    CLOSE = "close"
    """Two contacts a hair apart (value: the gap, m)."""
    PULL = "pull"
    """The ground pulls at a point (value: the force, N, negative)."""
    JUNCTION = "junction"
    """A flat region contains a jump of -EI kappa0 (value 0)."""
    FLAT_END = "flat_end"
    """A flat region reaches a free end where M = -EI kappa0 != 0 (value: M, N m)."""


@dataclass(frozen=True)
class Violation:
    """One complementarity violation of an exact solution, at ``x`` (m)."""

    kind: ViolationKind
    x: float
    value: float


@dataclass(slots=True)
class CheckResult:
    """What :func:`check` found: the violations (empty: complementarity holds), the
    solution's polynomials (:func:`piezocrawl._beam.shape_pieces`), its lowest height
    (m), its smallest ground point force (N; None without one) and the kernel's point
    forces and clamp forces (:func:`piezocrawl._beam.point_forces`, which the result
    is built from). Its y(x) as a
    ``PPoly``, :attr:`shape`, is built on first access: a check that fails never
    needs one."""

    violations: list[Violation]
    pieces: tuple
    min_height: float
    min_point_force: float | None
    kernel_forces: tuple = ((), ())
    """(ground point forces, clamp forces) as :func:`piezocrawl._beam.point_forces` gives."""
    _shape: PPoly | None = None

    @property
    def shape(self) -> PPoly:
        """y(x) of the checked solution (PPoly's default extrapolation)."""
        if self._shape is None:
            breaks, yc, _ = self.pieces
            self._shape = PPoly(yc, breaks)
        return self._shape


def lowest_point(poly: PPoly) -> tuple[float, float]:
    """(x, y) of the lowest point of a piecewise polynomial on its breakpoints' range:
    its critical points there and the breakpoints are the candidates (of degree <= 4,
    :func:`piezocrawl._lowest.lowest_of_quartics`; higher, PPoly's roots)."""
    if poly.c.shape[0] <= 5 and poly.c.ndim == 2:
        return lowest_of_quartics(poly.x, poly.c)
    crit = poly.derivative().roots(extrapolate=False)
    crit = crit[np.isfinite(crit)]
    cand = np.concatenate([crit, poly.x])
    yv = poly(cand)
    k = int(np.nanargmin(yv))
    return float(cand[k]), float(yv[k])


def check(tab: PieceTable, features, spans, tol: Tolerances) -> CheckResult:
    """Complementarity of an exact solution: y >= 0, contacts apart, no pull, flat
    regions free of junctions and of free ends with a moment."""
    pieces = _beam.shape_pieces(tab, features, spans)
    # the lowest point inside the breakpoints, from the coefficients themselves (a
    # passed check builds the result's PPoly from the same arrays, on first access)
    low = lowest_of_quartics(pieces[0], pieces[1])
    forces, clamps = _beam.point_forces(tab, features, spans)
    return check_solved(tab, features, pieces, low, forces, clamps, tol)


def check_solved(tab: PieceTable, features, pieces, low, forces, clamps, tol: Tolerances):
    """:func:`check` on what it reads off the solution: its polynomials ``pieces``, their
    lowest point ``low`` (x, y) and its point ``forces`` and ``clamps``
    (:func:`piezocrawl._beam.solve_checked` gives them all at once)."""
    x_low, y_low = low
    problems = []
    if y_low < -tol.below:
        problems.append(Violation(ViolationKind.BELOW, x_low, y_low))
    body = [f for f in features if f.kind not in END_KINDS]
    for f, g in zip(body[:-1], body[1:], strict=True):
        if g.a - f.b < tol.close:
            problems.append(Violation(ViolationKind.CLOSE, float(f.b), float(g.a - f.b)))
    for e in (c for c in features if c.kind == CLAMPED):  # a contact a hair short of it
        for f in body:  # is the contact reaching it (#4132 of issue #10: 0.2 um short)
            gap = f.a - e.a if f.a >= e.a else e.a - f.b
            if 0.0 < gap < tol.close:
                problems.append(Violation(ViolationKind.CLOSE, float(e.a), float(gap)))
    problems += _short_of_free_end(tab, features, body, tol)
    min_force = None
    for x, f in forces:
        if min_force is None or f < min_force:
            min_force = float(f)
        if f < -tol.pull:
            problems.append(Violation(ViolationKind.PULL, float(x), float(f)))
    flats = [f for f in features if f.kind == FLAT]
    if flats:
        clamped = {g.a for g in features if g.kind == CLAMPED}
        for f in flats:
            problems += _flat_violations(tab, f, clamped, tol)
    return CheckResult(problems, pieces, y_low, min_force, (forces, clamps))


def _short_of_free_end(tab: PieceTable, features, body, tol: Tolerances):
    """CLOSE at a free end that a contact stops a hair (< tol.close) short of.

    Why (2026-12-24, issue #10): the overhang d beyond a flat gives the flat's end
    the moment q g d^2 / 2 + m_end g d, a flat's end has M = -EI kappa0 =: Mf, so the
    exact flat ends d* short (erratum 8, :func:`detach_free_end`). Where |Mf| <=
    tol.moment, d* = 0, yet one a hair short certifies too (q g d^2 / 2 < 5e-13 W L,
    under tol.moment >= 1e-9 W L): the normal form takes the end. Where |Mf| is
    over it, the flat on the end is FLAT_END and one a hair short may be exact (a
    heavy end mass: d* = Mf / (m_end g)): not flagged. A touch point a hair inside a
    free end is the limit of a tip (y'(end) -> 0, no moment condition at either):
    flagged. Beside a tip likewise (a tip and a flat are 2 sqrt(Mf / (q g)) apart,
    over 6e-5 L once |Mf| > tol.moment). ``_certify._violations`` counts the same.
    """
    out = []
    clamped = [e.a for e in features if e.kind == CLAMPED]
    x, moments = tab.x, tab.flat_moments
    for x_end, m_end in ((x[0], moments[0]), (x[-1], moments[-1])):
        if x_end in clamped:
            continue
        for f in body:
            gap = f.a - x_end if x_end == x[0] else x_end - f.b
            if 0.0 < gap < tol.close and (f.kind != FLAT or abs(m_end) <= tol.moment):
                out.append(Violation(ViolationKind.CLOSE, float(x_end), float(gap)))
    return out


def _flat_violations(tab: PieceTable, f: Feature, clamped: set, tol: Tolerances):
    """Every piece under a flat region (x[k] < f.b, x[k + 1] > f.a: by bisection) must
    have the same -EI kappa0, and one that reaches a free end must have none."""
    out, x, m_tol = [], tab.x, tol.moment
    lo, hi = max(bisect_right(x, f.a) - 1, 0), min(bisect_left(x, f.b), len(tab.EI))
    moments, jumps = tab.flat_moments[lo:hi], tab.moment_jumps
    for k1 in range(lo + 1, hi):  # consecutive pieces: the jump at their shared boundary
        if jumps[k1] > m_tol:
            out.append(Violation(ViolationKind.JUNCTION, float(x[k1]), 0.0))
            break
    if f.a <= x[0] and x[0] not in clamped and abs(moments[0]) > m_tol:
        out.append(Violation(ViolationKind.FLAT_END, x[0], moments[0]))
    if f.b >= x[-1] and x[-1] not in clamped and abs(moments[-1]) > m_tol:
        out.append(Violation(ViolationKind.FLAT_END, x[-1], moments[-1]))
    return out


# --------------------------------------------------------------------------- edits
def bump_half_width(tab: PieceTable, x: float) -> float:
    """Start half-width of the bump at a junction at ``x`` where -EI kappa0 jumps.

    Gravity must build up the moment jump dM over the bump: l ~ sqrt(2 dM / (q g)),
    times :data:`BUMP_START_FRACTION`.
    """
    k = tab.piece_right_of(x)
    qg = max(tab.g * min(tab.q[k], tab.q[k - 1]), 1e-300)
    return BUMP_START_FRACTION * math.sqrt(2 * tab.moment_jumps[k] / qg)


def bump_edges(tab: PieceTable, x: float) -> tuple[float, float]:
    """How far the exact bump at a junction at ``x`` reaches to its left and its right.

    :data:`BUMP_REACH_UNCURLED` l into the side with the smaller kappa0,
    :data:`BUMP_REACH_CURLED` l into the other, l = sqrt(2 dM / (q g)): exact between
    two flat regions of one section, a start near the bump where the sections differ
    (l then from the lighter side, as :func:`bump_half_width`).
    """
    k = tab.piece_right_of(x)
    qg = max(tab.g * min(tab.q[k], tab.q[k - 1]), 1e-300)
    ell = math.sqrt(2 * tab.moment_jumps[k] / qg)
    # flat moment -EI kappa0: the larger one is on the side of the smaller kappa0
    left_uncurled = -tab.flat_moments[k - 1] / tab.EI[k - 1] < -tab.flat_moments[k] / tab.EI[k]
    reach = (BUMP_REACH_UNCURLED * ell, BUMP_REACH_CURLED * ell)
    return reach if left_uncurled else reach[::-1]


def detach_free_end(tab: PieceTable, flat: Feature, side: str | None = None) -> list[Feature]:
    """Features replacing a flat region that runs into a free end where kappa0 != 0.

    A flat region has M = -EI kappa0, a free end M = 0, so the end cannot lie flat.
    A concave-up end (kappa0 > 0) lifts off over the overhang d whose weight builds
    the moment up, q g d^2 / 2 + m_end g d = EI kappa0 (erratum 8; exact for a
    uniform end piece). A concave-down end presses its tip down and lifts behind it:
    between the tip (y = 0, M = 0, net upward force N) and the flat (y = y' = 0,
    M = Mf = -EI kappa0 > 0) over a length S, M(s) = N s - q g s^2 / 2 with
    M(S) = Mf, and y(tip) = int_0^S s (M - Mf) / EI ds = 0 gives
    N S / 3 - q g S^2 / 8 - Mf / 2 = 0; together q g S^2 / 24 = Mf / 6, so
    S = 2 sqrt(Mf / (q g)) whatever mass sits on the tip (the ground carries it
    there directly; N > 0, so the tip presses).
    """
    at_left = flat.a <= tab.x0 if side is None else side == "left"
    x_end = tab.x0 if at_left else tab.x1
    j = tab.piece_at(x_end) if at_left else tab.piece_left_of(x_end)
    m = -tab.flat_moments[j]  # EI kappa0 of the end piece
    q = max(tab.q[j], 1e-300)
    qg = max(tab.g * q, 1e-300)
    if m < 0:  # the tip touches: S = 2 sqrt(|m| / (q g)), no end mass in it
        d = 2 * math.sqrt(abs(m) / qg)
    else:  # the overhang that gravity needs to build m up (erratum 8)
        mu = (tab.mass[0] if at_left else tab.mass[-1]) / q
        d = -mu + math.sqrt(mu * mu + 2 * abs(m) / qg)
    extent = flat.b - flat.a
    out: list[Feature] = []
    if m < 0 and at_left:  # concave down at the left end: the tip touches
        out.append(Feature(TIP, tab.x0, tab.x0))
    if d < DETACH_FLAT_FRACTION * extent:
        out.append(
            Feature(FLAT, flat.a + d, flat.b) if at_left else Feature(FLAT, flat.a, flat.b - d)
        )
    else:
        mid = flat.b if at_left else flat.a
        out.append(Feature(POINT, mid, mid))
    if m < 0 and not at_left:
        out.append(Feature(TIP, tab.x1, tab.x1))
    return out


def normalize(tab: PieceTable, features: list[Feature], merge_gap: float) -> list[Feature]:
    """Sort features and merge those that overlap or nearly touch into flat regions."""
    # the ends read once: their property calls were a third of this function's time
    x0, x1 = tab.x[0], tab.x[-1]
    ends, body = [], []
    for f in features:
        (ends if f.kind in END_KINDS else body).append(f)
    body.sort(key=attrgetter("a"))  # stable, as sorted() of them was
    merged: list[Feature] = []
    # a flat edge closer to an end than Newton keeps positions from it (NEWTON_GAP) is
    # at that end: Newton could step it onto the end, where its equation vanishes
    at_end = _beam.NEWTON_GAP * (x1 - x0)
    for f in body:
        if merged and f.a - merged[-1].b < merge_gap:
            prev = merged.pop()
            f = Feature(FLAT, min(prev.a, f.a), max(prev.b, f.b))
        if f.kind == FLAT and (f.a - x0 < at_end or x1 - f.b < at_end):
            f = Feature(FLAT, x0 if f.a - x0 < at_end else f.a, x1 if x1 - f.b < at_end else f.b)
        merged.append(f)
    out = []
    for e in ends:
        x = e.a
        near = [m for m in merged if abs(m.a - x) < merge_gap or abs(m.b - x) < merge_gap]
        if e.kind == TIP and near:
            # the tip is part of a contact that reaches the end: extend it there
            m = near[0]
            merged[merged.index(m)] = Feature(FLAT, min(m.a, x), max(m.b, x))
            continue
        if e.kind == CLAMPED:
            for m in near:
                merged[merged.index(m)] = Feature(FLAT, min(m.a, x), max(m.b, x))
        out.append(e)
    # one feature per end, and a clamp before a tip: a repair may put a tip on a
    # clamped end, and keeping the tip would solve the problem without its clamp
    left = [f for f in out if f.a == x0]
    right = [f for f in out if f.a == x1]
    mid = merged + [f for f in out if f.a != x0 and f.a != x1]  # merged: no end kinds
    left.sort(key=lambda f: f.kind != CLAMPED)
    right.sort(key=lambda f: f.kind != CLAMPED)
    mid.sort(key=attrgetter("a"))
    return left[:1] + mid + right[:1]


def with_clamps(tab: PieceTable, features, left: bool, right: bool) -> list[Feature]:
    """``features`` holding the problem's clamps: at a clamped end the clamp, whatever
    the topology had there (a caller's predicted topology may leave it out)."""
    ends = [x for x, on in ((tab.x0, left), (tab.x1, right)) if on]
    kept = [f for f in features if not (f.kind in END_KINDS and f.a in ends)]
    return kept + [Feature(CLAMPED, x, x) for x in ends]


def junction_between(tab: PieceTable, lo: float, hi: float, m_tol: float) -> bool:
    """Whether the flat-region moment -EI kappa0 jumps somewhere in (lo, hi)."""
    jumps = tab.moment_jumps
    return any(lo < tab.x[k] < hi and jumps[k] > m_tol for k in range(1, len(tab.EI)))


def merge_closest(tab: PieceTable, features: list[Feature], tol: Tolerances):
    """Merge the two neighbouring contacts closest together (if closer than
    ``tol.merge_within``), or a contact with the end it runs into; None if none is.

    Two contacts either side of a junction are never merged: a flat region cannot
    contain a junction (they keep the bump between them).
    """
    body = [(i, f) for i, f in enumerate(features) if f.kind not in END_KINDS]
    best, gap = None, tol.merge_within
    for (i, f), (j, g) in zip(body[:-1], body[1:], strict=True):
        if g.a - f.b < gap and not junction_between(tab, f.b, g.a, tol.moment):
            best, gap = (i, j), g.a - f.b
    drop = None
    for i, f in enumerate(features):  # a contact running into a tip or clamp at an end
        if f.kind in END_KINDS:
            for j, g in body:
                d = g.a - tab.x0 if f.a == tab.x0 else tab.x1 - g.b
                if d <= 0.0 and f.kind == CLAMPED:
                    # a flat region held by the clamp that shrinks towards it: the
                    # clamp alone holds that end
                    d, drop = g.b - g.a, j
                if d < gap:
                    best, gap = (i, j), d
    if drop is not None and best is not None and best[1] == drop:
        return [h for k, h in enumerate(features) if k != drop]
    into_end = _into_free_end(tab, features, body, gap, tol)
    if into_end is not None:
        return into_end
    if best is None:
        return None
    i, j = best
    f, g = features[i], features[j]
    keep = [f if f.kind == CLAMPED else g] if CLAMPED in (f.kind, g.kind) else []
    out = [h for k, h in enumerate(features) if k not in (i, j)] + keep
    out.append(Feature(FLAT, min(f.a, g.a), max(f.b, g.b)))
    return out


def _into_free_end(tab, features, body, gap: float, tol: Tolerances):
    """A contact closer than ``gap`` to a free end becomes a tip there (or a flat
    region reaching it, if it is a flat of some length)."""
    ends = {f.a for f in features if f.kind in END_KINDS}
    for j, g in body:
        for x_end, d in ((tab.x0, g.a - tab.x0), (tab.x1, tab.x1 - g.b)):
            if x_end not in ends and 0 < d < gap:
                out = [h for k, h in enumerate(features) if k != j]
                lo, hi = (tab.x0, g.b) if x_end == tab.x0 else (g.a, tab.x1)
                out.append(
                    Feature(TIP, x_end, x_end)
                    if g.kind == POINT or g.b - g.a < tol.tip_flat
                    else Feature(FLAT, lo, hi)
                )
                return out
    return None


def collapse_flat(features: list[Feature]):
    """The shortest flat region replaced by a touch point at its middle (None if none)."""
    flats = [i for i, f in enumerate(features) if f.kind == FLAT]
    if not flats:
        return None
    i = min(flats, key=lambda k: features[k].b - features[k].a)
    f = features[i]
    mid = 0.5 * (f.a + f.b)
    out = list(features)
    out[i] = Feature(POINT, mid, mid)
    return out


def with_feature(features: list[Feature], kind: FeatureKind, x: float) -> list[Feature]:
    """The features plus one of ``kind`` at ``x`` (a == b), sorted by position."""
    return sorted([*features, Feature(kind, x, x)], key=lambda f: f.a)
