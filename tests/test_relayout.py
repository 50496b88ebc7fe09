"""The cheap path of a layout change from a warm start (``_relayout``, issue #10)
against the search alone.

Every solve whose warm starts all misfit on the lean path (``solver._run_converted``
called with NOT_FITTED) is solved twice: by the search alone (``solver.RELAYOUT``
off, the path as it was) and by the cheap path (on). The two results must agree bit
for bit in every field (counters included), which implies the 1e-12 the issue asks
for: the search's rounds are the same rounds, only run on the compiled lean path. The
solves are those of random walks over the ratings (solve_many: a layout change every
few steps), of the paper robot's Coulomb gait cycle and, slow, of the eight
regression gaits.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from piezocrawl import _beam, _lean, _relayout, _search, load_robot, solve, solve_many
from piezocrawl import solver as solver_module
from piezocrawl._beam import FLAT, NOT_FITTED, POINT, Feature
from piezocrawl._lean import NEWTON, VIOLATED, LeanLoads, lean_result
from piezocrawl._problem import StartKind, loads, start_list
from piezocrawl._search import WARM_ROUNDS, first_round, search
from piezocrawl.equilibrium import Equilibrium
from piezocrawl.gait import paper_gait, simulate_gait
from test_warm import assert_same_equilibrium, assert_same_result


def both_paths(monkeypatch) -> dict:
    """Solve every search's solve both ways (module docstring), compare, and count in
    the returned dict: ``changes`` (such solves) and ``cheap`` (those the cheap path
    answered, without the whole search)."""
    counts = {"changes": 0, "cheap": 0, "moved": 0, "merged": 0}
    real_run, real_change = solver_module._run_converted, solver_module._layout_change

    def change(*args):
        eq = real_change(*args)
        counts["cheap"] += eq is not None and _relayout.QP_AFTER_FAILURE  # the last run
        return eq

    def run(prepared, kappa, v_phys, v_model, initial, mesh_size, raise_on_failure, level,
            lean=None, first=None):
        def once(on: bool):
            monkeypatch.setattr(solver_module, "RELAYOUT", on)
            return real_run(prepared, kappa, v_phys, v_model, initial, mesh_size, False, level,
                            lean, first)
        if lean is not NOT_FITTED:
            return real_run(prepared, kappa, v_phys, v_model, initial, mesh_size,
                            raise_on_failure, level, lean, first)
        counts["changes"] += 1
        monkeypatch.setattr(_relayout, "QP_AFTER_FAILURE", False)
        full, cheap = once(False), once(True)
        assert_same_result(full, cheap)
        monkeypatch.setattr(_relayout, "QP_AFTER_FAILURE", True)
        quick = once(True)  # the QP's start right after a failed warm Newton
        if quick.topologies_tried != full.topologies_tried or quick.iterations != full.iterations:
            counts["moved"] += 1
        if first and len(first) >= 4 and isinstance(first[3], _lean.Merged):
            # the lean try's Newton stopped at a merge (_lean.WATCH): the cheap path starts
            # from the merged layout, the search alone from the start, whose Newton may
            # end a hair (~45 nm) short of the merge: the cold solve's equilibrium, or
            # where the search's own (unwatched) rounds that follow creep so too, its
            counts["merged"] += 1
            cold = real_run(prepared, kappa, v_phys, v_model, None, mesh_size, False, level)
            try:
                assert_same_equilibrium(cold, quick)
            except AssertionError:
                assert_same_equilibrium(full, quick)
        else:
            assert_same_equilibrium(full, quick)
        return quick

    monkeypatch.setattr(solver_module, "_layout_change", change)
    monkeypatch.setattr(solver_module, "_run_converted", run)
    return counts


def random_walk(robot, steps: int, step: float, seed: int) -> np.ndarray:
    """Voltage sets of a random walk over the ratings, each actuator ``step`` of its
    span (standard deviation) from the set before, clipped to the ratings."""
    lo = np.array([robot.actuator_type(k).voltage_min for k in range(robot.n_actuators)])
    hi = np.array([robot.actuator_type(k).voltage_max for k in range(robot.n_actuators)])
    rng = np.random.default_rng(seed)
    v = lo + (hi - lo) * rng.random(robot.n_actuators)
    rows = []
    for _ in range(steps):
        v = np.clip(v + step * (hi - lo) * rng.standard_normal(robot.n_actuators), lo, hi)
        rows.append(v.copy())
    return np.array(rows)


@pytest.mark.parametrize("preset", ["paper", "datasheet"])
@pytest.mark.parametrize("masses", [(), ((-0.25, 0.005), (0.25, 0.003))])
def test_random_walks_change_layout_the_same_way(monkeypatch, preset, masses):
    robot = load_robot(preset)
    counts = both_paths(monkeypatch)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for step, seed in ((0.03, 0), (0.06, 1)):
            solve_many(robot, random_walk(robot, 80, step, seed), masses=list(masses))
    assert counts["changes"] >= 20
    assert counts["cheap"] >= 0.8 * counts["changes"]


@pytest.mark.parametrize("preset", ["paper", "datasheet"])
def test_near_and_unrelated_starts_change_layout_the_same_way(monkeypatch, preset):
    """bench/warm_start.py's starts: random sets over the ratings (3 in 10 all zero,
    a strip lying flat, whose second round has nothing for the lean path to solve),
    each from the solution of a set 1 % of the ratings away, from two such, and from
    the previous set's (unrelated)."""
    robot = load_robot(preset)
    lo = np.array([robot.actuator_type(k).voltage_min for k in range(robot.n_actuators)])
    hi = np.array([robot.actuator_type(k).voltage_max for k in range(robot.n_actuators)])
    rng = np.random.default_rng(1)
    sets = lo + (hi - lo) * rng.random((50, robot.n_actuators))
    sets[rng.random(50) < 0.3] = 0.0
    counts = both_paths(monkeypatch)
    prev = None
    for v in sets:
        near = solve(robot, np.clip(v + 0.01 * (hi - lo), lo, hi), raise_on_failure=False)
        below = solve(robot, np.clip(v - 0.01 * (hi - lo), lo, hi), raise_on_failure=False)
        for initial in (near, [below, near], prev):
            if initial is not None:
                solve(robot, v, initial=initial, raise_on_failure=False)
        prev = near
    assert counts["changes"] >= 25
    assert counts["cheap"] >= 0.9 * counts["changes"]


def test_a_gait_cycle_changes_layout_the_same_way(monkeypatch):
    """The paper robot's Coulomb cycle of bench_gait.py (4 x 20): 16 layout changes,
    every one answered by the cheap path (7 in the warm start's second round, 8 in the
    QP's first, one by the resumed search), and the gait's motion unchanged. (18 before
    a flat predicted past itself became a touch point, ``_problem.extrapolate``: two of
    them now keep the predicted layout.) Since 2026-12-24 four of the 16 start from a
    warm Newton that failed and go to the QP's start at once (``QP_AFTER_FAILURE``):
    their counters move, not the motion; since the stall test (``_beam.STALL_WINDOW``,
    2026-12-24) five: one more warm Newton stops as stalled. Since the merge watch
    (``_lean.WATCH``, 2026-12-24) a lean try whose Newton stops at a merge certifies the
    merged layout at once: the 16 are those with the watch off; with it fewer reach the
    search, those whose starts all misfit unwatched and certified merged (counted)
    among them."""
    robot = load_robot("paper")
    gait = paper_gait(robot, "forward")
    kwargs = dict(mode="coulomb", mu=0.3, cycles=1, substeps=20, tolerance=None)
    merges: list = []
    real_try = solver_module._lean_try

    def lean_try(prepared, v_phys, allow, initial, first=None):
        eq = real_try(prepared, v_phys, allow, initial, first)
        if isinstance(eq, Equilibrium) and eq.topologies_tried > 1:  # certified merged
            _lean.WATCH = False
            merges.append(real_try(prepared, v_phys, allow, initial) is NOT_FITTED)
            _lean.WATCH = True
        return eq

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        monkeypatch.setattr(_lean, "WATCH", False)
        unwatched = both_paths(monkeypatch)
        simulate_gait(robot, gait, **kwargs)
        monkeypatch.undo()
        monkeypatch.setattr(solver_module, "RELAYOUT", False)
        before = simulate_gait(robot, gait, **kwargs)
        monkeypatch.undo()
        counts = both_paths(monkeypatch)
        monkeypatch.setattr(solver_module, "_lean_try", lean_try)
        after = simulate_gait(robot, gait, **kwargs)
    assert unwatched["changes"] == unwatched["cheap"] == 16
    # fewer reach the search (the gait's path moves with the merged results, so not
    # exactly 16 less those merges: 10 against 16 - 7 on 2026-12-24)
    assert counts["changes"] == counts["cheap"] < 16 and sum(merges) >= 1
    # a failed warm Newton: the QP's start at once (pins the gait's path: a harmless
    # change of the search's order may change this count, not the equilibria above)
    assert unwatched["moved"] == 6  # (with the watch the gait's path moves: not pinned)
    assert after.per_cycle == before.per_cycle
    assert after.tie_decisions == before.tie_decisions


@pytest.mark.slow
@pytest.mark.parametrize("preset", ["paper", "datasheet"])
@pytest.mark.parametrize("direction", ["forward", "backward"])
@pytest.mark.parametrize("mode", ["ideal", "coulomb"])
def test_the_regression_gaits_change_layout_the_same_way(monkeypatch, preset, direction, mode):
    """The eight gaits of tests/data/regression.json, as recorded (default ramp,
    mu = 0.3, two cycles)."""
    robot = load_robot(preset)
    counts = both_paths(monkeypatch)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        simulate_gait(robot, paper_gait(robot, direction), cycles=2, mode=mode)
    assert counts["changes"] > 0


def search_second(tab, start, tol) -> list[Feature] | None:
    """The topology :func:`search` solves second from the warm ``start`` (a spy on its
    Newton), None if it stops before."""
    solved = []
    real = _search._solve_topology

    def spy(tab, features, *args):
        solved.append(features)
        return real(tab, features, *args)

    _search._solve_topology = spy
    try:
        search(tab, start, tol, WARM_ROUNDS, False, None)
    except _search.SearchFailure:
        pass
    finally:
        _search._solve_topology = real
    return solved[1] if len(solved) > 1 else None


def test_first_round_names_the_topology_the_search_tries_second():
    """From starts that misfit in each way (a contact missing, one too many, Newton
    failing), first_round's second topology is the one the search solves second."""
    robot = load_robot("paper")
    problem = loads(robot, (), None, None).problem(
        robot, *solver_module.converted(robot, [300.0, 300.0, 1000.0, 300.0, 300.0], None,
                                        False))
    tab, tol = problem.tab, problem.tol
    starts = [
        [Feature(POINT, 0.05, 0.05)],  # one foot of two: it dips below the ground
        [Feature(POINT, -0.142, -0.142), Feature(POINT, 0.0, 0.0),
         Feature(POINT, 0.142, 0.142)],  # a third foot under the hump: it pulls
        [Feature(POINT, -0.1419, -0.1419), Feature(FLAT, 0.1, 0.1419001)],
        [Feature(POINT, -0.2, -0.2), Feature(POINT, -0.19999, -0.19999)],  # a hair apart
    ]
    seconds = 0
    for start in starts:
        first = first_round(tab, start, tol)
        expected = search_second(tab, start, tol)
        assert first.second == expected
        seconds += expected is not None
    assert seconds >= 3


def test_lean_result_says_why_a_start_misfits():
    """A start missing a foot is solved and violates a check (VIOLATED, with Newton's
    iterations); one that makes Newton fail says NEWTON."""
    robot = load_robot("paper")
    v = np.array([300.0, 300.0, 1000.0, 300.0, 300.0])
    lean = LeanLoads(robot, loads(robot, (), None, None))
    args = dict(max_iter=40, balance=solver_module.BALANCE_TOLERANCE)
    why: list = []
    assert lean_result(lean, v, False, [Feature(POINT, 0.05, 0.05)], misfit=why,
                       **args) is NOT_FITTED
    assert why[0] == VIOLATED and why[1] > 0
    why = []
    two = [Feature(POINT, -0.2, -0.2), Feature(POINT, -0.19999, -0.19999)]
    answer = lean_result(lean, v, False, two, misfit=why, **args)
    assert answer is NOT_FITTED and why == [NEWTON, 0]


def test_a_layout_change_without_a_warm_start_first_is_the_search():
    """Starts that lead with a cold one are not the cheap path's (None)."""
    robot = load_robot("paper")
    loads_ = loads(robot, (), None, None)
    problem = loads_.problem(robot, *solver_module.converted(robot, [300.0] * 5, None, False))
    starts = start_list(problem, [], None)
    assert starts[0].kind != StartKind.WARM
    lean = LeanLoads(robot, loads_)
    assert solver_module._layout_change(lean, problem, starts, np.array([300.0] * 5)) is None


def test_the_lean_round_of_a_misfit_is_solve_checked_s():
    """What lean_result keeps of a start that did not fit (keep_round) is what
    _beam.solve_checked answers for it, bit for bit: the solved features, iterations,
    polynomials, lowest point and forces, or the failure's last iterate. (Newton
    unwatched: where the watch stops it, at a merge or a creep, the round is not known,
    ``_lean.Crept``, tests/test_watch_creep.py.)"""
    robot = load_robot("paper")
    v = [300.0, 300.0, 1000.0, 300.0, 300.0]
    loads_ = loads(robot, (), None, None)
    problem = loads_.problem(robot, *solver_module.converted(robot, v, None, False))
    lean = LeanLoads(robot, loads_)
    starts = [
        [Feature(POINT, 0.05, 0.05)],
        [Feature(POINT, -0.142, -0.142), Feature(POINT, 0.0, 0.0), Feature(POINT, 0.142, 0.142)],
        [Feature(POINT, -0.2, -0.2), Feature(POINT, -0.19999, -0.19999)],
    ]
    kinds = set()
    for start in starts:
        why: list = []
        assert lean_result(lean, np.array(v), False, start, max_iter=40, keep_round=True,
                           balance=solver_module.BALANCE_TOLERANCE, misfit=why,
                           watch=False) is NOT_FITTED
        kept, topology = why[2], why[3]
        assert topology == start
        try:
            expected = _beam.solve_checked(problem.tab, start, scale=problem.tol.moment_scale)
        except _beam.NewtonFailure as exc:
            assert isinstance(kept, _beam.NewtonFailure) and kept.features == exc.features
            kinds.add("failed")
            continue
        feats, it, pieces, low, forces, clamps = kept
        assert (feats, it, low, forces, clamps) == (expected[0], expected[1], *expected[3:])
        for a, b in zip(pieces, expected[2], strict=True):
            assert a.dtype == b.dtype and np.array_equal(a, b)
        kinds.add("solved")
    assert kinds == {"failed", "solved"}


def test_a_lone_warm_start_s_newton_is_solved_once(monkeypatch):
    """A lone warm start that misfits after more than LEAN_NEWTON_ITERATIONS: the near
    set's three flats, which Newton merges into the zero set's one flat end to end in
    about 20 iterations, and a start whose Newton creeps (status STALLED since
    2026-12-24, ``_beam.STALL_WINDOW``: it ran out its 24 before, BUDGET). Its lean
    try gets ``_lean.LONE_NEWTON_ITERATIONS`` (24). With ``_relayout.QP_AFTER_FAILURE``
    off the result is the search alone's (``RELAYOUT`` off), bit for bit, counters
    included, and the merge's round is read off the lean try instead of calling
    ``_beam.solve_checked`` again; with it on (as shipped) the same equilibrium to
    1e-12, and neither start's Newton solved again (the stalled Newton goes to the
    QP's start). From two starts (the second far) the lean try keeps its 12."""
    from piezocrawl import _kernel, _lean_call

    monkeypatch.setattr(_lean, "WATCH", False)  # Newton's own path (tests/test_watch.py)
    robot = load_robot("paper")
    lo = np.array([robot.actuator_type(k).voltage_min for k in range(robot.n_actuators)])
    hi = np.array([robot.actuator_type(k).voltage_max for k in range(robot.n_actuators)])
    budgets, statuses, checked = [], [], []
    real_lean, real_checked = _lean_call.solve_lean_one, _beam.solve_checked

    def lean_spy(*a):
        res = real_lean(*a)
        budgets.append(int(a[4][2]))
        statuses.append(int(res[1]))
        return res

    monkeypatch.setattr(_lean_call, "solve_lean_one", lean_spy)
    cases = [(np.zeros(robot.n_actuators), _kernel.OK),
             (np.array([351.0, 0.0, 3.0, -13.0, 0.0]), _kernel.STALLED)]
    nears = [solve(robot, np.clip(v + 0.01 * (hi - lo), lo, hi)) for v, _ in cases]
    for (v, status), near in zip(cases, nears, strict=True):
        monkeypatch.setattr(solver_module, "RELAYOUT", False)
        alone = solve(robot, v, initial=near)
        monkeypatch.setattr(solver_module, "RELAYOUT", True)
        monkeypatch.setattr(_beam, "solve_checked",
                            lambda *a, **k: checked.append(1) or real_checked(*a, **k))
        for initial in (near, [near]):
            budgets.clear()
            statuses.clear()
            checked.clear()
            monkeypatch.setattr(_relayout, "QP_AFTER_FAILURE", False)
            assert_same_result(solve(robot, v, initial=initial), alone)
            assert budgets[0] == _lean.LONE_NEWTON_ITERATIONS and statuses[0] == status
            if status == _kernel.OK:  # converged past the lean path's 12 (and misfit)
                assert alone.iterations > solver_module.LEAN_NEWTON_ITERATIONS
                assert not checked
            checked.clear()
            monkeypatch.setattr(_relayout, "QP_AFTER_FAILURE", True)
            assert_same_equilibrium(alone, solve(robot, v, initial=initial))
            assert not checked
        monkeypatch.setattr(_beam, "solve_checked", real_checked)
    far = solve(robot, hi)
    budgets.clear()
    assert solve(robot, cases[0][0], initial=[nears[0], far]).success
    assert budgets[0] == solver_module.LEAN_NEWTON_ITERATIONS
