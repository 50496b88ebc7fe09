"""The lean warm path and the prepared problem (issue #10, "warm"): the same results
bit for bit as the full search and as :func:`piezocrawl.solve`, the same errors.

The reference of every comparison here is the code path the shortcut replaces: the
full search from every start (``solver._lean_fit`` and ``solver._warm_fit`` switched
off), a fresh
:func:`~piezocrawl._problem.setup`, ``Tolerances.for_table`` on the solve's own table,
a dataclass's own constructor.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from piezocrawl import _lean, _relayout, load_robot, solve
from piezocrawl import solver as solver_module
from piezocrawl._beam import NOT_FITTED
from piezocrawl._problem import Loads, is_normal, loads, setup
from piezocrawl._tolerances import Tolerances
from piezocrawl.equilibrium import (
    Contact,
    ContactKind,
    Equilibrium,
    SolveStatus,
    new_equilibrium,
    new_frozen,
    weight_sums,
)
from piezocrawl.errors import ConfigError
from piezocrawl.robot import Payload
from piezocrawl.solver import Prepared, iter_solutions

FIELDS = [f.name for f in dataclasses.fields(Equilibrium)]


def assert_same_result(a: Equilibrium, b: Equilibrium, but: tuple = ()) -> None:
    """Every field equal bit for bit (arrays: same dtype, shape and values), but those
    named in ``but``."""
    for name in FIELDS:
        if name in but:
            continue
        x, y = getattr(a, name), getattr(b, name)
        if name == "pieces":
            for u, v in zip(x, y, strict=True):
                assert u.dtype == v.dtype and u.shape == v.shape
                assert np.array_equal(u, v), name
        elif isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and np.array_equal(x, y), name
        else:
            assert x == y, name


LEAN_TRIES = (solver_module._warm_fit, solver_module._lean_fit)
"""The two lean tries as shipped (before any test replaces them)."""


def assert_same_equilibrium(a, b, tol: float = 1e-12) -> None:
    """``b`` is ``a``'s equilibrium (issue #10's 1e-12): both certified, the same
    contacts (kinds, edges in m, forces in N within ``tol``), the same shape (the
    pieces' breakpoints and coefficients within ``tol``), whatever the counters. ``a``
    comes from the search alone, ``b`` from the cheap path that skipped a warm round."""
    assert a.success and b.success
    assert [c.kind for c in a.contacts] == [c.kind for c in b.contacts]
    for c, d in zip(a.contacts, b.contacts, strict=True):
        assert abs(c.x_start - d.x_start) <= tol and abs(c.x_end - d.x_end) <= tol
        assert abs(c.force - d.force) <= tol
    for u, v in zip(a.pieces, b.pieces, strict=True):
        assert u.shape == v.shape and np.max(np.abs(u - v), initial=0.0) <= tol


def lean_counted(monkeypatch, taken: list) -> None:
    """Count in ``taken`` each lean try (True where it certified): the one that builds
    no problem (``solver._lean_fit``, counted where it decides) and the one on a built
    problem (``solver._warm_fit``, where the first did not decide)."""
    warm, lean = LEAN_TRIES

    def counting_warm(problem, start):
        eq = warm(problem, start)
        taken.append(eq is not None)
        return eq

    def counting_lean(*args):
        eq = lean(*args)
        if eq is not None:
            taken.append(eq is not NOT_FITTED)
        return eq

    monkeypatch.setattr(solver_module, "_warm_fit", counting_warm)
    monkeypatch.setattr(solver_module, "_lean_fit", counting_lean)


def lean_off(monkeypatch) -> None:
    """Both lean tries switched off: the full search from every start (the code
    before them)."""
    monkeypatch.setattr(solver_module, "_warm_fit", lambda problem, start: None)
    monkeypatch.setattr(solver_module, "_lean_fit", lambda *args: None)


def _continuations():
    """(robot, voltage rows, loads) of continuations that keep and change contact
    layouts: the bench's ramp, a datasheet ramp with end masses, a clamped strip, a
    three-actuator strip at lunar gravity, a sub-volt ramp."""
    paper, datasheet = load_robot("paper"), load_robot("datasheet")
    v3 = np.linspace(0.0, 1000.0, 40)
    ramp = np.column_stack([np.full(40, 300.0), 0.3 * v3, v3, 0.3 * v3, np.zeros(40)])
    three = paper.with_segments([1, 2, 3])
    t = np.linspace(0.0, 1.0, 25)[:, None]
    return [
        (paper, ramp, {}),
        (datasheet, ramp[::-1], {"masses": [(-0.25, 0.005), (0.25, 0.012)]}),
        (paper, ramp[:25], {"clamp": "left"}),
        (three, t * np.array([200.0, 900.0, -40.0]), {"g": 1.62}),
        (paper, t * np.array([0.4, 0.0, -0.9, 0.2, 0.05]), {}),
    ]


@pytest.mark.parametrize("case", range(5))
def test_the_lean_warm_path_gives_the_full_searchs_results_bit_for_bit(case, monkeypatch):
    """Each continuation solved twice: as shipped, and with the lean warm path off (the
    full search from every start, warm ones first: the code before it). Every result
    equal in every field, bit for bit, and the lean path taken on most steps (else this
    would compare the full search with itself). Where the first warm start did not fit
    and a later one did (``solver._warm_topologies``), the search's result all the same,
    found by one topology instead of the search's several (case 3: step 6, 1 against 2).
With ``_relayout.QP_AFTER_FAILURE`` and ``_lean.WATCH`` (on as shipped; off for that
comparison: the search's rounds, Newton unwatched) the same equilibria to 1e-12, whatever
the counters."""
    robot, rows, kw = _continuations()[case]
    taken = []
    quick = list(iter_solutions(robot, rows, **kw))  # as shipped: QP_AFTER_FAILURE, WATCH
    monkeypatch.setattr(_relayout, "QP_AFTER_FAILURE", False)  # the search's warm rounds
    monkeypatch.setattr(_lean, "WATCH", False)
    lean_counted(monkeypatch, taken)
    fast = list(iter_solutions(robot, rows, **kw))
    lean_off(monkeypatch)
    full = list(iter_solutions(robot, rows, **kw))
    for a, b in zip(quick, full, strict=True):
        assert_same_equilibrium(b, a)
    assert all(eq.success for eq in fast)
    later = 0
    for a, b in zip(fast, full, strict=True):
        if a.topologies_tried < b.topologies_tried:
            later += 1
            assert a.topologies_tried == 1
            assert_same_result(a, b, but=("topologies_tried", "iterations"))
        else:
            assert_same_result(a, b)
    assert sum(taken) >= len(rows) // 2
    assert later == (case == 3)


@pytest.mark.parametrize(
    ("clamp", "masses"), [(None, ()), ("left", ()), (None, [(-0.25, 0.004), (0.25, 0.01)])]
)
def test_the_lean_path_from_an_equilibrium_alone_is_the_full_search(clamp, masses, monkeypatch):
    """A warm start that is an equilibrium only (no predicted topology: the step after a
    layout change) takes the lean path too; from near voltages (some fit, some do not)
    and from another clamp's equilibrium (not a warm start at all) every result equals
    the full search's bit for bit (``_relayout.QP_AFTER_FAILURE`` and ``_lean.WATCH``
    off: the search's rounds; on, as shipped, the same equilibria), and the lean path
    certified most of them."""
    robot = load_robot("paper")
    rng = np.random.default_rng(3)
    taken = []
    base = np.array([300.0, 150.0, 500.0, 150.0, 0.0])
    prev = solve(robot, base, clamp=clamp, masses=masses)
    other = solve(robot, base, clamp="right", masses=masses)
    for step in range(12):
        v = base + rng.normal(0.0, 8.0 * (1 + step % 3), 5)
        start = other if step == 11 else prev
        quick = solve(robot, v, clamp=clamp, masses=masses, initial=start)  # as shipped
        monkeypatch.setattr(_relayout, "QP_AFTER_FAILURE", False)
        monkeypatch.setattr(_lean, "WATCH", False)
        lean_counted(monkeypatch, taken)
        fast = solve(robot, v, clamp=clamp, masses=masses, initial=start)
        lean_off(monkeypatch)
        full = solve(robot, v, clamp=clamp, masses=masses, initial=start)
        monkeypatch.undo()
        assert_same_result(fast, full)
        assert_same_equilibrium(full, quick)
    assert sum(taken) >= 6 and len(taken) <= 11  # never from the other clamp's


def test_prepared_solve_is_solve_bit_for_bit():
    """Prepared(robot, loads).solve(v) against solve(robot, v, loads): masses as
    tuples, arrays and payloads, a clamp, another gravity, model voltages, a warm start
    and out-of-rating voltages allowed."""
    paper = load_robot("paper")
    volts = [300.0, 300.0, 1000.0, 300.0, 300.0]
    cases = [
        ({}, {"voltages": volts}),
        ({"masses": [(-0.25, 0.005), np.array([0.1, 0.002])]}, {"voltages": volts}),
        ({"masses": [Payload(position=0.25, mass=0.01)]}, {"voltages": volts}),
        ({"clamp": "right", "g": 1.62}, {"voltages": [0.0, 0.0, 200.0, 100.0, 50.0]}),
        ({}, {"model_voltages": [300.0, 300.0, -588.0, 300.0, 300.0]}),
        ({}, {"voltages": [400.0, 0.0, 0.0, 0.0, 0.0], "allow_out_of_rating": True}),
    ]
    for fixed, solve_kw in cases:
        prepared = Prepared(paper, **fixed)
        first = prepared.solve(**solve_kw)
        assert_same_result(first, solve(paper, **fixed, **solve_kw))
        near = {k: np.asarray(v) * 0.99 if k != "allow_out_of_rating" else v
                for k, v in solve_kw.items()}
        assert_same_result(
            prepared.solve(**near, initial=first), solve(paper, **fixed, **near, initial=first)
        )


def _error(call):
    with pytest.raises((ConfigError, ValueError, TypeError)) as info:
        call()
    return type(info.value), str(info.value)


BAD_INPUTS = [
    {"voltages": [300.0, 300.0, 1000.0, 300.0, 400.0]},  # above the P2 rating
    {"voltages": [300.0, math.nan, 1000.0, 300.0, 300.0]},
    {"voltages": [300.0, 300.0, 1000.0]},  # the wrong count
    {"voltages": ["x"] * 5},
    {"voltages": [300.0] * 5, "clamp": "middle"},
    {"voltages": [300.0] * 5, "masses": [(0.3, 0.01)]},  # beyond the strip's end
    {"voltages": [300.0] * 5, "masses": [(0.1, -0.01)]},
    {"voltages": [300.0] * 5, "masses": [(0.1,)]},
    {"voltages": [300.0] * 5, "g": 1000.0},
    # two wrong at once: the first in setup's order (g, voltages, clamp, masses) is named
    {"voltages": [900.0] * 5, "clamp": "middle"},
    {"voltages": [900.0] * 5, "masses": [(9.0, 0.01)]},
    {"voltages": [900.0] * 5, "g": -1.0},
    {"voltages": [300.0] * 5, "clamp": "middle", "masses": [(9.0, 0.01)]},
]


@pytest.mark.parametrize("bad", BAD_INPUTS)
def test_solve_prepared_and_iter_solutions_raise_setups_errors(bad):
    """The reference is setup, what solve called before Prepared existed: the same
    exception type and message from solve, from Prepared(...).solve (the loads'
    error at construction), and from iter_solutions' first row."""
    paper = load_robot("paper")
    fixed = {k: bad[k] for k in ("masses", "clamp", "g") if k in bad}
    def setup_error(volts):
        masses, clamp, g = fixed.get("masses", ()), fixed.get("clamp"), fixed.get("g")
        return _error(lambda: setup(paper, volts, None, masses, clamp, g, False))

    ref = setup_error(bad["voltages"])
    assert _error(lambda: solve(paper, **bad)) == ref
    try:
        prepared = Prepared(paper, **fixed)
    except ConfigError as exc:
        # a wrong load is named when the loads are prepared, before any voltages
        assert (type(exc), str(exc)) == setup_error([300.0] * 5)
    else:
        assert _error(lambda: prepared.solve(bad["voltages"])) == ref
    if np.ndim(bad["voltages"]) == 1 and not isinstance(bad["voltages"][0], str):
        assert _error(lambda: list(iter_solutions(paper, [bad["voltages"]], **fixed))) == ref


def test_masses_read_once_from_an_iterator():
    """A generator of masses is read once (not kept): the result carries them."""
    paper = load_robot("paper")
    eq = solve(paper, [300.0] * 5, masses=((x, 0.004) for x in (-0.25, 0.25)))
    assert eq.payloads == ((-0.25, 0.004), (0.25, 0.004))
    with pytest.raises(ConfigError, match=r"masses\[0\].position"):
        solve(paper, [300.0] * 5, masses=((x, 0.004) for x in (0.3,)))


@pytest.mark.parametrize("preset", ["paper", "datasheet", "paper-packaged"])
@pytest.mark.parametrize("g", [9.8, 0.05, 1e-6])
def test_the_kept_tolerances_are_those_of_the_solves_table(preset, g):
    """Loads.problem reuses the zero-curvature tolerances when the natural curvature's
    moment is below the weight's; the reference is Tolerances.for_table on the table of
    the solve itself, every field equal. At g = 0.05 and 1e-6 m/s^2 the curvature's
    moment |EI kappa0| exceeds weight x length for most voltages, the other branch."""
    robot = load_robot(preset)
    rng = np.random.default_rng(7)
    lo, hi = robot.voltage_ratings
    branches = set()
    for _ in range(30):
        v = lo + (hi - lo) * rng.random(robot.n_actuators)
        v[rng.random(v.size) < 0.3] = 0.0
        problem = setup(robot, v, None, [(-0.25, 0.003)], None, g, False)
        weight = g * problem.total_mass
        assert problem.tol == Tolerances.for_table(problem.tab, weight)
        length = problem.tab.x1 - problem.tab.x0
        branches.add(max(problem.tab.flat_moment_magnitudes) > weight * length)
    assert branches == ({False, True} if g < 1 else {False})


def test_the_loads_are_kept_per_robot_and_loads():
    """Same robot and loads: the same Loads object (checked and built once); other
    masses, clamp or gravity, or another robot: another."""
    paper, datasheet = load_robot("paper"), load_robot("datasheet")
    a = loads(paper, [(-0.25, 0.005)], None, None)
    assert isinstance(a, Loads)
    assert loads(paper, [(-0.25, 0.005)], None, None) is a
    assert loads(paper, [np.array([-0.25, 0.005])], None, 9.8) is a  # the same numbers
    assert loads(paper, np.array([[-0.25, 0.005]]), None, 9.8) is a
    assert loads(paper, np.zeros((0, 2)), None, None) is loads(paper, (), None, None)
    for other in (
        loads(paper, [(-0.25, 0.006)], None, None),
        loads(paper, [(-0.25, 0.005)], "left", None),
        loads(paper, [(-0.25, 0.005)], None, 1.62),
        loads(datasheet, [(-0.25, 0.005)], None, None),
    ):
        assert other is not a


def test_the_weights_sum_to_the_robots_weight_by_hand():
    """weight_sums: the force is -g (strip mass + payloads), the moment about the
    centre -g sum m x (the symmetric strip adds nothing), the magnitude g x the mass."""
    paper = load_robot("paper")
    g, payloads = 9.8, ((-0.25, 0.005), (0.1, 0.002))
    force, moment, magnitude = weight_sums(paper.table, g, payloads)
    mass = paper.strip_mass + 0.007
    assert force == pytest.approx(-g * mass, rel=1e-14)
    assert magnitude == pytest.approx(g * mass, rel=1e-14)
    assert moment == pytest.approx(-g * (-0.25 * 0.005 + 0.1 * 0.002), rel=1e-12, abs=1e-16)


def test_fast_construction_is_the_constructor():
    """new_frozen and new_equilibrium against the dataclasses' own __init__: equal
    instances, still frozen, and an inconsistent status refused with __post_init__'s
    message."""
    fields = dict(kind=ContactKind.FLAT, x_start=-0.1, x_end=0.1, force=0.2,
                  distributed_force=0.15, edge_forces=(0.02, 0.03), force_per_width=8.0)
    c = new_frozen(Contact, **fields)
    assert c == Contact(**fields) and vars(c) == vars(Contact(**fields))
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.force = 1.0
    eq = solve(load_robot("paper"), [300.0] * 5)
    given = {k: getattr(eq, k) for k in ("robot", "voltages", "model_voltages", "g", "clamp",
                                         "contacts", "clamp_reactions", "pieces", "success",
                                         "message")}
    built = new_equilibrium(**given)
    assert_same_result(built, Equilibrium(**given))
    with pytest.raises(dataclasses.FrozenInstanceError):
        built.g = 0.0
    bad = dict(given, success=True, status=SolveStatus.BALANCE)
    assert _error(lambda: new_equilibrium(**bad)) == _error(lambda: Equilibrium(**bad))


def _topology(rng, x0: float, x1: float, gap: float, at_end: float) -> list:
    """A random topology of touch points, flats, tips and clamps, often normal, often
    a hair from being so: positions on and near the ends (within and beyond NEWTON_GAP
    x length and the merge gap), neighbours at about the merge gap, ends misplaced or
    doubled, the order sometimes shuffled."""
    from piezocrawl._beam import CLAMPED, FLAT, POINT, TIP, Feature

    near = max(at_end, gap)

    def position():
        return [
            x0, x1, x0 + rng.uniform(0, 3) * near, x1 - rng.uniform(0, 3) * near,
            rng.uniform(x0, x1),
        ][rng.integers(5)]

    body = []
    for _ in range(rng.integers(0, 5)):
        if body and rng.random() < 0.4:  # right after the one before, about the gap
            a = body[-1].b + gap * float(rng.choice([0.5, 1.0, 1.0 + 1e-9, 1.5, 0.0]))
        else:
            a = position()
        if rng.random() < 0.5:
            body.append(Feature(POINT, a, a))
        else:
            b = a + float(rng.choice([0.0, 0.5 * gap, 2 * gap, rng.uniform(0, 0.1)]))
            body.append(Feature(FLAT, a, min(b, x1) if rng.random() < 0.8 else b))
    if rng.random() < 0.8:
        body.sort(key=lambda f: f.a)
    else:
        rng.shuffle(body)
    ends = {0: [], 1: [TIP], 2: [CLAMPED], 3: [TIP, CLAMPED]}
    left = [Feature(k, x0, x0) for k in ends[int(rng.integers(4))]]
    right = [Feature(k, x1, x1) for k in ends[int(rng.integers(4))]]
    if rng.random() < 0.1:
        left, right = right, left  # each end feature at the other end of the list
    return left + body + right


def test_is_normal_only_where_normalize_changes_nothing():
    """_problem.is_normal against normalize itself (the reference), on 20,000 random
    topologies of the paper strip built to sit on and about every threshold: where it
    says normal, normalize returns the same features in the same order; and it says so
    for most of normalize's fixed points (else the lean path would gain nothing)."""
    from piezocrawl._beam import NEWTON_GAP
    from piezocrawl._topology import normalize

    paper = load_robot("paper")
    problem = setup(paper, [300.0] * 5, None, (), None, None, False)
    tab, gap = problem.tab, problem.tol.merge_gap
    rng = np.random.default_rng(3)
    said = fixed = both = 0
    for _ in range(20000):
        features = _topology(rng, tab.x0, tab.x1, gap, NEWTON_GAP * (tab.x1 - tab.x0))
        normal = is_normal(tab, features, gap)
        unchanged = normalize(tab, features, gap) == features
        assert unchanged or not normal, features
        said += normal
        fixed += unchanged
        both += normal and unchanged
    assert said > 2000 and both >= 0.8 * fixed


def test_a_continuations_predicted_topologies_are_normal():
    """On the bench's ramp every predicted topology the lean path starts from is normal
    (so normalize is skipped), and normalize agrees."""
    from piezocrawl._problem import extrapolate
    from piezocrawl._topology import normalize

    paper = load_robot("paper")
    robot, rows, _ = _continuations()[0]
    eqs = list(iter_solutions(robot, rows))
    tab_problem = setup(paper, rows[0], None, (), None, None, False)
    gap = tab_problem.tol.merge_gap
    predicted = [extrapolate(a, b) for a, b in zip(eqs[:-1], eqs[1:], strict=True)]
    predicted = [p for p in predicted if p]
    assert len(predicted) > len(rows) // 2
    for p in predicted:
        assert is_normal(tab_problem.tab, p, gap)
        assert normalize(tab_problem.tab, p, gap) == p


def test_checked_results_are_the_constructors():
    """equilibrium.checked_result builds its Equilibrium without the constructor: against
    Equilibrium(**its fields) every field equal bit for bit, the instance frozen, and the
    point forces it keeps those the constructor's result computes from the same fields
    (touch points, end masses, a clamp holding a flat region)."""
    paper = load_robot("paper")
    cases = [
        ({}, [300.0, 300.0, 1000.0, 300.0, 300.0]),
        ({"masses": [(-0.25, 0.005), (0.25, 0.012)]}, [300.0, 0.0, 1000.0, 0.0, 300.0]),
        ({"clamp": "left"}, [0.0, 0.0, 0.0, 300.0, 300.0]),  # a flat held by the clamp
    ]
    for fixed, volts in cases:
        eq = solve(paper, volts, **fixed)
        fresh = Equilibrium(**{name: getattr(eq, name) for name in FIELDS})
        assert_same_result(eq, fresh)
        assert eq.point_forces() == fresh.point_forces()
        assert {k for k in vars(eq) if not k.startswith("_")} == set(FIELDS)
        with pytest.raises(dataclasses.FrozenInstanceError):
            eq.success = False


@pytest.mark.parametrize("case", range(5))
def test_iter_solutions_is_a_loop_of_prepared_solves(case):
    """iter_solutions converts its rows at once; the reference is the loop it replaces:
    Prepared.solve of each row, warm-started with warm_start of the two before (none
    after a failure). Every result equal bit for bit."""
    robot, rows, kw = _continuations()[case]
    fixed = {k: kw[k] for k in ("masses", "clamp", "g") if k in kw}
    prepared = Prepared(robot, **fixed)
    older = prev = None
    for row, eq in zip(rows, iter_solutions(robot, rows, **kw), strict=True):
        ref = prepared.solve(row, initial=solver_module.warm_start(older, prev))
        assert_same_result(eq, ref)
        older, prev = (prev, ref) if ref.success else (None, None)


def test_warm_start_extrapolates_by_hand():
    """warm_start of two results with one layout: each touch point and flat edge one
    step further on the line through its two positions (2 x1 - x0), a tip or clamp
    left at its end, a flat edge on an end kept there; prev follows. Another layout,
    or no older result: prev alone. Results built by hand (only the fields read)."""
    from piezocrawl._beam import FLAT, POINT, TIP, Feature

    def result(*features):
        breaks = np.array([-0.25, 0.25])
        return new_equilibrium(
            robot=None, voltages=np.zeros(5), model_voltages=np.zeros(5), g=9.8, clamp=None,
            contacts=(), clamp_reactions=(), success=True, message="",
            pieces=(breaks, np.zeros((5, 1)), np.zeros((3, 1))), topology=tuple(features),
        )

    older = result(Feature(FLAT, -0.25, -0.1), Feature(POINT, 0.1, 0.1), Feature(TIP, 0.25, 0.25))
    prev = result(Feature(FLAT, -0.25, -0.125), Feature(POINT, 0.125, 0.125),
                  Feature(TIP, 0.25, 0.25))
    assert solver_module.warm_start(older, prev) == [
        [Feature(FLAT, -0.25, -0.15), Feature(POINT, 0.15, 0.15), Feature(TIP, 0.25, 0.25)],
        prev,
    ]
    other = result(Feature(POINT, -0.1, -0.1), Feature(POINT, 0.1, 0.1), Feature(TIP, 0.25, 0.25))
    assert solver_module.warm_start(other, prev) == [prev]
    assert solver_module.warm_start(None, prev) == [prev]
    assert solver_module.warm_start(older, None) == []


def test_the_fused_kernels_reference_status_falls_back_to_the_four_calls(monkeypatch):
    """The fused warm kernel answers REFERENCE where the reference would raise (a lookup
    it cannot make compiled); ``_beam.solve_checked`` then runs the four reference calls
    (and the lean path's ``solve_certified`` and ``solve_lean``, answering the same,
    hand over to it).
    Forced here on every call: each result must be the same bits as without it (the
    review found this fallback never exercised)."""
    from piezocrawl import _beam, _kernel, _lean_call, _warm
    from piezocrawl._lean_call import pack_answers

    robot = load_robot("paper")
    sets = [[300, 300, 1000, 300, 300], [0, 0, 1000, 0, 0], [300, 0, 1000, 0, 300],
            [120, -40, 500, 200, 0]]
    plain = [solve(robot, v) for v in sets]
    ramp = [[0.3 * v, 0.3 * v, v, 0.3 * v, 0.3 * v] for v in np.linspace(500, 1000, 8)]
    # warm-started along a ramp: the lean path, where the fused kernel runs
    plain_chain = [eq.height(eq.grid(301)).tolist() for eq in iter_solutions(robot, ramp)]
    real = _warm.solve_checked
    calls = []

    def referenced(*args):
        out = real(*args).copy()
        out[0] = _kernel.REFERENCE
        calls.append(1)
        return out

    real_certified = _warm.solve_certified

    def certified_referenced(*args):
        out, cert = real_certified(*args)
        out = out.copy()
        out[0] = _kernel.REFERENCE
        calls.append(1)
        return out, cert

    real_lean = _warm.solve_lean

    def lean_referenced(*args):  # the lean path's call from voltages
        status, model, out, cert = real_lean(*args)
        if status == _warm.LEAN_GO:
            out = out.copy()
            out[0] = _kernel.REFERENCE
            calls.append(1)
        return status, model, out, cert

    _beam._kernel_module()
    monkeypatch.setattr(_beam._WARM, "solve_checked", referenced)
    monkeypatch.setattr(_beam._WARM, "solve_certified", certified_referenced)
    monkeypatch.setattr(_lean_call, "solve_lean_one",  # the lean path's one array of them
                        lambda *args: pack_answers(*lean_referenced(*args), args[4][1]))
    forced = [solve(robot, v) for v in sets]
    forced_chain = [eq.height(eq.grid(301)).tolist() for eq in iter_solutions(robot, ramp)]
    assert calls, "the fused kernel was never called"
    for a, b in zip(plain, forced, strict=True):
        assert a.success and b.success
        assert a.height(a.grid(301)).tolist() == b.height(b.grid(301)).tolist()
        assert [c.force for c in a.contacts] == [c.force for c in b.contacts]
    assert plain_chain == forced_chain


def test_packed_topology_is_the_unknowns_and_positions_of_every_kind_layout():
    """``_beam.packed_topology`` keeps its integer array per layout of kinds (issue #10):
    on random topologies (points, tips, clamps, flats on and off the strip's ends, the
    same layout met again at new positions) its arrays are those built from
    ``_beam.unknowns`` directly, and a kept array is never changed by a later call."""
    from piezocrawl import _beam
    from piezocrawl._beam import CLAMPED, FLAT, POINT, TIP, Feature

    if not _beam.compiled():
        pytest.skip("the pure-Python path packs nothing")
    x0, x1 = -0.25, 0.25
    rng = np.random.default_rng(7)
    kept = []
    for _ in range(300):
        cuts = np.sort(rng.uniform(x0 + 0.01, x1 - 0.01, 8))
        features, k = [], 0
        if rng.random() < 0.3:
            features.append(Feature(rng.choice([TIP, CLAMPED]).item(), x0, x0))
        while k < 7:
            if rng.random() < 0.5:
                features.append(Feature(POINT, cuts[k], cuts[k]))
                k += 1
            else:
                a = x0 if not features and rng.random() < 0.4 else cuts[k]
                features.append(Feature(FLAT, a, cuts[k + 1]))
                k += 2
        if rng.random() < 0.3:
            last = features[-1]
            features[-1] = Feature(FLAT, last.a, x1) if last.kind == FLAT else last
        features = [Feature(str(f.kind), float(f.a), float(f.b)) for f in features]
        packed = _beam.packed_topology(features, x0, x1, 40, 1.5)
        table = _beam.PieceTable.build([x0, x1], [1.0], [0.0], [1.0], [], 9.81)
        slots = _beam.unknowns(table, features)
        if not slots:
            assert packed is None
            continue
        ints, floats, params, got = packed
        codes = {POINT: 0, FLAT: 1, TIP: 2, CLAMPED: 3}
        expected = [len(features), len(slots), 40, 1, *(codes[f.kind] for f in features),
                    *(i for i, _ in slots), *(s for _, s in slots)]
        z = [features[i].a if s == 0 else features[i].b for i, s in slots]
        assert ints.tolist() == expected
        assert floats.tolist() == [f.a for f in features] + [f.b for f in features] + z
        assert list(got) == slots
        assert params.tolist()[:2] == [1.5, _beam.NEWTON_RTOL]
        kept.append((ints, list(expected)))
    for ints, expected in kept:
        assert ints.tolist() == expected


def test_the_colouring_is_read_and_carried_by_the_packed_topology():
    """``_beam.coloured_jacobian()`` says what ``set_coloured_jacobian`` set, and the
    packed topology's integer array carries it (its fourth entry), kept apart per
    setting, so a kept array never holds a stale colouring."""
    from piezocrawl import _beam
    from piezocrawl._beam import FLAT, POINT, Feature

    if not _beam.compiled():
        pytest.skip("the pure-Python path packs nothing")
    features = [Feature(POINT, -0.1, -0.1), Feature(FLAT, 0.0, 0.05)]
    previous = _beam.set_coloured_jacobian(False)
    try:
        assert _beam.coloured_jacobian() is False
        off = _beam.packed_topology(features, -0.25, 0.25, 40, 1.0)[0]
        _beam.set_coloured_jacobian(True)
        assert _beam.coloured_jacobian() is True
        on = _beam.packed_topology(features, -0.25, 0.25, 40, 1.0)[0]
    finally:
        _beam.set_coloured_jacobian(previous)
    assert off[3] == 0 and on[3] == 1
    assert off[:3].tolist() == on[:3].tolist() and off[4:].tolist() == on[4:].tolist()
