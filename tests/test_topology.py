"""Tests of the topology layer on its own: tolerances, checks, violations, repairs.

One physical situation per test on a hand-built piece table (whole-width values of
the paper's laminate: EI = 0.41641 N m x 25 mm, q = 1.46362 kg/m^2 x 25 mm), with
the expected value derived in the docstring from beam theory, never by calling the
function under test.
"""

import dataclasses
import math

import numpy as np
import pytest

from piezocrawl import _beam, load_robot, solve
from piezocrawl._beam import (
    FLAT,
    POINT,
    TIP,
    DegenerateTopology,
    Feature,
    NewtonFailure,
    PieceTable,
    residuals,
    solve_span,
    spans_of,
)
from piezocrawl._qp import QPResult
from piezocrawl._repair import repairs, reseat_bumps, speculative_repairs
from piezocrawl._topology import (
    BUMP_START_FRACTION,
    Tolerances,
    Violation,
    ViolationKind,
    bump_edges,
    bump_half_width,
    check,
    check_solved,
    detach_free_end,
)
from piezocrawl.equilibrium import STATUS_MESSAGES, SolveStatus

EI = 0.41641 * 0.025  # N m^2, whole width
Q = 1.46362 * 0.025  # kg/m
G = 9.8
L = 0.1
X0, X1 = -L / 2, L / 2


def table(kappa=(0.0,), g=G, edges=None):
    """A strip of length L cut into len(kappa) equal pieces."""
    n = len(kappa)
    edges = edges or [X0 + L * k / n for k in range(n + 1)]
    return PieceTable.build(edges, [EI] * n, list(kappa), [Q] * n, [], g)


def solved(tab, feats):
    return [solve_span(tab, *s) for s in spans_of(tab, feats)]


TOLERANCE_UNITS = {
    "m": {
        "length", "below", "close", "merge_gap", "close_repair_gap", "merge_within",
        "at_end", "beside", "neighbourhood", "flat_pad", "across_junction", "tip_flat",
        "scan_gap",
    },
    "N": {"force_scale", "pull"},
    "N m": {"moment_scale", "moment"},
    # absolute (m) or pure numbers: they must not move with the robot
    "fixed": {
        "same_position", "qp_force_noise", "qp_height_noise", "qp_height_floor", "bump_floor",
    },
}  # fmt: skip
"""The unit of every Tolerances field, from its docstring."""


@pytest.mark.parametrize("stretch, heavier", [(2.0, 1.0), (1.0, 3.0), (0.5, 7.0)])
def test_tolerances_scale_with_the_strip_and_the_weight(stretch, heavier):
    """The search must behave the same on a robot drawn at another scale: an uncurled
    strip (no curvature moment, so every moment scale is weight x length) stretched
    by s and loaded r times heavier has every length tolerance s times, every force
    tolerance r times and every moment tolerance r s times the original; the absolute
    and relative ones stay. Every field has a unit here, so a new one must say how it
    scales."""
    units = set().union(*TOLERANCE_UNITS.values())
    assert units == {f.name for f in dataclasses.fields(Tolerances)}
    w = Q * G * L
    base = Tolerances.for_table(table(), w)
    edges = [stretch * (X0 + L * k) for k in range(2)]
    scaled = Tolerances.for_table(table(edges=edges), heavier * w)
    # for_table fills the frozen fields at once: every field must be set
    assert set(vars(scaled)) == units
    factor = {"m": stretch, "N": heavier, "N m": heavier * stretch, "fixed": 1.0}
    for unit, names in TOLERANCE_UNITS.items():
        for name in names:
            assert getattr(scaled, name) == pytest.approx(
                factor[unit] * getattr(base, name), rel=1e-14
            ), name


def test_tolerances_without_gravity_use_the_curvature_moment():
    """g = 0, curl kappa: nothing weighs, so the moment scale is EI |kappa| and the force
    scale the force that moment makes over the length, EI |kappa| / L."""
    k = 0.3
    tab = table((k,), g=0.0)
    tol = Tolerances.for_table(tab, 0.0)
    assert tol.moment_scale == pytest.approx(EI * k, rel=1e-15)
    assert tol.force_scale == pytest.approx(EI * k / L, rel=1e-15)


def test_pinned_ends_only_sag_below_the_ground_at_the_centre():
    """A straight strip resting on its two tips only: a simply supported beam under
    q g, which sags below the ground by 5 q g L^4 / (384 EI) at its middle. The check
    reports exactly that: a BELOW violation at x = 0 of that depth."""
    tab = table()
    feats = [Feature(TIP, X0, X0), Feature(TIP, X1, X1)]
    tol = Tolerances.for_table(tab, Q * G * L)
    result = check(tab, feats, solved(tab, feats), tol)
    (below,) = [v for v in result.violations if v.kind == ViolationKind.BELOW]
    assert below.x == pytest.approx(0.0, abs=1e-9 * L)
    assert below.value == pytest.approx(-5 * Q * G * L**4 / (384 * EI), rel=1e-9)
    assert result.min_height == below.value
    # the tips carry half the weight each (statics of a simply supported beam)
    assert result.min_point_force == pytest.approx(Q * G * L / 2, rel=1e-12)


def test_curled_strip_on_three_supports_pulls_at_its_tips():
    """A concave-up strip (kappa0 > 0) pinned at both tips and touching at its middle.

    With y = 0 at both ends, the middle force R satisfies y(0) = 0:
    R L^3 / (48 EI) - 5 w L^4 / (384 EI) - kappa0 L^2 / 8 = 0 (w = q g), so
    R = 5 w L / 8 + 6 EI kappa0 / L and each tip carries (w L - R) / 2 =
    3 w L / 16 - 3 EI kappa0 / L: a pull once kappa0 > w L^2 / (16 EI). At twice that
    curvature the check must report PULL at both tips with that force.
    """
    w = Q * G
    k = 2 * w * L**2 / (16 * EI)
    tab = table((k, k))
    feats = [Feature(TIP, X0, X0), Feature(POINT, 0.0, 0.0), Feature(TIP, X1, X1)]
    tol = Tolerances.for_table(tab, w * L)
    result = check(tab, feats, solved(tab, feats), tol)
    pulls = sorted(
        (v for v in result.violations if v.kind == ViolationKind.PULL), key=lambda v: v.x
    )
    expected = 3 * w * L / 16 - 3 * EI * k / L
    assert expected < 0
    assert [v.x for v in pulls] == [X0, X1]
    for v in pulls:
        assert v.value == pytest.approx(expected, rel=1e-9)


def test_flat_over_a_junction_and_a_curled_free_end():
    """Left half uncurled, right half curled (kappa0 = k), the whole strip lying flat.
    A flat region has M = -EI kappa0, which jumps from 0 to -EI k at x = 0 (the
    ground cannot apply a point moment: JUNCTION at 0), and at the free right end M
    must be 0 but is -EI k (FLAT_END at x1 with value -EI k). The uncurled left end
    may lie flat (no violation there)."""
    k = 0.5
    tab = table((0.0, k))
    feats = [Feature(FLAT, X0, X1)]
    tol = Tolerances.for_table(tab, Q * G * L)
    result = check(tab, feats, [], tol)
    kinds = {(v.kind, v.x) for v in result.violations}
    assert kinds == {(ViolationKind.JUNCTION, 0.0), (ViolationKind.FLAT_END, X1)}
    (end,) = [v for v in result.violations if v.kind == ViolationKind.FLAT_END]
    assert end.value == pytest.approx(-EI * k, rel=1e-15)


def test_two_contacts_a_hair_apart_are_one():
    """Two touch points 1e-8 L apart (below the 1e-6 L that separates contacts): CLOSE,
    at the first one's position, its value the gap."""
    tab = table()
    gap = 1e-8 * L
    feats = [Feature(TIP, X0, X0), Feature(POINT, 0.0, 0.0), Feature(POINT, gap, gap)]
    feats.append(Feature(TIP, X1, X1))
    tol = Tolerances.for_table(tab, Q * G * L)
    result = check(tab, feats, solved(tab, feats), tol)
    (close,) = [v for v in result.violations if v.kind == ViolationKind.CLOSE]
    assert close.x == 0.0
    assert close.value == pytest.approx(gap, rel=1e-12)


@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("gap_in_l, close", [(1e-8, True), (5e-7, True), (2e-6, False)])
def test_a_contact_a_hair_short_of_a_clamp_is_close(gap_in_l, close, side):
    """A strip clamped at its left end with a touch point ``gap`` from the clamp: below
    the 1e-6 L that separates contacts it is CLOSE (at the clamp, its value the gap:
    the touch point is the clamp's own contact, #4132 of issue #10 certified a flat
    1.8e-7 m short of a clamp with a 0.18 um suspended stretch), above it not; the
    compiled twin (``_certify._violations``) counts the same. A flat reaching the clamp
    itself (gap 0) is not close."""
    from piezocrawl._beam import CLAMPED
    from piezocrawl._certify import _violations
    from piezocrawl._kernel import K_CLAMP, K_POINT, K_TIP, unpack_table

    tab = table()
    gap = gap_in_l * L
    at = X0 if side == "left" else X1
    point = X0 + gap if side == "left" else X1 - gap
    feats = [Feature(CLAMPED, X0, X0), Feature(POINT, point, point), Feature(TIP, X1, X1)]
    if side == "right":
        feats = [Feature(TIP, X0, X0), Feature(POINT, point, point), Feature(CLAMPED, X1, X1)]
    tol = Tolerances.for_table(tab, Q * G * L)
    # the contacts' positions alone decide: no solution needed (its lowest point at 0)
    found = check_solved(tab, feats, None, (0.0, 0.0), [], [], tol).violations
    closes = [v for v in found if v.kind == ViolationKind.CLOSE]
    expected = [(at, pytest.approx(gap, rel=1e-6))] if close else []
    assert [(v.x, v.value) for v in closes] == expected
    kinds = np.array([K_CLAMP, K_POINT, K_TIP] if side == "left" else [K_TIP, K_POINT, K_CLAMP])
    fa = np.array([f.a for f in feats])
    fb = np.array([f.b for f in feats])
    cert = np.array([tol.below, tol.close, tol.pull, tol.moment])
    count = _violations(unpack_table(tab.kernel_table), kinds, fa, fb, 0.0,
                        np.zeros((0, 2)), cert, np.array([side == "left", side == "right"]))
    assert count == (1 if close else 0)
    flat = [Feature(CLAMPED, X0, X0), Feature(FLAT, X0, X0 + 0.01), Feature(TIP, X1, X1)]
    found = check_solved(tab, flat, None, (0.0, 0.0), [], [], tol).violations
    assert not [v for v in found if v.kind == ViolationKind.CLOSE]


def test_repairs_of_a_penetration_at_an_end_and_a_pulling_tip():
    """The strip dipping below the ground at its left end is repaired by a tip there;
    a tip that pulls is removed (the ground can only push)."""
    tab = table()
    tol = Tolerances.for_table(tab, Q * G * L)
    feats = [Feature(POINT, 0.0, 0.0)]
    (fix,) = repairs(feats, Violation(ViolationKind.BELOW, X0, -1e-6), tab, tol)
    assert fix == [Feature(TIP, X0, X0), Feature(POINT, 0.0, 0.0)]
    feats = [Feature(TIP, X0, X0), Feature(POINT, 0.0, 0.0)]
    (fix,) = repairs(feats, Violation(ViolationKind.PULL, X0, -1e-3), tab, tol)
    assert fix == [Feature(POINT, 0.0, 0.0)]


@pytest.mark.parametrize("k", [0.05, 0.5, 5.0])
def test_bump_start_lies_inside_the_exact_bump(k):
    """The search starts a junction bump at the half-width bump_half_width gives; Newton
    only moves the edges out from a start inside the bump. Between two flat regions
    the exact bump reaches a = 1.038 l into the uncurled side and b = 0.278 l into the
    curled one, l = sqrt(2 dM / (q g)) with dM = EI k (:func:`_bump_extent`), so the
    start must be shorter than b l, on a junction curled either way round, for any
    curvature."""
    a, b, _ = _bump_extent()
    ell = math.sqrt(2 * EI * k / (Q * G))
    for kappa in ((0.0, k), (k, 0.0)):
        width = bump_half_width(table(kappa), 0.0)
        assert 0.0 < width < min(a, b) * ell


def test_detached_free_end_lifts_over_the_length_gravity_needs():
    """A flat region ending at a free right end curled up (kappa0 = k > 0) lifts off
    over d with q g d^2 / 2 = EI k (no end mass): the free end's zero moment must be
    built up to the flat's -EI k by the overhang's weight. No tip: the end curls up.
    k = 0.01 /m gives d = sqrt(2 EI k / (q g)) = 24 mm, short of the flat's 90 mm."""
    k = 0.01
    tab = table((k,))
    feats = detach_free_end(tab, Feature(FLAT, X0 + 0.01, X1))
    d = math.sqrt(2 * EI * k / (Q * G))
    assert [f.kind for f in feats] == [FLAT]
    assert feats[0].b == pytest.approx(X1 - d, rel=1e-12)


def test_a_concave_down_end_with_a_tip_mass_lifts_behind_its_tip():
    """A flat region ending at a free left end curled down (kappa0 = -k) keeps its tip on
    the ground and lifts between the tip and the flat: with Mf = EI k the span is
    S = 2 sqrt(Mf / (q g)) (M(s) = N s - q g s^2 / 2 = Mf at S, and y(tip) = 0 gives
    N S / 3 - q g S^2 / 8 = Mf / 2, so q g S^2 / 24 = Mf / 6). A mass on the tip is
    carried by the ground there and leaves S alone; the old start (the overhang a
    5 g tip mass needs, Mf / (m g) = 0.2 um) was inside the merge gap, so the repair
    merged back into the flat it came from. Newton from the new start moves nothing
    and the check passes."""
    k = 1e-4
    base = table((-k,))
    tab = PieceTable.build(list(base.x), [EI], [-k], [Q], [(X0, 0.005)], G)
    feats = detach_free_end(tab, Feature(FLAT, X0, X1), "left")
    feats = feats[:1] + detach_free_end(tab, feats[1], "right")
    s = 2 * math.sqrt(EI * k / (Q * G))
    assert [f.kind for f in feats] == [TIP, FLAT, TIP]
    assert feats[1].a == pytest.approx(X0 + s, rel=1e-12)  # the tip mass changes nothing
    assert feats[1].b == pytest.approx(X1 - s, rel=1e-12)
    tol = Tolerances.for_table(tab, (Q * L + 0.005) * G)
    out, spans, _ = _beam.newton(tab, feats, scale=tol.moment_scale)
    assert (out[1].a, out[1].b) == (pytest.approx(X0 + s, rel=1e-9), pytest.approx(X1 - s))
    assert check(tab, out, spans, tol).violations == []


def test_a_flat_edge_within_newtons_gap_of_an_end_is_at_the_end():
    """Newton keeps positions NEWTON_GAP L (1e-9 L = 0.1 nm here) from the ends and from
    each other; a flat edge closer than that to an end is at the end (else a Newton
    step could put it there, where its equation vanishes). Farther ones are kept."""
    from piezocrawl._topology import normalize

    tab = table()
    gap = _beam.NEWTON_GAP * L
    feats = normalize(tab, [Feature(FLAT, X0 + 0.5 * gap, X1 - 0.5 * gap)], 1e-6 * L)
    assert feats == [Feature(FLAT, X0, X1)]
    feats = normalize(tab, [Feature(FLAT, X0 + 2 * gap, X1 - 2 * gap)], 1e-6 * L)
    assert feats == [Feature(FLAT, X0 + 2 * gap, X1 - 2 * gap)]


def test_bump_edges_are_the_exact_bump_either_way_round():
    """bump_edges puts a junction bump at its exact edges, l = sqrt(2 dM / (q g)):
    a = 1.038 l into the side of smaller kappa0, b = 0.278 l into the other
    (:func:`_bump_extent`, solved here apart from the package)."""
    a, b, _ = _bump_extent()
    k = 0.3
    ell = math.sqrt(2 * EI * k / (Q * G))
    left, right = bump_edges(table((0.0, k)), 0.0)
    assert (left, right) == (pytest.approx(a * ell, rel=1e-7), pytest.approx(b * ell, rel=1e-7))
    left, right = bump_edges(table((k, 0.0)), 0.0)
    assert (left, right) == (pytest.approx(b * ell, rel=1e-7), pytest.approx(a * ell, rel=1e-7))
    # shifting both sides' kappa0 changes nothing: only the jump and its sign matter
    left, right = bump_edges(table((-1.0, -1.0 + k)), 0.0)
    assert (left, right) == (pytest.approx(a * ell, rel=1e-7), pytest.approx(b * ell, rel=1e-7))


@pytest.mark.parametrize("k", [1e-7, 1e-5, 1e-4])
def test_a_bump_reseated_at_its_edges_solves_at_once(k):
    """Two flats either side of a junction with a bump three times too wide (a coarse
    QP mesh proposes wider ones): Newton on a sub-volt bump (k = 1e-7 /m: l = 0.04 mm, heights of
    1e-16 m) may not converge from there. reseat_bumps moves both edges to the exact
    bump (:func:`_bump_extent`); from there Newton needs at most a step or two and the
    check passes. A topology without a bump to move is left alone (None)."""
    a, b, _ = _bump_extent()
    tab = table((0.0, k))
    ell = math.sqrt(2 * EI * k / (Q * G))
    tol = Tolerances.for_table(tab, Q * G * L)
    wide = [Feature(FLAT, X0, -3 * a * ell), Feature(FLAT, 3 * b * ell, X1)]
    # the curled right end (kappa0 = k > 0) lifts off: its flat stops short of it
    lift = math.sqrt(2 * EI * k / (Q * G))
    wide[1] = Feature(FLAT, wide[1].a, X1 - lift)
    moved = reseat_bumps(tab, wide, tol)
    assert moved[0].b == pytest.approx(-a * ell, rel=1e-7)
    assert moved[1].a == pytest.approx(b * ell, rel=1e-7)
    out, spans, it = _beam.newton(tab, moved, scale=tol.moment_scale)
    assert it <= 2
    assert check(tab, out, spans, tol).violations == []
    assert reseat_bumps(tab, out, tol) is None


def test_a_chain_of_touch_points_is_guessed_as_one_flat():
    """A penetration between two of three consecutive touch points is guessed as the
    flat the chain converges to: from the first point to the last, cut at the junction
    inside it at the bump's exact edges (a = 1.038 l into the uncurled side, b = 0.278 l
    into the curled one, :func:`_bump_extent`). Two points, or another violation, give
    no guess."""
    a, b, _ = _bump_extent()
    k = 1e-5
    tab = table((0.0, k))
    ell = math.sqrt(2 * EI * k / (Q * G))
    tol = Tolerances.for_table(tab, Q * G * L)
    pts = [Feature(POINT, x, x) for x in (-0.04, -0.02, 0.03)]
    below = Violation(ViolationKind.BELOW, -0.01, -1e-9)
    (guess,) = speculative_repairs(pts, below, tab, tol)
    assert [f.kind for f in guess] == [FLAT, FLAT]
    assert guess[0].a == -0.04 and guess[1].b == 0.03
    assert guess[0].b == pytest.approx(-a * ell, rel=1e-7)
    assert guess[1].a == pytest.approx(b * ell, rel=1e-7)
    assert speculative_repairs(pts[1:], below, tab, tol) == []
    pull = Violation(ViolationKind.PULL, -0.02, -1e-3)
    assert speculative_repairs(pts, pull, tab, tol) == []


def test_a_search_skips_what_an_earlier_start_tried():
    """search(seen=...) shares the record of tried topologies between the starts of a
    solve: a start whose topology is in it is a cycle at once (nothing tried), and a
    search adds what it tries. A uniform strip curled up (kappa0 = k) lies on its
    centre, the start here (one touch point at 0, by symmetry)."""
    from piezocrawl._search import SearchFailure, _signature, search
    from piezocrawl._topology import normalize

    tab = table((0.5,))
    tol = Tolerances.for_table(tab, Q * G * L)
    start = normalize(tab, [Feature(POINT, 0.0, 0.0)], tol.merge_gap)
    seen = {_signature(start)}
    with pytest.raises(SearchFailure) as failure:
        search(tab, start, tol, seen=seen)
    assert failure.value.tried == 0 and "cycles" in str(failure.value)
    fresh: set = set()
    sol = search(tab, start, tol, seen=fresh)
    tried = [k for k in fresh if k[0] != "near"]  # beside each, its near keys
    assert _signature(start) in fresh and sol.topologies_tried == len(tried)


def test_a_topology_tried_again_within_round_off_is_a_cycle():
    """The search recognises a topology it already tried by its kinds and positions to
    0.1 um (absolute): a repair that moves a touch point by 10 nm (far below the
    1e-6 L = 100 nm that separates contacts, far above round-off) leads back to the
    same topology; one that moves it by 1 um, or changes a kind, does not."""
    from piezocrawl._search import _signature

    def key(x, kind=POINT):
        return _signature([Feature(TIP, X0, X0), Feature(kind, x, x)])

    x = 0.0123
    assert key(x + 1e-8) == key(x)
    assert key(x + 1e-6) != key(x)
    assert key(x, TIP) != key(x)


def test_a_topology_a_few_um_from_one_tried_is_a_cycle():
    """Beside the exact key, the search keeps two keys rounded to 10 um (on grids half a
    cell apart): a touch point re-seated up to 5 um along, with the same kinds, is
    always caught by one of them (repairs that cycle move their points by 1-50 um each
    round); one moved by 30 um, or of another kind, is not."""
    from piezocrawl._search import _near_signatures

    def keys(x, kind=POINT):
        return set(_near_signatures([Feature(TIP, X0, X0), Feature(kind, x, x)]))

    for x in np.linspace(0.0123, 0.0124, 41):
        assert keys(x) & keys(x + 4.9e-6)
        assert not keys(x) & keys(x + 3e-5)
        assert not keys(x) & keys(x, TIP)


def test_a_strip_lying_flat_passes_every_check():
    """An uncurled strip lying flat along its whole length is an equilibrium: M = 0 =
    -EI kappa0 everywhere, y = 0, and the ground carries the weight as the density
    q g, with no point force. The check finds no violation, lowest height 0 and no
    point force; the same strip curled (kappa0 = k) cannot lie flat: FLAT_END at both
    free ends with M = -EI k."""
    tab = table()
    tol = Tolerances.for_table(tab, Q * G * L)
    result = check(tab, [Feature(FLAT, X0, X1)], [], tol)
    assert result.violations == []
    assert result.min_height == 0.0 and result.min_point_force is None
    k = 0.2
    curled = table((k,))
    result = check(curled, [Feature(FLAT, X0, X1)], [], tol)
    assert sorted((v.kind, v.x) for v in result.violations) == [
        (ViolationKind.FLAT_END, X0),
        (ViolationKind.FLAT_END, X1),
    ]
    for v in result.violations:
        assert v.value == pytest.approx(-EI * k, rel=1e-15)


def test_qp_status_outcomes():
    """Clarabel's statuses map onto solved / inaccurate / failed."""

    def outcome(status):
        r = QPResult(None, None, None, status)
        return r.solved, r.inaccurate, r.failed

    assert outcome("Solved") == (True, False, False)
    assert outcome("AlmostSolved") == (False, True, False)
    assert outcome("NumericalError") == (False, False, True)


def test_status_and_certificate_of_the_paper_case():
    """The paper's five-actuator case rests on two symmetric touch points, each
    carrying half the weight (statics): the certificate's smallest point force is
    W / 2 with W = g x (strip mass), its lowest height 0 to round-off; status 0."""
    robot = load_robot("paper")
    eq = solve(robot, [300, 300, 1000, 300, 300])
    t = robot.table
    weight = eq.g * sum(
        m * (b - a) for m, a, b in zip(t.mass_per_length, t.edges[:-1], t.edges[1:], strict=True)
    )
    assert eq.status == SolveStatus.CERTIFIED and eq.success
    assert eq.message == STATUS_MESSAGES[SolveStatus.CERTIFIED]
    assert eq.certificate.min_point_force_N == pytest.approx(weight / 2, rel=1e-9)
    assert abs(eq.certificate.min_height_m) <= 1e-12
    assert eq.topologies_tried >= 1 and eq.nit == eq.iterations
    summary = eq.summary()
    assert summary["status"] == 0
    assert summary["certificate"]["min_point_force_N"] == eq.certificate.min_point_force_N


def test_status_of_the_rest_position_without_gravity():
    """g = 0 and no clamp: the rest position (status 4, a success), forces all zero."""
    eq = solve(load_robot("paper"), [300, 300, 1000, 300, 300], g=0)
    assert eq.success and eq.status == SolveStatus.REST_WITHOUT_GRAVITY
    assert all(c.force == 0.0 for c in eq.contacts)


def test_a_contact_on_a_free_end_and_unbalanced_spans_are_typed_failures():
    """A touch point exactly on the free left end leaves no span ending there (no
    moment continuity to write: it should have been a tip), and a strip free at both
    ends with nothing under it cannot be in equilibrium: both are a
    DegenerateTopology, a NewtonFailure the search handles and a ValueError as
    before."""
    tab = table()
    with pytest.raises(DegenerateTopology):
        residuals(tab, [Feature(POINT, X0, X0), Feature(POINT, 0.0, 0.0)])
    with pytest.raises(DegenerateTopology) as info:
        solve_span(tab, X0, X1, "free", "free")
    assert isinstance(info.value, ValueError) and isinstance(info.value, NewtonFailure)


def test_a_programming_error_in_the_kernel_is_not_another_topology(monkeypatch):
    """Only the numerics' own failures mean "try another topology": a KeyError from a
    bug in the kernel must reach the caller, not become NoEquilibriumError (the search
    used to catch KeyError and ValueError with its numerical failures). Newton itself
    is broken here: with the compiled path it no longer calls the Python residuals."""

    def broken(*args, **kwargs):
        raise KeyError("a bug")

    monkeypatch.setattr(_beam, "newton", broken)
    with pytest.raises(KeyError, match="a bug"):
        solve(load_robot("paper"), [300, 300, 1000, 300, 300])


def _uncertifiable(monkeypatch, what):
    """Solve the paper case with one part of the search made to fail."""
    import warnings

    import piezocrawl._search as search_module
    import piezocrawl.solver as solver_module

    if what == "balance":  # no balance error can be below a negative tolerance
        monkeypatch.setattr(solver_module, "BALANCE_TOLERANCE", -1.0)
    elif what == "newton":

        def fail(*args, **kwargs):
            raise _beam.NoConvergence("made to fail")

        monkeypatch.setattr(_beam, "newton", fail)
        monkeypatch.setattr(_beam, "solve_bounded", fail)
    else:  # every exact solution dips 1 m below the ground: no repair can fix that
        real = search_module.check

        def below(tab, features, spans, tol):
            found = real(tab, features, spans, tol)
            v = Violation(ViolationKind.BELOW, 0.0, -1.0)
            return type(found)([v], found.pieces, found.shape, -1.0, found.min_point_force)

        monkeypatch.setattr(search_module, "check", below)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return solve(load_robot("paper"), [300, 300, 1000, 300, 300], raise_on_failure=False)


@pytest.mark.parametrize(
    "what, status",
    [
        ("balance", SolveStatus.BALANCE),
        ("checks", SolveStatus.COMPLEMENTARITY),
        ("newton", SolveStatus.NO_CONVERGENCE),
    ],
)
def test_failure_status_says_which_stage_failed(monkeypatch, what, status):
    """A failure's status names the furthest stage reached: an exact, checked solution
    whose balance fails (1); exact solutions that never pass the checks (2); Newton
    converging on no topology (3). success is False and the search's work is counted."""
    eq = _uncertifiable(monkeypatch, what)
    assert not eq.success
    assert eq.status == status
    assert eq.topologies_tried >= 1
    assert eq.message.startswith(STATUS_MESSAGES[status])
    assert "could not certify an equilibrium from any start" in eq.message


def _bump_extent():
    """(a, b, L) of the bump at a junction between two flat regions, in units of
    l = sqrt(2 dM / (q g)), derived apart from the solver.

    Left of the junction kappa0 = 0 (flat moment 0), right kappa0 = k (flat moment
    -EI k = -dM); the bump spans [-a, b]. There M'' = -q g, so with s = x + a,
    M = V s - q g s^2 / 2 (M(-a) = 0), and M(b) = -EI k. The strip leaves and rejoins
    the ground flat, y = y' = 0 at both edges: int y'' = 0 and int s y'' = 0 with
    y'' = kappa0 + M / EI. In units EI = q g = 1, k = 1/2 (so l = 1):
      V L - L^2 / 2 + 1/2 = 0,  b / 2 + V L^2 / 2 - L^3 / 6 = 0,
      (L^2 - a^2) / 4 + V L^3 / 3 - L^4 / 8 = 0,  L = a + b.
    """
    from scipy.optimize import least_squares

    def eqs(p):
        V, a, b = p
        L = a + b
        return [
            V * L - L**2 / 2 + 0.5,
            0.5 * b + V * L**2 / 2 - L**3 / 6,
            0.5 * (L**2 - a**2) / 2 + V * L**3 / 3 - L**4 / 8,
        ]

    sol = least_squares(eqs, [0.3, 1.0, 0.3], bounds=([-10, 0.05, 0.05], [10, 10, 10]))
    sol = least_squares(eqs, sol.x, xtol=1e-15, ftol=1e-15, gtol=1e-15)
    _, a, b = sol.x
    assert max(abs(r) for r in sol.fun) < 1e-12
    return a, b, a + b


def test_junction_bump_matches_its_closed_conditions():
    """The paper strip with 5 V on actuator #2 only lies flat except for a bump at each
    junction of #2 (-150 mm and -50 mm). Each bump's edges sit where the three
    conditions of :func:`_bump_extent` put them: a = 1.038 l on the uncurled side,
    b = 0.278 l on the curled side (l = sqrt(2 EI kappa0 / (q g))). The search's
    start, BUMP_START_FRACTION l either side, lies inside the bump on both sides."""
    robot = load_robot("paper")
    eq = solve(robot, [0, 5, 0, 0, 0])
    t = robot.table
    kappa = robot.natural_curvature([0, 5, 0, 0, 0])
    seg = int(np.argmax(np.abs(kappa)))
    ell = math.sqrt(2 * t.EI[seg] * kappa[seg] / (t.mass_per_length[seg] * eq.g))
    a, b, _ = _bump_extent()
    flats = [c for c in eq.contacts if c.kind == "flat"]
    for xj, uncurled_left in ((t.edges[seg], True), (t.edges[seg + 1], False)):
        left = max(c.x_end for c in flats if c.x_end < xj)
        right = min(c.x_start for c in flats if c.x_start > xj)
        lo, hi = (a, b) if uncurled_left else (b, a)
        assert xj - left == pytest.approx(lo * ell, rel=1e-6)
        assert right - xj == pytest.approx(hi * ell, rel=1e-6)
        assert BUMP_START_FRACTION < min(a, b)


def test_later_starts_do_not_repeat_the_earlier_starts_topologies(monkeypatch):
    """A 9-actuator paper strip with sub-volt and large voltages side by side and a
    tip mass (stress_solve.py, seed 0, #48): the coarse QP's start spends its budget,
    and the later starts led back to its topologies (105 tried in all, 51 of them a
    second time, when each start kept its own record). The cold starts share one
    record (solver._search_starts), so a topology is solved twice in one solve only
    if it was first a speculative guess, which stays unrecorded by design: at most
    SPECULATIVE_TRIES per start, of the four cold starts (three QPs, the rest)."""
    from piezocrawl import _search

    tried: list[tuple] = []
    solve_topology = _search._solve_topology

    def recording(tab, features, *args):
        tried.append(_search._signature(features))
        return solve_topology(tab, features, *args)

    monkeypatch.setattr(_search, "_solve_topology", recording)
    robot = load_robot("paper").with_segments([2, 0, 4, 0, 2, 2, 0, 4, 2])
    volts = [280.6857741663032, 0.0, -0.9980624066206679, 0.24693577244897436,
             179.09392739316445, -2.8302410817497794, 230.54024648395148,
             5.1181739874460925, -40.867127932942424]
    eq = solve(robot, volts, masses=[(0.45, 0.00260226678672121)])
    assert eq.success
    assert len(tried) > 1
    assert len(tried) - len(set(tried)) <= 4 * _search.SPECULATIVE_TRIES


def test_a_flat_over_a_junction_is_cut_before_nanometre_dips_beside_it():
    """A datasheet strip clamped on the left, at -3.5 V and -75 mV, lying nearly flat
    (stress_solve.py, seed 0, #208): the first exact solution has two flat regions
    each over a junction, and a dip of 1 nm between them. Repaired first, the dip came
    back a few mm away with every new touch point or flat (65 topologies, 2.6 s);
    cut at the junctions after JUNCTION_PATIENCE rounds, the flats end at the bumps'
    edges and the solution is certified in 5."""
    robot = load_robot("datasheet").with_segments([1, 1, 4, 0])
    volts = [-3.548472165718257, 0.0, -0.07488457553139272, 0.0]
    eq = solve(robot, volts, masses=[(-0.1669208074056127, 0.005747179093268808)],
               clamp="left")
    assert eq.success
    assert eq.topologies_tried <= 10


def test_a_search_gives_up_the_fallback_after_it_failed_twice(monkeypatch):
    """A 6-actuator paper strip with three masses (stress_solve.py, seed 0, #639): the
    coarse QP's start met one topology after another where Newton and then the
    bounded least-squares fallback failed, the next alternatives near copies of the
    last (bumps re-seated, contacts merged), six failed fallbacks at ~80 ms each in
    one search. Past FALLBACK_FAILURES a search tries Newton alone; the solve is
    still certified (by a later start)."""
    import piezocrawl.solver as solver_module
    from piezocrawl import _search

    failed_per_search: list[int] = []
    bounded, search = _beam.solve_bounded, _search.search

    def counting_bounded(*args, **kwargs):
        try:
            return bounded(*args, **kwargs)
        except _search.NUMERIC_FAILURES:
            failed_per_search[-1] += 1
            raise

    def counting_search(*args, **kwargs):
        failed_per_search.append(0)
        return search(*args, **kwargs)

    monkeypatch.setattr(_beam, "solve_bounded", counting_bounded)
    monkeypatch.setattr(solver_module, "search", counting_search)
    robot = load_robot("paper").with_segments([0, 1, 1, 1, 3, 4])
    volts = [10.526785081363931, 1.023518753189144, -21.592189822200048,
             0.26333403625253465, 38.12614061218174, 0.0]
    masses = [(0.3, 0.01438780992147407), (0.07432538778279585, 0.01287929578835884),
              (-0.17530610420326764, 0.012302687197387465)]
    eq = solve(robot, volts, masses=masses)
    assert eq.success
    assert max(failed_per_search) <= _search.FALLBACK_FAILURES


def test_a_flat_detached_a_hair_from_its_end_is_not_a_cycle():
    """A flat reaching a free end with a moment is repaired by detaching it a few um
    (stress #1058 at seed 0: 6 um): within one 10 um cell of the flat it repairs, but a
    different topology (a free end, not a flat to the end), so its near keys differ
    from those of the flat on the end; the same flat moved a few um along, both off
    the end, is still a near copy."""
    from piezocrawl._search import _near_signatures

    ends = (X0, X1)
    on_end = [Feature(FLAT, X0, X0 + 0.01)]
    detached = [Feature(FLAT, X0 + 6e-6, X0 + 0.01)]
    assert not set(_near_signatures(on_end, ends)) & set(_near_signatures(detached, ends))
    moved = [Feature(FLAT, X0 + 8e-6, X0 + 0.01)]
    assert set(_near_signatures(moved, ends)) & set(_near_signatures(detached, ends))


def _normalize_as_written_first(tab, features, merge_gap):
    """normalize's rules as first written (before its lists were split once, stage
    table of issue #10): every comparison on the whole list, the reference here."""
    from piezocrawl._beam import CLAMPED, END_KINDS

    ends = [f for f in features if f.kind in END_KINDS]
    body = sorted((f for f in features if f.kind not in END_KINDS), key=lambda f: f.a)
    merged = []
    at_end = _beam.NEWTON_GAP * (tab.x1 - tab.x0)
    for f in body:
        if merged and f.a - merged[-1].b < merge_gap:
            prev = merged.pop()
            f = Feature(FLAT, min(prev.a, f.a), max(prev.b, f.b))
        if f.kind == FLAT and (f.a - tab.x0 < at_end or tab.x1 - f.b < at_end):
            f = Feature(
                FLAT,
                tab.x0 if f.a - tab.x0 < at_end else f.a,
                tab.x1 if tab.x1 - f.b < at_end else f.b,
            )
        merged.append(f)
    out = []
    for e in ends:
        x = e.a
        near = [m for m in merged if abs(m.a - x) < merge_gap or abs(m.b - x) < merge_gap]
        if e.kind == TIP and near:
            m = near[0]
            merged[merged.index(m)] = Feature(FLAT, min(m.a, x), max(m.b, x))
            continue
        if e.kind == CLAMPED:
            for m in near:
                merged[merged.index(m)] = Feature(FLAT, min(m.a, x), max(m.b, x))
        out.append(e)
    feats = merged + out
    left = [f for f in feats if f.kind in END_KINDS and f.a == tab.x0]
    right = [f for f in feats if f.kind in END_KINDS and f.a == tab.x1]
    mid = [f for f in feats if f not in left and f not in right]
    left.sort(key=lambda f: f.kind != CLAMPED)
    right.sort(key=lambda f: f.kind != CLAMPED)
    return left[:1] + sorted(mid, key=lambda f: f.a) + right[:1]


def test_normalize_follows_its_rules_on_random_topologies():
    """normalize (merging, snapping flat edges to the ends, one end feature per end, a
    clamp before a tip) gives what its rules stated plainly give, feature for feature,
    on random topologies: touch points, flats, tips and clamps at either end, in any
    order, with duplicates, edges within Newton's gap of an end, and merge gaps from
    none to wide."""
    from piezocrawl._beam import CLAMPED
    from piezocrawl._topology import normalize

    tab = table()
    gap = _beam.NEWTON_GAP * L
    rng = np.random.default_rng(11)
    for _ in range(600):
        feats = []
        for _ in range(int(rng.integers(0, 7))):
            a = float(rng.choice([X0 + 0.5 * gap, X0 + 2 * gap, rng.uniform(X0, X1)]))
            if rng.random() < 0.5:
                feats.append(Feature(POINT, a, a))
            else:
                b = float(min(X1 - 0.5 * gap * rng.integers(0, 2), a + rng.uniform(0, 0.4 * L)))
                feats.append(Feature(FLAT, a, max(a, b)))
        for _ in range(int(rng.integers(0, 4))):
            x = X0 if rng.random() < 0.5 else X1
            feats.append(Feature(TIP if rng.random() < 0.5 else CLAMPED, x, x))
        if feats and rng.random() < 0.2:
            feats.append(feats[int(rng.integers(0, len(feats)))])
        order = rng.permutation(len(feats))
        feats = [feats[k] for k in order]
        merge_gap = float(rng.choice([0.0, 1e-6 * L, 0.05 * L]))
        assert normalize(tab, feats, merge_gap) == _normalize_as_written_first(
            tab, feats, merge_gap
        )


def test_flat_violations_read_the_pieces_under_the_flat():
    """A flat region's junction and free-end violations come from the pieces it
    covers: found here by testing every piece (x[k] < b and x[k + 1] > a), on a strip
    of five pieces with two equal curvatures side by side, flats of random extent
    (edges on boundaries, inside pieces, at and past the ends), clamped or free ends."""
    from piezocrawl._topology import _flat_violations

    tab = table((0.0, 0.3, 0.3, -0.2, 0.0))
    tol = Tolerances.for_table(tab, Q * L * G)
    x = tab.x
    rng = np.random.default_rng(5)
    for _ in range(400):
        a, b = sorted(float(rng.choice([*x, rng.uniform(X0 - 0.01, X1 + 0.01)])) for _ in "ab")
        clamped = {e for e in (X0, X1) if rng.random() < 0.3}
        covered = [k for k in range(len(tab.EI)) if x[k] < b and x[k + 1] > a]
        if not covered:
            continue
        want = []
        jump = next((k for k in covered[1:] if tab.moment_jumps[k] > tol.moment), None)
        if jump is not None:
            want.append(Violation(ViolationKind.JUNCTION, x[jump], 0.0))
        for end, k, reached in ((X0, covered[0], a <= X0), (X1, covered[-1], b >= X1)):
            m = -EI * tab.kappa[k]
            if reached and end not in clamped and abs(m) > tol.moment:
                want.append(Violation(ViolationKind.FLAT_END, end, m))
        got = _flat_violations(tab, Feature(FLAT, a, b), clamped, tol)
        assert got == want
