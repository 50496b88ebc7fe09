"""The friction rules on systems small enough to solve by hand (piezocrawl.friction)."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from piezocrawl import ConfigError, load_robot, solve
from piezocrawl.friction import _even_edges, coulomb_shift, friction_at, stick_slip_shift
from piezocrawl.friction_rules import ContactPoints, held_point, shape_slips
from piezocrawl.gait import Gait, paper_gait, simulate_gait

PAPER = load_robot("paper")


def run_quiet(*args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return simulate_gait(*args, **kw)


# ----------------------------------------------------------------- kinetic median
def test_coulomb_shift_weighted_median_and_tie():
    # the heavier contact does not slip
    assert coulomb_shift(np.array([0.1, -0.1]), np.array([2.0, 1.0])) == pytest.approx(-0.1)
    assert coulomb_shift(np.array([0.1, -0.1]), np.array([1.0, 2.0])) == pytest.approx(0.1)
    # a tie: symmetric
    assert coulomb_shift(np.array([0.1, -0.1]), np.array([1.0, 1.0])) == pytest.approx(0.0)
    # friction cannot hold the push
    assert coulomb_shift(np.array([0.0]), np.array([1.0]), push=2.0) == -math.inf


# ----------------------------------------------------------------- stick-slip by hand
# Two contacts pulled together by the shape change: d_A = +a, d_B = -a, normal forces
# N_A = 2, N_B = 1, mu_k = 0.3. If A sticks (u = -a), B slides by -2a and carries
# mu_k N_B = 0.3 towards +x; A must carry -0.3, within mu_k N_A = 0.6: a solution.
# If B sticks (u = +a), A slides by +2a and carries -0.6; B must carry +0.6, which
# kinetic friction (0.3) cannot but static friction mu_s N_B can if mu_s >= 0.6.
D = np.array([1e-4, -1e-4])
N = np.array([2.0, 1.0])
MU_K = np.array([0.3, 0.3])


def test_stick_slip_without_history_is_the_kinetic_median():
    r = stick_slip_shift(D, N, MU_K, np.array([1.0, 1.0]))
    assert r.shift == pytest.approx(-1e-4) and r.sticking.tolist() == [True, False]


@pytest.mark.parametrize("mu_s,keeps", [(0.7, True), (0.6 + 1e-9, True), (0.5, False)])
def test_a_sticking_contact_holds_while_static_friction_allows(mu_s, keeps):
    r = stick_slip_shift(D, N, MU_K, np.array([mu_s, mu_s]), held=1)
    assert r.kept is keeps
    # kept: B stays put (u = +a); let go: the body slides until A sticks (u = -a)
    assert r.shift == pytest.approx(1e-4 if keeps else -1e-4)


def test_incline_thresholds_by_hand():
    # one contact, W = 1: at rest it holds while tan(theta) <= mu_s; once it slips it
    # cannot stop while tan(theta) > mu_k
    one, w = np.array([0.0]), np.array([1.0])
    push = 0.5  # W sin(theta) for tan(theta) = 0.5, with the normal force W cos(theta) = 1
    mu_k, mu_s = np.array([0.3]), np.array([0.6])
    assert stick_slip_shift(one, w, mu_k, mu_s, push, at_rest=True).shift == 0.0
    assert stick_slip_shift(one, w, mu_k, mu_s, 0.61, at_rest=True).shift == -math.inf
    # sliding (no contact held, not at rest): kinetic friction decides
    assert stick_slip_shift(one, w, mu_k, mu_s, push).shift == -math.inf
    assert stick_slip_shift(one, w, mu_k, mu_s, 0.29).shift == 0.0
    # held: static friction keeps it
    assert stick_slip_shift(one, w, mu_k, mu_s, push, held=0).kept


# ----------------------------------------------------------------- on the robot
def resting(robot=PAPER):
    """A 'gait' that changes nothing: the robot stands still."""
    return Gait("rest", np.zeros((2, robot.n_actuators)), ("stand", "stand"))


def test_robot_at_rest_on_an_incline_holds_up_to_atan_mu_static():
    # the case: mu_k = 0.3, mu_s = 1.0 on 17.2 deg (tan = 0.31 > mu_k) holds
    res = run_quiet(PAPER, resting(), mu=0.3, mu_static=1.0, incline_deg=17.2)
    assert not res.slides_down and res.per_cycle == 0.0
    limit = math.degrees(math.atan(0.6))
    assert not run_quiet(
        PAPER, resting(), mu=0.3, mu_static=0.6, incline_deg=limit - 0.2
    ).slides_down
    assert run_quiet(PAPER, resting(), mu=0.3, mu_static=0.6, incline_deg=limit + 0.2).slides_down


def test_a_walking_robot_keeps_sliding_above_atan_mu_kinetic():
    # the paper's gait hands the anchor from one side to the other: in between the
    # body slides, and once it slides it stops only while tan(theta) < mu_k
    limit = math.degrees(math.atan(0.3))
    kw = dict(mu=0.3, mu_static=0.6, cycles=1)
    assert run_quiet(PAPER, paper_gait(PAPER), incline_deg=limit + 0.3, **kw).slides_down
    assert not run_quiet(PAPER, paper_gait(PAPER), incline_deg=limit - 0.3, **kw).slides_down


def test_static_friction_keeps_the_anchor_where_the_feet_carry_alike():
    """It used to be dropped (re-weighting sticking contacts cannot move a median).

    By hand: with the middle on, the two hump feet carry N_L ~ N_R (the exact
    solver's seesaw asymmetry is ~1e-4). The foot that holds needs the kinetic
    friction of the other, mu_k N_other ~ 0.3 N, and may give up to mu_s N_held: with
    mu_s = 0.5 it never lets go, so the same foot holds while the middle contracts
    (step 2) and extends (step 4) and the cycle closes on itself. With mu_s = mu_k
    the heavier foot holds and the anchor changes sides between steps 2 and 4.
    """
    hump = PAPER.drive.on_voltages[1:4]
    eq = solve(PAPER, [0, *hump, PAPER.drive.on_voltages[4]])
    feet = sorted((c for c in eq.contacts if c.kind == "point"), key=lambda c: c.x_start)
    n_l, n_r = feet[0].force, feet[-1].force
    assert 0.3 * max(n_l, n_r) < 0.5 * min(n_l, n_r)  # the premise
    kinetic = run_quiet(PAPER, paper_gait(PAPER), mu=0.3, cycles=2)
    static = run_quiet(PAPER, paper_gait(PAPER), mu=0.3, mu_static=0.5, cycles=2)
    assert kinetic.steps[1].anchor != kinetic.steps[3].anchor
    assert kinetic.steady_per_cycle > 0.1e-3
    assert static.steps[1].anchor == static.steps[3].anchor
    assert abs(static.steady_per_cycle) < 0.5e-6


def test_friction_errors_name_the_values():
    g = paper_gait(PAPER)
    with pytest.raises(ConfigError, match=r"mu_static.*0\.2.*mu = 0\.3"):
        run_quiet(PAPER, g, mu=0.3, mu_static=0.2)
    with pytest.raises(ConfigError, match="a quasi-static gait needs mu > 0"):
        run_quiet(PAPER, g, mu=0.0)
    with pytest.raises(ConfigError, match="mu_static.*needs mu > 0"):
        run_quiet(PAPER, g, mu=0.3, mu_static=[0.3, 0.3, 0.0, 0.3, 0.3])
    with pytest.raises(ConfigError, match="one value per segment"):
        friction_at([0.3, 0.3], PAPER, np.array([0.0]), "mu")


# ----------------------------------------------------------------- invariants
@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(-1e-3, 1e-3),  # d_i
            st.floats(1e-3, 1.0),  # N_i
            st.floats(0.05, 1.0),  # mu_k
            st.floats(0.0, 1.0),  # mu_s - mu_k
        ),
        min_size=1,
        max_size=6,
    ),
    st.floats(-0.5, 0.5),  # push as a fraction of the kinetic capacity
    st.integers(0, 5),
)
def test_stick_slip_balances_forces_within_the_friction_bounds(contacts, push_frac, held):
    """Whatever it returns, the increment is a stick-slip equilibrium: sliding
    contacts carry mu_k N against their slip, the sticking group carries the rest of
    the force balance within mu_s N; without a kept group it is the shift of least
    dissipation (checked against every candidate kink)."""
    d, n, mu_k, extra = (np.array(v) for v in zip(*contacts, strict=True))
    mu_s = mu_k + extra
    push = push_frac * float(np.sum(mu_k * n))
    held = held if held < d.size else None
    r = stick_slip_shift(d, n, mu_k, mu_s, push, held=held)
    assert math.isfinite(r.shift)
    slip = r.shift + d
    scale = 1e-12 + 1e-9 * float(np.max(np.abs(d)))
    stuck = np.abs(slip) <= scale
    friction = -mu_k * n * np.sign(slip)
    if np.any(stuck):
        need = push - float(np.sum(friction[~stuck]))
        assert abs(need) <= float(np.sum(mu_s[stuck] * n[stuck])) * (1 + 1e-9) + 1e-12
    else:  # a tie: everything slides and kinetic friction balances exactly
        assert float(np.sum(friction)) == pytest.approx(push, abs=1e-9)
    if not r.kept:

        def dissipation(u):
            return float(np.sum(mu_k * n * np.abs(u + d)) + push * u)

        best = min(dissipation(-x) for x in d)
        assert dissipation(r.shift) <= best + 1e-12


# ----------------------------------------------------------------- the rules (#9)
def test_both_friction_rules_keep_a_symmetric_step_symmetric():
    """The middle actuators switching on with the ends flat: the robot is its own
    mirror image (x -> -x), so neither rule may shift it (by symmetry the shift u
    and -u are equally right, hence u = 0) and the contact points' slips come in
    mirror pairs, slip(-s) = -slip(s). The paper's rule holding the left foot
    instead cancels that foot's displacement d_L; by symmetry d_R = -d_L, so the
    shift -d_L is half the change of the span d_R - d_L between the outermost
    contacts (here the two tips, on the ground before and after)."""
    from piezocrawl.friction_rules import CoulombStickSlip, IdealAnchoring

    before = solve(PAPER, [0, 0, 0, 0, 0])
    after = solve(PAPER, [0, 30, 100, 30, 0])  # a tenth of the way to (300, 1000, 300)
    for rule in (CoulombStickSlip(PAPER, 0.3, 0.3), IdealAnchoring((("left", "right"),))):
        inc = rule.increment(0, before, after, at_rest=True)
        s, slips = inc.points.positions, inc.slips
        scale = float(np.max(np.abs(inc.shape_slips)))
        assert scale > 1e-7  # the premise: the feet move
        assert abs(inc.shift) < 1e-9 * scale
        mirror = np.array([slips[np.argmin(np.abs(s + x))] for x in s])
        assert slips == pytest.approx(-mirror, abs=1e-9 * scale)
    left = IdealAnchoring((("left",),)).increment(0, before, after)
    ends = np.array([-0.25, 0.25])
    for eq in (before, after):  # the premise: the tips are the outermost contacts
        assert min(c.x_start for c in eq.contacts) == pytest.approx(-0.25, abs=1e-12)
    span_change = np.diff(after.horizontal_position(ends) - before.horizontal_position(ends))
    assert left.shift == pytest.approx(float(span_change[0]) / 2, rel=1e-9)
    assert left.slips[np.argmin(left.points.positions)] == pytest.approx(0, abs=1e-15)


def test_contact_samples_carry_the_ground_force_piece_by_piece():
    """The friction samples split the ground force without losing or inventing any:
    every contact's samples add up to its force, and a flat piece with no payload on
    it carries q g times its length (the ground's density there, hand check: a flat
    region's moment is constant, so the density is the weight per length). With #1
    curled and 3 g at 10 cm and 5 g at the right end, the right part lies flat under
    both masses."""
    from piezocrawl.friction import contact_samples

    masses = [(0.1, 0.003), (0.25, 0.005)]
    eq = solve(PAPER, [300, 0, 0, 0, 0], masses=masses)
    s, n = contact_samples(eq, per_flat=8)
    assert [c.kind for c in eq.contacts] == ["point", "flat"]
    k = 0
    for c in eq.contacts:
        m = 10 if c.kind == "flat" else 1
        assert n[k : k + m].sum() == pytest.approx(c.force, rel=1e-12)
        if c.kind == "flat":
            piece = (c.x_end - c.x_start) / 8
            mids = s[k : k + 8]
            seg = np.searchsorted(PAPER.table.edges, mids, side="right") - 1
            free = [j for j in range(8) if all(abs(mids[j] - x) > piece for x, _ in masses)]
            assert len(free) >= 4
            qg = PAPER.table.mass_per_length[seg] * eq.g * piece
            assert n[k : k + 8][free] == pytest.approx(qg[free], rel=1e-9)
        k += m
    assert n.sum() == pytest.approx(eq.total_contact_force, rel=1e-12)


def test_horizontal_displacement_of_the_shape_change():
    """The shape's part of a friction increment, both shapes integrated in one pass:
    the difference of the two horizontal positions (each checked against adaptive
    quadrature in test_solver), zero at the centre (each position is measured from
    its own centre) and for an unchanged shape; a point beyond the hump's foot moves
    inwards when the hump rises (the span between the feet contracts, Eq. 27)."""
    from piezocrawl.equilibrium import horizontal_displacement

    flat = solve(PAPER, [0.0] * 5)
    hump = solve(PAPER, [0, 300, 1000, 300, 0])
    s = np.array([-0.25, -0.2, -0.1, 0.0, 0.1, 0.2, 0.25])
    d = horizontal_displacement(flat, hump, s)
    assert np.array_equal(d, hump.horizontal_position(s) - flat.horizontal_position(s))
    assert d[3] == 0.0 and np.all(horizontal_displacement(hump, hump, s) == 0.0)
    assert d[0] > 0 > d[-1]  # the ends come in towards the centre


def test_shape_slips_are_the_horizontal_displacement():
    """The gait's shape slips (each shape's projection table kept for the next
    increment) against the reference, equilibrium.horizontal_displacement (each shape's
    own table), along a ramp whose contact layout changes (tips touch down, a hump
    lifts) and back: every slip the same bits (both add the Gauss rule's sums node after
    node), on first sight of a shape and on a second (its kept table)."""
    from piezocrawl.equilibrium import horizontal_displacement

    ramp = [
        solve(PAPER, [300 * (1 - f), 300 * f, 1000 * f, 300 * f, 300]) for f in np.linspace(0, 1, 9)
    ]
    ramp += ramp[-2::-1]
    kinds = {tuple(c.kind for c in eq.contacts) for eq in ramp}
    assert len(kinds) >= 3  # the layouts differ along the ramp
    for _ in range(2):
        for before, after in zip(ramp[:-1], ramp[1:], strict=True):
            s = ContactPoints.of(after).positions
            ref = horizontal_displacement(before, after, s)
            assert shape_slips(before, after, s).tobytes() == ref.tobytes()
            # what ideal anchoring computed its feet's motion from before
            feet = s[[0, -1]]
            moved = after.horizontal_position(feet) - before.horizontal_position(feet)
            assert shape_slips(before, after, feet).tobytes() == moved.tobytes()
            back = horizontal_displacement(after, before, s)
            assert shape_slips(after, before, s).tobytes() == back.tobytes()


# ----------------------------------------------------------------- float paths
# The gait's per-substep helpers run in plain floats; these compare them, bit for bit,
# with the numpy expressions they replace (the reference: the same definition written
# with array calls, not the function under test).
@settings(max_examples=200, deadline=None)
@given(
    st.floats(-0.3, 0.3, allow_nan=False),
    st.floats(0.0, 0.2, allow_nan=False),
    st.integers(1, 20),
)
def test_flat_piece_edges_are_numpys_linspace(start, width, pieces):
    assert (
        _even_edges(start, start + width, pieces)
        == np.linspace(start, start + width, pieces + 1).tolist()
    )


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.sampled_from([0, 1, 2]), min_size=1, max_size=12),
    st.floats(-0.15, 0.15),
    st.booleans(),
)
def test_held_point_is_the_nearest_inner_point_of_the_nearest_contact(owners, held_at, ties):
    owner = np.array(sorted(owners))
    # positions on a coarse grid make equal distances (ties: the first one wins)
    s = np.round(np.linspace(-0.1, 0.1, owner.size), 2 if ties else 12)
    inner = np.array([k % 3 != 1 for k in range(owner.size)])
    points = ContactPoints(s, np.ones(owner.size), owner, inner)
    got = held_point(points, held_at, 1.0)
    dist = np.abs(s - held_at)
    i = int(np.argmin(dist))
    if dist[i] > 0.05:
        assert got is None
        return
    same = (owner == owner[i]) & inner
    assert got == int(np.argmin(np.where(same, dist, np.inf)))


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.tuples(st.sampled_from([-2e-4, -1e-4, 0.0, 1e-4, 3e-4]), st.floats(0.0, 2.0)),
        min_size=1,
        max_size=24,
    ),
    st.floats(-0.5, 0.5),
)
def test_coulomb_shift_minimises_the_dissipation_over_every_candidate(contacts, push_frac):
    """The objective sum w |u + d| + push u is convex and piecewise linear with kinks
    at u = -d_i, so its minimum is at one of them: brute force over all of them
    (shifts drawn from a few values, so equal shifts and ties are common)."""
    d = np.array([c[0] for c in contacts])
    w = np.array([c[1] for c in contacts])
    push = push_frac * float(w.sum())
    u = coulomb_shift(d, w, push)
    if float(w.sum()) <= abs(push):
        assert math.isinf(u)
        return

    def cost(v):
        return float(np.sum(w * np.abs(v + d)) + push * v)

    best = min(cost(-x) for x in d)
    assert cost(u) <= best + 1e-9 * float(w.sum()) * 1e-3


def test_shape_slips_compiled_and_numpy_agree_bit_for_bit():
    """The compiled projection kernels (_projection_kernel.table, slips) against their
    numpy twins (Equilibrium.projection_table and equilibrium.horizontal_displacement,
    which the solver's pure-Python setting selects), along a ramp whose layout changes
    and back: every slip and every projection table (breakpoints, cumulative deficit,
    slopes) the same bits, each table built afresh by each path."""
    from piezocrawl import _beam

    ramp = [
        solve(PAPER, [300 * (1 - f), 300 * f, 1000 * f, 300 * f, 300]) for f in np.linspace(0, 1, 7)
    ]
    ramp += ramp[-2::-1]
    runs = {}
    for compiled in (True, False, True):
        previous = _beam.set_compiled(compiled)
        for eq in ramp:
            eq.__dict__.pop("projection_table", None)  # built again by this path
        try:
            slips, tables = [], []
            for before, after in zip(ramp[:-1], ramp[1:], strict=True):
                s = ContactPoints.of(after).positions
                slips.append(shape_slips(before, after, s).tobytes())
                slips.append(shape_slips(before, after, s[[0, -1]]).tobytes())
                tables.append([np.ascontiguousarray(a).tobytes() for a in after.projection_table])
        finally:
            _beam.set_compiled(previous)
        runs.setdefault(compiled, []).append((slips, tables))
    assert runs[True][0] == runs[True][1] == runs[False][0]


def test_horizontal_positions_compiled_and_numpy_agree_bit_for_bit():
    """Equilibrium.horizontal_position in one compiled call from the pieces
    (_projection_kernel.positions) against its numpy evaluation of the projection table
    (the solver's pure-Python setting): the same bits at the breakpoints, between them,
    at the centre and beyond both ends, along a ramp whose layout changes."""
    from piezocrawl import _beam

    ramp = [
        solve(PAPER, [300 * (1 - f), 300 * f, 1000 * f, 300 * f, 300]) for f in np.linspace(0, 1, 5)
    ]
    rng = np.random.default_rng(7)
    points = []
    for eq in ramp:
        br = eq.pieces[0]
        points.append(np.concatenate([br, 0.5 * (br[1:] + br[:-1]), [0.0, br[0] - 0.01,
                                      br[-1] + 0.01], rng.uniform(br[0], br[-1], 20)]))
    runs = {}
    for compiled in (True, False):
        previous = _beam.set_compiled(compiled)
        try:
            out = []
            for eq, s in zip(ramp, points, strict=True):
                eq.__dict__.pop("projection_table", None)  # built again by this path
                out.append(eq.horizontal_position(s).tobytes())
                out.append(eq.horizontal_position(0.1).tobytes())
        finally:
            _beam.set_compiled(previous)
        runs[compiled] = out
    assert runs[True] == runs[False]


def test_coulomb_rule_keeps_a_one_number_coefficient_array_and_asks_a_field_every_time():
    """CoulombStickSlip.coefficients: for one number, the array of the first call with as
    many points, which holds that number wherever the points are (friction_at's own
    answer for the new points, compared); a per-position field is evaluated anew."""
    from piezocrawl.friction_rules import CoulombStickSlip

    rule = CoulombStickSlip(PAPER, 0.3, 0.5)
    first = rule.coefficients(0.3, np.array([-0.2, 0.0, 0.1]), "mu")
    moved = np.array([-0.1, 0.05, 0.2])
    again = rule.coefficients(0.3, moved, "mu")
    assert again is first and np.array_equal(again, friction_at(0.3, PAPER, moved, "mu"))
    assert np.array_equal(rule.coefficients(0.5, moved[:2], "mu_static"), [0.5, 0.5])
    calls = []

    def field(s):
        calls.append(s.copy())
        return 0.2 + s

    assert np.array_equal(rule.coefficients(field, moved, "mu"), 0.2 + moved)
    assert np.array_equal(rule.coefficients(field, moved + 0.01, "mu"), 0.2 + (moved + 0.01))
    assert len(calls) == 2
    with pytest.raises(ConfigError, match="mu"):
        CoulombStickSlip(PAPER, -0.3, 0.5).coefficients(-0.3, moved, "mu")
