"""The watch's creep stop (``_watch.CREPT``, ``CREEP_STEPS`` damped steps in a row of at
most ``CREEP_STEP``; issue #10): a lean Newton that can only creep stops after a few
iterations instead of at the stall test's 8th, and the solve goes to the QP's start as
after a stall, with the same equilibrium.

The sets are bench/warm_start.py's (seed 1), each from its near start (1 % of the
ratings above). What a stopped Newton would have done is found another way: the
pure-Python reference with the stall test off (it fails all the same), and
``_kernel.newton`` unwatched with the lean budget (it never fits where the watch
stopped it).
"""

from __future__ import annotations

import numpy as np
import pytest

from piezocrawl import _beam, _lean, _problem, solve
from piezocrawl._beam import NOT_FITTED
from piezocrawl.equilibrium import BALANCE_TOLERANCE
from piezocrawl.solver import Prepared
from test_warm import assert_same_equilibrium
from test_watch import HI, LO, ROBOT, _newtons, near
from test_watched_rounds import SETS

pytestmark = pytest.mark.skipif(not _beam.compiled(), reason="the lean path is compiled only")

CREEPING = [105, 302, 414, 428]
"""bench/warm_start.py's sets (seed 1) whose near start's Newton creeps: unwatched it
stalls after 8 iterations, the reference without the stall test fails too."""


@pytest.mark.parametrize("index", CREEPING)
def test_a_creeping_newton_stops_before_the_stall_test_at_newtons_iterate(index):
    """The watched Newton stops CREPT before STALL_FROM; its iterate there is
    ``_kernel.newton``'s after as many iterations (its budget run out: BUDGET), bit for
    bit; unwatched the same Newton stalls at STALL_FROM."""
    from piezocrawl._kernel import BUDGET, STALLED
    from piezocrawl._watch import CREEP_STEPS, CREPT

    v = SETS[index + 1]
    start = near(v).topology
    (watched, zw), (plain, _) = _newtons(v, start, 24)
    assert plain[0] == STALLED and plain[1] == _beam.STALL_FROM
    assert watched[0] == CREPT and CREEP_STEPS <= watched[1] < _beam.STALL_FROM
    _, (budget, zb) = _newtons(v, start, int(watched[1]))
    assert budget[0] == BUDGET and np.array_equal(zw, zb)


@pytest.mark.parametrize("index", CREEPING)
def test_the_stop_abandons_no_solution(index, monkeypatch):
    """The reference's Newton on the same start, without the stall test and with the
    search's budget of 40, fails all the same."""
    v = SETS[index + 1]
    start = near(v).topology
    problem = _problem.setup(ROBOT, v, None, (), None, None, False)
    monkeypatch.setattr(_beam, "STALL_FROM", 10**6)
    previous = _beam.set_compiled(False)
    try:
        with pytest.raises(_beam.NewtonFailure):
            _beam.newton(problem.tab, list(start), scale=problem.tol.moment_scale)
    finally:
        _beam.set_compiled(previous)


@pytest.mark.parametrize("index", CREEPING)
def test_a_crept_start_goes_to_the_qp_start_with_the_cold_equilibrium(index, monkeypatch):
    """The solve from the near start: the lean try's round not known
    (:class:`~piezocrawl._lean.Crept`), the QP's start next, as after a stall: the
    cold solve's equilibrium, and the topologies tried those of the stalled path."""
    v = SETS[index + 1]
    start = near(v)
    rounds: list = []
    real = _lean._round_of

    def spy(*args):
        out = real(*args)
        rounds.append(out)
        return out

    monkeypatch.setattr(_lean, "_round_of", spy)
    quick = solve(ROBOT, v, initial=start)
    assert isinstance(rounds[0], _lean.Crept)
    monkeypatch.undo()
    cold = solve(ROBOT, v)
    assert_same_equilibrium(cold, quick)
    monkeypatch.setattr(_lean, "WATCH", False)
    stalled = solve(ROBOT, v, initial=start)
    assert_same_equilibrium(stalled, quick)
    assert quick.topologies_tried == stalled.topologies_tried


def test_no_lean_try_the_watch_stops_as_creeping_would_have_fitted():
    """bench/warm_start.py's 599 near starts: every lean try stopped CREPT, solved
    again unwatched (``_kernel.newton``, the same budget), does not fit either."""
    prepared = Prepared(ROBOT)
    lean = _lean.lean_loads(ROBOT, prepared.loads)
    crept = 0
    for v in SETS[1:]:
        start = solve(ROBOT, np.clip(v + 0.01 * (HI - LO), LO, HI), raise_on_failure=False)
        if not start.success:
            continue
        misfit: list = []
        kw = dict(max_iter=_lean.LONE_NEWTON_ITERATIONS, balance=BALANCE_TOLERANCE, misfit=misfit,
                  keep_round=True)
        watched = _lean.lean_result(lean, v, False, start.topology, watch=True, **kw)
        if watched is NOT_FITTED and isinstance(misfit[2], _lean.Crept):
            crept += 1
            kw["misfit"] = []
            assert _lean.lean_result(lean, v, False, start.topology, watch=False,
                                     **kw) is NOT_FITTED
    assert crept >= 10
