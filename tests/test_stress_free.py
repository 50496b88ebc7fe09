"""Issue #10's unclamped stress failures, certified, against the fine discretised QP.

Five configurations of ``bench/stress_solve.py --n 100000`` (seed 0, no clamp, the
robots' gravity) raised NoEquilibriumError on b6799c8: the topology search never
reached their contact layout. Each has a bump over a junction that the repairs could
not place: a payload inside the bump narrows it (#24349, #26302, #42206: now
:func:`piezocrawl._repair.pinned_reach`, the free side no wider than the pinned one),
or the strip touches once just across a junction from a flat region (#42652, #93956:
now :func:`piezocrawl._repair.seated_beside`). The clamped failures of the same run are
tests/test_stress_cases.py's.

Each answer is compared with the discretised QP (:func:`piezocrawl._qp.solve_qp`) on
a mesh of L/1600 (0.31-0.5 mm elements), solved apart from the exact search: its
nodal ground forces must sit on the exact contacts and split between them as the
exact forces do, and its highest point must match. Tolerances, with h the element
size and W the robot's weight:

* every QP node carrying a force lies within 2 h of an exact contact (the QP's
  contact edges are resolved to a node, and a concentrated edge force spreads over
  the two nodes beside it); the force outside those windows is below 1e-4 W;
* each exact contact carrying more than 1 % of W gets its force from the nodes
  nearest it to within 3 % of W: where two contacts are a few mm apart (#93956's
  touch point 3 mm from a flat's edge with a 20 g payload between), a node's share
  can move across by about h / gap of the local force (0.5 / 3 x 0.12 N = 0.02 N,
  3 % of W); observed 0.003-1.1 %;
* the highest point within 2e-3 of the exact one (the QP's heights converge with the
  mesh; observed 1e-6 to 7e-4 at L/1600).

Two slow certified cases of the same run (2026-12-24) are checked the same way with
their topology counts: #77322 (a flat ending on a junction's node,
:func:`piezocrawl._repair.off_junctions`) and #96080 (the limit case right after the
first start, :data:`piezocrawl._search.LIMIT_PATIENCE`); #61005 and #56846 (a finer QP
start before the rest start, :data:`piezocrawl._search.FINER_ROUNDS`); #36748 and
#64970 (the coarse QP start's first leg, :data:`piezocrawl._search.FIRST_ROUNDS`);
#35543, #53519 and #37297 (the finest QP after a finer leg that spent its budget,
:data:`piezocrawl._search.FINEST_AFTER_FINER`).

(Written by the helper that diagnosed these cases, whose own last resort was not
merged: the repairs above certify them earlier and more cheaply.)
"""

from __future__ import annotations

import numpy as np
import pytest

from piezocrawl import load_robot, solve
from piezocrawl._problem import setup
from piezocrawl._qp import solve_qp
from test_obstacle_fine import _clarabel_on_the_finer_meshes

# (preset, segments, voltages, masses): bench/stress_solve.py --only INDEX, seed 0
CASES = {
    24349: ("paper", None,
            [0.0, 0.0, 466.32882779102954, 1.7119435754719792, 0.0],
            [(0.15078656411385177, 0.01196752601344961),
             (0.084379482814197, 0.014821309784900635)]),
    26302: ("paper", [1, 2, 3, 4, 2, 3, 0, 4],
            [124.18366387392933, 0.018372258455483754, 70.4866498128936, -0.010602494564380584,
             1.2844467644321753, -0.02394167197918466, 0.016601953480548992, 3.5403714776830406],
            [(0.0996836370829765, 0.013479696107192296),
             (0.39999999999999997, 0.0005289992606149042),
             (0.39999999999999997, 0.008664738618445654)]),
    42206: ("datasheet", [4, 2, 4, 0, 4, 0],
            [39.286041702436734, 1429.7558437082264, 157.10990888473978, 1.0287212247740993,
             0.0, 0.0],
            [(0.1000297180572321, 0.01185334455657761), (0.2657325513198702, 0.0026362308710769678),
             (-0.15730297059806053, 0.009708228860986117)]),
    42652: ("paper", [4, 1, 0, 1, 2, 2],
            [-16.784836010872525, 0.0, 123.2720700096555, 0.24047456556822708, 0.0,
             21.54787754550106],
            [(-0.3, 0.01830637708914517), (0.3, 0.014394903178730638)]),
    93956: ("paper", [3, 0, 3, 4, 0, 4, 1, 3],
            [127.3217601552428, 60.19778686554686, 212.0827464686643, 40.66683414851444, 0.0,
             0.21823019831120194, 215.30968770889172, 229.46952895896044],
            [(0.0019482185414741449, 0.019814662800411866),
             (0.178592699011554, 0.006238802448021126),
             (0.39999999999999997, 0.00975542452416486)]),
}  # fmt: skip


def _robot(preset, segments):
    robot = load_robot(preset)
    return robot if segments is None else robot.with_segments(segments)


@pytest.mark.parametrize("index", sorted(CASES))
def test_stress_case_certifies_and_agrees_with_the_fine_qp(index):
    preset, segments, volts, masses = CASES[index]
    robot = _robot(preset, segments)
    eq = solve(robot, volts, masses=masses)  # raises NoEquilibriumError if not certified
    _agrees_with_the_fine_qp(robot, volts, masses, eq)


# stress #77322 at seed 0: certified on int27 only after 67 topologies (107 ms, issue
# #10's slowest search of its 100,000 run), since Newton failed on the QP's flat ending
# on the junction at 50 mm (piezocrawl._repair.off_junctions)
SLOW = ("datasheet", [3, 2, 0, 4, 4], [0.0, 0.0, -7.991010880559523, 0.0, 252.23569000527226],
        [(-0.14427780822733183, 0.013094342884604614),
         (-0.10632207707332686, 0.0032066618867963624),
         (-0.1925003657550542, 0.011702256198943203)])  # fmt: skip


def test_a_flat_ending_on_a_junction_node_is_moved_off_it_at_once():
    """Stress #77322: the first QP's flat [-10, 50] mm ends on the junction at 50 mm,
    where Newton (re-seated or not) does not converge; with its edge moved 10 % of its
    length into it, Newton converges on the certified layout (two flats, a touch point)
    in the third topology; 67 were tried before. The fine QP (L/1600) confirms it, the
    window 5 h instead of 2 h: the second flat's right edge (42.07 mm) is where the
    strip leaves the ground nearly tangent, so the QP's nodes carry a little force up to
    43.1 mm (41.7 mm at L/3200), 0.4 % of W beyond 2 h."""
    preset, segments, volts, masses = SLOW
    robot = _robot(preset, segments)
    eq = solve(robot, volts, masses=masses)
    _agrees_with_the_fine_qp(robot, volts, masses, eq, window=5)
    assert [c.kind.value for c in eq.contacts] == ["flat", "flat", "point"]
    # pins the search's path, not its correctness (checked above): a harmless change of
    # the search's order may need this bound revised
    assert eq.topologies_tried <= 3


# stress #96080 at seed 0: a sub-volt actuator (0.25 V) between two at 864 and 0 V
PATIENT = ("paper", None, [317.17590557961444, 0.0, 864.5029062307854, 0.2522749793131284, 0.0],
           [(-0.06816993825568701, 0.014307102293127599),
            (-0.15210578125850965, 0.002092925684473317)])  # fmt: skip


def test_the_limit_case_follows_the_first_failed_start():
    """Stress #96080: the first QP start fails, and the limit case (its sub-nanometre
    bump dropped) waits for LIMIT_PATIENCE topologies over all starts
    (:data:`piezocrawl._search.LIMIT_PATIENCE`, 40 until 2026-12-24, then 24 = 16 + 8,
    the first leg and the finer QP's). Before FIRST_ROUNDS (2026-12-24) that
    was the first QP's own 40, then the limit, then the exact problem from it: 42, where
    the rest start's own 40 came first before (82). With the coarse QP's first leg of
    16 (:data:`piezocrawl._search.FIRST_ROUNDS`): 16 + 2 (the QP at h / 4, its repairs
    run out) + 24 (the coarse QP's search resumed, failed) + 1 (the limit) + 1 (the
    exact problem from it) = 44. Exact, not flagged, and the fine QP confirms it. That
    path is counted without Newton's stall test (``_beam.without_stall``); with it (the
    default, 2026-12-24) the searches stop their creeping Newtons at other iterates: the
    QP at h / 4 spends its 8, so 16 + 8 = 24 = LIMIT_PATIENCE come before the limit
    (1) and the exact problem from it (1): 26 (with a patience of 40, 50 measured), the
    same equilibrium: heights within 1e-12 m. Since the limit's search takes the finest
    QP first (``solver.LIMIT_FINEST_FIRST``, 2026-12-25) the limit takes 2 there: 27."""
    from piezocrawl import _beam

    preset, segments, volts, masses = PATIENT
    robot = _robot(preset, segments)
    with _beam.without_stall():
        eq = solve(robot, volts, masses=masses)
    assert eq.limit is None and "limit case" not in eq.message
    _agrees_with_the_fine_qp(robot, volts, masses, eq)
    assert eq.topologies_tried <= 44  # the path, as above
    stalled = solve(robot, volts, masses=masses)
    assert stalled.success and stalled.limit is None and stalled.topologies_tried == 27
    x = eq.grid(2001)
    assert np.max(np.abs(stalled.height(x) - eq.height(x))) < 1e-12


# stress #61005 and #56846 at seed 0 (unclamped, sub-volt actuators): the coarse QP
# start spends its 40 topologies; on int27 the rest start's 40 failed ones followed
# before a finer QP start certified (124 and 82 topologies, 94 and 56 ms)
FINER_FIRST = {
    61005: ("paper", [1, 0, 2, 3, 4, 1],
            [0.0, 0.1147814136038435, 15.220994570182024, 0.0, 0.03547856764734367, 0.0],
            [(0.29503706892804876, 0.006939043735402277),
             (0.2001736459277063, 0.006145302840702065),
             (-0.07520538852677502, 0.0017831589865044096)], 92),
    56846: ("paper", [1, 2, 3, 2, 1, 0, 4, 3],
            [0.0, 0.0, -58.45910402095527, 0.08203732236833994, 0.6229156050501027,
             0.012022229554326016, 224.18926266681052, -3.6409439993612835],
            [(0.22927991072054327, 0.011515722522310867),
             (0.3445548236416905, 0.006246258450784723),
             (-0.11946813721424016, 0.016968906148831103)], 18),
}  # fmt: skip


@pytest.mark.parametrize("index", sorted(FINER_FIRST))
def test_a_finer_qp_start_goes_before_the_rest_start(index):
    """:data:`piezocrawl._search.FINER_ROUNDS` (2026-12-24): once the coarse QP start
    spent its first leg (:data:`piezocrawl._search.FIRST_ROUNDS`, 16 topologies), the
    QP at h / 4 is tried, 8 topologies at most, before the rest start. #56846 (no
    sub-nanometre bump, no limit case): 16 + 2 (the QP at h / 4 certifies) = 18, where
    the coarse QP's 40 came first on order27 (42) and the rest start's 40 between
    before (82). #61005: 16 (coarse QP) + 8 (QP at h / 4, failed) + 24 (the coarse QP
    resumed, failed) + 1 (its limit case) + 2 (the exact problem from it, failed) + 40
    (the rest start, failed) + 1 (QP at h / 16) = 92, as on order27 (40 + 1 + 2 + 8 +
    40 + 1), where the QP at h / 4 spent 40 after the rest start before (124). Exact,
    not flagged, and the fine QP confirms each. Those paths are counted without
    Newton's stall test (``_beam.without_stall``); with it (the default, 2026-12-24)
    #61005's coarse QP start certifies in 7 topologies (measured; 13 ms against 70-100)
    and #56846 takes 18 again: the same equilibria, heights within 1e-12 m."""
    from piezocrawl import _beam

    preset, segments, volts, masses, topologies = FINER_FIRST[index]
    robot = _robot(preset, segments)
    with _beam.without_stall():
        eq = solve(robot, volts, masses=masses)
    assert eq.limit is None and "limit case" not in eq.message
    _agrees_with_the_fine_qp(robot, volts, masses, eq)
    assert eq.topologies_tried <= topologies
    stalled = solve(robot, volts, masses=masses)
    assert stalled.success and stalled.topologies_tried <= {61005: 7, 56846: 18}[index]
    x = eq.grid(2001)
    assert np.max(np.abs(stalled.height(x) - eq.height(x))) < 1e-12


# stress #36748 and #64970 at seed 0 (unclamped, the robots' gravity): the coarse QP
# start spent its 40 topologies and failed; then the limit case's own coarse QP spent
# 40 before its QP at h / 4 certified (#36748: 83 topologies, 53-74 ms), or the limit
# case's topology failed and the QP at h / 4 certified (#64970: 45, 65-70 ms)
FIRST_LEG = {
    36748: ("datasheet", None, [0.0, -13.916126255786615, -0.1464042377894411,
                                0.26680654138631577, 0.0],
            [(-0.053047390373056724, 0.012474114461250725),
             (-0.21893404981466297, 0.0012025933911705056)], 22),
    64970: ("paper", None, [356.2307397751493, 68.51471234507659, 0.0, 0.010526126132750141,
                            46.95244291030278],
            [(0.060544558462157394, 0.005854143856217302),
             (0.25, 0.007441406877316541)], 23),
}  # fmt: skip


@pytest.mark.parametrize("index", sorted(FIRST_LEG))
def test_the_coarse_qp_start_yields_to_a_finer_one_after_its_first_leg(index, monkeypatch):
    """:data:`piezocrawl._search.FIRST_ROUNDS` (2026-12-24): the coarse QP start
    spends its first 16 topologies, then the QP at h / 4 certifies: #36748 16 + 6 = 22
    topologies (83 with the coarse QP's whole 40 first); #64970's h / 4 leg, read off
    the banded answer alone (2026-12-24), fails in 5 and the coarse search resumed
    certifies in 2: 16 + 5 + 2 = 23 (45 with the whole 40 first; 18 while the h / 4
    proposal read Clarabel's answer). The fine QP confirms each, and so does the path
    of order27, reached another way: the search without a first leg (FIRST_ROUNDS =
    MAX_ROUNDS), without Newton's stall test, with the finer QPs Clarabel's full
    settings (their solver then; read off the banded answer that path certifies
    #64970 from no start) and their touch points left on the junctions
    (``_proposal.JUNCTION_OFFSET = 0``, as then; moved off, that path fails it too):
    the same contacts, heights within 1e-12 m on 2001 points. (The
    stall test alone also shortens #64970's coarse search: 18 without the first leg.)"""
    from piezocrawl import _beam, _proposal, _search

    preset, segments, volts, masses, topologies = FIRST_LEG[index]
    robot = _robot(preset, segments)
    eq = solve(robot, volts, masses=masses)
    assert eq.limit is None and "limit case" not in eq.message
    _agrees_with_the_fine_qp(robot, volts, masses, eq)
    assert eq.topologies_tried <= topologies  # the path, as above
    monkeypatch.setattr(_search, "FIRST_ROUNDS", _search.MAX_ROUNDS)
    _clarabel_on_the_finer_meshes(monkeypatch)
    monkeypatch.setattr(_proposal, "JUNCTION_OFFSET", 0.0)
    with _beam.without_stall():
        whole = solve(robot, volts, masses=masses)
    assert whole.success and whole.topologies_tried > 40  # the coarse QP's 40 first
    assert [c.kind for c in whole.contacts] == [c.kind for c in eq.contacts]
    x = eq.grid(2001)
    assert np.max(np.abs(whole.height(x) - eq.height(x))) < 1e-12


# stress #35543, #53519 and #37297 at seed 0 (unclamped, the robots' gravity, no
# sub-nanometre bump): the 10^5 run's slowest solves under gravity on b8c35f0 (89, 81
# and 63 topologies, 30-40 ms)
FINEST_NEXT = {
    35543: ("paper", [3, 1, 2, 1, 4, 0, 2, 1],
            [13.565806249652686, 0.0, -410.52969877552914, 0.0, 0.0, 0.09453546154802457,
             -0.9446095138339446, 61.48639559263039],
            [(-0.1445944937329136, 0.018838836571258902),
             (0.1910539264046423, 0.004064370667181559)], 89),
    53519: ("datasheet", [0, 4, 0, 1],
            [3.396066291815772, 5.148356764198885, 2.832606956821091, 1.7066593749500047],
            [(-0.11748397412749485, 0.017287839586162028), (0.2, 0.009816548608999522),
             (0.10179397218684744, 0.011977372649318769)], 81),
    37297: ("paper", [4, 2, 0, 1, 0, 1, 4, 4, 1],
            [0.5732582761563377, 0.0, 0.0, 98.29825015266331, 17.87624221070821,
             263.90163617370627, 23.019520049007788, 277.5621293719129, 0.0],
            [(0.44999999999999996, 0.004826319346799897),
             (-0.3489729345835271, 0.019613103084605968)], 63),
}  # fmt: skip


@pytest.mark.parametrize("index", sorted(FINEST_NEXT))
def test_the_finest_qp_follows_a_finer_leg_that_spent_its_budget(index, monkeypatch):
    """:data:`piezocrawl._search.FINEST_AFTER_FINER` (2026-12-25): the coarse QP start
    spends its first leg (16 topologies, none cycling), the QP at h / 4 spends its 8
    the same way, and the QP at h / 16 goes next and certifies in 1: 16 + 8 + 1 = 25.
    Before, the coarse search resumed (24, failed) and the rest start (40, 32 and 14,
    failed) came first: 89, 81, 63 topologies. The fine QP confirms the answer, and so
    does the old order (the rule off), reached that other way: the same contacts,
    heights within 1e-12 m on 2001 points."""
    from piezocrawl import _search

    preset, segments, volts, masses, before = FINEST_NEXT[index]
    robot = _robot(preset, segments)
    eq = solve(robot, volts, masses=masses)
    assert eq.limit is None and "limit case" not in eq.message
    _agrees_with_the_fine_qp(robot, volts, masses, eq)
    assert eq.topologies_tried == _search.FIRST_ROUNDS + _search.FINER_ROUNDS + 1
    monkeypatch.setattr(_search, "FINEST_AFTER_FINER", False)
    old = solve(robot, volts, masses=masses)
    assert old.success and old.topologies_tried == before
    assert [c.kind for c in old.contacts] == [c.kind for c in eq.contacts]
    x = eq.grid(2001)
    assert np.max(np.abs(old.height(x) - eq.height(x))) < 1e-12


def _agrees_with_the_fine_qp(robot, volts, masses, eq, window=2):
    """The module docstring's comparison of a certified ``eq`` with the QP at L/1600
    (``window``: the 2 h of the force outside the contacts, in elements)."""
    assert eq.success and eq.certificate is not None
    prob = setup(robot, volts, None, masses, None, None, False)
    h = prob.tol.length / 1600
    qp = solve_qp(prob.tab, False, False, h)
    nodes, force = qp.nodes, qp.force
    weight = float(force.sum())
    # every node's distance to the nearest exact contact, and which contact that is
    dist = np.full(nodes.size, np.inf)
    owner = np.full(nodes.size, -1)
    for k, c in enumerate(eq.contacts):
        d = np.maximum(np.maximum(c.x_start - nodes, nodes - c.x_end), 0.0)
        closer = d < dist
        dist[closer], owner[closer] = d[closer], k
    assert force[dist > window * h].sum() < 1e-4 * weight
    for k, c in enumerate(eq.contacts):
        if c.force > 0.01 * weight:
            assert abs(force[owner == k].sum() - c.force) < 0.03 * weight, (k, c)
    assert abs(float(qp.y.max()) / eq.max_height - 1.0) < 2e-3
