"""The lean warm path without a Problem (:mod:`piezocrawl._lean`, issue #10): what it
answers outside the common case, that a start which does not fit costs one compiled
try and then the search (never the lean try twice), and that the reference path gives
the same equilibria. The expected results come from the full path (both lean tries
switched off) and from the pure-Python kernels, never from the lean path itself."""

from __future__ import annotations

import numpy as np
import pytest

from piezocrawl import _beam, _lean, _relayout, load_robot, solve
from piezocrawl import solver as solver_module
from piezocrawl._beam import FLAT, NOT_FITTED, POINT, TIP, Feature, compiled
from piezocrawl.equilibrium import Equilibrium
from piezocrawl.solver import LEAN_NEWTON_ITERATIONS, Prepared
from test_warm import assert_same_equilibrium, assert_same_result, lean_off

ARGS = {"max_iter": LEAN_NEWTON_ITERATIONS, "balance": solver_module.BALANCE_TOLERANCE}
pytestmark = pytest.mark.skipif(not compiled(), reason="the lean path is compiled only")


def _prepared(robot, **loads):
    prepared = Prepared(robot, **loads)
    return prepared, _lean.LeanLoads(robot, prepared.loads)


def test_outside_the_common_case_the_full_path_decides():
    """A clamp, zero gravity: not the common case. A start out of order (normalize
    would change it) or a curvature moment above the weight's: None, the full path."""
    paper = load_robot("paper")
    assert not _prepared(paper, clamp="left")[1].common
    assert not _prepared(paper, g=0.0)[1].common
    prepared, lean = _prepared(paper)
    assert lean.common
    v = np.array([300.0, 300.0, 1000.0, 300.0, 300.0])
    eq = prepared.solve(v)
    backwards = list(eq.topology)[::-1]
    assert _lean.lean_result(lean, v, False, backwards, **ARGS) is None
    # a hundred times the voltages, allowed: |EI kappa0| far above weight x length
    assert _lean.lean_result(lean, 100.0 * v, True, list(eq.topology), **ARGS) is None
    # voltages the full path refuses: None, and the full path raises (test below)
    assert _lean.lean_result(lean, np.array([np.nan, 0, 0, 0, 0.0]), False, list(eq.topology),
                             **ARGS) is None


def test_a_start_that_does_not_fit_tries_the_kernel_once_then_searches(monkeypatch):
    """A one-point predicted topology for a strip that rests on two feet: the lean
    try answers NOT_FITTED, the compiled Newton-check-certificate runs once for it
    (the full path's own lean try is skipped), once for the repair the search tries
    second and once for the QP's start (``solver._layout_change``; without it, once in
    all), and the result is the full path's."""
    paper = load_robot("paper")
    v = [300.0, 300.0, 1000.0, 300.0, 300.0]
    start = [[Feature(POINT, 0.05, 0.05)]]
    prepared, lean = _prepared(paper)
    answer = _lean.lean_result(lean, np.array(v), False, start[0], **ARGS)
    assert answer is NOT_FITTED
    calls = []

    def counting(real):
        def count(*args):
            calls.append(1)
            return real(*args)
        return count

    from piezocrawl import _lean_call

    monkeypatch.setattr(_beam._WARM, "solve_certified", counting(_beam._WARM.solve_certified))
    monkeypatch.setattr(_lean_call, "solve_lean_one", counting(_lean_call.solve_lean_one))
    eq = solve(paper, v, initial=start)
    # the start, the repair the search tries second (_relayout), the QP's start
    assert len(calls) == 3
    assert eq.success and eq.topologies_tried > 1
    calls.clear()
    monkeypatch.setattr(solver_module, "RELAYOUT", False)
    assert_same_result(eq, solve(paper, v, initial=start))
    assert len(calls) == 1
    monkeypatch.undo()
    lean_off(monkeypatch)
    assert_same_result(eq, solve(paper, v, initial=start))


def test_a_flat_at_the_end_and_a_tip_take_the_lean_path_as_the_full_one(monkeypatch):
    """Topologies with a flat that starts at the strip's end (no unknown there) and a
    tip, from a continuation of the datasheet robot with end masses: the lean results
    equal the full path's bit for bit (the merge watch off, ``_lean.WATCH``; on, as
    shipped, the same equilibria), and the lean path certified some of them."""
    robot = load_robot("datasheet")
    masses = [(-0.25, 0.005), (0.25, 0.012)]
    rows = np.linspace(0.0, 1.0, 12)[:, None] * np.array([0.0, 200.0, 400.0, 200.0, 0.0])
    taken = []
    real = solver_module._lean_fit

    def counting(*args):
        out = real(*args)
        taken.append(out is not None and out is not NOT_FITTED)
        return out

    quick = list(solver_module.iter_solutions(robot, rows, masses=masses))  # as shipped
    monkeypatch.setattr(_relayout, "QP_AFTER_FAILURE", False)  # the search's warm rounds
    monkeypatch.setattr(_lean, "WATCH", False)  # and its Newton (tests/test_watch.py)
    monkeypatch.setattr(solver_module, "_lean_fit", counting)
    fast = list(solver_module.iter_solutions(robot, rows, masses=masses))
    lean_off(monkeypatch)
    full = list(solver_module.iter_solutions(robot, rows, masses=masses))
    for a, b, c in zip(fast, full, quick, strict=True):
        assert_same_result(a, b)
        assert_same_equilibrium(b, c)  # a failed warm Newton's QP start: the same shape
    assert sum(taken) >= 4
    kinds = {f.kind for eq in fast for f in eq.topology}
    assert kinds & {FLAT, TIP}


def test_the_reference_path_gives_the_same_continuation():
    """``PIEZOCRAWL_PURE_PYTHON``'s path (``_beam.set_compiled(False)``: the lean path
    answers None, the Python check decides) against the compiled one along a ramp:
    the same topologies, heights and forces to 1e-12."""
    robot = load_robot("paper")
    v3 = np.linspace(0.0, 1000.0, 10)
    ramp = np.column_stack([np.full(10, 300.0), 0.3 * v3, v3, 0.3 * v3, np.zeros(10)])
    fast = list(solver_module.iter_solutions(robot, ramp))
    previous = _beam.set_compiled(False)
    try:
        ref = list(solver_module.iter_solutions(robot, ramp))
    finally:
        _beam.set_compiled(previous)
    for a, b in zip(fast, ref, strict=True):
        assert [f.kind for f in a.topology] == [f.kind for f in b.topology]
        x = a.grid(201)
        assert np.max(np.abs(a.height(x) - b.height(x))) <= 1e-12 * robot.total_length
        fa, fb = [c.force for c in a.contacts], [c.force for c in b.contacts]
        assert np.allclose(fa, fb, rtol=1e-12, atol=1e-15)


def test_bad_voltages_with_a_warm_start_raise_the_full_paths_errors():
    """NaN, out of rating, a wrong count, warm-started (the lean path refuses them, the
    full path converts them): the ConfigError naming the field and what is allowed;
    a row of a 2-D array, which the full path accepts, is solved as the 1-D one."""
    from piezocrawl.errors import ConfigError

    paper = load_robot("paper")
    prepared, _ = _prepared(paper)
    eq = prepared.solve([300.0, 300.0, 1000.0, 300.0, 300.0])
    bad = {"finite": [np.nan, 0, 0, 0, 0], "rated range -60 V .. 360 V": [300.0, 400.0, 0, 0, 0],
           "expected 5 values": [300.0, 0.0]}
    for what, v in bad.items():
        with pytest.raises(ConfigError, match="voltages") as err:
            prepared.solve(v, initial=eq)
        assert what in str(err.value)
    assert _lean.lean_voltages([[300.0] * 5]) is None
    near = [300.0, 300.0, 990.0, 300.0, 300.0]
    flat, two_d = (prepared.solve(v, initial=eq) for v in (near, [near]))
    assert two_d.topology == flat.topology
    assert two_d.pieces[1].tobytes() == flat.pieces[1].tobytes()


def test_the_lean_start_is_the_first_start_that_fits():
    """``_lean.lean_start`` against the full path's choice (``fitting_for``, then
    ``solver._first_topology_of`` of its first): predicted topologies, near and far
    equilibria, one far equilibrium given twice, all far, nothing."""
    from piezocrawl._problem import fitting_for

    paper = load_robot("paper")
    prepared, lean = _prepared(paper)
    near = prepared.solve([300.0, 300.0, 1000.0, 300.0, 300.0])
    far = prepared.solve([0.0, 0.0, 0.0, 0.0, 0.0])
    clamped = solve(paper, [300.0, 300.0, 1000.0, 300.0, 300.0], clamp="left")
    topo = list(near.topology)
    v = np.array([300.0, 300.0, 990.0, 300.0, 300.0])
    cases = [[topo, near], [far, topo, near], [far, topo, far], [far, far], [far], [],
             [[], near], near, far, [clamped, near], [near, far], (topo,)]
    for initial in cases:
        fitted = fitting_for(paper, prepared.loads.g, prepared.loads.payloads, v, initial)
        want = solver_module._first_topology_of(None, fitted[0]) if fitted else None
        got = _lean.lean_start(lean, v, initial)
        assert (got or None) == (want or None), initial
        # FAR exactly where equilibria were given and every one is far
        given = initial if isinstance(initial, list | tuple) else [initial]
        all_far = fitted == [] and any(isinstance(s, Equilibrium) for s in given)
        assert (got is _lean.FAR) == all_far, initial


def test_a_far_warm_start_is_the_cold_solve(monkeypatch):
    """Every equilibrium given far (a quarter of a rating or more away): the solve is
    the cold one bit for bit, counters included, and the full path measures no
    distance again (``_problem.distance_for`` is not called: the lean path's FAR)."""
    from piezocrawl import _problem

    paper = load_robot("paper")
    far = solve(paper, [0.0, 0.0, 0.0, 0.0, 0.0])
    v = [300.0, 300.0, 1000.0, 300.0, 300.0]
    cold = solve(paper, v)
    measured: list = []
    real = _problem.distance_for
    monkeypatch.setattr(_problem, "distance_for", lambda *a: measured.append(1) or real(*a))
    for initial in (far, [far], [far, far], [list(far.topology), far]):
        assert_same_result(solve(paper, v, initial=initial), cold)
    # solve_many's second row starts from the first's solution, far
    assert_same_result(solver_module.solve_many(paper, [far.voltages, v])[1], cold)
    assert not measured


@pytest.mark.parametrize("clamp", [None, "left"])
def test_a_later_warm_start_that_fits_spares_the_search(clamp, monkeypatch):
    """A first start that cannot fit (one touch point for a strip on two feet), then a
    near equilibrium: the second is tried as it is, on the lean path (no clamp: two
    compiled calls in all) or the full one (a clamp), and fits: one topology tried, no
    search, and the equilibrium is the cold solve's (the QP's search, another path): the
    same contact kinds, contact positions to 1e-12 m, forces to 1e-12 of the weight."""
    paper = load_robot("paper")
    near = solve(paper, [300.0, 300.0, 1000.0, 300.0, 300.0], clamp=clamp)
    v = [300.0, 300.0, 990.0, 300.0, 300.0]
    cold = solve(paper, v, clamp=clamp)
    calls, searches = [], []
    from piezocrawl import _lean_call

    real_lean, real_search = _lean_call.solve_lean_one, solver_module._search_starts
    monkeypatch.setattr(_lean_call, "solve_lean_one", lambda *a: calls.append(1) or real_lean(*a))
    monkeypatch.setattr(solver_module, "_search_starts",
                        lambda *a: searches.append(1) or real_search(*a))
    eq = solve(paper, v, clamp=clamp, initial=[[Feature(POINT, 0.05, 0.05)], near])
    assert eq.success and eq.topologies_tried == 1 and not searches
    assert len(calls) == (2 if clamp is None else 0)
    assert [f.kind for f in eq.topology] == [f.kind for f in cold.topology]
    for a, b in zip(eq.contacts, cold.contacts, strict=True):
        assert abs(a.x_start - b.x_start) <= 1e-12 and abs(a.x_end - b.x_end) <= 1e-12
        assert abs(a.force - b.force) <= 1e-12 * paper.total_mass * 9.8


def test_positioned_features_are_set_positions_ones():
    """``_lean.positioned`` against the features written out by hand (a point, a flat
    with both edges free, a flat from the end, a tip): equal, hashed alike, the same
    class and fields in the same order, frozen."""
    features = [Feature(TIP, -0.25, -0.25), Feature(POINT, -0.1, -0.1),
                Feature(FLAT, 0.0, 0.05), Feature(FLAT, 0.2, 0.25)]
    slots = [(1, 0), (2, 0), (2, 1), (3, 0)]
    z = [-0.11, 0.001, 0.052, 0.21]
    want = [Feature(TIP, -0.25, -0.25), Feature(POINT, -0.11, -0.11),
            Feature(FLAT, 0.001, 0.052), Feature(FLAT, 0.21, 0.25)]
    got = _lean.positioned(features, slots, z)
    assert got == want and [hash(f) for f in got] == [hash(f) for f in want]
    assert got[0] is features[0] and features[1] == Feature(POINT, -0.1, -0.1)
    for f, w in zip(got, want, strict=True):
        assert type(f) is Feature and vars(f) == vars(w) and list(vars(f)) == ["kind", "a", "b"]
        with pytest.raises(AttributeError):
            f.a = 0.0


def test_positioned_moves_each_edge_of_its_own_flat():
    """A flat whose right edge alone is free beside one whose both edges are (each made
    once) and a point: the positions written out by hand; a count of positions that
    is not the unknowns' is refused (as ``zip(..., strict=True)`` refused it)."""
    features = [Feature(FLAT, -0.25, -0.2), Feature(FLAT, -0.1, 0.0), Feature(POINT, 0.1, 0.1)]
    slots = [(0, 1), (1, 0), (1, 1), (2, 0)]
    got = _lean.positioned(features, slots, [-0.19, -0.09, 0.01, 0.12])
    assert got == [Feature(FLAT, -0.25, -0.19), Feature(FLAT, -0.09, 0.01),
                   Feature(POINT, 0.12, 0.12)]
    with pytest.raises(ValueError, match="3 positions for 4 unknowns"):
        _lean.positioned(features, slots, [-0.19, -0.09, 0.01])
