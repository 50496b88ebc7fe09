"""Clamped equilibria: the clamp's reactions, derived by hand, and the balance certificate.

Conventions under test (``ClampReaction``): ``force`` is the vertical force of the clamp
on the strip (positive up); ``moment`` is the couple the clamp applies to the strip,
positive counterclockwise (x to the right, y up); ``bending_moment`` is the bending
moment M = EI (y'' - kappa0) in the strip at the clamp (positive when the strip is
bent more concave up than its natural shape). Free-body of the strip at a left clamp:
nothing lies beyond the end, so M(x0+) = -moment; at a right clamp M(x1-) = +moment.
"""

import copy
import math
import tomllib

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from beam_checks import first_variation, solver_settings, volt_sets
from piezocrawl import load_robot, solve
from piezocrawl.config import preset_path, robot_from_dict
from piezocrawl.equilibrium import BALANCE_TOLERANCE

PAPER = load_robot("paper")
V_ON = [300, 300, 1000, 300, 300]


def sub_robot(segments):
    """The paper's stack with only some of its segments (by index)."""
    data = tomllib.loads(preset_path("paper").read_text())
    data["segments"] = [copy.deepcopy(data["segments"][i % 5]) for i in segments]
    for k, seg in enumerate(data["segments"]):
        seg["label"] = f"#{k + 1}"
    del data["drive"]
    return robot_from_dict(data)


ONE = sub_robot([0])  # a single P2 actuator, 10 cm
T = ONE.table
EI = float(T.EI[0])  # whole width, N m^2
Q = float(T.mass_per_length[0])  # kg/m
GAMMA = float(T.curvature_per_volt[0])  # 1/(m V)
L = float(T.edges[1] - T.edges[0])
X0, X1 = float(T.edges[0]), float(T.edges[1])
G = 9.8


def lifted_length(volts, g=G):
    """Single clamped actuator: L_SUS = sqrt(2 EI gamma V / (q g)) (paper Sec. III-A)."""
    return math.sqrt(2 * EI * GAMMA * volts / (Q * g))


# ----------------------------------------------------------------- hand derivations
def test_whole_strip_lifted_clamp_left():
    """300 V: L_SUS = 0.20 m > L, so the whole actuator is in the air.

    Off the ground M'' = -q g with M = M' = 0 at the free end x1, so
    M(x) = -q g (x1 - x)^2 / 2: the bending moment at the clamp is -q g L^2/2. The clamp
    carries the whole weight, force q g L, and holds it up with the counterclockwise
    couple q g L^2/2 (moment balance about the clamp: q g L^2/2 - q g L * L/2 = 0).
    """
    assert lifted_length(300) > L
    eq = solve(ONE, [300], clamp="left")
    assert eq.success and eq.contacts == ()
    (r,) = eq.clamp_reactions
    assert r.side == "left" and r.position == X0
    assert r.force == pytest.approx(Q * G * L, rel=1e-12)
    assert r.moment == pytest.approx(Q * G * L**2 / 2, rel=1e-12)
    assert r.bending_moment == pytest.approx(-Q * G * L**2 / 2, rel=1e-12)
    assert float(eq.moment(X0)) == pytest.approx(r.bending_moment, rel=1e-12)
    assert eq.force_balance_error < 1e-14 and eq.moment_balance_error < 1e-14


def test_whole_strip_lifted_clamp_right_mirrors():
    """Mirror image: the free end is now on the left, M(x) = -q g (x - x0)^2/2 again
    negative at the clamp, but the couple that holds the strip up is clockwise."""
    eq = solve(ONE, [300], clamp="right")
    (r,) = eq.clamp_reactions
    assert r.side == "right" and r.position == X1
    assert r.force == pytest.approx(Q * G * L, rel=1e-12)
    assert r.moment == pytest.approx(-Q * G * L**2 / 2, rel=1e-12)
    assert r.bending_moment == pytest.approx(-Q * G * L**2 / 2, rel=1e-12)
    assert eq.moment_balance_error < 1e-14


def test_lifted_strip_with_end_mass():
    """A mass m at the free end adds m g to the clamp force and m g L to its couple."""
    m = 0.002
    eq = solve(ONE, [300], clamp="left", masses=[(X1, m)])
    assert eq.contacts == ()  # L_SUS with the mass (erratum 8) is still > L
    (r,) = eq.clamp_reactions
    assert r.force == pytest.approx((Q * L + m) * G, rel=1e-12)
    assert r.moment == pytest.approx(Q * G * L**2 / 2 + m * G * L, rel=1e-12)
    assert eq.moment_balance_error < 1e-14


@pytest.mark.parametrize("volts", [30, 300])
def test_payload_on_the_clamped_end_is_carried_by_the_clamp(volts):
    """A mass m exactly at the clamp adds m g to the clamp force and nothing to its
    couple (no lever arm), whether the strip next to it is lifted (300 V) or flat
    (30 V); the ground's share does not change."""
    m = 0.004
    bare = solve(ONE, [volts], clamp="left")
    eq = solve(ONE, [volts], clamp="left", masses=[(X0, m)])
    (r0,), (r,) = bare.clamp_reactions, eq.clamp_reactions
    assert r.force == pytest.approx(r0.force + m * G, rel=1e-12, abs=1e-15)
    assert r.moment == pytest.approx(r0.moment, rel=1e-12)
    assert eq.total_contact_force == pytest.approx(bare.total_contact_force, rel=1e-12)
    assert eq.force_balance_error < 1e-13 and eq.moment_balance_error < 1e-13


@pytest.mark.parametrize("volts", [10, 30, 50])
def test_flat_part_at_the_clamp(volts):
    """L_SUS < L: the strip lies flat from the clamp to x0 + L - L_SUS.

    On the flat part M = -EI kappa0 and the shear is zero (paper Sec. V-A): the ground
    carries q g there plus the point force q g L_SUS at lift-off, the clamp carries no
    force and only the couple -M(x0+) = EI kappa0 = q g L_SUS^2 / 2.
    """
    ls = lifted_length(volts)
    assert ls < L
    eq = solve(ONE, [volts], clamp="left")
    assert eq.success
    (r,) = eq.clamp_reactions
    kappa = GAMMA * volts
    assert r.force == pytest.approx(0.0, abs=1e-12 * Q * G * L)
    assert r.moment == pytest.approx(EI * kappa, rel=1e-12)
    assert r.moment == pytest.approx(Q * G * ls**2 / 2, rel=1e-10)
    assert r.bending_moment == pytest.approx(-EI * kappa, rel=1e-12)
    (flat,) = eq.contacts
    assert flat.x_end == pytest.approx(X0 + L - ls, abs=1e-9)
    assert flat.edge_forces[1] == pytest.approx(Q * G * ls, rel=1e-8)
    assert eq.force_balance_error < 1e-12 and eq.moment_balance_error < 1e-12


def test_three_actuators_clamped_both_with_flat_ends():
    """Paper Sec. III-B set-up (edges held flat), model voltages (v4, -v3, v4) with
    L_SUS < 3L: each end lies flat over (3L - L_SUS)/2 with M = -EI kappa4 and no shear,
    so each clamp carries no force and the couple -M(x0+) = EI kappa4 on the left,
    M(x1-) = -EI kappa4 on the right; the ground carries the whole weight."""
    robot = sub_robot([1, 2, 3])
    eq = solve(robot, model_voltages=[60, -100, 60], clamp="both", allow_out_of_rating=True)
    t = robot.table
    kappa4 = float(t.curvature_per_volt[0]) * 60
    couple = float(t.EI[0]) * kappa4
    left, right = eq.clamp_reactions
    assert eq.contacts[0].x_start == t.edges[0] and eq.contacts[-1].x_end == t.edges[-1]
    assert (left.side, right.side) == ("left", "right")
    assert abs(left.force) < 1e-15 and abs(right.force) < 1e-15
    assert left.moment == pytest.approx(couple, rel=1e-12)
    assert right.moment == pytest.approx(-couple, rel=1e-12)
    weight = G * float(np.sum(t.mass_per_length * np.diff(t.edges)))
    assert eq.total_contact_force == pytest.approx(weight, rel=1e-12)
    assert eq.moment_balance_error < 1e-13


def test_zero_gravity_clamp_curling_up_is_the_free_shape():
    """g = 0, 300 V: nothing loads the strip, y = kappa0 (x - x0)^2 / 2, no reactions."""
    eq = solve(ONE, [300], clamp="left", g=0)
    assert eq.success and eq.contacts == ()
    x = np.linspace(X0, X1, 11)
    assert eq.height(x) == pytest.approx(GAMMA * 300 * (x - X0) ** 2 / 2, rel=1e-12, abs=1e-15)
    (r,) = eq.clamp_reactions
    assert abs(r.force) < 1e-15 and abs(r.moment) < 1e-15


def test_zero_gravity_clamp_curling_down_is_a_propped_cantilever():
    """g = 0, -60 V (kappa0 < 0): the strip curls into the ground and rests on its tip.

    No load between clamp and tip, so M is linear and zero at the pinned tip:
    M = V (x - x1) with V the clamp force. y'' = kappa0 + M/EI with y(x0) = y'(x0) = 0
    and y(x1) = 0 gives kappa0 L^2/2 - V L^3/(3 EI) = 0, V = 3 EI kappa0 / (2 L):
    y = (kappa0 s^2 / 4)(s/L - 1) >= 0 (s = x - x0), tip force -V = -3 EI kappa0/(2L) > 0,
    clamp force V < 0 (it pulls), couple -M(x0+) = -V L... = 3 EI kappa0 / 2.
    """
    kappa = GAMMA * -60
    eq = solve(ONE, [-60], clamp="left", g=0)
    assert eq.success
    (tip,) = eq.contacts
    assert tip.kind == "tip" and tip.x_start == X1
    assert tip.force == pytest.approx(-3 * EI * kappa / (2 * L), rel=1e-9)
    (r,) = eq.clamp_reactions
    assert r.force == pytest.approx(3 * EI * kappa / (2 * L), rel=1e-9)
    assert r.moment == pytest.approx(3 * EI * kappa / 2, rel=1e-9)
    assert r.bending_moment == pytest.approx(-3 * EI * kappa / 2, rel=1e-9)
    s = np.linspace(0, L, 21)
    assert eq.height(X0 + s) == pytest.approx(kappa * s**2 / 4 * (s / L - 1), abs=1e-12 * L)
    assert eq.force_balance_error < 1e-12 and eq.moment_balance_error < 1e-12


def test_zero_gravity_clamp_five_actuators():
    """The paper robot clamped at its left end without gravity: the free shape
    y'' = kappa0 from y = y' = 0 at the clamp, integrated here piece by piece, stays
    above the ground (its slope after #3 is still positive), so nothing else acts."""
    eq = solve(PAPER, V_ON, clamp="left", g=0)
    assert eq.success and eq.contacts == ()
    kappa = PAPER.natural_curvature(V_ON)
    e = PAPER.table.edges
    y = yp = 0.0
    for k in range(5):
        h = e[k + 1] - e[k]
        y, yp = y + yp * h + kappa[k] * h * h / 2, yp + kappa[k] * h
        assert float(eq.height(e[k + 1])) == pytest.approx(y, rel=1e-10)
    assert all(abs(r.force) < 1e-15 and abs(r.moment) < 1e-15 for r in eq.clamp_reactions)


def test_zero_gravity_touch_points_either_side_of_a_junction():
    """g = 0, clamp left, #1 #2 curled down, 1 V on #3 (barely curled down), #4 curled up.

    Beyond the last contact P nothing loads the strip, so M = 0 and y'' = kappa0 there:
    P cannot lie on #3 (kappa0 < 0: the strip would curl into the ground), nor on the
    junction (y''(P-) = kappa3 < 0 again), so it lies just inside #4, with a second
    touch point on #3 before it: y'' integrates to zero between them while kappa4 is
    220 times |kappa3|, so P is within about 1/220 of their distance past the junction.
    An independent discretisation (the 1 mm QP) puts the ground force at the nodes
    0.045 and 0.050 m, 6.39 mN in all. The search used to cycle between a flat region
    and two points left of the junction."""
    from piezocrawl._beam import PieceTable
    from piezocrawl._qp import solve_qp

    volts = [-60.0, -56.853401254220145, 1.0, 128.78968464416323, -1.9]
    eq = solve(PAPER, volts, clamp="left", g=0)
    p1, p2 = eq.contacts
    junction = PAPER.table.edges[3]
    assert p1.kind == p2.kind == "point"
    assert 0.04 < p1.x_start < junction < p2.x_start < junction + (junction - p1.x_start) / 100
    t = PAPER.table
    kappa = PAPER.natural_curvature(volts)
    qp = solve_qp(
        PieceTable.build(t.edges, t.EI, kappa, t.mass_per_length, [], 0.0), True, False, 1e-3
    )
    assert p1.force + p2.force == pytest.approx(float(qp.force[1:].sum()), rel=1e-2)
    assert eq.height(eq.grid(20001)).min() >= -1e-15


# Clamped end actuator curled slightly down (kappa_e < 0) beside an actuator curled a
# little (kappa_n, 0 or small) and strongly curled ones beyond, zero gravity. These went
# uncertified: the first touch point was started at the deepest penetration of the
# clamped free shape, where its residual is stationary (see the test's docstring).
PROPPED_CASES = [
    # the property test's example, and with its masses and 1.5 V on #5
    ([-1.5, 0, 0, 352.25, 0], "left", []),
    (
        [-1.5, 0, 0, 352.2483359867879, 1.5],
        "left",
        [
            (-0.01793651628350651, 0.001),
            (-0.10354922067734804, 0.005),
            (-0.08788396564329234, 0.005),
        ],
    ),
    ([0, 352.25, 0, 0, -1.5], "right", []),  # mirrored
    # found by a clamped zero-gravity sweep (3000 random voltage sets)
    (
        [4.414248036437533, 335.10202082410285, 1.207149310937355, 1.0845563514521053, -36.58],
        "right",
        [],
    ),
    (
        [48.03034081522557, 234.72252001884988, 0.8671085222613325, 1.2476191403258055, -3.67],
        "right",
        [(0.1258842076925643, 0.005), (-0.19209970077586624, 0.02)],
    ),
    (
        [227.97343350443458, 110.38151488819784, 0.0, 1.796065188067585, -2.2478222288925105],
        "right",
        [(-0.12179513554773941, 0.005)],
    ),
    # one that a first attempt at the fix (bounds in the least-squares fallback) lost
    ([79.5780281420544, 0.0, -3.8970227367577377, 0.0, -3.294195668519285], "right", []),
]


@pytest.mark.parametrize("volts,clamp,masses", PROPPED_CASES)
def test_zero_gravity_propped_by_the_ground_beside_the_clamp(volts, clamp, masses):
    """g = 0, one end clamped flat, its actuator (length l) curled down, kappa_e < 0: the
    strip touches the ground once, at u = c from the clamp inside the neighbour (kappa_n).

    Beyond the touch point nothing loads the strip (no gravity; masses weigh nothing),
    so M = 0 there and M(c) = 0; between clamp and touch point M/EI = B (u - c).
    y(0) = y'(0) = 0 at the clamp and y(c) = y'(c) = 0 (a touch point is tangent):
        int_0^c y'' du = kappa_e l + kappa_n (c - l) - B c^2 / 2 = 0,
        int_0^c (c - u) y'' du = kappa_e (c l - l^2/2) + kappa_n (c - l)^2/2 - B c^3/3 = 0.
    Eliminating B: kappa_n c^2 + 2 l (kappa_n - kappa_e) c - 3 l^2 (kappa_n - kappa_e) = 0,
    so c = 3 l / 2 for a passive neighbour (the touch point 5 cm inside #2 or #4, whatever
    curls beyond it; past it the neighbour lies on the ground carrying nothing, which the
    solver may report as a flat out to the junction instead of a point: the same shape).
    The ground force is the jump of the shear, F = -EI B > 0, and the clamp pulls with -F.
    (A 1 mm finite-difference energy minimisation with the ground as a bound, run by
    hand on the 36.58 V case, touches only at 0.101..0.106 m and hovers 9 um above the
    #2/#3 junction: the one-touch-point topology is the right one.)
    """
    eq = solve(PAPER, volts, clamp=clamp, masses=masses, g=0.0)
    assert eq.success
    kappa = PAPER.natural_curvature(volts)
    t = PAPER.table
    ei = float(t.EI[0])
    lo, hi = (0, 1) if clamp == "left" else (4, 3)
    l = float(t.edges[lo + 1] - t.edges[lo])
    k_e, k_n = float(kappa[lo]), float(kappa[hi])
    if k_n == 0.0:
        c = 1.5 * l
    else:
        d = k_n - k_e
        c = (-2 * l * d + math.sqrt(4 * l * l * d * d + 12 * l * l * k_n * d)) / (2 * k_n)
    assert l < c < 2 * l  # the touch point lies in the neighbour, as assumed
    x_touch = float(t.edges[0]) + c if clamp == "left" else float(t.edges[-1]) - c
    force = -ei * 2 * (k_e * l + k_n * (c - l)) / c**2
    assert force > 0
    (contact,) = eq.contacts
    if contact.kind == "flat":
        # the same shape reported otherwise: on a passive neighbour (kappa_n = 0) past
        # the touch point M = 0 and y'' = 0, so the strip lies on the ground out to the
        # neighbour's far junction, carrying nothing; all of F acts at the touch point
        far = float(t.edges[lo + 2] if clamp == "left" else t.edges[hi])
        near_end, far_end = (1, 0) if clamp == "right" else (0, 1)
        edges = (contact.x_start, contact.x_end)
        assert k_n == 0.0
        assert edges[far_end] == pytest.approx(far, abs=1e-12)
        assert contact.distributed_force == pytest.approx(0.0, abs=1e-12 * force)
        assert contact.edge_forces[far_end] == pytest.approx(0.0, abs=1e-12 * force)
        assert contact.edge_forces[near_end] == pytest.approx(force, rel=1e-9)
        x_seen = edges[near_end]
    else:
        assert contact.kind == "point"
        x_seen = contact.x_start
    assert x_seen == pytest.approx(x_touch, abs=1e-12)
    assert contact.force == pytest.approx(force, rel=1e-9)
    (r,) = eq.clamp_reactions
    assert r.force == pytest.approx(-force, rel=1e-9)
    assert eq.height(eq.grid(20001)).min() >= -1e-15


def test_zero_gravity_propped_shape_and_free_end():
    """The property test's example in full: clamp left, #1 at -1.5 V, #4 at 352.25 V.

    With c = 3 l / 2 from the derivation above (kappa_n = 0), B = 2 kappa_e l / c^2 and
    M(0) = -EI B c, so between the clamp and the touch point (s = x - x0)
        y = (kappa_e + A) s^2/2 + B s^3/6 (s <= l),  k_e (l s - l^2/2) + A s^2/2 + B s^3/6,
    A = -B c. From the touch point to #4 the strip lies on the ground (y = 0, y'' = 0),
    then curls freely: the end rises kappa_4 l^2/2 + kappa_4 l^2 = 3 kappa_4 l^2 / 2.
    """
    volts = [-1.5, 0, 0, 352.25, 0]
    eq = solve(PAPER, volts, clamp="left", g=0.0)
    kappa = PAPER.natural_curvature(volts)
    e = PAPER.table.edges
    l, x0 = float(e[1] - e[0]), float(e[0])
    k_e, c = float(kappa[0]), 1.5 * l
    B = 2 * k_e * l / c**2
    A = -B * c
    s = np.linspace(0, c, 31)
    expected = np.where(
        s <= l,
        (k_e + A) * s**2 / 2 + B * s**3 / 6,
        k_e * (l * s - l * l / 2) + A * s**2 / 2 + B * s**3 / 6,
    )
    assert eq.height(x0 + s) == pytest.approx(expected, abs=1e-14)
    on_ground = np.linspace(x0 + c, float(e[3]), 21)
    assert np.abs(eq.height(on_ground)).max() <= 1e-14
    assert float(eq.height(e[-1])) == pytest.approx(1.5 * float(kappa[3]) * l * l, rel=1e-12)
    (r,) = eq.clamp_reactions
    assert r.bending_moment == pytest.approx(float(PAPER.table.EI[0]) * A, rel=1e-9)


def test_zero_gravity_overhang_curling_down_moves_the_touch_point_across_a_junction():
    """g = 0, clamp right, #5 and #4 curled down, #3 curled strongly up (P1 at -324 V).

    Left of the outermost touch point P nothing loads the strip, so M = 0 and
    y'' = kappa0 there: P cannot lie on #4 (kappa0 < 0, the overhang would curl into the
    ground at once), so it lies on #3, just left of the #3/#4 junction; a second touch
    point on #4 props the span between P and the clamp. An independent discretisation
    (the 2 mm QP) puts the ground force at 0.048 + 0.050 m and 0.110 m (a 1 mm
    finite-difference energy minimisation, run by hand: 0.049..0.050 and 0.108..0.111 m). The
    search used to add the second point and leave the first on #4, and failed.
    """
    from piezocrawl._beam import PieceTable
    from piezocrawl._qp import solve_qp

    volts = [-1.037279244374943, -0.5137396623595465, -323.76, -6.407338478759934, -38.64]
    eq = solve(PAPER, volts, clamp="right", g=0.0)
    assert eq.success
    p1, p2 = eq.contacts
    junction = PAPER.table.edges[3]
    assert p1.kind == p2.kind == "point"
    assert junction - 2e-3 < p1.x_start < junction < p2.x_start < PAPER.table.edges[4]
    t = PAPER.table
    kappa = PAPER.natural_curvature(volts)
    qp = solve_qp(
        PieceTable.build(t.edges, t.EI, kappa, t.mass_per_length, [], 0.0), False, True, 2e-3
    )
    near_p1 = (qp.nodes > junction - 0.01) & (qp.nodes < junction + 0.01)
    near_p2 = (qp.nodes > p2.x_start - 0.01) & (qp.nodes < p2.x_start + 0.01)
    assert p1.force == pytest.approx(float(qp.force[near_p1].sum()), rel=2e-2)
    assert p2.force == pytest.approx(float(qp.force[near_p2].sum()), rel=2e-2)
    x2 = float(np.sum(qp.force[near_p2] * qp.nodes[near_p2]) / qp.force[near_p2].sum())
    assert p2.x_start == pytest.approx(x2, abs=2e-3)
    assert eq.height(eq.grid(20001)).min() >= -1e-15


# ----------------------------------------------------------------- the cases
def test_clamped_paper_robot_reports_reactions_and_balances():
    """Issue #8 item 7: this returned success with no reactions and a balance error 0.08."""
    eq = solve(PAPER, V_ON, clamp="left")
    assert eq.success
    assert [r.side for r in eq.clamp_reactions] == ["left"]
    assert eq.force_balance_error < BALANCE_TOLERANCE
    assert eq.moment_balance_error < BALANCE_TOLERANCE


def test_reaction_moment_and_strip_moment_signs():
    """Issue #8 item 7: the reported moment was -M(x0+) but documented as M(x0+)."""
    eq = solve(PAPER, [300, 0, 0, 0, 0], clamp="left")
    (r,) = eq.clamp_reactions
    assert r.bending_moment == pytest.approx(float(eq.moment(r.position)), rel=1e-12)
    assert r.moment == -r.bending_moment
    assert eq.moment_balance_error < BALANCE_TOLERANCE
    eq = solve(PAPER, [0, 0, 0, 0, 300], clamp="right")
    (r,) = eq.clamp_reactions
    assert r.bending_moment == pytest.approx(float(eq.moment(r.position)), rel=1e-12)
    assert r.moment == r.bending_moment


def test_summary_has_clamp_reactions_in_si():
    eq = solve(ONE, [300], clamp="left")
    (d,) = eq.summary()["clamp_reactions"]
    assert d == {
        "side": "left",
        "position_m": X0,
        "force_N": eq.clamp_reactions[0].force,
        "moment_Nm": eq.clamp_reactions[0].moment,
        "bending_moment_Nm": eq.clamp_reactions[0].bending_moment,
    }
    assert eq.summary()["force_balance_error"] == eq.force_balance_error


# ----------------------------------------------------------------- the property test
def ground_loads(eq):
    """The ground's loads on the strip from the reported contacts and the robot's table:
    uniform loads (a, b, N/m) under flat parts and point forces (x, N, up > 0)."""
    t = eq.robot.table
    lo, hi = eq.x_range
    uniform, points = [], []
    for c in eq.contacts:
        if c.kind == "flat":
            # the ground under a flat part carries q g there, and any payload on it
            for k in range(len(t.EI)):
                a, b = max(c.x_start, t.edges[k]), min(c.x_end, t.edges[k + 1])
                if b > a:
                    uniform.append((a, b, eq.g * t.mass_per_length[k]))
            # (one strictly inside, or on a free end of the strip inside the flat part;
            # one at a lift-off point is in that edge force, one at a clamp the clamp's)
            on_flat = [
                (p, m)
                for p, m in eq.payloads
                if (c.x_start < p < c.x_end or (p in (lo, hi) and c.x_start <= p <= c.x_end))
                and not any(r.position == p for r in eq.clamp_reactions)
            ]
            points += [(p, eq.g * m) for p, m in on_flat]
            points += [(c.x_start, c.edge_forces[0]), (c.x_end, c.edge_forces[1])]
        else:
            points.append((c.x_start, c.force))
    return uniform, points


def loads_on_strip(eq):
    """Every load on the strip, from the reported contacts and clamp reactions and the
    robot's own table (not the library's balance functions): uniform loads
    (a, b, N/m), point forces (x, N, up > 0) and couples (x, N m, counterclockwise)."""
    t = eq.robot.table
    uniform, points = ground_loads(eq)
    uniform += [
        (t.edges[k], t.edges[k + 1], -eq.g * t.mass_per_length[k]) for k in range(len(t.EI))
    ]
    points += [(p, -eq.g * m) for p, m in eq.payloads]
    points += [(r.position, r.force) for r in eq.clamp_reactions]
    couples = [(r.position, r.moment) for r in eq.clamp_reactions]
    return uniform, points, couples


def independent_balance(eq):
    """Vertical force and moments about both ends of all loads, and their scales (sum
    of force magnitudes; that times the length)."""
    uniform, points, couples = loads_on_strip(eq)
    lo, hi = eq.x_range
    resultants = [(0.5 * (a + b), w * (b - a)) for a, b, w in uniform] + points
    fz = sum(f for _, f in resultants)
    moments = [
        sum(f * (x - ref) for x, f in resultants) + sum(c for _, c in couples) for ref in (lo, hi)
    ]
    mag = sum(abs(f) for _, f in resultants) + sum(abs(c) for _, c in couples) / (hi - lo)
    return fz, moments, mag, mag * (hi - lo)


def moment_from_the_left(eq, x):
    """Bending moment at a cut x from the free body left of it: a load F at x_i < x
    gives F (x - x_i), a counterclockwise couple C there gives -C (M'' = load, M jumps
    by -C at a couple, and nothing acts beyond the left end)."""
    uniform, points, couples = loads_on_strip(eq)
    m = 0.0
    for a, b, w in uniform:
        b = min(b, x)
        if b > a:
            m += w * (b - a) * (x - 0.5 * (a + b))
    m += sum(f * (x - xi) for xi, f in points if xi < x)
    m -= sum(c for xc, c in couples if xc < x)
    return m


mass_sets = st.lists(
    st.tuples(st.floats(-0.25, 0.25), st.sampled_from([0.001, 0.005, 0.02])), max_size=3
)


@solver_settings(160)
@given(
    volts=volt_sets(PAPER),
    masses=mass_sets,
    clamp=st.sampled_from(["left", "right", "both"]),
    g=st.sampled_from([0.0, 1.62, 9.8, 30.0]),
)
# derandomize=True fixes the seed, not the cases: Hypothesis also draws the literals of
# every loaded module, so the cases depend on which test files ran before. This one
# (uncertified once) failed only after tests/test_cli.py; it is now always run.
@example(
    volts=(-1.5, 0.0, 0.0, 352.2483359867879, 1.5),
    masses=[
        (-0.01793651628350651, 0.001),
        (-0.10354922067734804, 0.005),
        (-0.08788396564329234, 0.005),
    ],
    clamp="left",
    g=0.0,
)
def test_clamped_equilibrium_balances(volts, masses, clamp, g):
    eq = solve(PAPER, list(volts), masses=masses, clamp=clamp, g=g)
    assert eq.success
    sides = {"left": ["left"], "right": ["right"], "both": ["left", "right"]}[clamp]
    assert [r.side for r in eq.clamp_reactions] == sides
    fz, (m_lo, m_hi), f_scale, m_scale = independent_balance(eq)
    assert abs(fz) <= 1e-9 * f_scale + 1e-15
    assert abs(m_lo) <= 1e-9 * m_scale + 1e-15
    assert abs(m_hi) <= 1e-9 * m_scale + 1e-15
    assert eq.force_balance_error <= BALANCE_TOLERANCE
    assert eq.moment_balance_error <= BALANCE_TOLERANCE
    # the scales (ground only) and the clamps carry the weight between them
    weight = eq.g * (PAPER.strip_mass + sum(m for _, m in masses))
    held = eq.segment_contact_force.sum() + sum(r.force for r in eq.clamp_reactions)
    assert abs(held - weight) <= 1e-9 * f_scale + 1e-15
    lo, hi = eq.x_range
    # the reported loads also bend the strip into the reported shape: M at any cut,
    # from the free body left of it, is the solver's EI (y'' - kappa0)
    cuts = lo + (hi - lo) * np.array([0.013, 0.21, 0.37, 0.5003, 0.66, 0.81, 0.987])
    cuts = [x for x in cuts if all(abs(x - p) > 1e-9 for p, _ in loads_on_strip(eq)[1])]
    for x in cuts:
        assert moment_from_the_left(eq, x) == pytest.approx(
            float(eq.moment(x)), abs=1e-9 * m_scale + 1e-15
        )
    for r in eq.clamp_reactions:
        # held at y = y' = 0; the strip's moment there is the reported one
        assert abs(float(eq.height(r.position))) <= 1e-12
        assert abs(float(eq.slope(r.position))) <= 1e-9
        assert r.bending_moment == pytest.approx(float(eq.moment(r.position)), abs=1e-12)
        assert r.moment == (-r.bending_moment if r.side == "left" else r.bending_moment)
    assert eq.height(eq.grid(3001)).min() >= -1e-12
    assert all(c.force >= -1e-12 for c in eq.contacts)
    assert all(f >= -1e-12 for _, f in eq.point_forces())


@solver_settings(60)
@given(
    volts=volt_sets(PAPER),
    masses=mass_sets,
    clamp=st.sampled_from(["left", "right", "both"]),
    g=st.sampled_from([0.0, 9.8]),
    seed=st.integers(0, 2**31 - 1),
)
def test_clamped_equilibrium_is_the_energy_minimiser(volts, masses, clamp, g, seed):
    """Optimality of the convex problem with the clamp: every admissible perturbation
    (phi = phi' = 0 at a clamp, phi >= 0 where y = 0) raises the energy to first order,
    and dE[phi] is the work of the ground forces alone (integrating by parts, the clamp
    does no work on such a phi and the free ends carry no moment or shear)."""
    eq = solve(PAPER, list(volts), masses=masses, clamp=clamp, g=g)
    lo, hi = eq.x_range
    length = hi - lo
    rng = np.random.default_rng(seed)
    base = np.polynomial.Polynomial(rng.normal(size=7) / np.arange(1, 8) ** 2)
    s = np.polynomial.Polynomial([-lo / length, 1 / length])  # s = (x - lo) / L
    hold = np.polynomial.Polynomial([1.0])
    if clamp in ("left", "both"):
        hold = hold * s**2
    if clamp in ("right", "both"):
        hold = hold * (1 - s) ** 2
    # lift phi where the strip touches the ground so that it only moves up there
    touching = [np.linspace(c.x_start, c.x_end, 50) for c in eq.contacts]
    shift = max(0.0, -min((float(np.min(base(s(x)))) for x in touching), default=0.0))
    phi_poly = hold * (base(s) + shift)
    d2 = phi_poly.deriv(2)
    w = eq.g * (PAPER.strip_mass + sum(m for _, m in masses)) + abs(eq.total_contact_force)
    # dE holds int M phi'' (M up to max |EI kappa0|, phi'' ~ 1/L^2): without gravity its
    # round-off (1e-21 J at 1 V) is far above the clamp forces' share of the scale
    m0 = max(abs(m) for m in PAPER.table.EI * PAPER.natural_curvature(list(volts)))
    # ... floored at a nanovolt's moment: Hypothesis draws rated values such as 1e-300 V,
    # where EI kappa0 (~1e-309 N m) is subnormal and its products underflow, so dE
    # (1.8e-305 J there) carries no digits at the scale such a moment would set
    m0 = max(m0, max(abs(m) for m in PAPER.table.EI * PAPER.natural_curvature([1e-9] * 5)))
    clamp_force = max(abs(r.force) for r in eq.clamp_reactions)
    scale = max(w, 1e-3 * clamp_force, m0 / length**2) * length
    dE = first_variation(eq, phi_poly, d2)
    assert dE >= -1e-9 * scale
    uniform, points = ground_loads(eq)
    nodes, weights = np.polynomial.legendre.leggauss(8)
    work = sum(f * float(phi_poly(x)) for x, f in points)
    for a, b, wq in uniform:  # phi is a polynomial of degree <= 10: exact quadrature
        x = 0.5 * (b - a) * nodes + 0.5 * (a + b)
        work += wq * 0.5 * (b - a) * float(np.sum(weights * phi_poly(x)))
    assert dE == pytest.approx(work, rel=1e-9, abs=1e-9 * scale)


def _assert_clamped_as_asked(eq, clamp):
    """What a clamp means, read off the result: a reaction on each clamped side and
    y = y' = 0 at each clamped end (the shape's own polynomials, not the topology)."""
    sides = {"left": ["left"], "right": ["right"], "both": ["left", "right"]}[clamp]
    assert sorted(c.side for c in eq.clamp_reactions) == sides
    lo, hi = eq.x_range
    for side in sides:
        x = lo if side == "left" else hi
        assert abs(float(eq.height(x))) <= 1e-15
        assert abs(float(eq.slope(x))) <= 1e-12


def test_a_flat_reaching_a_clamped_end_keeps_the_clamp():
    """Found by review: the junction repair put a tip on the clamped end, the topology
    kept the tip instead of the clamp, and a later repair dropped the tip, so a
    clamp="right" solve came back certified with the right end free (y' = 0.025)."""
    eq = solve(PAPER, [-52.223, 237.148, -497.601, 151.413, 123.4],
               masses=[(0.15817929576565043, 0.0026165864040730053)], clamp="right")
    _assert_clamped_as_asked(eq, "right")


def test_a_warm_start_keeps_the_clamp():
    """The same defect from a warm start: an equilibrium clamped at the right, then a
    solve with other voltages and a mass started from it."""
    rng = np.random.default_rng(3)
    lo, hi = PAPER.voltage_ratings
    for _ in range(3):
        v0 = lo + (hi - lo) * rng.random(5)
        v1 = lo + (hi - lo) * rng.random(5)
        m = [(float(rng.uniform(-0.2, 0.2)), 2e-3)]
    e0 = solve(PAPER, v0, clamp="right")
    warm = solve(PAPER, v1, masses=m, clamp="right", initial=e0)
    _assert_clamped_as_asked(warm, "right")
    cold = solve(PAPER, v1, masses=m, clamp="right")
    assert [c.kind for c in warm.contacts] == [c.kind for c in cold.contacts]


def test_a_given_topology_without_the_clamp_is_solved_clamped():
    """A caller's predicted topology that leaves out the clamp: the problem's clamp
    still holds (the topology is only a start)."""
    from piezocrawl._beam import Feature

    free = solve(PAPER, [300, 300, 1000, 300, 300])
    eq = solve(PAPER, [300, 300, 1000, 300, 300], clamp="left",
               initial=[[Feature(f.kind, f.a, f.b) for f in free.topology]])
    _assert_clamped_as_asked(eq, "left")


@pytest.mark.parametrize("clamp", ["left", "right", "both"])
def test_every_clamped_solve_is_clamped(clamp):
    """Random voltages over the ratings with a payload, cold: the clamp always holds."""
    rng = np.random.default_rng({"left": 1, "right": 2, "both": 3}[clamp])
    lo, hi = PAPER.voltage_ratings
    for _ in range(40):
        v = lo + (hi - lo) * rng.random(5)
        m = [(float(rng.uniform(-0.25, 0.25)), float(rng.uniform(0, 5e-3)))]
        _assert_clamped_as_asked(solve(PAPER, v, masses=m, clamp=clamp), clamp)
