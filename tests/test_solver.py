"""The driver :func:`piezocrawl.solve` and the result contract of its failures
(SciPy's ``OptimizeResult``: ``success``, ``status``, ``message``, ``nit``, the
certificate), on the paper robot.

The failure case: 6.1e-5 V on every actuator bends the strip by femtometres, in bumps
a tenth of a millimetre wide (``test_equilibrium.test_sub_volt_junction_bumps_are_resolved``);
no solve in the ratings fails any more, so the failure tests allow each start one
topology (``one_topology_per_start``), too few for these bumps: the solve fails with
exact solutions found but none certified.
"""

import warnings

import numpy as np
import pytest

from piezocrawl import load_robot, solve

TINY = [6.1e-5] * 5


@pytest.fixture(scope="module")
def paper():
    return load_robot("paper")


@pytest.fixture
def one_topology_per_start(monkeypatch):
    """Each start of a solve may try one topology (module docstring)."""
    import piezocrawl.solver as solver_module

    monkeypatch.setattr(solver_module, "MAX_ROUNDS", 1)


def test_a_failure_warning_names_the_callers_line(paper, one_topology_per_start):
    """raise_on_failure=False warns; the warning points at this file (the line that
    called solve), not inside the package."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        eq = solve(paper, TINY, raise_on_failure=False)
    assert not eq.success
    runtime = [w for w in caught if issubclass(w.category, RuntimeWarning)]
    assert runtime, "a failed solve must warn"
    assert all(w.filename == __file__ for w in runtime)


def test_a_programming_error_in_the_bounded_fallback_propagates(monkeypatch, paper):
    """A ValueError raised by the residuals while the least-squares fallback runs is a
    bug, not "no bounded solution from this start": it must reach the caller instead of
    turning into a NoConvergence and a failed (or differently certified) solve. Newton
    is made to fail without two contacts merging, so every topology takes the fallback."""
    from piezocrawl import _beam

    def newton_fails(tab, features, **kwargs):
        raise _beam.NoConvergence("made to fail", features)

    def residuals_bug(*args, **kwargs):
        raise ValueError("a bug in the residuals")

    monkeypatch.setattr(_beam, "newton", newton_fails)
    monkeypatch.setattr(_beam, "residuals", residuals_bug)
    with pytest.raises(ValueError, match="a bug in the residuals"):
        solve(paper, [300, 300, 1000, 300, 300], raise_on_failure=False)


def test_the_bounded_fallback_cannot_start_from_empty_bounds(paper):
    """Two touch points 1e-10 m and 2e-10 m from the left end: both positions are held
    1e-9 m inside the strip, so the first one's interval [x0 + 1e-9, x0 + 1.5e-10] is
    empty. That is no bounded solution from this start (NoConvergence, a typed failure
    the search handles), not an error."""
    from piezocrawl import _beam
    from piezocrawl._beam import POINT, Feature, PieceTable

    t = paper.table
    tab = PieceTable.build(t.edges, t.EI, [0.0] * len(t.EI), t.mass_per_length, [], 9.8)
    feats = [Feature(POINT, tab.x0 + k * 1e-10, tab.x0 + k * 1e-10) for k in (1, 2)]
    with pytest.raises(_beam.NoConvergence, match="cannot start"):
        _beam.solve_bounded(tab, feats)


def test_the_starts_are_typed_and_follow_the_documented_order(paper):
    """Without a warm start the search starts from the QP on the default mesh
    (length / 50), the rest position, then QPs four and sixteen times finer; a warm
    start (a list of topologies) comes first, as its own kind. The problem they start
    from cannot be changed behind the search's back (frozen)."""
    import dataclasses

    from piezocrawl._beam import POINT, Feature
    from piezocrawl._problem import Start, StartKind, setup, start_list

    problem = setup(paper, [300, 300, 1000, 300, 300], None, (), None, None, False)
    length = paper.table.edges[-1] - paper.table.edges[0]
    starts = start_list(problem, None, None)
    assert all(isinstance(s, Start) for s in starts)
    assert [s.kind for s in starts] == [StartKind.QP, StartKind.REST, StartKind.QP, StartKind.QP]
    qp_h = [s.mesh_size for s in starts if s.kind == StartKind.QP]
    assert qp_h == pytest.approx([length / 50, length / 200, length / 800], rel=1e-12)
    topology = [Feature(POINT, -0.1, -0.1), Feature(POINT, 0.1, 0.1)]
    warm = start_list(problem, [topology], None)
    assert warm[0] == Start(StartKind.WARM, tuple(topology))
    with pytest.raises(dataclasses.FrozenInstanceError):
        problem.g = 0.0


# ------------------------------------------------------------ the failure contract
def _recording_search(monkeypatch, fail_first=None):
    """Wrap the driver's search: record what each start's search reports (its Newton
    iterations and topologies, solved or failed); optionally make the first start fail
    with ``fail_first`` = (solved, tried, iterations) made-up counts."""
    import piezocrawl.solver as solver_module
    from piezocrawl._search import SearchFailure

    real, log = solver_module.search, []

    def search(*args, **kwargs):
        if fail_first is not None and not log:
            log.append(fail_first[1:])
            raise SearchFailure("made to fail", *fail_first)
        try:
            sol = real(*args, **kwargs)
        except SearchFailure as exc:
            log.append((exc.tried, exc.iterations))
            raise
        log.append((sol.topologies_tried, sol.iterations))
        return sol

    monkeypatch.setattr(solver_module, "search", search)
    return log


def test_a_failure_reports_its_status_message_and_newton_work(
    monkeypatch, paper, one_topology_per_start
):
    """The tiny-voltage failure: exact solutions found, none certified (status 2). Its
    message starts with the status's standard message, then names every start (the
    QPs and the rest position); nit is the Newton iterations of all starts, positive
    since exact solutions were found, and topologies_tried their topologies. No
    solution passed the checks, so there is no certificate. Its junction bumps are
    far below a nanometre, so after the four exact starts fail the same four run on
    the limit problem (piezocrawl._limit), which also fails under this budget and is
    named in the message."""
    from piezocrawl.equilibrium import STATUS_MESSAGES, SolveStatus

    log = _recording_search(monkeypatch)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        eq = solve(paper, TINY, raise_on_failure=False)
    assert (eq.success, eq.status) == (False, SolveStatus.COMPLEMENTARITY)
    assert eq.message.startswith(STATUS_MESSAGES[SolveStatus.COMPLEMENTARITY] + " (")
    assert "qp" in eq.message and "rest:" in eq.message
    assert "limit case, " in eq.message
    assert len(log) == 8  # QP, rest, two finer QPs, then the same on the limit problem
    assert eq.nit == eq.iterations == sum(it for _, it in log) > 0
    assert eq.topologies_tried == sum(n for n, _ in log)
    assert eq.certificate is None


def test_a_success_counts_the_newton_work_of_every_start(monkeypatch, paper):
    """The first start fails (made to, with 3 topologies tried and 7 Newton
    iterations); the next one certifies the paper case. nit and topologies_tried count
    both starts, as topologies_tried always did."""
    log = _recording_search(monkeypatch, fail_first=(1, 3, 7))
    eq = solve(paper, [300, 300, 1000, 300, 300])
    assert eq.success and len(log) == 2
    assert eq.nit == 7 + log[1][1]
    assert eq.topologies_tried == 3 + log[1][0]


def test_a_balance_failure_keeps_the_certificate_it_checked(monkeypatch, paper):
    """With a negative balance tolerance no exact solution can certify (status 1), but
    each was built and checked: the failure carries the certificate of the one closest
    to balance. On the paper case that is the two-point solution: balance errors at
    round-off (exact solutions reach ~1e-14, far below the real tolerance 1e-9), lowest
    point on the ground, and each point carrying half the strip's weight (mirror
    symmetry, no payload)."""
    import piezocrawl.solver as solver_module
    from piezocrawl.equilibrium import STATUS_MESSAGES, SolveStatus

    monkeypatch.setattr(solver_module, "BALANCE_TOLERANCE", -1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        eq = solve(paper, [300, 300, 1000, 300, 300], raise_on_failure=False)
    assert (eq.success, eq.status) == (False, SolveStatus.BALANCE)
    assert eq.message.startswith(STATUS_MESSAGES[SolveStatus.BALANCE])
    assert eq.nit > 0
    cert = eq.certificate
    assert cert is not None
    assert 0 <= cert.force_balance_error < 1e-9 and 0 <= cert.moment_balance_error < 1e-9
    assert abs(cert.min_height_m) <= 1e-13 * paper.total_length
    half_weight = paper.strip_mass * paper.gravity / 2
    assert cert.min_point_force_N == pytest.approx(half_weight, rel=1e-6)


def test_success_and_status_must_agree(paper):
    """A hand-built result cannot say success=False with the default status 0
    (CERTIFIED), nor success=True with a failure's status; a failure with its status,
    or a success with status 4 (rest without gravity), is accepted."""
    import numpy as np

    from piezocrawl.equilibrium import Equilibrium, SolveStatus

    zero = (np.array([-0.1, 0.1]), np.zeros((1, 1)), np.zeros((1, 1)))
    fields = dict(
        robot=paper,
        voltages=np.zeros(5),
        model_voltages=np.zeros(5),
        g=9.8,
        clamp=None,
        contacts=(),
        clamp_reactions=(),
        pieces=zero,
        message="hand-built",
    )
    with pytest.raises(ValueError, match="contradicts status=0"):
        Equilibrium(success=False, **fields)
    with pytest.raises(ValueError, match="contradicts status=3"):
        Equilibrium(success=True, status=SolveStatus.NO_CONVERGENCE, **fields)
    assert Equilibrium(success=False, status=SolveStatus.BALANCE, **fields).status == 1
    assert Equilibrium(success=True, status=SolveStatus.REST_WITHOUT_GRAVITY, **fields).success


def test_a_warm_start_that_does_not_fit_gives_way_to_the_cold_start(paper):
    """From the flat strip (all off) to (130, -4, 306, 25, 50) V the contact layout
    changes completely: the old solution is no guide. The warm start may try
    ``WARM_ROUNDS`` topologies (Newton only) before the QP's start takes over, so the
    warm solve tries at most that many more than the cold one, and finds the same
    certified minimiser (it is unique, so the same contacts and forces)."""
    from piezocrawl._search import WARM_ROUNDS

    volts = [130.0, -4.0, 306.0, 25.0, 50.0]
    cold = solve(paper, volts)
    warm = solve(paper, volts, initial=solve(paper, [0.0] * 5))
    assert warm.success and cold.success
    assert warm.topologies_tried <= cold.topologies_tried + WARM_ROUNDS
    assert [c.kind for c in warm.contacts] == [c.kind for c in cold.contacts]
    for a, b in zip(warm.contacts, cold.contacts, strict=True):
        assert a.x_start == pytest.approx(b.x_start, abs=1e-12)
        assert a.force == pytest.approx(b.force, rel=1e-10, abs=1e-15)


def test_results_build_their_polynomials_on_first_access_and_pickle_small(paper):
    """An Equilibrium carries its solution as coefficient arrays; the scipy PPoly of
    y and M (and the horizontal-projection table) are built on first access and left
    out of a pickle, so a used result pickles as small as a fresh one and comes back
    with the same heights and moments (the same polynomials, rebuilt)."""
    import pickle

    eq = solve(paper, [300, 300, 1000, 300, 300])
    assert not {"shape", "moment_poly"} & set(vars(eq))
    fresh = pickle.dumps(eq)
    x = eq.grid(301)
    y, m, contraction = eq.height(x), eq.moment(x), eq.contraction
    assert {"shape", "moment_poly", "projection_table"} <= set(vars(eq))
    used = pickle.dumps(eq)
    assert len(used) == len(fresh)
    back = pickle.loads(used)
    assert np.array_equal(back.height(x), y) and np.array_equal(back.moment(x), m)
    assert back.contraction == contraction
    # the breakpoints of y and M are the ones of the exact solution's pieces
    assert np.array_equal(back.shape.x, eq.pieces[0]) and back.x_range == eq.x_range


def test_horizontal_position_is_the_integral_of_cos_atan_slope(paper):
    """x(s) = int_0^s cos(atan y'(t)) dt, here by adaptive quadrature of the PPoly's
    own derivative (split at every breakpoint), against the Gauss-16 table the result
    evaluates from the quartics' coefficients: the same integral to round-off. With a
    mass on one end the shape is asymmetric, so the centre's own offset matters."""
    from scipy.integrate import quad

    eq = solve(paper, [300, 100, 1000, 0, 300], masses=[(0.25, 0.004)])
    slope = eq.shape.derivative()
    br = eq.pieces[0]
    s = np.array([-0.25, -0.1419, -0.03, 0.0, 0.07, 0.2, 0.25])

    def brute(target: float) -> float:
        lo, hi = sorted((0.0, target))
        cuts = [lo, *[b for b in br if lo < b < hi], hi]
        total = sum(
            quad(lambda t: 1 - np.cos(np.arctan(slope(t))), a, b, epsabs=1e-16, epsrel=1e-13)[0]
            for a, b in zip(cuts[:-1], cuts[1:], strict=True)
        )
        return target - np.sign(target) * total

    expected = np.array([brute(v) for v in s])
    assert np.max(np.abs(eq.horizontal_position(s) - expected)) < 1e-15
    # the whole projection is the length minus the contraction
    span = eq.horizontal_position([0.25])[0] - eq.horizontal_position([-0.25])[0]
    assert span == pytest.approx(0.5 - eq.contraction, abs=1e-15)


def test_a_start_from_far_voltages_is_not_tried(paper):
    """From the flat strip (all off) to (130, -4, 306, 25, 50) V actuator #1 moves by
    130 V of its 420 V rated span (0.31 > WARM_FIT_FRACTION): the old topology is no
    guide, so the warm solve does exactly what the cold one does (the same topologies
    and Newton iterations, the same minimiser to the last bit), instead of trying the
    misfit first. The extrapolation solve_many would add is dropped with it."""
    from piezocrawl.solver import WARM_FIT_FRACTION, warm_start

    volts = [130.0, -4.0, 306.0, 25.0, 50.0]
    assert 130 / 420 > WARM_FIT_FRACTION
    cold = solve(paper, volts)
    flat, flatter = solve(paper, [0.0] * 5), solve(paper, [0.0, 0.0, 1.0, 0.0, 0.0])
    for initial in (flat, warm_start(flat, flatter)):
        warm = solve(paper, volts, initial=initial)
        assert (warm.topologies_tried, warm.nit) == (cold.topologies_tried, cold.nit)
        assert [c.x_start for c in warm.contacts] == [c.x_start for c in cold.contacts]


def test_a_start_from_near_voltages_is_used(paper, monkeypatch):
    """A step of 2 % of a rating from the paper's state keeps its two hump feet: the
    warm start solves that topology directly (one topology, the QP never asked) and
    reaches the cold solve's minimiser; the feet move inwards as #3 relaxes (hand
    check: the hump narrows as |V3| falls, Eq. 10's L_SUS ~ cbrt(S))."""
    from piezocrawl import solver

    base = solve(paper, [300, 300, 1000, 300, 300])
    volts = [300, 300, 960, 300, 300]
    cold = solve(paper, volts)
    asked = []
    real_qp = solver.solve_qp
    monkeypatch.setattr(solver, "solve_qp", lambda *a, **k: asked.append(a) or real_qp(*a, **k))
    warm = solve(paper, volts, initial=base)
    assert warm.topologies_tried == 1 and not asked
    for a, b in zip(warm.contacts, cold.contacts, strict=True):
        assert a.x_start == pytest.approx(b.x_start, abs=1e-12)
    assert warm.contacts[1].x_start - warm.contacts[0].x_start < (
        base.contacts[1].x_start - base.contacts[0].x_start
    )


def test_iter_solutions_keeps_no_more_than_its_warm_starts(paper):
    """A long sweep must not hold every equilibrium: iter_solutions keeps only the two
    its warm start extrapolates from, so of six yielded and dropped results at most
    two are alive; and it yields what solve_many returns (the same warm-start chain,
    so the same contacts to the last bit)."""
    import gc
    import weakref

    from piezocrawl.solver import iter_solutions, solve_many

    volts = [[300, 300, v3, 300, 300] for v3 in (1000, 980, 960, 940, 920, 900)]
    alive = []
    for eq in iter_solutions(paper, volts):
        alive.append(weakref.ref(eq))
        last = [c.x_start for c in eq.contacts]
    del eq
    gc.collect()
    assert sum(r() is not None for r in alive) <= 2
    assert [c.x_start for c in solve_many(paper, volts)[-1].contacts] == last


def test_segment_forces_of_a_flat_strip_by_hand(paper):
    """All actuators off, 4 g exactly on the edge between #3 and #4 (x = 50 mm): the
    strip lies flat, so each actuator carries its own weight q g L, and the mass's
    weight, a point force on a shared boundary, goes half to each neighbour. The halves
    carry half the strip each, plus the mass on the right; the actuators add up to the
    whole weight."""
    g, m = 9.8, 0.004
    eq = solve(paper, [0.0] * 5, masses=[(0.05, m)])
    assert [c.kind for c in eq.contacts] == ["flat"]
    t = paper.table
    edges = t.segment_edges
    own = [
        sum(
            q * g * (min(b, edges[k + 1]) - max(a, edges[k]))
            for q, a, b in t.piece_spans
            if min(b, edges[k + 1]) > max(a, edges[k])
        )
        for k in range(5)
    ]
    expected = np.array(own) + np.array([0, 0, 0.5, 0.5, 0]) * m * g
    assert eq.actuator_contact_force == pytest.approx(expected, rel=1e-12)
    assert eq.actuator_contact_force.sum() == pytest.approx(eq.weight, rel=1e-12)
    left, right = eq.half_contact_force
    assert left == pytest.approx(sum(own) / 2, rel=1e-12)
    assert right == pytest.approx(sum(own) / 2 + m * g, rel=1e-12)


def test_highest_point_of_random_quartics_against_numpy_roots(paper):
    """max_height and its position on hand-made continuous piecewise quartics (random
    pieces, some with a double root of y', some of lower degree, some level), against
    a brute force: numpy's companion-matrix roots of each piece's y', kept where they
    are real and inside the piece, and the breakpoints."""
    from piezocrawl.equilibrium import Equilibrium, SolveStatus

    rng = np.random.default_rng(11)
    for _ in range(300):
        n = int(rng.integers(1, 7))
        breaks = np.cumsum(np.r_[-0.25, rng.uniform(0.01, 0.15, n)])
        c = rng.normal(0, 1, (5, n)) * np.array([[30.0], [3.0], [0.3], [0.03], [1e-3]])
        for k in range(n):
            kind = rng.integers(4)
            if kind == 1:  # y' = 4 a (t - r)^2 (t - s): a double root of y' inside
                a, w = rng.normal(0, 30), breaks[k + 1] - breaks[k]
                r, s_ = rng.uniform(0, w, 2)
                c[:4, k] = np.polyint(a * np.poly([r, r, s_]))[:4]
            elif kind == 2:
                c[:2, k] = 0.0  # a quadratic
            elif kind == 3:
                c[:4, k] = 0.0  # level (lying flat, if at height 0)
        for k in range(1, n):  # continuous, as every solution is
            c[4, k] = np.polyval(c[:, k - 1], breaks[k] - breaks[k - 1])
        fields = dict(
            robot=paper,
            voltages=np.zeros(5),
            model_voltages=np.zeros(5),
            g=9.8,
            clamp=None,
            contacts=(),
            clamp_reactions=(),
            message="hand-built",
            status=SolveStatus.BALANCE,
            success=False,
        )
        eq = Equilibrium(pieces=(breaks, c, np.zeros((1, n))), **fields)
        cand = list(breaks)
        for k in range(n):
            w = breaks[k + 1] - breaks[k]
            for t in np.roots(np.polyder(np.poly1d(c[:, k]))):
                if abs(t.imag) < 1e-9 and 0 < t.real < w:
                    cand.append(breaks[k] + t.real)
        y = eq.height(np.array(cand))
        assert eq.max_height == pytest.approx(y.max(), abs=1e-12 * (1 + abs(y.max())))
        assert eq.height(eq.max_height_position) == pytest.approx(eq.max_height, abs=1e-15)


def test_the_cold_starts_follow_the_warm_ones_and_keep_their_mesh_sizes(paper):
    """The order the solver docstring states: warm starts, the coarse QP (length/50 by
    default, else the given mesh size), the rest, then the QP on meshes 4 and 16 times
    finer; the kept cold starts of one mesh size are never handed to another."""
    from piezocrawl._problem import StartKind, setup, start_list

    problem = setup(paper, [300, 0, 0, 0, 0], None, (), None, None, False)
    prev = solve(paper, [300, 0, 0, 0, 0])
    h = paper.total_length / 50
    for mesh, expected_h in ((None, h), (0.002, 0.002), (None, h)):
        starts = start_list(problem, [prev], mesh)
        assert [s.kind for s in starts] == [
            StartKind.WARM, StartKind.QP, StartKind.REST, StartKind.QP, StartKind.QP
        ]
        assert starts[0].topology == tuple(prev.topology)
        sizes = [s.mesh_size for s in starts if s.kind == StartKind.QP]
        assert sizes == pytest.approx([expected_h, expected_h / 4, expected_h / 16], rel=1e-12)


def test_piece_index_is_ppolys_choice_of_piece():
    """The projection's piece lookup against its definition, PPoly's: searchsorted to
    the right, minus one, clipped to the pieces (ties at breakpoints, points beyond
    either end, NaN and infinities, a single piece)."""
    from piezocrawl.equilibrium import _piece_index

    rng = np.random.default_rng(0)
    for n in (2, 3, 5, 40):
        br = np.sort(rng.random(n))
        x = np.concatenate([rng.random(500) * 1.4 - 0.2, br, [np.nan, -np.inf, np.inf]])
        expected = np.clip(np.searchsorted(br, x, side="right") - 1, 0, br.size - 2)
        assert np.array_equal(_piece_index(br, x), expected)


def test_solve_many_on_the_rig_equals_independent_solves(paper):
    """A continuation on the five-platform rig used to crash: the flat ground's warm
    start extrapolated the platforms' touches (``Touch`` has no ``moved``). The rig's
    own search takes no start, so each row must be what a lone ``solve`` gives."""
    from piezocrawl.ground import paper_rig
    from piezocrawl.solver import solve_many

    rig = paper_rig(paper.total_length)
    rows = np.array([[0.0, 0.0, v, 0.0, 0.0] for v in (900.0, 1200.0, 1500.0)])
    many = solve_many(paper, rows, ground=rig)
    for v, eq in zip(rows, many, strict=True):
        alone = solve(paper, v, ground=rig)
        assert eq.success and alone.success
        np.testing.assert_array_equal(eq.grid(201), alone.grid(201))
        assert eq.height(eq.grid(201)).tolist() == alone.height(alone.grid(201)).tolist()
        assert [c.force for c in eq.contacts] == [c.force for c in alone.contacts]
