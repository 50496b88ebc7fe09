"""Stress cases of issue #10 that the topology search once failed, each certified now
and checked against the discretised QP (piezocrawl._qp), which never looks at a
topology.

The five clamped cases without gravity (bench/stress_solve.py at seed 0: #24191,
#30294, #30408, #73535 clamped right, #54712 clamped both) raised NoEquilibriumError
until _repair.midway_point (2026-12-24): a touch point holds a straight stretch and the
strip dips a few tenths of a micrometre just past a junction or next to a clamp; the
exact second contact lies tens of mm from the dip.

The QP check: on elements of L/200 (2.5 mm on the paper strip) the QP's cubic Hermite
elements hold the exact shape's cubics between contacts, so its nodal heights differ
from the exact solution only by where a contact falls between nodes and by Clarabel's
accuracy: measured 5e-9 to 2e-8 m over these five, on lifts of 1.4-75 mm. 1e-7 m is
five times the worst of them and 1e-4 of the smallest lift; a wrong contact layout
(the dips the search stopped at: 0.02-0.9 um) or a missing contact (a lift of mm)
fails it. The largest contact force is compared too: the QP's nodal forces within two
elements of it agree to 0.1 % (measured 0.005-0.12 %); 0.5 % is allowed. The second,
small contact (1e-5 N beside 1e-2 N, on a stretch lying within nanometres of the
ground) is spread over the QP's nodes and is not compared.
"""

from __future__ import annotations

import numpy as np
import pytest

from piezocrawl import load_robot, solve
from piezocrawl._problem import setup
from piezocrawl._qp import solve_qp

CASES = {
    24191: (
        "paper", None,
        [-1.1339329440863974, 41.35406842917014, 0.0, -0.033037673417686146,
         -43.28139565859465],
        [], "right",
    ),
    30294: (
        "datasheet", [4, 3, 0, 3, 1, 3, 0, 3],
        [0.2652802378568342, 0.0, 0.0, 24.49262169095421, 0.0, 0.0, -0.020483359451943614,
         -23.240812553280627],
        [(-0.39999999999999997, 0.00035223623058456833),
         (0.39999999999999997, 0.009779130857928918)],
        "right",
    ),
    30408: (
        "datasheet", [0, 3, 1, 0, 0, 3, 2, 0],
        [-59.87787701140009, 337.03374299317284, 0.0, 0.503144692831641, 308.28043038600987,
         0.0, 0.04900596715007686, -11.365560966797126],
        [(-0.39999999999999997, 0.015404292749992875),
         (0.39999999999999997, 0.012544523821225752)],
        "right",
    ),
    73535: (
        "datasheet", [2, 3, 0, 3, 0],
        [1378.0814278531072, 346.8501692699841, 0.0, -0.013680683695479496,
         -52.90034721638488],
        [(-0.25, 0.017249700127197582), (0.25, 0.0011241250640158464)],
        "right",
    ),
    54712: (
        "paper", [2, 0, 3, 2, 1, 3, 4, 3, 1],
        [0.0, 0.0, 0.0, 1261.2942440356364, 3.106019362359102, 267.61329083979126,
         -31.685263031549077, -0.059139195518329586, 0.0],
        [(-0.44999999999999996, 0.00367037311123072),
         (0.44999999999999996, 0.007422517490051077)],
        "both",
    ),
}  # fmt: skip

HEIGHT_AGREEMENT = 1e-7
"""m: the exact solution's heights against the QP's on L/200 elements (module docstring)."""

FORCE_AGREEMENT = 5e-3
"""Relative: the largest contact force against the QP's nodal forces around it."""


def _case(index: int):
    preset, segments, volts, masses, clamp = CASES[index]
    robot = load_robot(preset)
    robot = robot if segments is None else robot.with_segments(segments)
    return robot, dict(voltages=volts, masses=masses, clamp=clamp, g=0.0)


@pytest.mark.parametrize("index", sorted(CASES))
def test_clamped_zero_gravity_case_certifies_and_matches_the_qp(index):
    robot, kw = _case(index)
    eq = solve(robot, kw["voltages"], masses=kw["masses"], clamp=kw["clamp"], g=kw["g"])
    assert eq.success
    assert eq.certificate.min_height_m >= -1e-12
    assert all(c.force >= 0.0 for c in eq.contacts)
    assert max(eq.force_balance_error, eq.moment_balance_error) <= 1e-9
    pr = setup(robot, kw["voltages"], None, kw["masses"], kw["clamp"], kw["g"], False)
    h = pr.tol.length / 200
    qp = solve_qp(pr.tab, pr.clamp_left, pr.clamp_right, h)
    assert np.max(np.abs(eq.height(qp.nodes) - qp.y)) <= HEIGHT_AGREEMENT
    main = max((c for c in eq.contacts if c.kind == "point"), key=lambda c: c.force)
    near = np.abs(qp.nodes - main.x_start) <= 2 * h
    assert qp.force[near].sum() == pytest.approx(main.force, rel=FORCE_AGREEMENT)


CLAMPED_BOTH_8008 = (
    [126.05831325849451, 0.0, 30.125028384666848, -45.37733296403054, -0.04638117771092274]
)
"""Stress #8008 at seed 0: the paper robot clamped both ends, with gravity."""


def test_clamped_both_8008_certifies_and_the_fine_qp_converges_to_it():
    """The paper robot clamped at both ends lies nearly flat (lifted 57 um at most); its
    flat over the junction at x = -50 mm ran 0.5 mm past it and pulled there, and
    neither repair of the short side (dropped, or a touch point at the flat's end) let
    Newton converge (NoEquilibriumError, 48 topologies). _repair.seated_beside's touch
    point beside the junction certifies: a touch point 16 um left of it, the flat 7.6 mm
    right. Independently, the QP's heights converge to the exact ones with the mesh:
    measured 1.2e-8 m on L/200 elements, 7.3e-10 on L/800, 1.3e-10 on L/3200 (against
    dips of 1e-6 to 2e-5 m in the search's failed tries); 1e-8 m on L/800 is allowed,
    14 x the measured. The touch point must be there: one of the search's tries, a chain
    of touch points with none there, passed 0.9 um below the ground at x = -50.7 mm;
    and the QP carries force near it (within 1 mm: measured 1.4e-4 N against
    the exact 1.6e-4 N on L/200; more than half is required)."""
    robot = load_robot("paper")
    eq = solve(robot, CLAMPED_BOTH_8008, clamp="both")
    assert eq.success
    assert eq.certificate.min_height_m >= -1e-12
    points = [c for c in eq.contacts if c.kind == "point"]
    assert len(points) == 1 and abs(points[0].x_start + 0.05) < 1e-3
    pr = setup(robot, CLAMPED_BOTH_8008, None, (), "both", None, False)
    qp = solve_qp(pr.tab, True, True, pr.tol.length / 800)
    assert np.max(np.abs(eq.height(qp.nodes) - qp.y)) <= 1e-8
    coarse = solve_qp(pr.tab, True, True, pr.tol.length / 200)
    near = np.abs(coarse.nodes - points[0].x_start) <= 1e-3
    assert coarse.force[near].sum() > 0.5 * points[0].force


CLAMPED_BOTH_96173 = (
    [1, 4, 3, 1, 4, 3, 0, 2, 2],
    [0.0, 164.50562284368718, 10.85767845376661, 0.0, -0.03030836176074861,
     -0.11012967748228458, 13.116268739885111, 0.19582083145408513, 388.9813510407472],
    [(-0.04967959048312709, 0.019836209575851874), (-0.1925506999773855, 0.006175233934504656),
     (0.09982377136265674, 0.004004517988197724)],
)  # fmt: skip
"""Stress #96173 at seed 0: the datasheet robot, 9 actuators, clamped both ends."""


def test_clamped_both_96173_certifies_and_the_fine_qp_agrees():
    """19.8 g sit 0.32 mm right of a junction (x = -50 mm) whose sub-volt bump would
    reach 0.74 mm left of it: started there, Newton did not converge and the search
    spent 132 topologies (NoEquilibriumError). _repair.pinned_reach cuts the free side
    back to the pinned one: certified, the bump from 0.16 mm left of the junction to
    1.6 um beyond the payload. Independently, the QP on L/800 elements (1.1 mm) agrees
    with the exact heights to 6.0e-9 m (measured; 1.3e-7 on L/200, where the bumps and
    the payload fall inside one element); 3e-8 m is allowed, 1.2e-4 of the lift of
    0.24 mm. The two touch points' forces agree with the QP's nodal forces within two
    L/200 elements of them to 1.2 % and 0.06 % (measured); 3 % is allowed."""
    segments, volts, masses = CLAMPED_BOTH_96173
    robot = load_robot("datasheet").with_segments(segments)
    eq = solve(robot, volts, masses=masses, clamp="both")
    assert eq.success
    assert eq.certificate.min_height_m >= -1e-12
    pr = setup(robot, volts, None, masses, "both", None, False)
    qp = solve_qp(pr.tab, True, True, pr.tol.length / 800)
    assert np.max(np.abs(eq.height(qp.nodes) - qp.y)) <= 3e-8
    h = pr.tol.length / 200
    coarse = solve_qp(pr.tab, True, True, h)
    points = [c for c in eq.contacts if c.kind == "point"]
    assert len(points) == 2
    for c in points:
        near = np.abs(coarse.nodes - c.x_start) <= 2 * h
        assert coarse.force[near].sum() == pytest.approx(c.force, rel=0.03)


CLAMPED_BOTH_88317 = (
    [316.054903676652, 162.43931374681532, -33.80757847461899, -0.2213102155514067,
     167.34243967656934],
    [(0.12816581052872777, 0.01881480219268989)],
)  # fmt: skip
"""Stress #88317 at seed 0: the paper robot clamped both ends, 18.8 g at 128 mm."""


def test_clamped_both_88317_certifies_from_a_touch_point_off_the_junction(monkeypatch):
    """#88317's finest QP proposes a touch point on the junction at x = 50 mm (a loaded
    node whose neighbours' forces are noise). Moved off it (``_proposal._off_junctions``,
    2026-12-24) the first search certifies from that start (37 topologies): two flats
    on the clamps, two touch points, a flat under the payload, the touch point near the
    junction 0.12 mm left of it, the side the proposal moved it to. Independently, the
    QP on L/800 elements agrees with the exact heights to 4.0e-8 m and on L/1600 to
    3.0e-8 (measured: converging on the exact shape, 1.1e-7 on L/200); 1e-7 is allowed
    on L/800, 1.7e-3 of the lift of 58 um.

    Left on the junction (``JUNCTION_OFFSET = 0``), every start ends in repair cycles
    with Newton's stall test (``_beam.STALL_WINDOW``, 44 topologies), and the solver's
    second search without it (``_beam.without_stall``), its finest QP start first
    (``solver.SECOND_FINEST_FIRST``), certifies the same equilibrium (heights within
    1e-12 m on 2001 points). Counted by hand from the calls: two searches, the second
    from the finest QP, each QP proposed once (``solver._remembered``), the counters
    their sums. With the second search made to keep the stall test, the solve fails."""
    import collections
    import contextlib

    import piezocrawl.solver as solver_module
    from piezocrawl import NoEquilibriumError, _proposal

    volts, masses = CLAMPED_BOTH_88317
    robot = load_robot("paper")
    searches, qps = [], collections.Counter()
    search_starts, qp_of = solver_module._search_starts, solver_module.solve_qp

    def counted_search(problem, starts, propose):
        eq = search_starts(problem, starts, propose)
        searches.append(([(s.kind, s.mesh_size) for s in starts], eq))
        return eq

    def counted_qp(tab, left, right, h, **kw):
        qps[h] += 1
        return qp_of(tab, left, right, h, **kw)

    monkeypatch.setattr(solver_module, "_search_starts", counted_search)
    monkeypatch.setattr(solver_module, "solve_qp", counted_qp)
    eq = solve(robot, volts, masses=masses, clamp="both")
    assert eq.success and eq.certificate.min_height_m >= -1e-12
    assert [c.kind for c in eq.contacts] == ["flat", "point", "point", "flat", "flat"]
    assert eq.contacts[0].x_start == -0.25 and eq.contacts[-1].x_end == 0.25
    assert 0.0498 < eq.contacts[2].x_start < 0.05
    assert len(searches) == 1 and eq.topologies_tried <= 40
    pr = setup(robot, volts, None, masses, "both", None, False)
    qp = qp_of(pr.tab, True, True, pr.tol.length / 800)
    assert np.max(np.abs(eq.height(qp.nodes) - qp.y)) <= 1e-7

    monkeypatch.setattr(_proposal, "JUNCTION_OFFSET", 0.0)
    searches.clear()
    qps.clear()
    on = solve(robot, volts, masses=masses, clamp="both")
    (order1, first), (order2, second) = searches
    assert not first.success and second.success
    finest = min(h for kind, h in order1 if kind == "qp")
    assert order2[0] == ("qp", finest) and sorted(order2) == sorted(order1)
    assert on.topologies_tried == first.topologies_tried + second.topologies_tried
    assert on.iterations == first.iterations + second.iterations
    assert sorted(qps.values()) == [1, 1, 1]  # three QP starts, each solved once
    x = eq.grid(2001)
    assert np.max(np.abs(on.height(x) - eq.height(x))) <= 1e-12
    monkeypatch.setattr(solver_module, "_search_starts", search_starts)
    monkeypatch.setattr(solver_module, "without_stall", contextlib.nullcontext)
    with pytest.raises(NoEquilibriumError):
        solve(robot, volts, masses=masses, clamp="both")
    with pytest.warns(RuntimeWarning):
        twice = solve(robot, volts, masses=masses, clamp="both", raise_on_failure=False)
    assert "searched again without Newton's stall test" in twice.message
