"""The solver's second search (``solver._search_twice``, 2026-12-24): it reuses the
first search's QP proposals (``solver._remembered``) and takes the finest QP start
first (``solver.SECOND_FINEST_FIRST``).

The proposals are checked against :func:`piezocrawl.solver._proposal` called afresh on
the same problem (the QP is deterministic: the same topology, feature for feature), the
QP solver counted by hand; the order against the starts' mesh sizes. Stress #88317 at
seed 0, the one solve of stop 29's 10^5 stress run searched twice (since 2026-12-24
certified in its first search; searched twice again with its finer QP's touch point
left on the junction), is tests/test_stress_cases.py's.
"""

from __future__ import annotations

import collections
import types

import piezocrawl.solver as solver_module
from piezocrawl import load_robot
from piezocrawl._problem import StartKind, setup, start_list


def _problem():
    robot = load_robot("paper")
    return setup(robot, [120.0, -40.0, 0.0, 60.0, 10.0], None, [(0.05, 0.01)], None, None,
                 False)


def test_remembered_proposes_each_qp_start_once(monkeypatch):
    """Three QP starts and a rest start, each proposed twice: the QP solved three
    times in all (once per mesh), the rest start's proposal made both times, and the
    second proposal of a QP start the first's features, in a list of its own."""
    prob = _problem()
    starts = start_list(prob, None, None)
    solved = collections.Counter()
    qp_of = solver_module.solve_qp

    def counted(tab, left, right, h, **kw):
        solved[h] += 1
        return qp_of(tab, left, right, h, **kw)

    monkeypatch.setattr(solver_module, "solve_qp", counted)
    propose = solver_module._remembered(prob)
    first = [propose(prob, s) for s in starts]
    second = [propose(prob, s) for s in starts]
    qp_meshes = [s.mesh_size for s in starts if s.kind == StartKind.QP]
    assert len(qp_meshes) == 3 and sorted(solved.values()) == [1, 1, 1]
    for start, (label, feats), (label2, feats2) in zip(starts, first, second, strict=True):
        assert label == label2 and feats == feats2
        if start.kind == StartKind.QP:
            assert feats is not feats2
            assert solver_module._proposal(prob, start)[1] == feats  # afresh, the same
    # another problem (the limit case's is one) is proposed afresh each time
    other = _problem()
    propose(other, starts[0])
    propose(other, starts[0])
    # the first proposal, the check's afresh, then the other problem's two
    assert solved[starts[0].mesh_size] == 4


def test_second_search_takes_the_finest_qp_first(monkeypatch):
    """Where the first search certifies nothing and a Newton stalled, the second search
    gets the same starts with the cold ones reversed: the QP of the smallest mesh first,
    the coarse QP last. The first search is made to fail by hand (its result replaced
    by a failure) and a stall counted, so that the second runs."""
    prob = _problem()
    starts = start_list(prob, None, None)
    orders = []
    search_starts = solver_module._search_starts

    def recorded(problem, candidates, propose):
        orders.append([(s.kind, s.mesh_size) for s in candidates])
        eq = search_starts(problem, candidates, propose)
        if len(orders) == 1:  # the first: a stall counted, the answer a failure
            solver_module.STALLS[0] += 1
            return types.SimpleNamespace(success=False, topologies_tried=eq.topologies_tried,
                                         iterations=eq.iterations)
        return eq

    monkeypatch.setattr(solver_module, "_search_starts", recorded)
    eq = solver_module._search_twice(prob, list(starts))
    assert eq.success and len(orders) == 2
    assert eq.topologies_tried > 1  # both searches' counters
    cold = [(s.kind, s.mesh_size) for s in starts]
    assert orders[0] == cold
    finest = min(h for k, h in cold if k == StartKind.QP)
    coarsest = max(h for k, h in cold if k == StartKind.QP)
    assert orders[1][0] == (StartKind.QP, finest) and orders[1][-1] == (StartKind.QP, coarsest)
    assert sorted(orders[1]) == sorted(cold)
