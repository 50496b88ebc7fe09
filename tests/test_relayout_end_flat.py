"""The warm rounds' end flat (``_relayout.end_flat``) and the QP start's re-seated round
(``_relayout.cold_round``), issue #10, 2026-12-24. The end flat: where a
near start's first round dips below the ground at a free end and the search's repair
(a tip added at that end) fails too, a third warm round tries the end's neighbour as a
flat reaching the end, instead of going to the QP's start.

The expected equilibria come from the cold solve (the QP's proposal, another path: no
warm start, no relayout); the expected rounds from the search's own repair order (the
start, then the tip's round, then the end flat: 3 topologies, and no QP proposal; without
the end flat the QP's start is the third topology, its proposal asked for).
"""

from __future__ import annotations

import pytest

from piezocrawl import _relayout, _search, load_robot, solve
from piezocrawl import solver as solver_module
from piezocrawl._beam import FLAT, POINT, TIP, Feature
from piezocrawl._problem import StartKind, loads
from piezocrawl._topology import Violation, ViolationKind
from piezocrawl._voltages import converted
from test_warm import assert_same_equilibrium, assert_same_result

# bench/warm_start.py --n 600's sets 50 and 152 (voltages rounded to 0.1 V): each near
# start (every voltage 1 % of its span above) is three / two touch points, the last
# 19-23 mm from an end; the exact solution has a flat reaching that end
SETS = {
    "left end (set 50)": ([0.0, -51.7, -336.3, 0.0, 114.2], [4.2, -47.5, -316.3, 4.2, 118.4],
                          0),
    "right end (set 152)": ([0.0, 348.6, 1326.5, 0.0, 0.0], [4.2, 352.8, 1346.5, 4.2, 4.2],
                            -1),
}


@pytest.mark.parametrize("name", list(SETS))
def test_end_flat_round_gives_the_cold_equilibrium(name, monkeypatch):
    volts, near_volts, end = SETS[name]
    robot = load_robot("paper")
    cold = solve(robot, volts)
    near = solve(robot, near_volts)
    x_end = -0.25 if end == 0 else 0.25
    # the near start has a touch point by the end, the cold solve a flat reaching it
    assert near.topology[end].kind == POINT
    assert cold.topology[end].kind == FLAT and x_end in (cold.topology[end].a,
                                                         cold.topology[end].b)
    kinds = []
    real = solver_module._proposal

    def proposal(problem, start):  # the starts whose proposal the solve asks for
        kinds.append(start.kind)
        return real(problem, start)

    monkeypatch.setattr(solver_module, "_proposal", proposal)
    warm = solve(robot, volts, initial=near)
    assert_same_equilibrium(cold, warm)
    assert warm.topologies_tried == 3  # the start, the tip's round, the end flat
    assert kinds == [StartKind.WARM]  # no cold start's (the QP's) proposal
    kinds.clear()
    monkeypatch.setattr(_relayout, "end_flat", lambda *args: None)
    without = solve(robot, volts, initial=near)
    assert_same_equilibrium(cold, without)
    # two warm rounds, then the QP's start certifies (the third topology tried)
    assert without.topologies_tried == 3 and kinds == [StartKind.WARM, StartKind.QP]


def test_end_flat_layout_by_hand():
    """The layout itself: a BELOW violation at an end turns the end's neighbour into a
    flat reaching it (a point at a: the flat [x0, a]; a flat [a, b]: [a, x1]), and the
    other end's too where its height is below the ground; a BELOW inside the strip,
    another kind of violation or a tip beside the end: None."""
    robot = load_robot("paper")
    problem = loads(robot, (), None, None).problem(  # only its table and tolerances
        robot, *converted(robot, [0.0] * 5, None, False))
    x0, x1 = problem.tab.x0, problem.tab.x1
    pts = [Feature(POINT, -0.23, -0.23), Feature(POINT, 0.0, 0.0), Feature(FLAT, 0.2, 0.24)]
    below_left = [Violation(ViolationKind.BELOW, x0, -1e-7)]
    below_right = [Violation(ViolationKind.BELOW, x1, -1e-7)]
    assert _relayout.end_flat(problem, pts, below_left) == [
        Feature(FLAT, x0, -0.23), pts[1], pts[2]]
    assert _relayout.end_flat(problem, pts, below_right) == [
        pts[0], pts[1], Feature(FLAT, 0.2, x1)]
    assert _relayout.end_flat(problem, pts, [Violation(ViolationKind.BELOW, -0.1, -1e-7)]) is None
    assert _relayout.end_flat(problem, pts, [Violation(ViolationKind.PULL, x0, -1e-3)]) is None
    tipped = [Feature(TIP, x0, x0), *pts[1:]]
    assert _relayout.end_flat(problem, tipped, below_left) is None
    # the other end below the ground too (its height under -tol.below): both flats
    deep, dry = -10.0 * problem.tol.below, 0.0
    assert _relayout.end_flat(problem, pts, below_left, (deep, deep)) == [
        Feature(FLAT, x0, -0.23), pts[1], Feature(FLAT, 0.2, x1)]
    assert _relayout.end_flat(problem, pts, below_left, (deep, dry)) == [
        Feature(FLAT, x0, -0.23), pts[1], pts[2]]


# bench/warm_start.py --n 600's sets 105 and 381 (rounded to 0.1 V): the near start's
# Newton fails (the warm rounds spent), and so does Newton on the QP's start, whose
# flats end at junction nodes; the search then re-seats the bumps and solves that
COLD_SETS = {
    "set 105": ([78.3, 0.0, 0.0, -5.1, 0.0], [82.5, 4.2, 20.0, -0.9, 4.2]),
    "set 381": ([-1.7, 0.0, 161.2, 0.0, 295.9], [2.5, 4.2, 181.2, 4.2, 300.1]),
}


@pytest.mark.parametrize("name", list(COLD_SETS))
def test_the_qp_start_s_reseated_round_is_the_search_s(name, monkeypatch):
    """``_relayout.cold_round`` solves the re-seated QP start on the lean path: the same
    result, bit for bit and counters included, as the Python search's own round on it
    (the lean round of the QP's start alone, then ``search_each``: the path before
    2026-12-24), and the Python search runs no round at all."""
    robot = load_robot("paper")
    volts, near_volts = COLD_SETS[name]
    near = solve(robot, near_volts)
    rounds = []
    real = _search._solve_topology

    def counted(*args):
        rounds.append(1)
        return real(*args)

    monkeypatch.setattr(_search, "_solve_topology", counted)
    lean = solve(robot, volts, initial=near)
    assert lean.success and rounds == []
    monkeypatch.setattr(solver_module, "cold_round",  # the lean round alone, as before
                        lambda lean_, problem, *args: _relayout.lean_round(lean_, *args))
    searched = solve(robot, volts, initial=near)
    # one round of the search: Newton on the QP's start failed, then on its bumps re-seated
    assert len(rounds) == 1
    assert_same_result(searched, lean)
    assert_same_equilibrium(solve(robot, volts), lean)
