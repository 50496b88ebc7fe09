"""The warm rounds after a misfit lean try are watched for a merge (``_relayout.lean_round``
with ``watch``, under ``_relayout.QP_AFTER_FAILURE``; issue #10): where the repair's
Newton creeps to a double root, the merged layout is solved instead, and certifies.

The expected equilibria come from two other paths, never from the one under test: the
cold solve (no warm start: the QP's start and the search) and the search alone from
the same warm start (``solver.RELAYOUT`` and ``QP_AFTER_FAILURE`` off: the search's own
unwatched rounds, whose second round converges ~45 nm short of the merge, is refused
by the check, and hands over to the QP's start). The sets are bench/warm_start.py's
(seed 1, --n 600), its near starts 1 % of the ratings above; the four are those of its
139 layout-changed sets whose second round the watch stops: unwatched it converged in
17-18 iterations (120-190 us) and was violated.
"""

from __future__ import annotations

import numpy as np
import pytest

from piezocrawl import _beam, _relayout, load_robot, solve
from piezocrawl import solver as solver_module
from test_warm import assert_same_equilibrium

pytestmark = pytest.mark.skipif(not _beam.compiled(), reason="the lean path is compiled only")

ROBOT = load_robot("paper")
LO = np.array([ROBOT.actuator_type(k).voltage_min for k in range(ROBOT.n_actuators)])
HI = np.array([ROBOT.actuator_type(k).voltage_max for k in range(ROBOT.n_actuators)])


def _bench_sets(n: int = 600, seed: int = 1) -> np.ndarray:
    """bench/warm_start.py's voltage sets (the same draws, in its order)."""
    rng = np.random.default_rng(seed)
    sets = LO + (HI - LO) * rng.random((n, ROBOT.n_actuators))
    sets[rng.random(sets.shape) < 0.3] = 0.0
    return sets


SETS = _bench_sets()


def _watched(monkeypatch) -> list:
    """Spy on ``lean_round``: the rounds (topologies before them) whose watched Newton
    stopped at a merge and whose merged layout certified (counted one topology more)."""
    hits: list = []
    real = _relayout.lean_round

    def spy(lean, v_phys, features, tried, nit, misfit=None, watch=False):
        eq = real(lean, v_phys, features, tried, nit, misfit, watch)
        if eq is not None and eq.topologies_tried > tried:
            hits.append(tried)
        return eq

    monkeypatch.setattr(_relayout, "lean_round", spy)
    return hits


@pytest.mark.parametrize("index", [17, 48, 136, 558])
def test_a_warm_round_that_creeps_to_a_merge_certifies_merged(monkeypatch, index):
    v = SETS[index + 1]
    near = solve(ROBOT, np.clip(v + 0.01 * (HI - LO), LO, HI))
    hits = _watched(monkeypatch)
    quick = solve(ROBOT, v, initial=near)
    assert hits and hits[0] in (2, 3)  # the second warm round (third after a merge)
    cold = solve(ROBOT, v)
    monkeypatch.setattr(_relayout, "QP_AFTER_FAILURE", False)
    monkeypatch.setattr(solver_module, "RELAYOUT", False)
    alone = solve(ROBOT, v, initial=near)
    assert_same_equilibrium(cold, quick)
    assert_same_equilibrium(alone, quick)
    # the creeping Newton's 17-18 iterations (counted: it converged) are not run
    assert quick.iterations + 10 <= alone.iterations


def test_no_certified_round_is_stopped_by_the_watch(monkeypatch):
    """Over the first 300 sets' near and unrelated starts, every warm round that
    certifies unwatched certifies watched, the same equilibrium: the watch stops only
    rounds that would not have certified (module docstring)."""
    calls: list = []
    real = _relayout.lean_round

    def both(lean, v_phys, features, tried, nit, misfit=None, watch=False):
        eq = real(lean, v_phys, features, tried, nit, misfit, watch)
        if watch:
            calls.append((real(lean, v_phys, features, tried, nit, [], False), eq))
        return eq

    monkeypatch.setattr(_relayout, "lean_round", both)
    prev = None
    for v in SETS[1:301]:
        near = solve(ROBOT, np.clip(v + 0.01 * (HI - LO), LO, HI), raise_on_failure=False)
        for initial in (near, prev):
            if initial is not None:
                solve(ROBOT, v, initial=initial, raise_on_failure=False)
        prev = near
    unwatched = [(u, w) for u, w in calls if u is not None]
    assert len(calls) >= 40 and len(unwatched) >= 30
    for u, w in unwatched:
        assert w is not None
        assert_same_equilibrium(u, w)
        assert (w.topologies_tried, w.iterations) == (u.topologies_tried, u.iterations)
    assert sum(u is None and w is not None for u, w in calls) >= 2  # merged ones certified


def test_a_merged_round_that_misfits_is_counted(monkeypatch):
    """Seed 4's set 361 of bench/warm_start.py's draws, from the near start of the set
    before it (an unrelated start): every topology is solved once, on the lean path, in
    one compiled call each (a spy on the kernel): the start (its Newton stops at a
    merge), the merged layout (violated), the repair (stops at a merge), its merged
    layout (stops: it creeps), the QP's proposal (certified). Five topologies tried,
    the merged layout that misfit counted (``_relayout._merges``); the cold solve's
    equilibrium."""
    from piezocrawl import _lean
    from piezocrawl._watch import CREPT, MERGING

    sets = _bench_sets(seed=4)
    v, before = sets[361], sets[360]
    start = solve(ROBOT, np.clip(before + 0.01 * (HI - LO), LO, HI))
    call = _lean._lean_call()
    real, statuses = call.solve_lean_one, []

    def spy(*args):
        res = real(*args)
        statuses.append(int(res[1]))
        return res

    monkeypatch.setattr(call, "solve_lean_one", spy)
    eq = solve(ROBOT, v, initial=start)
    assert statuses == [MERGING, 0, MERGING, CREPT, 0]
    assert eq.topologies_tried == len(statuses)
    assert_same_equilibrium(solve(ROBOT, v), eq)
