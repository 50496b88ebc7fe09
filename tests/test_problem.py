"""The solve's set-up: the cached piece layout gives the table a fresh build gives."""

import numpy as np
import pytest

from piezocrawl import load_robot
from piezocrawl._beam import PieceTable
from piezocrawl._problem import piece_layout, setup


def _built(robot, kappa, pm, g):
    t = robot.table
    return PieceTable.build(t.edges, t.EI, kappa, t.mass_per_length, pm, g)


@pytest.mark.parametrize("preset", ["paper", "datasheet", "paper-packaged"])
@pytest.mark.parametrize(
    "masses",
    [(), [(-0.25, 0.005), (0.25, 0.005)], [(0.05, 0.002), (0.05, 0.003), (-0.1, 0.001)]],
)
def test_the_layout_gives_the_table_a_fresh_build_gives(preset, masses):
    """The reference is PieceTable.build on the same inputs (what setup called before
    the layout was cached): every field equal bit for bit, twice (cold and cached)."""
    robot = load_robot(preset)
    rng = np.random.default_rng(len(masses))
    lo, hi = robot.voltage_ratings
    for _ in range(2):
        volts = lo + (hi - lo) * rng.random(robot.n_actuators)
        problem = setup(robot, volts, None, masses, None, None, False)
        kappa = robot.natural_curvature(volts)
        masses_in = [(p, m) for p, m in masses]
        ref = _built(robot, kappa, masses_in, robot.gravity)
        assert problem.tab == ref
        # every payload reported at the boundary that carries it
        for (pos, m), (at, m2) in zip(masses_in, problem.payloads, strict=True):
            assert m == m2 and at in ref.x and abs(at - pos) <= 1e-9 * (ref.x1 - ref.x0)


def test_a_layout_is_never_shared_by_two_robots():
    """Same payload positions, different strips: each gets its own boundaries."""
    paper = load_robot("paper")
    three = paper.with_segments([1, 2, 3])
    a = piece_layout(paper, ())
    b = piece_layout(three, ())
    assert a.x == tuple(paper.table.edges) and b.x == tuple(three.table.edges)
    assert a.x != b.x


def _voltage_cases(robot, rng):
    """Voltages over (and, for allow_out_of_rating, beyond) the ratings: zeros, signed
    zeros, the rating edges, sub-volt and random values."""
    lo, hi = robot.voltage_ratings
    n = robot.n_actuators
    cases = [np.zeros(n), -np.zeros(n), lo.copy(), hi.copy(), 1e-3 * hi]
    cases += [lo + (hi - lo) * rng.random(n) for _ in range(20)]
    for v in cases[5:15]:
        v[rng.random(n) < 0.3] = 0.0
    return cases


@pytest.mark.parametrize("preset", ["paper", "datasheet", "paper-packaged"])
def test_the_fast_voltage_conversion_gives_the_robots_bits(preset):
    """The reference is the robot's own natural_curvature and physical_to_model (what
    setup called before): kappa of every piece (margins included: paper-packaged),
    the physical and model voltages equal bit for bit, signs of zeros included, with
    and without allow_out_of_rating (then also twice the ratings)."""
    robot = load_robot(preset)
    rng = np.random.default_rng(7)
    for allow in (False, True):
        cases = _voltage_cases(robot, rng)
        if allow:
            cases += [2.0 * robot.voltage_ratings[1], -3.0 * robot.voltage_ratings[1]]
        for volts in cases:
            for given in (volts, volts.tolist()):
                problem = setup(robot, given, None, (), None, None, allow)
                kappa = robot.natural_curvature(volts, allow_out_of_rating=allow)
                ref_tab = _built(robot, kappa, [], robot.gravity)
                assert problem.tab == ref_tab
                assert np.array_equal(np.signbit(problem.tab.kappa), np.signbit(ref_tab.kappa))
                model = robot.physical_to_model(volts)
                assert problem.voltages.tobytes() == np.asarray(volts, dtype=float).tobytes()
                assert problem.model_voltages.tobytes() == model.tobytes()


@pytest.mark.parametrize(
    "volts, allow, message",
    [
        ([300, 0, 0, 0], False, "expected 5 values"),
        ([300, 0, np.nan, 0, 0], False, "voltages[2]"),
        ([300, 0, np.inf, 0, 0], True, "must be a finite number"),
        ([300, 0, 2000, 0, 0], False, "outside the rated range"),
        ([[300, 0, 0, 0, 0]], False, None),
    ],
)
def test_inputs_outside_the_fast_path_keep_the_robots_answer(volts, allow, message):
    """Wrong count, NaN, infinity, out of rating: the robot's own error message (the
    same as robot.natural_curvature's); a (1, 5) array is read as its five values."""
    from piezocrawl.errors import ConfigError

    robot = load_robot("paper")
    try:
        robot.natural_curvature(volts, allow_out_of_rating=allow)
    except ConfigError as exc:
        expected = str(exc)
    else:
        expected = None
    if expected is None:
        problem = setup(robot, volts, None, (), None, None, allow)
        kappa = robot.natural_curvature(volts, allow_out_of_rating=allow)
        assert problem.tab.kappa == tuple(kappa.tolist())
        return
    assert message in expected
    with pytest.raises(ConfigError) as got:
        setup(robot, volts, None, (), None, None, allow)
    assert str(got.value) == expected


def test_a_result_keeps_its_own_voltages():
    """A caller who refills one voltage buffer between solves must not rewrite the
    earlier results (they kept the caller's array before)."""
    from piezocrawl import solve

    robot = load_robot("paper")
    volts = np.array([300.0, 300.0, 1000.0, 300.0, 300.0])
    eq = solve(robot, volts)
    volts[:] = 0.0
    assert eq.voltages.tolist() == [300.0, 300.0, 1000.0, 300.0, 300.0]


def test_the_object_cache_never_mixes_objects_and_stays_bounded():
    """A value is returned only for the very object (and key) it was built for: a new
    object, even one that reuses a collected object's id, gets its own; past the size
    the oldest entry goes."""
    import gc

    from piezocrawl._cache import ObjectCache

    class Frozen:
        def __init__(self, value):
            self.value = value

    cache = ObjectCache(2)
    built = []

    def value_of(obj, key):
        return cache.get(obj, key, lambda: built.append(obj.value) or (obj.value, key))

    a = Frozen("a")
    assert value_of(a, 1) == ("a", 1) and value_of(a, 1) == ("a", 1) and built == ["a"]
    assert value_of(a, 2) == ("a", 2)  # another key: built anew
    for n in range(50):  # new objects, many at a collected object's address
        obj = Frozen(f"n{n}")
        assert value_of(obj, 1) == (f"n{n}", 1)
        del obj
        gc.collect()
    assert len(cache._items) <= 2


@pytest.mark.parametrize("preset", ["paper", "datasheet"])
@pytest.mark.parametrize("allow", [False, True])
def test_rows_converted_at_once_give_each_rows_conversion(preset, allow):
    """VoltageMap.convert_rows against convert, row by row (the reference, plain floats):
    the same rows taken as the common case, and for them the same kappa and model
    voltages bit for bit; rows over the ratings, with NaN or inf, zeros and -0.0 mixed
    in."""
    from piezocrawl._voltages import voltage_map

    robot = load_robot(preset)
    vm = voltage_map(robot)
    lo, hi = robot.voltage_ratings
    rng = np.random.default_rng(11)
    rows = lo - 0.2 * (hi - lo) + 1.4 * (hi - lo) * rng.random((400, robot.n_actuators))
    rows[rng.random(rows.shape) < 0.2] = 0.0
    rows[rng.random(rows.shape) < 0.05] = -0.0
    rows[rng.random(rows.shape) < 0.02] = np.nan
    rows[rng.random(rows.shape) < 0.02] = np.inf
    common, kappa, model = vm.convert_rows(rows, allow)
    taken = 0
    for k, row in enumerate(rows):
        one = vm.convert(row.tolist(), allow)
        assert common[k] == (one is not None)
        if one is not None:
            taken += 1
            assert np.array_equal(kappa[k], np.array(one[0]))
            assert np.array_equal(np.signbit(kappa[k]), np.signbit(one[0]))
            assert np.array_equal(model[k], np.array(one[1]))
    assert 20 < taken < len(rows)
    assert vm.convert_rows(rows[:, :-1], allow) is None


def test_the_kept_kernel_table_is_the_packed_table():
    """Loads.problem writes each table's curvatures into a copy of the loads' packed
    table instead of packing it: against _kernel.pack_table of the table's own fields,
    the same float64 values bit for bit (masses, a clamp, lunar gravity, sub-volt and
    full voltages)."""
    from piezocrawl._kernel import pack_table
    from piezocrawl._problem import loads
    from piezocrawl._voltages import converted

    paper = load_robot("paper")
    for masses, clamp, g in (((), None, None), ([(-0.25, 0.004), (0.07, 0.01)], "left", 1.62)):
        kept = loads(paper, masses, clamp, g)
        for volts in ([300, 300, 1000, 300, 300], [0.01, 0, -0.3, 0, 0.2], [-32, -60, 33, -4, 332]):
            tab = kept.problem(paper, *converted(paper, volts, None, False)).tab
            packed = tab.__dict__["kernel_table"]
            expected = pack_table(tab.x, tab.EI, tab.kappa, tab.q, tab.mass, tab.g)
            assert packed.dtype == expected.dtype
            assert packed.tobytes() == expected.tobytes()


def _by_hand(*features):
    """An equilibrium of the paper robot's length holding only ``features`` (all that
    extrapolate reads: the topology and the strip's ends)."""
    from piezocrawl.equilibrium import new_equilibrium

    breaks = np.array([-0.25, 0.25])
    return new_equilibrium(
        robot=None, voltages=np.zeros(5), model_voltages=np.zeros(5), g=9.8, clamp=None,
        contacts=(), clamp_reactions=(), success=True, message="",
        pieces=(breaks, np.zeros((5, 1)), np.zeros((3, 1))), topology=tuple(features),
    )


def test_a_flat_predicted_past_itself_is_a_touch_point_by_hand():
    """A flat shrinking from 40 mm to 10 mm long in one step would be -20 mm long in the
    next (edges 2 x1 - x0: 0.16 - 0.13 = 0.13 and 0.14 - 0.17 = 0.11): the prediction
    holds a touch point halfway, at 0.12; the features either side extrapolate as ever.
    A flat on an end predicted inverted, or a touch point predicted past its neighbour,
    gives no prediction."""
    from piezocrawl._beam import FLAT, POINT, TIP, Feature
    from piezocrawl._problem import extrapolate

    older = _by_hand(Feature(TIP, -0.25, -0.25), Feature(POINT, -0.1, -0.1),
                     Feature(FLAT, 0.1, 0.14))
    prev = _by_hand(Feature(TIP, -0.25, -0.25), Feature(POINT, -0.09, -0.09),
                    Feature(FLAT, 0.115, 0.125))
    got = extrapolate(older, prev)
    assert [f.kind for f in got] == [TIP, POINT, POINT]
    assert got[0] == Feature(TIP, -0.25, -0.25)
    assert got[1].a == got[1].b and abs(got[1].a - -0.08) < 1e-15
    assert got[2].a == got[2].b and abs(got[2].a - 0.12) < 1e-15
    # a flat on the left end, 40 mm then 10 mm long: -20 mm next, no prediction
    older = _by_hand(Feature(FLAT, -0.25, -0.21), Feature(POINT, 0.1, 0.1))
    prev = _by_hand(Feature(FLAT, -0.25, -0.24), Feature(POINT, 0.1, 0.1))
    assert extrapolate(older, prev) is None
    # two touch points 20 mm then 4 mm apart, closing: they would cross
    older = _by_hand(Feature(POINT, 0.0, 0.0), Feature(POINT, 0.02, 0.02))
    prev = _by_hand(Feature(POINT, 0.008, 0.008), Feature(POINT, 0.012, 0.012))
    assert extrapolate(older, prev) is None
    # a flat that shrinks but stays a flat is extrapolated as before
    older = _by_hand(Feature(FLAT, 0.1, 0.14))
    prev = _by_hand(Feature(FLAT, 0.11, 0.13))
    got = extrapolate(older, prev)
    assert [f.kind for f in got] == [FLAT]
    assert abs(got[0].a - 0.12) < 1e-15 and abs(got[0].b - 0.12) < 1e-15


def test_a_gaits_collapsed_predictions_certify_the_cold_answer(monkeypatch):
    """In the paper robot's forward Coulomb cycle (4 x 20) some flats shrink to a touch
    point within a substep. Where the prediction held such a point (a flat in ``prev``,
    a point in the prediction) and the solve kept the prediction's layout, its result
    is the cold solve's (no warm start: another route) to 1e-12 m, and it was the first
    topology tried."""
    import warnings

    from piezocrawl import _ramp
    from piezocrawl._beam import FLAT, POINT
    from piezocrawl.gait import paper_gait, simulate_gait
    from piezocrawl.solver import solve

    robot = load_robot("paper")
    seen = []
    solve0 = _ramp.solve_state

    def solve_state(ramp, v, initial):
        eq = solve0(ramp, v, initial)
        if initial and isinstance(initial[0], list):
            ahead, prev = initial[0], initial[-1]
            collapsed = any(p.kind == FLAT and f.kind == POINT
                            for f, p in zip(ahead, prev.topology, strict=True))
            if collapsed and [f.kind for f in eq.topology] == [f.kind for f in ahead]:
                seen.append((v.copy(), eq))
        return eq

    monkeypatch.setattr(_ramp, "solve_state", solve_state)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        simulate_gait(robot, paper_gait(robot, "forward"), mode="coulomb", mu=0.3,
                      cycles=1, substeps=20, tolerance=None)
    assert len(seen) >= 2
    for v, eq in seen:
        assert eq.success and eq.topologies_tried == 1
        cold = solve(robot, v, allow_out_of_rating=True)
        assert [f.kind for f in cold.topology] == [f.kind for f in eq.topology]
        for f, g in zip(cold.topology, eq.topology, strict=True):
            assert abs(f.a - g.a) <= 1e-12 and abs(f.b - g.b) <= 1e-12
        weight = sum(c.force for c in cold.contacts)  # the strip's weight: the scale
        for c, d in zip(cold.contacts, eq.contacts, strict=True):
            assert abs(c.force - d.force) <= 1e-12 * weight
