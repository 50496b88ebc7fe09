"""A contact-layout change from a warm start, cheaply (issue #10).

Private module behind ``solver._run_converted``. Where no warm start fits on the lean
path (``solver._lean_try`` answered NOT_FITTED: in a Coulomb gait cycle of the paper
robot 16 of 111 solves), the search starts from the first warm start: its first round
(Newton, the check), then the repair on top of its stack (a touch point added where
the strip dipped below the ground, a pulling contact dropped, two contacts merged, a
flat cut at a junction); where that fails too the warm starts' two rounds are spent
and the QP's start follows, whose first round certifies as a rule. :func:`relayout`
runs the warm start's two rounds as the search does
(:func:`~piezocrawl._search.first_round`, the first in one compiled call) and solves
the second on the lean compiled path (:func:`~piezocrawl._lean.lean_result`, one call
of ~50-100 us against a Python Newton and check and the result object); where it
fails, the caller goes on with the QP's start (:func:`lean_round` tries its first
round on the lean path too), without solving the warm rounds again. Each round is
the search's: the same topology, the same Newton (``NEWTON_MAX_ITER`` iterations),
the same certificate, the same bits, and the result's counters as the search counts
them (``topologies_tried``, ``iterations``: of the topologies whose Newton converged).
The first round is read off the lean try of that start where it tells
(``lean_result``'s ``keep_round``; since 2026-12-24 a lone warm start's lean try has
``_lean.LONE_NEWTON_ITERATIONS``, 24, so a Newton that converges past the lean path's
12 iterations is read too, not solved again, and one that runs out of the 24 goes to
the QP's start, as a failed first Newton does: :data:`QP_AFTER_FAILURE`); a second
round the lean path cannot take (nothing to solve: a strip flat end to end) is solved
as the search solves it (:func:`~piezocrawl._search.warm_round`). Where the balance
fails (the search would then go on to the next warm start) or the first round leaves
no repair to try (the next warm start would get the round left), it answers None and
the full search runs exactly as before. Since 2026-12-24 a lean try whose Newton the
merge watch stopped (``_lean.WATCH``) and whose merged layout misfit hands that layout
over (``_merge.Merged``): the rounds start there, one topology tried before.

In a Coulomb gait cycle of the paper robot (4 x 20, bench/bench_gait.py): 7 of the 16
layout changes certify in the warm start's second round (a contact added, dropped or
merged), 8 in the QP's first, one later (the Python search, resumed). (There were 18,
8 and 9 before a flat predicted past itself became a touch point:
``_problem.extrapolate``.) Since 2026-12-24 (:data:`QP_AFTER_FAILURE`) a warm start whose
first Newton failed goes to the QP's start at once, its second warm round skipped (4 of
the cycle's 16: the same equilibria, fewer topologies tried).

Since 2026-12-24 (issue #10): where the second round failed after the first dipped
below the ground at a free end, a third warm round tries the end's neighbour as a flat
reaching it (:func:`end_flat`; bench/warm_start.py --n 600's near starts: 17 of the 24
whose warm rounds failed after a violated first round, all 17 certified there, the
cold solve's layout), and the QP's start whose lean Newton fails gets the search's
next step on the lean path too, its bumps re-seated (:func:`cold_round`: 6 of the 11
such QP rounds certified there, the search's result bit for bit).

Since 2026-12-25 (issue #10) the second and third warm rounds are watched for a merge as
the lean try is (``_lean.WATCH``, :func:`lean_round`'s ``watch``, with
:data:`QP_AFTER_FAILURE`): where the repair's Newton creeps to a double root (two
contacts closing, a flat's edge to the end), the merged layout is solved in its place.
Of the 448 such rounds before this change (the draws of bench/warm_start.py --n 600 at
seeds 1-4, each set from its near start and from the set before's near solution) the
watch stops 46, after 2-6 iterations; unwatched, none of them certified (38 converged in
10-20 iterations, 70-270 us, short of the merge, and the check refused them; 8 failed),
and the QP's start followed. Merged, 41 certified, each the cold solve's and the search
alone's equilibrium (contacts within 6e-14 m); none of the 285 rounds that certified
unwatched is stopped (tests/test_watched_rounds.py).
"""

from __future__ import annotations

from dataclasses import dataclass

from . import _lean
from ._beam import FLAT, NEWTON_MAX_ITER, POINT, Feature, NewtonFailure
from ._lean import (
    LONE_NEWTON_ITERATIONS,
    NEWTON,
    UNBALANCED,
    Crept,
    LeanLoads,
    Merged,
    Spent,
    lean_result,
)
from ._limit import BUMP_HEIGHT_LIMIT
from ._problem import Problem
from ._repair import reseat_bumps
from ._search import MERGING, RESEAT_FIRST, first_round, lowest_bump, warm_round
from ._topology import ViolationKind, junction_between, merge_closest, normalize
from .equilibrium import BALANCE_TOLERANCE, Equilibrium, checked_result

__all__ = ["WarmSpent", "cold_round", "end_flat", "lean_round", "relayout"]


@dataclass(frozen=True, slots=True)
class WarmSpent:
    """The warm starts' search failed after one round (a failed first Newton,
    :data:`QP_AFTER_FAILURE`) or its two (``WARM_ROUNDS``): the cold starts follow,
    with the topologies tried and the Newton iterations so far."""

    tried: int
    nit: int


def relayout(lean: LeanLoads, problem: Problem, start: list[Feature], v_phys,
             tried: list | None = None):
    """The search's first two rounds from the warm ``start`` (the first warm start's
    topology as the search proposes it): the certified result, :class:`WarmSpent`
    (the first round's Newton or both rounds failed: the QP's start is next) or None
    (the search decides).
    ``lean``: the problem's lean loads (the common case), ``v_phys``: its physical
    voltages (already checked); ``tried``: the lean try's ``misfit`` of ``start``
    (``lean_result``'s, with its round), whose Newton is then not solved again."""
    # the lean try's watched Newton stopped at a merge (_lean.Merged): the search's
    # rounds start from the merged layout, one topology tried before
    before = 0
    if QP_AFTER_FAILURE and tried and len(tried) >= 4 and isinstance(tried[3], Merged):
        start, before = list(tried[3]), tried[3].merges
    known = tried[2] if tried and len(tried) >= 4 and tried[3] == start else None
    if isinstance(known, Spent):  # a lean budget ran out or the watch saw Newton creep
        if QP_AFTER_FAILURE and (known.budget >= LONE_NEWTON_ITERATIONS
                                 or isinstance(known, Crept)):
            return WarmSpent(1 + before, 0)
        known = None  # the search's Newton goes on
    if QP_AFTER_FAILURE and tried and tried[0] == NEWTON and known is not None:
        return WarmSpent(1 + before, 0)  # Newton failed (its round known): the QP's start
    first = first_round(problem.tab, start, problem.tol, known)
    if first.check is not None and not first.check.violations:
        eq = checked_result(problem, first.features, first.check, 1 + before, first.iterations,
                            BALANCE_TOLERANCE)
        return eq if eq.success else None
    if first.second is None:
        return None
    misfit: list = []
    watch = QP_AFTER_FAILURE and _lean.WATCH  # the rounds watched as the lean try is
    eq = lean_round(lean, v_phys, first.second, 2 + before, first.iterations, misfit, watch)
    if eq is not None:
        return eq
    if not misfit:  # the lean path cannot decide (e.g. nothing to solve): as the search
        return _second_round(problem, first.second, first.iterations, before)
    merges = _merges(misfit)  # the merged layouts the watched round tried
    if misfit[0] == UNBALANCED and not merges:
        return None  # the balance failed: the search goes on to the next warm start
    before += merges
    # Newton or a check failed (a merged layout's misfit counts as one): so did the search
    nit = first.iterations + misfit[1]
    layout = None  # a third warm round (the search alone has none: QP_AFTER_FAILURE)
    if QP_AFTER_FAILURE and first.check is not None:
        layout = end_flat(problem, first.features, first.check.violations,
                          _end_heights(first.check))
    if layout is None:
        return WarmSpent(2 + before, nit)
    misfit = []
    eq = lean_round(lean, v_phys, layout, 3 + before, nit, misfit, watch)
    if eq is not None:
        return eq
    return WarmSpent(3 + before + _merges(misfit), nit + (misfit[1] if misfit else 0))


def _merges(misfit: list) -> int:
    """The merged layouts a watched round's ``misfit`` tried (its topology marked
    :class:`~piezocrawl._merge.Merged` by ``_lean._merged_try``), else 0."""
    return misfit[3].merges if len(misfit) >= 4 and isinstance(misfit[3], Merged) else 0


def end_flat(problem: Problem, features: list[Feature], violations,
             heights: tuple[float, float] | None = None) -> list[Feature] | None:
    """The first round's ``features`` with the feature next to a free end where the
    strip dipped below the ground (a BELOW violation at the end itself) made a flat
    reaching that end: a touch point at ``a`` the flat from the end to ``a``, a flat
    extended to the end (normalised); None where no violation is at an end, the
    end's neighbour is a tip or a clamp, or the check would refuse that flat (the end
    piece's -EI kappa0 over ``tol.moment``: FLAT_END; a junction inside it).
    ``heights``: the solution's y at both ends; where the other end is below the
    ground too (``tol.below``), its neighbour is made a flat the same way.
    (:func:`relayout`'s third warm round, 2026-12-24: the search's own repair there adds
    a tip at the end, which certifies where the last contact is far from the end;
    where it is close, the overhang lies down: bench/warm_start.py --n 600's near
    starts: all 17 whose tip round failed, the cold solve's layout.)"""
    tab, tol = problem.tab, problem.tol
    ends = [v.x == tab.x0 for v in violations
            if v.kind == ViolationKind.BELOW and v.x in (tab.x0, tab.x1)][:1]
    if not ends or not features:
        return None
    if heights is not None and heights[1 if ends[0] else 0] < -tol.below:
        ends.append(not ends[0])
    out = list(features)
    for k, left in enumerate(ends):
        flat = _flat_to_end(tab, tol, out[0 if left else -1], left)
        if flat is None and k == 0:
            return None
        if flat is not None:
            out[0 if left else -1] = flat
    return normalize(tab, out, tol.merge_gap)


def _flat_to_end(tab, tol, f: Feature, left: bool) -> Feature | None:
    """:func:`end_flat`'s flat from ``f`` to the left or right end, or None."""
    if f.kind not in (POINT, FLAT):
        return None
    flat = Feature(FLAT, tab.x0, f.b) if left else Feature(FLAT, f.a, tab.x1)
    m_end = tab.flat_moments[0 if left else -1]
    if abs(m_end) > tol.moment or junction_between(tab, flat.a, flat.b, tol.moment):
        return None  # FLAT_END or JUNCTION: the check would refuse that flat
    return flat


def _end_heights(check) -> tuple[float, float]:
    """The checked solution's y at both ends (its pieces: breakpoints, PPoly's
    coefficients in local powers, highest first)."""
    breaks, yc = check.pieces[0], check.pieces[1]
    h = float(breaks[-1] - breaks[-2])
    right = 0.0
    for c in yc[:, -1].tolist():
        right = right * h + c
    return float(yc[-1, 0]), right


QP_AFTER_FAILURE = True
"""Whether a warm start whose first round's Newton failed (the lean try's round known:
a step rejected, contacts colliding, the lean budget spent) goes to the QP's start at
once instead of the repair's second warm round (2026-12-24, issue #10). Such a second
round certified in 15 of 38 such layout changes of bench/warm_start.py's near starts
(--n 600); the other 23 paid its ~55 us of repairs and ~40 us of Newton before the QP
anyway. False: the search's two warm rounds, bit for bit the search alone (the tests
compare both; a lean try's merged layout, ``_merge.Merged``, is then not read either:
the search starts from the start given); True moves the counters of those solves
(``topologies_tried``, ``iterations``), not the equilibrium (tests/test_relayout.py).
Since 2026-12-25 True also watches the second and third warm rounds for a merge (with
``_lean.WATCH``; module docstring). A test hook, like ``solver.RELAYOUT``, not a setting:
the package always runs with True, and False is kept only so that the tests can hold the
cheap path to the search alone."""


def _second_round(problem: Problem, features: list[Feature], nit: int, before: int = 0):
    """:func:`relayout`'s answer from the second round solved as the search solves it
    (:func:`~piezocrawl._search.warm_round`); ``nit``: the first round's iterations,
    ``before``: topologies tried before the first round (a merge)."""
    solved = warm_round(problem.tab, features, problem.tol)
    if solved is None:
        return WarmSpent(2 + before, nit)
    feats, it, check = solved
    if check.violations:
        return WarmSpent(2 + before, nit + it)
    eq = checked_result(problem, feats, check, 2 + before, nit + it, BALANCE_TOLERANCE)
    return eq if eq.success else None


def lean_round(lean: LeanLoads, v_phys, features: list[Feature], tried: int, nit: int,
               misfit: list | None = None, watch: bool = False) -> Equilibrium | None:
    """The certified result of a search's round on ``features`` (normalised) on the
    lean path, its counters those of the whole solve (``tried`` topologies with this
    one, ``nit`` Newton iterations before it), or None (``misfit`` says why, where it
    did not fit: ``lean_result``'s). Newton is not watched for a merge
    (``_lean.WATCH``): the search's round, as the search solves it; with ``watch``
    (:func:`relayout`'s second and third warm rounds, :data:`QP_AFTER_FAILURE`) it is,
    and where it stops at a merge the merged layout is the round's (``_lean._merged_try``:
    one topology more in the counters; where that misfits, ``misfit`` holds its round
    and topology too, marked :class:`~piezocrawl._merge.Merged`: :func:`_merges`)."""
    eq = lean_result(lean, v_phys, True, features, max_iter=NEWTON_MAX_ITER,
                     balance=BALANCE_TOLERANCE, misfit=misfit,
                     keep_round=watch and misfit is not None, watch=watch)
    if not isinstance(eq, Equilibrium):
        return None
    merges = eq.topologies_tried - 1  # the merged layouts tried (a lean result counts one)
    eq.__dict__.update(topologies_tried=tried + merges, iterations=nit + eq.iterations)
    return eq


def cold_round(lean: LeanLoads, problem: Problem, v_phys, features: list[Feature], tried: int,
               nit: int) -> Equilibrium | None:
    """:func:`lean_round` of the QP's start after the warm rounds (``solver._layout_change``),
    and where its Newton failed, the search's next step on that topology on the lean
    path too (2026-12-24, issue #10): ``_search._solve_topology``, unless the failure is
    two contacts running together that ``merge_closest`` merges (the search then
    repairs), re-seats the proposal's bumps at their exact edges (``RESEAT_FIRST``,
    where the lowest bump reaches ``BUMP_HEIGHT_LIMIT``) and solves that, one topology
    in its counters (the failed Newton's iterations not counted). None where that does
    not certify either: the search runs from the QP's start as before."""
    misfit: list = []
    eq = lean_result(lean, v_phys, True, features, max_iter=NEWTON_MAX_ITER,
                     balance=BALANCE_TOLERANCE, misfit=misfit, keep_round=True, watch=False)
    if isinstance(eq, Equilibrium):
        eq.__dict__.update(topologies_tried=tried, iterations=nit + eq.iterations)
        return eq
    if len(misfit) < 4 or misfit[0] != NEWTON or not RESEAT_FIRST:
        return None
    failure, tab, tol = misfit[2], problem.tab, problem.tol
    if isinstance(failure, Spent):  # the search's own budget ran out: NoConvergence
        failure = None if failure.budget < NEWTON_MAX_ITER else NewtonFailure("budget", None)
    if not isinstance(failure, NewtonFailure):
        return None  # the lean call cannot tell: the search decides
    last = failure.features or features
    if isinstance(failure, MERGING) and merge_closest(tab, last, tol):
        return None  # the search repairs a merge instead
    if lowest_bump(tab, tol) < BUMP_HEIGHT_LIMIT:
        return None
    seated = reseat_bumps(tab, features, tol, edges=True)
    if seated is None:
        return None
    return lean_round(lean, v_phys, normalize(tab, seated, tol.merge_gap), tried, nit)
