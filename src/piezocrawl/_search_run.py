"""One solve's run over its starts: each start's search in turn, what failed gathered.

Private module. :func:`search_each` proposes each start's topology, runs
:func:`piezocrawl._search.search` from it and builds the result of the first that
is certified; a :class:`Run` gathers the topologies tried, the Newton iterations, the
failures and the best status over every call of one solve (the exact problem, then
perhaps its limit case, :mod:`piezocrawl._limit`). The solver passes its own
proposal and result builders in.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from ._problem import Problem, Start, StartKind
from ._search import MAX_ROUNDS, WARM_ROUNDS, SearchFailure
from .equilibrium import BALANCE_TOLERANCE, Certificate, SolveStatus

LIMIT_PATIENCE = 48
"""Topologies the exact search may try, over all its starts, when the problem has
junctions whose bumps are lower than :data:`piezocrawl._limit.BUMP_HEIGHT_LIMIT`,
before the limit case without them (:func:`piezocrawl._limit.limit_case`) is tried;
if that is not certified either, the exact search runs again with its own budgets.
Those bumps are what sends the search round in circles (stress #1464 at seed 0: a
touch point re-seated 6 mm along round after round, 2.8 s, then NoEquilibriumError).
48 is above the 46 of the regression set's dearest equilibrium (tests/data), so none
of those is cut short."""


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
    cut_short: bool = False
    """Whether a topology budget stopped the starts before their own budgets."""
    proposals: dict = field(default_factory=dict)
    """Each start's (label, topology) per problem, proposed once (a QP solve) however
    many passes try it."""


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
    start's (label, topology), ``searcher`` is :func:`~piezocrawl._search.search` (or
    a test's stand-in), ``build(problem, solution, tried, nit)`` the result.
    Warm starts share WARM_ROUNDS (past them a cold start is cheaper), cold starts the
    topologies tried (a later one skips). ``budget``: the topologies ``run`` may have
    tried in all before the starts stop (None: each start's own budget), and
    ``run.cut_short`` says if it did. ``max_rounds``: each cold start's own budget."""
    warm_left, seen = WARM_ROUNDS, set()
    for start in candidates:
        warm = start.kind == StartKind.WARM
        if warm and warm_left <= 0:
            continue
        rounds = warm_left if warm else max_rounds
        if budget is not None:
            if run.tried >= budget:
                run.cut_short = True
                return None
            rounds = min(rounds, budget - run.tried)
        key = (id(problem), start)
        if key not in run.proposals:
            run.proposals[key] = propose(problem, start)
        label, feats = run.proposals[key]
        try:
            shared = None if warm else seen
            sol = searcher(problem.tab, feats, problem.tol, rounds, not warm, shared)
        except SearchFailure as exc:
            run.failures.append(f"{tag}{label}: {exc}")
            warm_left -= exc.tried if warm else 0
            run.tried += exc.tried
            run.nit += exc.iterations
            if exc.solved:
                run.status = min(run.status, SolveStatus.COMPLEMENTARITY)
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
