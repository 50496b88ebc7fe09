"""A paused search resumed (:func:`piezocrawl._search.resume`) takes the path of one
search with the budgets added (:data:`piezocrawl._search.FIRST_ROUNDS`, 2026-12-24).

Checked on the coarse QP start of two stress cases (``bench/stress_solve.py``, seed 0):
#36748, whose coarse QP search fails after its 40 topologies, and #2204, whose coarse QP
search certifies its 20th topology. Each is searched once with the whole 40 and once
in two legs, 16 then 24, with nothing in between: the legs' topologies and Newton
iterations must add up to the whole search's, and they must end the same way (the same
failure message, or the same certified topology), the same topologies seen.
"""

from __future__ import annotations

import pytest

from piezocrawl import load_robot
from piezocrawl._problem import Start, StartKind, setup
from piezocrawl._search import MAX_ROUNDS, SearchFailure, resume, search
from piezocrawl.solver import _proposal

# (preset, segments, voltages, masses, clamp): bench/stress_solve.py --only INDEX, seed 0
CASES = {
    36748: ("datasheet", None,
            [0.0, -13.916126255786615, -0.1464042377894411, 0.26680654138631577, 0.0],
            [(-0.053047390373056724, 0.012474114461250725),
             (-0.21893404981466297, 0.0012025933911705056)], None),
    2204: ("paper", [3, 4, 4, 2, 4, 3, 1],
           [-0.3179660323276661, 0.0, 0.0, 490.7558435674084, 0.0, -0.7106191094522217, 0.0],
           [], None),
}  # fmt: skip


def _coarse_start(index):
    preset, segments, volts, masses, clamp = CASES[index]
    robot = load_robot(preset)
    robot = robot if segments is None else robot.with_segments(segments)
    prob = setup(robot, volts, None, masses, clamp, None, False)
    _, feats = _proposal(prob, Start(StartKind.QP, mesh_size=prob.tol.length / 50))
    return prob, feats


def _outcome(fn):
    try:
        sol = fn()
    except SearchFailure as exc:
        return ("failed", str(exc)), exc.tried, exc.iterations, exc
    return ("certified", [(f.kind, f.a, f.b) for f in sol.features]), sol.topologies_tried, \
        sol.iterations, None


@pytest.mark.parametrize("index", sorted(CASES))
def test_two_legs_are_one_search(index):
    prob, feats = _coarse_start(index)
    seen_whole, seen_legs = set(), set()
    whole = _outcome(lambda: search(prob.tab, feats, prob.tol, MAX_ROUNDS, True, seen_whole))
    first = _outcome(lambda: search(prob.tab, feats, prob.tol, 16, True, seen_legs))
    assert first[0][0] == "failed" and first[1] == 16 and first[3].paused is not None
    second = _outcome(lambda: resume(first[3].paused, MAX_ROUNDS - 16))
    assert second[0] == whole[0]
    assert first[1] + second[1] == whole[1]
    assert first[2] + second[2] == whole[2]
    assert seen_legs == seen_whole
    if index == 36748:
        assert whole[0][0] == "failed" and whole[1] == MAX_ROUNDS
    else:
        assert whole[0][0] == "certified" and 16 < whole[1] <= MAX_ROUNDS
