"""The topology search: Newton on a topology, complementarity checks, repairs.

Private module. :func:`search` starts from a proposed topology, solves its exact
conditions (:func:`piezocrawl._beam.newton`, with the bounded least-squares
fallback), checks the solution (:func:`piezocrawl._topology.check`) and tries the
repairs of its worst violation depth first (a penetration's together with those of
every other dip, :mod:`piezocrawl._dips`, tried first), until a topology passes or
the budget is spent. Its outcome is typed: an :class:`ExactSolution` or a
:class:`SearchFailure`. :func:`search_each` runs it from each start of a solve in
turn, a :class:`Run` gathering what the searches of one solve did (the exact problem,
then perhaps its limit case, :mod:`piezocrawl._limit`; the coarse QP start's search
pauses after a first leg of :data:`FIRST_ROUNDS` for the next finer QP and resumes
after it, :func:`resume`, 2026-12-24; where that finer QP's leg spends its budget too,
the finest QP goes next, :data:`FINEST_AFTER_FINER`, 2026-12-25).
:func:`first_round` and :func:`warm_round` are a warm start's rounds as :func:`search`
runs them, for the cheap path of a layout change (:mod:`piezocrawl._relayout`).

Why this module is long: the search's loop and the rules that steer it (budgets,
cycle keys, the order of the repairs, when to re-seat or fall back), each a named
constant beside the measurements that chose it; apart, a rule's figures would lie
away from the loop they steer.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import _beam
from ._beam import (
    CLAMPED,
    FLAT,
    ContactsCollide,
    Feature,
    NewtonFailure,
    PieceTable,
    Span,
    StepRejected,
)
from ._dips import Combinations
from ._limit import BUMP_HEIGHT_LIMIT, bump_height
from ._problem import Problem, Start, StartKind, is_normal
from ._repair import off_junctions, repairs, reseat_bumps, speculative_repairs
from ._topology import (
    CheckResult,
    Tolerances,
    Violation,
    ViolationKind,
    check,
    check_solved,
    collapse_flat,
    merge_closest,
    normalize,
)
from .equilibrium import BALANCE_TOLERANCE, Certificate, SolveStatus

NUMERIC_FAILURES = (NewtonFailure, np.linalg.LinAlgError, FloatingPointError)
"""What solving a topology's exact conditions can raise: the typed failures of the
kernel (:class:`~piezocrawl._beam.NewtonFailure` and its subclasses) and numpy's
numerical errors. Anything else is a programming error and propagates."""

MAX_ROUNDS = 40
"""Topologies one search tries at most (each a Newton solve, maybe the fallback)."""

WARM_ROUNDS = 2
"""Topologies the warm starts may try together, Newton only, before the search gives
them up for the QP's start. A start that fits needs one (the layout kept) or two (a
contact gained or lost); from an unrelated solution the repairs and the least-squares
fallback cost up to tens of cold solves (p90 190 ms against 4.5 ms cold before this
bound, bench/warm_start.py). Measured on the paper robot with 1 / 2 / 3 rounds per
start: gait 1.33 / 1.31 / 1.25 s (bench_solve.py), unrelated warm start median 4.1 /
4.6 / 6.6 ms against 3.5 ms cold, solve_many 1.71 / 1.55 / 1.76 ms per solve."""

SEEN_DECIMALS = 7
"""Two topologies are the same when their kinds agree and their positions rounded to
this many decimals of a metre do: absolute, 0.1 um (2e-7 of the paper strip's
0.5 m, below its 0.5 um merge gap), so a repair that leads back to a topology
already tried, up to round-off of its positions, is a cycle."""

SPECULATIVE_TRIES = 1
"""Speculative topologies (:func:`~piezocrawl._repair.speculative_repairs`) one search
tries at most. Each costs a Newton solve. On 2000 stress configurations
(bench/stress_solve.py, seed 0) one per search took the topologies of all solves
from 3820 to 3693 and their p99 from 21 to 17 (118 solves one topology dearer, 26
cheaper, e.g. 81 -> 9); three per search, 3722 and 18. One at every step of a chain
of touch points, with its repairs followed, doubled the chain's cost instead (4503)."""

JUNCTION_PATIENCE = 3
"""Solved rounds in a row with a flat region over a junction (a JUNCTION violation),
this one included, after which the junction is cut before any other violation. A
flat over a junction never passes; a penetration of a nanometre beside it, repaired
first, is re-seated by Newton a few mm away, round after round (stress #208 at seed
0, a sub-volt datasheet strip lying nearly flat: 65 topologies, a new touch point or
flat each time). Waiting three rounds keeps the order of the regression set."""

FALLBACK_FAILURES = 3
"""Failed least-squares fallbacks after which a search tries Newton alone. A fallback
that fails costs ~80 ms on the paper robot (tens of Newton solves), and the
alternatives tried after one fails are often near copies of it (its bumps re-seated,
two contacts merged), which fail the same way: stress #639 at seed 0 spent ten, 0.4 s.
Two were too few: a clamped strip without gravity (tests/test_clamp.py, touch points
either side of a junction) is solved by its third fallback. On 2000 stress
configurations (seed 0) no limit / 3 / 2: CPU p99 38.2 / 33.8 / 28.8 ms, mean 5.1 /
4.2 / 4.0 ms, no certified case lost. A later start (a finer QP) has its own."""

RESEAT_FIRST = True
"""Where Newton fails on a topology without a clamp (and not because two contacts run
together), it is tried once more with the junction bumps re-seated at their exact
edges (:func:`~piezocrawl._repair.reseat_bumps` with ``edges``) before the bounded
least-squares fallback. A nearly flat strip's first QP (21 % of bench_solve.py's
sets) leaves its bumps a mesh cell wide and its flats ending at the junctions' nodes,
where Newton's damped steps cannot keep the flats apart (StepRejected); re-seated,
Newton converges on the same topology at once, and the fallback (tens of Newton
solves) ran on 0 instead of 47 of the 55 near-flat sets of seed 0. Clamped strips
keep the former path: two of the regression set's (129, 222), clamped near-flat
strips, certify a few 1e-13 off their record from the re-seated start, past its
1e-12. Nor where a junction's bump is lower than the limit case's
:data:`~piezocrawl._limit.BUMP_HEIGHT_LIMIT` (sub-volt neighbours: the limit case's
domain, whose path tests/test_limit.py and the failure tests of tests/test_solver.py
were built on; stress #8041 at seed 0 needs its limit there)."""

MERGING = (ContactsCollide, StepRejected)
"""Newton failures that mean two contacts run together: merge them rather than try
the bounded fallback."""


@dataclass(slots=True)
class ExactSolution:
    """A topology whose exact solution passed every complementarity check."""

    features: list[Feature]
    spans: list[Span]
    check: CheckResult
    """The passed check (the solution's polynomials, lowest height, least force)."""
    iterations: int
    """Newton iterations of every topology of this search whose exact conditions were
    solved (after the least-squares fallback, the Newton that polishes its solution);
    Newton runs that failed are not counted."""
    topologies_tried: int


class SearchFailure(Exception):
    """No topology of the search passed its checks.

    ``solved`` counts the topologies whose exact conditions were solved (and then
    failed a check): 0 means Newton converged on none. ``tried`` counts the topologies
    tried and ``iterations`` the Newton iterations of the solved ones (as
    :attr:`ExactSolution.iterations`). ``paused``: where the budget ran out with
    topologies still to try, the search's state, which :func:`resume` goes on from
    (None where the repairs ran out).
    """

    def __init__(self, message: str, solved: int, tried: int, iterations: int,
                 paused: Paused | None = None):
        super().__init__(message)
        self.solved = solved
        self.tried = tried
        self.iterations = iterations
        self.paused = paused


@dataclass(slots=True, eq=False)
class Paused:
    """The state of a :func:`search` between two of its rounds: what it has still to
    try and what it has tried, so that :func:`resume` goes on as if it had not stopped
    (the topologies other starts tried meanwhile, in the shared ``seen``, are cycles)."""

    tab: PieceTable
    tol: Tolerances
    fallback: bool
    seen: set
    stack: list
    guesses: set = field(default_factory=set)
    """Speculative topologies pushed and not tried yet (tried once, not as cycles)."""
    guesses_left: int = SPECULATIVE_TRIES
    combos: Combinations = field(default_factory=lambda: Combinations(_signature))
    fallbacks: list = field(default_factory=list)
    """One entry per fallback run: True if it failed."""
    last_error: str = "no topology to try"
    total_it: int = 0
    attempts: int = 0
    solved: int = 0
    overlooked: int = 0


def search(
    tab: PieceTable,
    features: list[Feature],
    tol: Tolerances,
    max_rounds: int = MAX_ROUNDS,
    fallback: bool = True,
    seen: set | None = None,
) -> ExactSolution:
    """Newton + complementarity repair from a starting topology (depth first: each
    exact solution that fails a check proposes its repairs, the likeliest tried first;
    ``max_rounds`` topologies at most). ``fallback=False`` skips the bounded
    least-squares fallback where Newton fails (a warm start Newton cannot solve does
    not fit, and the fallback costs tens of Newton solves). ``seen``: the signatures of
    topologies already tried (by earlier starts of the same solve, if the caller
    shares one set between them), skipped as cycles; it is updated in place."""
    seen = set() if seen is None else seen
    state = Paused(tab, tol, fallback, seen, [normalize(tab, features, tol.merge_gap)])
    return _advance(state, max_rounds)


def resume(paused: Paused, rounds: int) -> ExactSolution:
    """Go on with a search that spent its budget (:attr:`SearchFailure.paused`) for at
    most ``rounds`` topologies more: the same path as one search with the budgets
    added, but for the topologies other searches added to its ``seen`` meanwhile.
    Its result or failure counts this leg's topologies and iterations alone."""
    return _advance(paused, paused.attempts + rounds, paused.attempts, paused.total_it,
                    paused.solved)


def _advance(p: Paused, max_rounds: int, attempts0: int = 0, it0: int = 0, solved0: int = 0):
    """:func:`search`'s loop on ``p`` until ``p.attempts`` reaches ``max_rounds``; what it
    reports counts from ``attempts0``, ``it0``, ``solved0`` (:func:`resume`)."""
    tab, tol, seen, stack, guesses, combos = p.tab, p.tol, p.seen, p.stack, p.guesses, p.combos
    # guesses (speculative_repairs) are tried once: they pass, or nothing follows
    # from them, and they stay unseen, so the search may still reach them as repairs
    while stack and p.attempts < max_rounds:
        features = stack.pop()
        sig = _signature(features)
        guess = sig in guesses
        # a search's first topology is a start, not a repair: no near keys (NEAR_DECIMALS)
        near = () if guess or not p.attempts else _near_signatures(features, (tab.x0, tab.x1))
        if sig in seen or any(k in seen for k in near):
            p.last_error = "topology repair cycles"
            continue
        guesses.discard(sig)
        if not guess:
            seen.add(sig)
            seen.update(near)
        p.attempts += 1
        bounded = p.fallback and sum(p.fallbacks) < FALLBACK_FAILURES and sig not in combos.tried
        try:
            feats, spans, it = _solve_topology(tab, features, tol, bounded, p.fallbacks)
        except NUMERIC_FAILURES as exc:
            p.last_error = f"{type(exc).__name__}: {exc}"
            alternatives = combos.after_failure if sig in combos.tried else _after_failure
            if not guess:
                stack.extend(alternatives(tab, features, exc, tol))
            continue
        p.total_it += it
        p.solved += 1
        result = check(tab, feats, spans, tol)
        if not result.violations:
            return ExactSolution(feats, spans, result, p.total_it - it0, p.attempts - attempts0)
        if guess and any(v.kind != ViolationKind.CLOSE for v in result.violations):
            continue  # a guess only CLOSE (two contacts one, or one at an end) is repaired
        junction = any(v.kind == ViolationKind.JUNCTION for v in result.violations)
        p.overlooked = p.overlooked + 1 if junction else 0
        worst, fixes, pushed = _push_repairs(stack, guesses, p.guesses_left, combos, tab, feats,
                                             result, tol, p.overlooked)
        if not fixes:
            p.last_error = f"cannot repair {worst.kind} at x = {worst.x:.6g} m"
        p.guesses_left -= pushed
    message = p.last_error if stack == [] else "topology search budget exhausted"
    raise SearchFailure(message, p.solved - solved0, p.attempts - attempts0,
                        p.total_it - it0, p if stack else None)


@dataclass(slots=True)
class FirstRound:
    """A warm start's first round as :func:`search` runs it (``fallback=False``), and
    the topology it would try second (:func:`first_round`)."""

    features: list[Feature]
    """The topology solved (its positions where Newton converged), normalised."""
    iterations: int
    """Newton iterations of the round, 0 where Newton failed (:attr:`ExactSolution.iterations`)."""
    check: CheckResult | None
    """The solution's check (None: Newton failed); passed if it has no violations."""
    second: list[Feature] | None
    """What the search tries next: the top of its stack not tried before (None: it stops)."""


def first_round(tab: PieceTable, features: list[Feature], tol: Tolerances,
                known=None) -> FirstRound:
    """The first round of ``search(tab, features, tol, max_rounds, fallback=False)`` (a
    warm start's: Newton without the fallback, the check, the repairs pushed) and the
    topology its second round solves, the same lists and bits: Newton and what the check
    reads off its solution in one compiled call (:func:`~piezocrawl._beam.solve_checked`,
    the same bits as :func:`~piezocrawl._beam.newton` then :func:`check`). ``known``:
    what that call answers for ``features`` (normalised already), or the
    :class:`~piezocrawl._beam.NewtonFailure` it raises, where the lean path has it."""
    if not is_normal(tab, features, tol.merge_gap):  # as solver._warm_fit: normal already
        features = normalize(tab, features, tol.merge_gap)
    stack: list = []
    guesses: set = set()
    try:
        if isinstance(known, NewtonFailure):
            raise known
        feats, it, *solved = known or _beam.solve_checked(tab, features, scale=tol.moment_scale)
    except NUMERIC_FAILURES as exc:
        stack.extend(_after_failure(tab, features, exc, tol))
        return FirstRound(features, 0, None, _untried(stack, _signature(features)))
    result = check_solved(tab, feats, *solved, tol)
    if not result.violations:
        return FirstRound(feats, it, result, None)
    junction = any(v.kind == ViolationKind.JUNCTION for v in result.violations)
    _push_repairs(stack, guesses, SPECULATIVE_TRIES, Combinations(_signature), tab, feats,
                  result, tol, 1 if junction else 0)
    return FirstRound(feats, it, result, _untried(stack, _signature(features)))


def warm_round(tab: PieceTable, features: list[Feature], tol: Tolerances):
    """A later round of a warm start's search on ``features`` (normalised): Newton
    without the fallback and the check, as :func:`search` runs it (in one compiled
    call, as :func:`first_round`); (features, iterations, check), or None where Newton
    fails."""
    try:
        feats, it, *solved = _beam.solve_checked(tab, features, scale=tol.moment_scale)
    except NUMERIC_FAILURES:
        return None
    return feats, it, check_solved(tab, feats, *solved, tol)


def _untried(stack: list, first: tuple):
    """The topology :func:`search` pops second from ``stack`` (``first``: the key of
    the one tried), skipping cycles as it does: after one round its ``seen`` holds
    ``first`` alone (a search's first topology adds no near keys), which no near key
    (tagged ``"near"``) equals, so a topology is skipped only if its own key is
    ``first``; None if there is none."""
    while stack:
        features = stack.pop()
        if _signature(features) != first:
            return features
    return None


def _push_repairs(stack, guesses: set, left: int, combos: Combinations, tab, feats, result,
                  tol: Tolerances, overlooked: int):
    """Push what :func:`search` tries after ``feats`` solved with the violations of
    ``result``: the repairs of the worst violation (the likeliest on top), every dip's
    repair, then at most ``left`` guesses; (the worst violation, its repairs, the guesses
    pushed)."""
    worst = _worst(result.violations, feats, overlooked)
    fixes = repairs(feats, worst, tab, tol)
    stack.extend(normalize(tab, f, tol.merge_gap) for f in reversed(fixes))
    stack.extend(combos.every_dip(tab, feats, result, worst, tol))
    return worst, fixes, _push_guesses(stack, guesses, feats, worst, tab, tol, left)


def _push_guesses(stack, guesses: set, feats, worst, tab, tol: Tolerances, left: int) -> int:
    """Push at most ``left`` speculative topologies on top of ``stack`` (tried first),
    their keys added to ``guesses``; how many were pushed."""
    guessed = [normalize(tab, f, tol.merge_gap)
               for f in speculative_repairs(feats, worst, tab, tol)[:left]]
    guesses.update(_signature(f) for f in guessed)
    stack.extend(guessed)
    return len(guessed)


def _after_failure(tab: PieceTable, features: list[Feature], exc, tol: Tolerances):
    """What to try after Newton failed on ``features``, in stack order (the last is
    tried first): its bumps re-seated at their exact edges (the proposal's bumps are a
    mesh cell wide, a sub-volt bump 0.1 mm), then a flat's edge moved off a junction's
    node (:func:`~piezocrawl._repair.off_junctions`, 2026-12-24), then the closest
    contacts merged, then the shortest flat collapsed, the last two from where Newton
    stopped."""
    last = getattr(exc, "features", None) or features
    alts = (reseat_bumps(tab, features, tol), off_junctions(tab, features, tol),
            merge_closest(tab, last, tol), collapse_flat(last))
    return [normalize(tab, a, tol.merge_gap) for a in reversed(alts) if a is not None]


def _signature(features: list[Feature]) -> tuple:
    """The key by which the search recognises a topology it tried (:data:`SEEN_DECIMALS`)."""
    return tuple((f.kind, round(f.a, SEEN_DECIMALS), round(f.b, SEEN_DECIMALS)) for f in features)


NEAR_DECIMALS = 5
"""A topology (not a search's first) whose positions all fall in the same cells of
10^-NEAR_DECIMALS m (10 um, on one of two grids half a cell apart) as those of one
already tried with the same kinds is a cycle too: repairs that lead round and round
re-seat their touch points a few um along each time (stress #11691 at seed 0: 40
topologies whose points and flat edges moved by 1-50 um, every one with the same
violations). A bump start differs by far more: a sub-volt bump is 0.1 mm wide, and
reseat_bumps moves edges by more than that."""


def _near_signatures(features: list[Feature], ends: tuple = ()) -> tuple:
    """The keys by which :func:`search` recognises a topology near one it tried
    (:data:`NEAR_DECIMALS`), on two grids half a cell apart. An edge on one of
    ``ends`` (the strip's ends) is told apart from one a hair off it: a flat that
    reaches a free end with a moment is repaired by detaching it a few um (stress #1058
    at seed 0: 6 and 12 um), and that repair, in the same 10 um cell, was skipped as a
    cycle (40 topologies, then a second start)."""
    scale = 10.0**NEAR_DECIMALS
    return tuple(
        ("near", shift, tuple(
            (f.kind, math.floor(f.a * scale + shift), math.floor(f.b * scale + shift),
             f.a in ends, f.b in ends)
            for f in features
        ))
        for shift in (0.0, 0.5)
    )  # fmt: skip


def _solve_topology(
    tab: PieceTable, features: list[Feature], tol: Tolerances, fallback: bool, runs: list
):
    """Newton on the topology's exact conditions; when it fails without two contacts
    merging (Newton overshot), Newton on its bumps re-seated (:data:`RESEAT_FIRST`),
    then the bounded least-squares fallback (if ``fallback``; ``runs`` gets True
    appended when it runs, changed to False if it succeeds)."""
    try:
        return _beam.newton(tab, features, scale=tol.moment_scale)
    except NUMERIC_FAILURES as exc:
        # two contacts running together: let the search merge them rather than retry,
        # unless none is close enough to merge
        last = getattr(exc, "features", None) or features
        if not fallback or (isinstance(exc, MERGING) and merge_closest(tab, last, tol)):
            raise
    # bumps a coarse QP left a mesh cell wide, its flats ending at a junction's node,
    # re-seated at their exact edges: Newton then solves what the fallback would
    # (RESEAT_FIRST); not with a clamp, whose recorded digits follow the fallback
    clamped = any(f.kind == CLAMPED for f in features)
    if RESEAT_FIRST and not clamped and lowest_bump(tab, tol) >= BUMP_HEIGHT_LIMIT:
        seated = reseat_bumps(tab, features, tol, edges=True)
    else:
        seated = None
    if seated is not None:
        try:
            return _beam.newton(tab, normalize(tab, seated, tol.merge_gap), scale=tol.moment_scale)
        except NUMERIC_FAILURES:
            pass
    runs.append(True)
    solution = _beam.solve_bounded(tab, features, scale=tol.moment_scale)
    runs[-1] = False
    return solution


def lowest_bump(tab: PieceTable, tol: Tolerances) -> float:
    """The height of the lowest junction bump of ``tab`` (:func:`piezocrawl._limit.bump_height`),
    m; infinity if no junction needs one."""
    jumps = tab.moment_jumps
    return min((bump_height(tab, jumps[k], k) for k in range(1, len(tab.EI))
                if jumps[k] > tol.moment), default=math.inf)


def _worst(problems: list[Violation], feats: list[Feature], overlooked: int = 0) -> Violation:
    """The violation to repair first: two contacts that are one, else the deepest
    penetration or strongest pull, junctions and ends after; but a flat region over a
    junction is cut first once ``overlooked`` (the solved rounds in a row, this one
    included, with a JUNCTION violation) reaches :data:`JUNCTION_PATIENCE`."""
    closes = [p for p in problems if p.kind == ViolationKind.CLOSE]
    if closes:
        return closes[0]
    junctions = [p for p in problems if p.kind == ViolationKind.JUNCTION]
    if junctions and overlooked >= JUNCTION_PATIENCE:
        return junctions[0]
    worst = min(
        problems,
        key=lambda p: p.value if p.kind in (ViolationKind.BELOW, ViolationKind.PULL) else 0.0,
    )
    if worst.kind == ViolationKind.PULL:
        # a pull at the edge of a flat region that contains a junction is a symptom:
        # the flat region itself is wrong
        for p in problems:
            if p.kind == ViolationKind.JUNCTION and any(
                g.kind == FLAT and g.a < p.x < g.b and worst.x in (g.a, g.b) for g in feats
            ):
                return p
    return worst


FINER_ROUNDS = 8
"""Topologies at most for the next finer QP start when a QP start spent its whole
MAX_ROUNDS (:func:`search_each`): it goes before the rest start, which follows it as
before (2026-12-24, issue #10). In the slowest stress solves of seed 0 such a coarse QP
start was followed by the rest start failing after 3-40 topologies (or winning after
29-34) and then a finer QP certifying in 1-4: #64970 85 -> 45 topologies, #56846 82 ->
42, #63213 87 -> 55, #61005 124 -> 92, #35543 69 -> 44, #47491 74 -> 42 (the finer QP
wins before the rest start that won them), #16040 69 -> 77 (its finer QP fails 8, then
the rest start wins as before). A finer QP start that fails within its 8 is not tried
again: the QP at h / 16 follows the rest start. Since :data:`FIRST_ROUNDS` the coarse
QP start hands over after 16 instead (this rule is then the path of a first QP start
without a first leg)."""


FIRST_ROUNDS = 16
"""Topologies of the first leg of a problem's first QP start (2026-12-24, issue #10):
once they are spent, the next finer QP start goes next (:data:`FINER_ROUNDS` at most),
then the first QP's search resumes with the rest of its MAX_ROUNDS (:func:`resume`:
the same search, paused), and the other starts follow as before. In the slowest stress
solves of seed 0 the coarse QP start spent its 40 and failed, and a finer QP then
certified in 1-8. Topologies (second solve timed, ms noisy: two cores shared) against
FIRST_ROUNDS = 40: #36748 83 -> 22, #31755 86 -> 20, #49408 82 -> 17, #64970 45 -> 18,
#96080 42 -> 44, #29019 41 -> 49; #61005 (92), #63213 (55), #88317 (58), #60826 (23)
the same. 12 and 24 measured: #36748 18 / 30, #64970 14 / 26, the others as with 16.
Of 20,000 stress solves (seed 0) 29 took 17 topologies or more; 24 take another path
(22 fewer topologies, mostly the QP at h / 4 certifying; the resumed leg certifies
#2204), the same equilibria (heights within 6.7e-17 m), the regression set bit for bit.
Resumed after every other start instead: #61005 68, #63213 28, #88317 36 topologies,
but #2204 11 -> 72 ms (the QP at h / 16 before the resumed leg that certifies in 4);
a first leg of 8 for the rest start too: #61005 33, but #96080 29 topologies in 101 ms
(the QP at h / 16 before the rest start's win). Neither kept."""


FINEST_AFTER_FINER = True
"""A finer QP leg that spends all its :data:`FINER_ROUNDS` (the budget exhausted, not a
cycle) sends the next finer QP start next, with its whole budget: before the resumed
coarse leg and the rest start (2026-12-25, issue #10). Both QP meshes then wandered
through new topologies without closing a cycle, which is what a mesh too coarse for
the contacts does; the finest QP's proposal is the nearest. The 10^5 stress run's
slowest solves under gravity (seed 0) went coarse 16, h / 4 8, resumed 24, rest 14-40
(all failing), then the QP at h / 16 certified in 1: #35543 89 topologies in 40 ms,
#53519 81 in 40 ms, #37297 63 in 31 ms. Only solves whose h / 4 leg spent its 8 can
change (33 rows of the run took 24 topologies or more); where a limit case follows
(:data:`LIMIT_PATIENCE`) it still goes first, and the exact problem's held-back starts
keep this order."""


LIMIT_PATIENCE = FIRST_ROUNDS + FINER_ROUNDS
"""Topologies tried, over all starts, after which no further start begins before the
limit case without the junction bumps lower than
:data:`piezocrawl._limit.BUMP_HEIGHT_LIMIT` (:func:`piezocrawl._limit.limit_case`) is
tried, if the problem has such bumps; if it has none, or the limit is not certified
either, the remaining starts follow as before (the same path as without the pause).
Those bumps are what sends the search round in circles (stress #1464 at seed 0: a
touch point re-seated 6 mm along round after round, 2.8 s, then NoEquilibriumError).
48 was above the 46 of the regression set's dearest equilibrium (tests/data); 40 (one
cold start's MAX_ROUNDS, 2026-12-24) pauses right after the first QP start fails, before
the rest start, which failed (3-40 topologies) in most of the stress set's slowest
solves. Seed 0's 49 certified cases once over 25 ms (of its 100,000 run): 2314 ->
2015 topologies together, 15 of them changed, e.g. #36748 138 -> 98, #46287 98 -> 58,
#96080 82 -> 42, one dearer (#45081 52 -> 86: the limit's own QP start spends 40). The
regression set passes unchanged. Since :data:`FIRST_ROUNDS` the first QP start's
legs (16, the QP at h / 4's 8, then the resumed 24) passed 40 only after the resumed
leg; 24 (the first leg and the finer QP's, 2026-12-24, issue #10) pauses before it
again. Second solve timed, seed 0, alternating, topologies (ms, two cores shared):
#91477 104 -> 80, #14036 50 -> 26, #96080 50 -> 26, #26302 57 -> 33, #29019 (the
set's one limit case) 49 -> 25."""


@dataclass(frozen=True, slots=True)
class Leg:
    """One entry of :func:`search_each`'s order: a start with its budget (None: the
    cold start's own), or (``paused``) the next leg of a search that spent its first."""

    start: Start
    rounds: int | None = None
    paused: Paused | None = None
    label: str = ""


@dataclass(slots=True)
class Run:
    """What the searches of one solve gathered (:func:`search_each`)."""

    failures: list = field(default_factory=list)
    """One line per failed start: its label and what failed."""
    tried: int = 0
    """Topologies tried, over every start."""
    nit: int = 0
    """Newton iterations of the solved topologies, over every start."""
    status: SolveStatus = SolveStatus.NO_CONVERGENCE
    """The best failure status reached (balance < complementarity < no convergence)."""
    best: Certificate | None = None
    """The certificate of the exact solution closest to balance."""
    pending: list = field(default_factory=list)
    """The starts a budget held back (:func:`search_each`), to resume with."""
    shared: dict = field(default_factory=dict)
    """Per problem (by id): [warm rounds left, topologies tried by its cold starts,
    whether a QP start spent all its topologies, whether its first QP start began (its
    first leg, :data:`FIRST_ROUNDS`)], so that resuming goes on as if nothing had
    paused."""


def balance_error(cert: Certificate) -> float:
    """The larger of a certificate's force and moment balance errors."""
    return max(cert.force_balance_error, cert.moment_balance_error)


def search_each(
    problem: Problem,
    candidates: list[Start],
    run: Run,
    budget: int | None,
    propose: Callable,
    searcher: Callable,
    build: Callable,
    tag: str = "",
    max_rounds: int = MAX_ROUNDS,
):
    """The certified result of the first start whose search succeeds, or None (``run``
    gathers the failures, labelled with ``tag``). ``propose(problem, start)`` gives a
    start's (label, topology), ``searcher`` is :func:`search` (or a test's stand-in),
    ``build(problem, solution, tried, nit)`` the result. Warm starts share WARM_ROUNDS
    (past them a cold start is cheaper), cold starts the topologies tried (a later one
    skips). ``budget``: once ``run`` has tried that many topologies no further start
    begins; the rest are left in ``run.pending``. ``max_rounds``: a cold start's own
    budget. The problem's first QP start gets :data:`FIRST_ROUNDS` of it; once it spent
    them the next finer QP start follows (:data:`FINER_ROUNDS` topologies at most), then
    the first one's search resumes (a :class:`Leg` holding it paused). Without a first
    leg (FIRST_ROUNDS >= ``max_rounds``), a QP start that spent all of it sends the next
    finer QP start before the rest start instead, with FINER_ROUNDS topologies at most.
    A finer QP leg that spends its FINER_ROUNDS (the budget exhausted, not a cycle) sends
    the next finer QP start next, with its whole budget (:data:`FINEST_AFTER_FINER`)."""
    state = run.shared.setdefault(id(problem), [WARM_ROUNDS, set(), False, False])
    run.pending = []
    order = [c if isinstance(c, Leg) else Leg(c) for c in candidates]
    k = 0
    while k < len(order):
        leg = order[k]
        start, cap = leg.start, leg.rounds
        warm = start.kind == StartKind.WARM
        if warm and state[0] <= 0:
            k += 1
            continue
        if budget is not None and run.tried >= budget:
            run.pending = order[k:]
            return None
        if start.kind == StartKind.REST and state[2] and leg.paused is None:  # FINER_ROUNDS
            leg = _finer_first(order, k, state)
            start, cap = leg.start, leg.rounds
        k += 1
        # the budget of a first leg, after which the search pauses (FIRST_ROUNDS)
        first = None if warm or cap is not None else _first_leg(start, order, k, max_rounds, state)
        rounds = state[0] if warm else cap or first or max_rounds
        label, sol = _leg_search(problem, leg, rounds, None if warm else state[1], propose,
                                 searcher)
        if isinstance(sol, SearchFailure):
            exc = sol
            run.failures.append(f"{tag}{label}: {exc}")
            state[0] -= exc.tried if warm else 0
            _reorder(order, k, leg, label, exc, first, max_rounds, state)
            _tally(run, exc)
            continue
        run.tried += sol.topologies_tried
        run.nit += sol.iterations
        # the certificate: complementarity was checked by the search; the balance of
        # every load, clamp reactions included, is checked by build from the forces
        eq = build(problem, sol, run.tried, run.nit)
        if eq.success:
            return eq
        run.status, cert = SolveStatus.BALANCE, eq.certificate
        run.best = min(run.best or cert, cert, key=balance_error)  # the first of equals kept
        run.failures.append(
            f"{tag}{label}: force/moment balance errors {cert.force_balance_error:.2e}/"
            f"{cert.moment_balance_error:.2e} above the tolerance {BALANCE_TOLERANCE:g}"
        )
    return None


def _leg_search(problem: Problem, leg: Leg, rounds: int, seen: set | None, propose: Callable,
                searcher: Callable):
    """Run one leg of :func:`search_each` for at most ``rounds`` topologies: a paused
    search resumed, or ``searcher`` from the start's proposal (``seen``: the cold
    starts' shared set, None for a warm start); (label, its solution or its
    :class:`SearchFailure`, returned)."""
    label = leg.label
    try:
        if leg.paused is not None:
            return label, resume(leg.paused, rounds)
        label, feats = propose(problem, leg.start)
        warm = leg.start.kind == StartKind.WARM
        return label, searcher(problem.tab, feats, problem.tol, rounds, not warm, seen)
    except SearchFailure as exc:
        return label, exc


def _tally(run: Run, exc: SearchFailure) -> None:
    """Add a failed search's topologies, iterations and status to ``run``."""
    run.tried += exc.tried
    run.nit += exc.iterations
    if exc.solved:
        run.status = min(run.status, SolveStatus.COMPLEMENTARITY)


def _finer_first(order: list[Leg], k: int, state: list) -> Leg:
    """:data:`FINER_ROUNDS`: the next finer QP start moved to ``k`` (before the rest
    start there) with FINER_ROUNDS topologies at most, and the rule spent; the leg at
    ``k`` then."""
    finer = _next_qp(order, k)
    if finer:
        order.insert(k, Leg(order.pop(finer).start, FINER_ROUNDS))
        state[2] = False
    return order[k]


def _reorder(order: list[Leg], k: int, leg: Leg, label: str, exc: SearchFailure,
             first: int | None, max_rounds: int, state: list) -> None:
    """:func:`search_each`'s order after ``leg`` (at ``k - 1``, its start's proposal
    ``label``) failed with ``exc``: its first leg spent (:data:`FIRST_ROUNDS`), the next
    finer QP start and then its search resumed go next; a QP start without a first leg
    that spent its whole ``max_rounds`` marks the rule of :func:`_finer_first`; a finer
    QP leg that spent its :data:`FINER_ROUNDS` sends the finest next
    (:data:`FINEST_AFTER_FINER`)."""
    start = leg.start
    if first and exc.paused is not None and exc.tried >= first:  # its first leg spent
        finer = Leg(order.pop(_next_qp(order, k - 1)).start, FINER_ROUNDS)
        order[k:k] = [finer, Leg(start, max_rounds - first, exc.paused, f"{label} (resumed)")]
    elif start.kind == StartKind.QP and leg == Leg(start) and exc.tried >= max_rounds:
        state[2] = True  # a QP start without a first leg spent its whole budget
    elif (FINEST_AFTER_FINER and start.kind == StartKind.QP and leg.paused is None
          and leg.rounds == FINER_ROUNDS and exc.paused is not None):  # its budget spent
        _finest_next(order, k, start)


def _finest_next(order: list[Leg], k: int, spent: Start) -> None:
    """:data:`FINEST_AFTER_FINER`: the next QP start after ``k - 1`` moved to ``k`` with
    its whole budget, if its mesh is finer than that of ``spent`` (the finer QP leg
    that spent its :data:`FINER_ROUNDS`; in a reversed order the next QP is coarser and
    nothing moves)."""
    j = _next_qp(order, k - 1)
    if j and order[j].start.mesh_size < spent.mesh_size:
        order.insert(k, Leg(order.pop(j).start))


def _next_qp(order: list[Leg], k: int) -> int:
    """The index of the first QP start after ``k`` in ``order`` (not a paused leg), 0 if none."""
    return next((j for j in range(k + 1, len(order))
                 if order[j].start.kind == StartKind.QP and order[j].paused is None), 0)


def _first_leg(start: Start, order: list[Leg], k: int, max_rounds: int, state: list):
    """The budget of a cold start's first leg: :data:`FIRST_ROUNDS` for the problem's
    first QP start where a finer one follows it in ``order`` (``k``: the index after
    it), else None (its whole ``max_rounds`` at once)."""
    if start.kind != StartKind.QP or state[3]:
        return None
    state[3] = True
    return FIRST_ROUNDS if FIRST_ROUNDS < max_rounds and _next_qp(order, k - 1) else None
