"""The limit case of junction bumps lower than a stated height.

Private module. Where the natural curvature -EI kappa0 jumps by dM at a junction of a
strip lying flat, the strip lifts off in a bump l ~ sqrt(2 dM / (q g)) wide and
:data:`BUMP_HEIGHT_COEFFICIENT` dM l^2 / EI high: at sub-volt voltages a tenth of a
millimetre wide and picometres to nanometres high. Next to a payload, or several in a
row, such bumps can defeat the topology search (stress run of issue #10: 31 of 10^5
configurations). Their *limit* is the same problem with those junctions gone: every
run of pieces joined by junctions whose bumps are lower than :data:`BUMP_HEIGHT_LIMIT`
takes one natural-curvature moment, that of its piece with the smallest |EI kappa0|
(a sub-volt actuator beside unpowered ones is taken as unpowered). :func:`limit_case`
builds that problem's piece table; the solver certifies its solution exactly as any
other (y >= 0, contact forces >= 0, balance, complementarity on the exact
polynomials) and says in the result's message which junctions it dropped, the highest
of their bumps and the largest change of natural curvature (:meth:`LimitCase.describe`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ._beam import Feature, PieceTable
from ._repair import bump_reach, flat_with_bumps
from ._tolerances import Tolerances
from ._topology import BUMP_REACH_CURLED, BUMP_REACH_UNCURLED

BUMP_HEIGHT_COEFFICIENT = 0.013461894
"""Height of the exact junction bump between two flat regions of one section, in units
of dM l^2 / EI, l = sqrt(2 dM / (q g)): the bump's three edge conditions
(:data:`piezocrawl._topology.BUMP_REACH_UNCURLED`) give M on it, and y is its double
integral from the uncurled edge (highest 0.834 l from that edge). tests/test_limit.py
derives it apart from the package."""

BUMP_HEIGHT_LIMIT = 1e-9
"""m, absolute: a junction whose bump would be lower than this (one nanometre, a few
atomic spacings, far below any flatness of a real strip or ground) may be dropped in
the limit case. It is used only when the exact search has failed or spent
:data:`piezocrawl.solver.LIMIT_PATIENCE` topologies; no certificate tolerance moves."""


@dataclass(frozen=True)
class LimitCase:
    """A problem's limit with its low junction bumps dropped (:func:`limit_case`)."""

    tab: PieceTable
    """The piece table of the limit problem (natural curvatures changed, all else kept)."""
    junctions: tuple[float, ...]
    """Positions of the dropped junctions, m."""
    bump_height: float
    """The highest bump dropped (its estimate, :func:`bump_height`), m."""
    curvature_change: float
    """The largest change of a piece's natural curvature kappa0, 1/m."""
    height_limit: float
    """The height limit it was built with, m (:data:`BUMP_HEIGHT_LIMIT`)."""
    source: PieceTable | None = None
    """The piece table of the problem itself (its own natural curvatures)."""
    force_shift: float = 0.0
    """N: the largest weight one dropped bump moves across its junction, an estimate
    of how far the limit's contact forces on either side of it may be off. The exact
    bump between two flats of one section rests on point forces q g b l and q g a l at
    its edges (a = :data:`~piezocrawl._topology.BUMP_REACH_UNCURLED` into the uncurled
    side, b = :data:`~piezocrawl._topology.BUMP_REACH_CURLED`), so it carries
    (a - b) q g l = 0.760 q g l = 0.760 sqrt(2 dM q g) of weight over to the curled side
    (the independent review of issue #10 derived it; 4-11 % of an actuator's weight on
    the stress cases where the limit was once returned); the heavier side's q here.
    Exact for one section; where the sections differ it is an estimate, not a bound
    (the second review solved the two-section bump: 0.3-1.2 x this for EI and q
    ratios of 0.2-5)."""

    def lifted_pieces(self, flats) -> tuple[int, ...]:
        """The pieces whose natural curvature the limit changed but which the flat
        regions ``flats`` ((start, end) pairs, m) of its solution do not cover.

        Only where a changed piece lies flat is the limit the exact solution but for
        bumps of at most :attr:`bump_height`: a lifted piece's shape changes with its
        curvature, by about curvature_change x length^2 (0.27 um over 0.1 m at
        5.3e-5 1/m, stress #11691 at seed 0), far above the height limit. Empty: the
        limit is faithful to the height limit."""
        x = self.tab.x
        changed = [i for i, k in enumerate(self.tab.kappa) if k != self.source.kappa[i]]
        return tuple(i for i in changed if not any(a <= x[i] and x[i + 1] <= b for a, b in flats))

    def crowded_junctions(self, flats) -> tuple[float, ...]:
        """The dropped junctions whose bump (its reach either side,
        :func:`~piezocrawl._repair.bump_reach` on :attr:`source`) does not fit inside
        one of the flat regions ``flats`` ((start, end) pairs, m) of the limit's
        solution. Where a bump would reach past a flat's edge the exact strip lifts
        off differently there, by more than :attr:`bump_height` (paper robot,
        [76.8, 0, -0.48, 0, 0] V: the limit's flat starts 0.16 mm past the junction
        at -50 mm, whose bump reaches 1.7 and 6.4 mm; the limit's height is off by
        2.4e-9 m, 7 x its bump height; found by the second review of issue #10).
        Empty (with no :meth:`lifted_pieces`): the limit is faithful."""
        out = []
        for xj in self.junctions:
            left, right = bump_reach(self.source, xj)
            if not any(a < xj - left and xj + right < b for a, b in flats):
                out.append(xj)
        return tuple(out)

    def exact_start(self, features: list[Feature], tol: Tolerances) -> list[Feature]:
        """A start for the problem itself from the topology ``features`` of a certified
        limit solution: every flat cut at each junction inside it at the bump's exact
        edges (:func:`~piezocrawl._repair.flat_with_bumps`, on :attr:`source`).

        Where the limit's flats cover its dropped junctions this is the exact topology
        but for the bumps: on the four limit cases left of seed 0's first 20000 stress
        configurations (#4132, #8041, #10939, #18608), each certified exactly in one
        Newton solve from it (under 1 ms), after 81-169 topologies that ended in the
        limit."""
        cut = flat_with_bumps(self.source, list(features), tol)
        return list(features) if cut is None else cut

    def describe(self) -> str:
        """One line for the result's message: what was dropped and the tolerance."""
        where = ", ".join(f"{x * 1e3:.4g}" for x in self.junctions)
        return (
            f"limit case: junction bumps lower than {self.height_limit:.3g} m dropped at "
            f"x = {where} mm (highest {self.bump_height:.3g} m, natural curvature changed "
            f"by at most {self.curvature_change:.3g} 1/m, up to {self.force_shift:.3g} N "
            f"of weight moved across a dropped junction)"
        )


def bump_height(tab: PieceTable, jump: float, k: int) -> float:
    """Height, m, of the bump a jump ``jump`` (N m) of -EI kappa0 raises at boundary ``k``.

    Exact between two flat regions of one section (:data:`BUMP_HEIGHT_COEFFICIENT`);
    where the sections differ, the more flexible side's EI and the lighter side's q: an
    upper bound of the exact bump (tests/test_limit.py solves it for EI and q ratios of
    0.2-5 either way round: 2-100 % of this). Infinite without gravity: nothing
    flattens it.
    """
    qg = tab.g * min(tab.q[k - 1], tab.q[k])
    if qg <= 0.0:
        return math.inf
    ei = min(tab.EI[k - 1], tab.EI[k])
    # l^2 = 2 dM / (q g), so dM l^2 / EI = 2 dM^2 / (EI q g)
    return BUMP_HEIGHT_COEFFICIENT * 2.0 * jump * jump / (ei * qg)


def limit_case(
    tab: PieceTable, moment_tolerance: float, height_limit: float = BUMP_HEIGHT_LIMIT
) -> LimitCase | None:
    """The limit problem without the junctions whose bumps are lower than
    ``height_limit`` (module docstring), or None if there is no such junction (a jump
    below ``moment_tolerance``, N m, is no junction: the checks ignore it already).

    Each run of pieces joined by such junctions (or by none) takes the flat moment of
    its piece with the smallest |EI kappa0|; a piece whose own change would raise a
    bump higher than ``height_limit`` (a staircase of small steps) makes the limit not
    apply (None)."""
    moments = tab.flat_moments
    n = len(moments)
    low = [
        bump_height(tab, tab.moment_jumps[k], k) <= height_limit for k in range(1, n)
    ]  # low[k - 1]: boundary k joins pieces k - 1 and k
    if not any(ok and tab.moment_jumps[k + 1] > moment_tolerance for k, ok in enumerate(low)):
        return None
    kappa = list(tab.kappa)
    dropped, highest, change, shift = [], 0.0, 0.0, 0.0
    start = 0
    for stop in range(1, n + 1):
        if stop < n and low[stop - 1]:
            continue  # the run goes on past boundary ``stop``
        run = range(start, stop)
        target = min((moments[i] for i in run), key=abs)
        for i in run:
            if moments[i] != target:
                if bump_height(tab, abs(moments[i] - target), max(i, 1)) > height_limit:
                    return None
                kappa[i] = -target / tab.EI[i]
                change = max(change, abs(kappa[i] - tab.kappa[i]))
        for k in range(start + 1, stop):
            if tab.moment_jumps[k] > moment_tolerance:
                dropped.append(tab.x[k])
                highest = max(highest, bump_height(tab, tab.moment_jumps[k], k))
                shift = max(shift, bump_force_shift(tab, tab.moment_jumps[k], k))
        start = stop
    limit = PieceTable(tab.x, tab.EI, tuple(kappa), tab.q, tab.mass, tab.g)
    return LimitCase(limit, tuple(dropped), highest, change, height_limit, tab, shift)


def bump_force_shift(tab: PieceTable, jump: float, k: int) -> float:
    """N: the weight the bump of a jump ``jump`` (N m) of -EI kappa0 at boundary ``k``
    moves across it, (a - b) sqrt(2 jump q g) with the heavier side's q
    (:attr:`LimitCase.force_shift`)."""
    qg = tab.g * max(tab.q[k - 1], tab.q[k])
    return (BUMP_REACH_UNCURLED - BUMP_REACH_CURLED) * math.sqrt(2.0 * jump * qg)
