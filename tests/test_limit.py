"""The limit case of junction bumps lower than BUMP_HEIGHT_LIMIT (piezocrawl._limit)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.polynomial import polynomial as P
from scipy.optimize import least_squares, minimize_scalar

from piezocrawl import load_robot, solve
from piezocrawl._beam import PieceTable
from piezocrawl._limit import BUMP_HEIGHT_COEFFICIENT, BUMP_HEIGHT_LIMIT, bump_height, limit_case
from piezocrawl._search import LIMIT_PATIENCE

EI = 0.41641 * 0.025  # N m^2, whole width (the paper laminate)
Q = 1.46362 * 0.025  # kg/m
G = 9.8
MOMENT_TOL = 1e-15  # N m: below every jump of these tables


def table(kappa, g=G, length=0.4):
    n = len(kappa)
    edges = [-length / 2 + length * k / n for k in range(n + 1)]
    return PieceTable.build(edges, [EI] * n, list(kappa), [Q] * n, [], g)


def _exact_bump_height() -> float:
    """Height of the bump between two flat regions, in units of dM l^2 / EI, derived
    apart from the package. Units EI = q g = 1, flat moment 0 on the left (kappa0 = 0),
    -1/2 on the right (kappa0 = 1/2), so dM = 1/2 and l = sqrt(2 dM / (q g)) = 1; the
    bump spans s in [0, a + b] from its left edge. There M = V s - s^2 / 2 (M = 0 at
    s = 0, M'' = -q g), and y = y' = 0 at both edges, y'' = kappa0 + M:
      V L - L^2 / 2 + 1/2 = 0,  b / 2 + V L^2 / 2 - L^3 / 6 = 0,
      (L^2 - a^2) / 4 + V L^3 / 3 - L^4 / 8 = 0,  L = a + b.
    y is then the double integral of y'' from the left edge (polynomials, exactly), and
    its maximum over the bump, divided by dM l^2 / EI = 1/2, is the coefficient."""

    def eqs(p):
        V, a, b = p
        L = a + b
        return [
            V * L - L**2 / 2 + 0.5,
            0.5 * b + V * L**2 / 2 - L**3 / 6,
            0.5 * (L**2 - a**2) / 2 + V * L**3 / 3 - L**4 / 8,
        ]

    sol = least_squares(eqs, [0.3, 1.0, 0.3], bounds=([-10, 0.05, 0.05], [10, 10, 10]))
    V, a, b = least_squares(eqs, sol.x, xtol=1e-15, ftol=1e-15, gtol=1e-15).x
    m = np.array([0.0, V, -0.5])  # M(s), powers of s
    y_left = P.polyint(m, 2)  # y'' = M before the junction, y(0) = y'(0) = 0
    y_right = P.polyint(m + [0.5, 0.0, 0.0], 2)  # y'' = M + 1/2 after it
    # continuity at s = a: the right polynomial plus the line matching y and y' there
    dy = P.polyval(a, P.polyder(y_left)) - P.polyval(a, P.polyder(y_right))
    y0 = P.polyval(a, y_left) - P.polyval(a, y_right) - dy * a

    def y(s):
        return P.polyval(s, y_left) if s <= a else P.polyval(s, y_right) + y0 + dy * s

    assert abs(y(a + b)) < 1e-14  # it lands flat on the ground again
    top = minimize_scalar(lambda s: -y(s), bounds=(0.0, a + b), method="bounded",
                          options={"xatol": 1e-12})  # fmt: skip
    return -top.fun / 0.5


def test_bump_height_coefficient_is_the_exact_bumps_height():
    assert BUMP_HEIGHT_COEFFICIENT == pytest.approx(_exact_bump_height(), rel=1e-7)


def test_bump_height_agrees_with_a_certified_bump():
    """The paper strip with 5 V on actuator #2 lies flat but for a bump at each junction
    of #2 (test_topology's test_junction_bump_matches_its_closed_conditions): the highest
    point within 2 l of the junction at -150 mm is the bump's, and bump_height gives it
    from dM = EI |kappa0| alone."""
    robot = load_robot("paper")
    volts = [0, 5, 0, 0, 0]
    eq = solve(robot, volts)
    t = robot.table
    kappa = robot.natural_curvature(volts)
    dm = t.EI[1] * abs(kappa[1])
    qg = t.mass_per_length[1] * eq.g
    ell = math.sqrt(2 * dm / qg)
    x = np.linspace(-0.15 - 2 * ell, -0.15 + 2 * ell, 20001)
    tab = PieceTable.build(t.edges, t.EI, kappa, t.mass_per_length, [], eq.g)
    assert float(eq.height(x).max()) == pytest.approx(bump_height(tab, dm, 1), rel=1e-6)


def test_force_shift_is_the_weight_a_certified_bump_moves():
    """LimitCase.force_shift against the exact solver: with 5 V on actuator #2 the
    paper strip lies flat but for a bump at each junction of #2, and the ground under
    the unpowered #1 (left of the junction at -150 mm, the bump's uncurled side)
    carries #1's weight less (a - b) q g l, a = 1.038, b = 0.278 (the bump's edge
    forces q g b l and q g a l; derived apart by the review of issue #10). Limit
    built with a 1 m height limit so that both junctions are dropped."""
    robot = load_robot("paper")
    volts = [0, 5, 0, 0, 0]
    eq = solve(robot, volts)
    t = robot.table
    tab = PieceTable.build(t.edges, t.EI, robot.natural_curvature(volts), t.mass_per_length,
                           [], eq.g)  # fmt: skip
    limit = limit_case(tab, MOMENT_TOL, height_limit=1.0)
    weight_1 = t.mass_per_length[0] * (t.edges[1] - t.edges[0]) * eq.g
    under_1 = sum(c.force for c in eq.contacts if c.x_end <= t.edges[1])
    assert weight_1 - under_1 == pytest.approx(limit.force_shift, rel=1e-7)
    assert "N of weight moved across a dropped junction" in limit.describe()


def test_limit_case_drops_only_the_low_junctions():
    """Pieces 0-2 are joined by junctions whose bumps are lower than the limit (piece 1
    curled by k, bump height 0.0269 (EI k)^2 / (EI q g) = 7.8e-12 m for k = 1e-4 /m):
    piece 1 takes the flat moment of the run's smallest |EI kappa0|, 0. The junction
    to piece 3 (k = 0.5 /m, a bump of 0.2 mm) stays; so does every other number."""
    k = 1e-4
    tab = table((0.0, k, 0.0, 0.5))
    assert bump_height(tab, EI * k, 1) == pytest.approx(
        _exact_bump_height() * 2 * (EI * k) ** 2 / (EI * Q * G), rel=1e-7
    )
    limit = limit_case(tab, MOMENT_TOL)
    assert limit.tab.kappa == (0.0, 0.0, 0.0, 0.5)
    assert limit.tab.x == tab.x and limit.tab.EI == tab.EI and limit.tab.mass == tab.mass
    assert limit.junctions == (tab.x[1], tab.x[2])
    assert limit.bump_height == pytest.approx(bump_height(tab, EI * k, 1), rel=1e-12)
    assert limit.bump_height < BUMP_HEIGHT_LIMIT
    assert limit.curvature_change == k
    text = limit.describe()
    assert "1e-09 m" in text and "-100, 0 mm" in text


def test_no_limit_without_low_junctions_or_gravity():
    """No limit case where no junction's bump is below the limit, without gravity
    (nothing flattens a bump), or where a run's pieces would change by more than one
    low step (a staircase of low steps is not one low bump)."""
    assert limit_case(table((0.0, 0.5)), MOMENT_TOL) is None
    assert limit_case(table((0.0, 0.0)), MOMENT_TOL) is None
    assert limit_case(table((0.0, 1e-4), g=0.0), MOMENT_TOL) is None
    # steps of 2.5e-3 /m: each bump 4.9e-9 m, below a limit of 1e-8 m; the run's
    # pieces would move by up to 7.5e-3 /m, a bump of 4.4e-8 m
    assert limit_case(table((0.0, 2.5e-3, 5e-3, 7.5e-3)), MOMENT_TOL, 1e-8) is None


def _independent_balance(eq, robot, masses):
    """Vertical force and moment (about the centre) of ground and weight, N and N m,
    from the robot's own table: the weight integrated per segment, the ground force
    as its point forces plus q g over every flat."""
    t = robot.table
    qg = t.mass_per_length * eq.g
    weight = float(np.sum(qg * np.diff(t.edges))) + sum(m * eq.g for _, m in masses)
    w_moment = float(np.sum(qg * np.diff(t.edges**2) / 2)) + sum(m * eq.g * x for x, m in masses)
    pts = eq.point_forces()
    ground = sum(f for _, f in pts)
    g_moment = sum(f * x for x, f in pts)
    for c in eq.contacts:
        if c.kind == "flat":
            for k in range(len(t.EI)):
                a, b = max(c.x_start, t.edges[k]), min(c.x_end, t.edges[k + 1])
                if b > a:
                    ground += qg[k] * (b - a)
                    g_moment += qg[k] * (b * b - a * a) / 2
    return ground - weight, g_moment - w_moment, weight


def _certified_apart(eq, robot, masses):
    """y >= 0 on a dense grid and at the shape's critical points, every ground force
    >= 0, force and moment balance from the robot's table: checked apart from the solver."""
    x = np.linspace(*eq.x_range, 80001)
    crit = eq.shape.derivative().roots(extrapolate=False)
    crit = crit[np.isfinite(crit)]
    assert eq.height(np.concatenate([x, crit])).min() >= -1e-12
    assert all(f >= 0.0 for _, f in eq.point_forces())
    assert all(c.force >= 0.0 for c in eq.contacts)
    df, dm, weight = _independent_balance(eq, robot, masses)
    assert abs(df) <= 1e-9 * weight
    assert abs(dm) <= 1e-9 * weight * (eq.x_range[1] - eq.x_range[0])


def test_stress_case_1464_is_exact_with_the_payload_pinning_its_bump():
    """bench/stress_solve.py seed 0 #1464, once a NoEquilibriumError (2.8 s), then a
    limit case (81 topologies): actuator #7 at -0.049 V (P1, model +0.028 V, EI kappa0
    = 1.2e-6 N m whole width) between unpowered ones, a 17 g payload 1.4 mm right of
    its junction at 300 mm, inside the 2.7 mm the bump there would reach. The payload
    pins the strip: the flat's edge sits just beyond it, and a bump started there
    (_repair.bump_reach) is the exact solution, certified in a few topologies."""
    robot = load_robot("datasheet").with_segments([1, 3, 1, 3, 4, 4, 2, 3])
    volts = [292.8351579784083, -21.58119587341461, 155.92302055875226, -0.5257661075233832,
             0.0, 0.0, -0.04897714728518955, 0.0]  # fmt: skip
    masses = [(0.30135672255670515, 0.017421539099128035),
              (-0.3574775697906359, 0.014975131118452641)]  # fmt: skip
    eq = solve(robot, volts, masses=masses)
    assert eq.success and "limit case" not in eq.message
    assert eq.topologies_tried <= 4
    x_payload = masses[0][0]
    edges = [c.x_start for c in eq.contacts if c.x_start > 0.3]
    # the flat right of the 300 mm junction starts beyond the payload, within 10 um
    assert edges and 0.0 < edges[0] - x_payload < 1e-5
    _certified_apart(eq, robot, masses)


def test_stress_case_11691_is_exact_once_near_cycles_are_cut():
    """bench/stress_solve.py seed 0 #11691, once a limit case (54 topologies): -0.437 V
    on actuator #6 between unpowered ones (bumps of 8e-10 m at 150 and 250 mm) and
    0.023 V on #4, beside a strip pressed down by 518 V on its P1 actuator. The exact
    search cycled over touch points re-seated a few um along each round; with those
    cycles cut (_search.NEAR_DECIMALS) a later start certifies the exact solution."""
    robot = load_robot("paper").with_segments([0, 4, 2, 0, 0, 1, 3])
    volts = [0.0, 54.53835611477102, 517.997133130147, 0.022784518982769564, 0.0,
             -0.43664232550593496, 0.0]  # fmt: skip
    eq = solve(robot, volts)
    assert eq.success and "limit case" not in eq.message
    assert eq.topologies_tried <= LIMIT_PATIENCE
    _certified_apart(eq, robot, [])


STRESS_8041 = (
    [4, 0, 3, 2, 3, 1, 2, 0],
    [42.90289352114253, -0.21051821377618016, 0.0, 15.040021125860628, 0.0,
     185.804926086702, -53.32650584004716, 0.7727441938651651],
    [(0.16668769279370105, 0.003911169757532498), (0.022706223521917757, 0.0022587000360501717),
     (0.04218042288844848, 0.010705805329027566)],
)  # fmt: skip
"""bench/stress_solve.py seed 0 #8041 (paper preset): segments, voltages, masses."""


def test_stress_case_8041_is_exact_from_its_limit(monkeypatch):
    """#8041: -0.21 V on actuator #2 between a 43 V and an unpowered one (bumps of
    1e-11 m and below). Without the re-try of a flat off a junction's node
    (:func:`piezocrawl._repair.off_junctions`, which now certifies it in 14
    topologies) the exact search spends its patience; the limit without the low bumps
    is certified, and the exact problem searched from the limit's topology with the
    bumps cut back in (LimitCase.exact_start) is certified too: the result is exact
    (no ``limit``, no limit in the message). Checked apart from the solver (y >= 0,
    forces >= 0, balance from the robot's table), and the two paths reach the same
    equilibrium."""
    import piezocrawl._search as search_module

    segments, volts, masses = STRESS_8041
    robot = load_robot("paper").with_segments(segments)
    direct = solve(robot, volts, masses=masses)
    monkeypatch.setattr(search_module, "off_junctions", lambda *args: None)
    eq = solve(robot, volts, masses=masses)
    assert eq.success and eq.limit is None and "limit case" not in eq.message
    assert eq.summary()["limit_case"] is None
    assert eq.topologies_tried > LIMIT_PATIENCE  # the limit was needed to get there
    _certified_apart(eq, robot, masses)
    _certified_apart(direct, robot, masses)
    assert direct.topologies_tried < LIMIT_PATIENCE and direct.limit is None
    x = eq.grid(2001)
    assert np.max(np.abs(direct.height(x) - eq.height(x))) < 1e-12


def test_a_faithful_limit_is_returned_as_a_limit_case(monkeypatch):
    """Where no exact search succeeds but the limit's solution lies flat over every
    piece whose curvature it changed, the result is the limit's, flagged: ``limit``
    holds the dropped junctions, the height limit and the force shift, the message and
    the summary say so, and success stays True. Made so by failing every search of
    the exact problem (61 uV on actuator #2 alone: the limit is the unpowered strip,
    flat from end to end, the two junctions of #2 dropped)."""
    import piezocrawl.solver as solver_module
    from piezocrawl._search import SearchFailure, search

    robot = load_robot("paper")
    volts = [0.0, 6.1e-5, 0.0, 0.0, 0.0]
    exact_kappa = tuple(robot.natural_curvature(volts))

    def exact_fails(tab, *args, **kwargs):
        if tab.kappa == exact_kappa:
            raise SearchFailure("made to fail", 1, 1, 2)
        return search(tab, *args, **kwargs)

    monkeypatch.setattr(solver_module, "search", exact_fails)
    eq = solve(robot, volts)
    assert eq.success and eq.limit is not None
    assert eq.limit.junctions == tuple(robot.table.edges[1:3])
    assert eq.limit.bump_height < eq.limit.height_limit == BUMP_HEIGHT_LIMIT
    assert eq.message.startswith("limit case, not the exact solution: ")
    assert "limit case: junction bumps lower than 1e-09 m dropped at x = " in eq.message
    assert "limit case (Equilibrium.limit)" in repr(eq)
    summary = eq.summary()["limit_case"]
    assert summary["junctions_m"] == list(eq.limit.junctions)
    assert summary["force_shift_N"] == eq.limit.force_shift > 0
    assert [c.kind for c in eq.contacts] == ["flat"]  # the limit: flat end to end
    _certified_apart(eq, robot, [])


@pytest.mark.parametrize(
    "robot, volts, masses",
    [
        ("paper", [6.1e-5] * 5, []),
        ("datasheet", [0.105, 0.0, -0.473, 0.0, -0.033], [(-0.25, 0.0077), (0.25, 0.0132)]),
    ],
)
def test_an_exact_answer_within_the_budget_is_never_a_limit(robot, volts, masses):
    """Sub-volt strips whose junction bumps are far below 1 nm (61 uV: 1e-24 m) but
    which the exact search certifies within LIMIT_PATIENCE topologies come out exact:
    the limit case is a last resort, never a shortcut."""
    robot = load_robot(robot)
    eq = solve(robot, volts, masses=masses)
    t = robot.table
    kappa = robot.natural_curvature(volts)
    tab = PieceTable.build(t.edges, t.EI, kappa, t.mass_per_length, [], eq.g)
    assert limit_case(tab, MOMENT_TOL) is not None  # a limit exists, and is not taken
    assert eq.success and "limit case" not in eq.message
    assert eq.topologies_tried <= LIMIT_PATIENCE


def test_a_paused_search_tries_the_limit_then_resumes(monkeypatch):
    """With a limit available no start begins past LIMIT_PATIENCE topologies (here 1):
    after the first start the limit problem's cold starts are searched, and when they
    fail too the exact search goes on with the three starts it held back. Every search
    here is made to fail after one topology (with 2 Newton iterations): 1 + 4 + 3
    searches, the failure message names the limit case's starts, and the counts add
    up over all of them."""
    import piezocrawl.solver as solver_module
    from piezocrawl._search import SearchFailure

    calls = []

    def failing(tab, *args, **kwargs):
        calls.append(tab)
        raise SearchFailure("made to fail", 1, 1, 2)

    monkeypatch.setattr(solver_module, "search", failing)
    monkeypatch.setattr(solver_module, "LIMIT_PATIENCE", 1)
    robot = load_robot("paper")
    with pytest.warns(RuntimeWarning, match="not certified"):
        eq = solve(robot, [6.1e-5] * 5, raise_on_failure=False)
    assert not eq.success
    assert len(calls) == 8
    kappas = [tab.kappa for tab in calls]
    assert kappas[0] == kappas[5] == kappas[7] != kappas[1] == kappas[4]  # exact, limit
    # 61 uV everywhere (one section): the run of all five takes the curvature of the
    # weakest, the P1 actuator #3 (its model voltage 61 uV / 1.7)
    assert set(kappas[1]) == {kappas[0][2]}
    assert eq.message.count("limit case, ") == 4
    assert eq.topologies_tried == 8 and eq.iterations == 16


def _mixed_bump_height(ei_ratio: float, q_ratio: float, uncurled_left: bool) -> float:
    """Height of the exact bump over a junction between two sections (left EI = q g = 1,
    right EI = ei_ratio, q g = q_ratio; dM = 1/2 between the flats), derived apart
    from the package: M = Mf_L + V s - s^2 / 2 from the left edge to the junction (a
    from it), then M'' = -q_ratio to the right edge (b beyond it), y'' = (M - Mf)/EI
    on each side, y = y' = 0 at both edges and M = Mf_R at the right one. Several
    starts: the bump's reaches depend on the ratios."""
    mf_l, mf_r = (0.5, 0.0) if uncurled_left else (0.0, 0.5)

    def pieces(p):
        V, a, b = p
        m_l = np.array([mf_l, V, -0.5])
        y_l = P.polyint(m_l - [mf_l, 0.0, 0.0], 2)
        mj, dmj = P.polyval(a, m_l), P.polyval(a, P.polyder(m_l))
        yj, dyj = P.polyval(a, y_l), P.polyval(a, P.polyder(y_l))
        m_r = np.array([mj, dmj, -0.5 * q_ratio])
        y_r = P.polyint((m_r - [mf_r, 0.0, 0.0]) / ei_ratio, 2) + [yj, dyj, 0, 0, 0]
        return y_l, m_r, y_r

    def eqs(p):
        y_l, m_r, y_r = pieces(p)
        b = p[2]
        return [P.polyval(b, m_r) - mf_r, P.polyval(b, y_r), P.polyval(b, P.polyder(y_r))]

    sizes = (0.3, 1.0, 3.0)
    starts = [(v, a, b) for v in (0.3, -0.3, 1.0, -1.0) for a in sizes for b in sizes]
    for start in starts:
        sol = least_squares(eqs, start, bounds=([-10, 1e-3, 1e-3], [10, 20, 20]),
                            xtol=1e-15, ftol=1e-15, gtol=1e-15)  # fmt: skip
        if max(abs(r) for r in sol.fun) > 1e-12:
            continue
        y_l, _, y_r = pieces(sol.x)
        ys = np.concatenate([P.polyval(np.linspace(0, sol.x[1], 2001), y_l),
                             P.polyval(np.linspace(0, sol.x[2], 2001), y_r)])  # fmt: skip
        if ys.min() >= -1e-9 * ys.max():
            return float(ys.max())
    raise AssertionError("no bump found")


@pytest.mark.parametrize("ei_ratio", [0.2, 1.0, 5.0])
@pytest.mark.parametrize("q_ratio", [0.2, 1.0, 5.0])
@pytest.mark.parametrize("uncurled_left", [True, False])
def test_bump_height_bounds_the_bump_where_the_sections_differ(ei_ratio, q_ratio, uncurled_left):
    """Where the two sides' sections differ, bump_height (the more flexible side's EI,
    the lighter side's q) is an upper bound of the exact bump (equal for one section):
    the limit never drops a bump higher than it says."""
    exact = _mixed_bump_height(ei_ratio, q_ratio, uncurled_left)
    # bump_height needs the two sections and the jump only (here 1/2)
    tab = PieceTable.build([0.0, 50.0, 100.0], [1.0, ei_ratio], [0.0, 0.0], [1.0, q_ratio], [], 1.0)
    assert exact <= bump_height(tab, 0.5, 1) * (1 + 1e-9)
    if ei_ratio == q_ratio == 1.0:
        assert exact == pytest.approx(bump_height(tab, 0.5, 1), rel=1e-6)


def test_the_limit_of_8041_changes_a_lifted_piece():
    """The limit of #8041 changes actuator #2 (-0.21 V) to the curvature of its
    unpowered neighbour: it is #8041 with 0 V on #2, whose solution holds #2 above the
    ground. There the limit is not faithful to 1 nm (a lifted piece bends with its
    curvature), so the solver would not return it (solver._faithful_limit). Checked
    from that solution's own flats and heights."""
    from piezocrawl.solver import _faithful_limit

    segments, volts, masses = STRESS_8041
    robot = load_robot("paper").with_segments(segments)
    limit_volts = [0.0 if k == 1 else v for k, v in enumerate(volts)]
    eq = solve(robot, limit_volts, masses=masses)
    t = robot.table
    tab = PieceTable.build(t.edges, t.EI, robot.natural_curvature(volts), t.mass_per_length,
                           [], eq.g)  # fmt: skip
    limit = limit_case(tab, MOMENT_TOL)
    assert np.array_equal(limit.tab.kappa, robot.natural_curvature(limit_volts))
    flats = [(c.x_start, c.x_end) for c in eq.contacts if c.kind == "flat"]
    assert limit.lifted_pieces(flats) == (1,)
    assert eq.height(np.linspace(t.edges[1], t.edges[2], 101)).max() > 1e-9  # #2 is lifted
    failures = []
    assert _faithful_limit(eq, limit, failures) is None
    assert failures == ["limit case certified but not faithful (pieces [1] lifted, bumps at "
                        "x = [] mm past a flat's edge)"]  # fmt: skip
    # a solution lying flat over every changed piece is faithful
    assert limit.lifted_pieces([(t.edges[0], t.edges[-1])]) == ()


def test_the_exact_solution_starts_from_the_limit_of_4132():
    """#4132 (paper robot clamped both ends, 0.024 V on the P1 actuator #3 between
    unpowered ones, 6 V and 162 V on the ends, two payloads) ends in a limit case after
    81 topologies. Its topology with the bumps cut (LimitCase.exact_start) is the exact
    solution: one Newton solve certifies it, and the flats either side of the junction
    at -50 mm end where the exact bump between two flats of one section does, 0.278 l
    into the unpowered #2 and 1.038 l into #3 (kappa0 < 0, the uncurled side),
    l = sqrt(2 EI |kappa0| / (q g)) = 1.38 mm."""
    from piezocrawl._search import search
    from piezocrawl._voltages import converted
    from piezocrawl.solver import Prepared

    robot = load_robot("paper")
    volts = [6.219464699689354, 0.0, 0.02401749622638137, 0.0, 161.6353653841037]
    masses = [(0.24414115242809364, 0.01748132656550132),
              (0.19176285798394443, 0.019905740614256106)]  # fmt: skip
    problem = Prepared(robot, masses=masses, clamp="both").loads.problem(
        robot, *converted(robot, volts, None, False)
    )
    limit = limit_case(problem.tab, problem.tol.moment)
    # the limit is #4132 with #3 unpowered (0.024 V beside two unpowered actuators)
    limit_volts = [0.0 if k == 2 else v for k, v in enumerate(volts)]
    approx = solve(robot, limit_volts, masses=masses, clamp="both")
    start = limit.exact_start(list(approx.topology), problem.tol)
    sol = search(problem.tab, start, problem.tol, 1)
    assert sol.topologies_tried == 1 and not sol.check.violations
    # and the solver's own answer is that exact one, not the limit
    eq = solve(robot, volts, masses=masses, clamp="both")
    assert eq.success and eq.limit is None and "limit case" not in eq.message
    assert [f.kind for f in eq.topology] == [f.kind for f in sol.features]
    ours = [(f.a, f.b) for f in eq.topology]
    assert np.allclose(ours, [(f.a, f.b) for f in sol.features], rtol=0, atol=1e-12)
    t = robot.table
    kappa3 = robot.natural_curvature(volts)[2]
    ell = math.sqrt(2 * t.EI[2] * abs(kappa3) / (t.mass_per_length[2] * eq.g))
    ends = [f.b for f in sol.features if f.kind == "flat" and f.b < -0.05]
    starts = [f.a for f in sol.features if f.kind == "flat" and f.a > -0.05]
    assert -0.05 - max(ends) == pytest.approx(0.27811916 * ell, rel=1e-4)
    assert min(starts) + 0.05 == pytest.approx(1.03795485 * ell, rel=1e-4)


def test_a_limit_whose_bump_reaches_past_a_flats_edge_is_not_returned(monkeypatch):
    """Paper robot, [76.8, 0, -0.48, 0, 0] V (found by the second review of issue #10):
    the limit drops the junctions of #3 (-0.48 V), but its flat starts 0.16 mm right of
    the junction at -50 mm, whose exact bump would reach 1.7 mm left and 6.4 mm right
    of it, so the limit's shape there is off by more than its bump height (2.4e-9 m
    against the exact solution, 7 x). With every exact search made to fail the solve
    fails, naming the crowded junction, instead of returning the limit."""
    import piezocrawl.solver as solver_module
    from piezocrawl._search import SearchFailure, search

    robot = load_robot("paper")
    volts = [76.8, 0.0, -0.48, 0.0, 0.0]
    exact_kappa = tuple(robot.natural_curvature(volts))

    def exact_fails(tab, *args, **kwargs):
        if tab.kappa == exact_kappa:
            raise SearchFailure("made to fail", 1, 1, 2)
        return search(tab, *args, **kwargs)

    assert solve(robot, volts).success  # unpatched: exact
    monkeypatch.setattr(solver_module, "search", exact_fails)
    with pytest.warns(RuntimeWarning, match="not certified"):
        eq = solve(robot, volts, raise_on_failure=False)
    assert not eq.success and eq.limit is None
    assert "limit case certified but not faithful (pieces [] lifted, bumps at x = [-50] mm" in (
        eq.message
    )
