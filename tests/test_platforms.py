"""solve(..., ground=Platforms): rigid platforms with gaps (the paper's force rig) and
spring-mounted ones, certified exactly like the flat ground.

Expected values come from elsewhere: the flat-ground solver (a platform under the whole
strip is the flat ground), a brute-force QP written here (Clarabel on a fine Hermite
mesh with the bound only over the platforms), symmetry, and closed forms.
"""

import warnings

import clarabel
import numpy as np
import pytest
from hypothesis import given
from scipy import sparse

from beam_checks import solver_settings, volt_sets
from piezocrawl import ConfigError, NoEquilibriumError, load_robot, solve
from piezocrawl.ground import Foundation, Platform, Platforms, paper_rig

PAPER = load_robot("paper")
WHOLE = Platforms((Platform(-1.0, 1.0),))
RIG = paper_rig()
WIDE = paper_rig(platform_length=0.06)
V_ON = [300, 300, 1000, 300, 300]
SETS = [
    V_ON,
    [0, 0, 0, 0, 0],
    [300] * 5,
    [300, 0, -200, 200, 200],
    [0, 300, 1000, 300, 0],
    [-60, 360, 1500, 0, 120],
    [301.9, 121.7, 46.7, 84.2, 357.3],
    [94.4, -13.9, -93.5, 59.2, 71.9],
]


def _grid():
    return np.linspace(PAPER.table.edges[0], PAPER.table.edges[-1], 2001)


# ------------------------------------------------------------ a platform under everything
@pytest.mark.parametrize("volts", SETS)
def test_one_platform_under_the_strip_is_the_flat_ground(volts):
    flat = solve(PAPER, volts)
    eq = solve(PAPER, volts, ground=WHOLE)
    assert eq.success and eq.ground is WHOLE
    x = _grid()
    assert np.max(np.abs(eq.height(x) - flat.height(x))) < 1e-12
    assert eq.actuator_contact_force == pytest.approx(flat.actuator_contact_force, abs=1e-12)
    assert [c.kind for c in eq.contacts] == [c.kind for c in flat.contacts]
    starts = [c.x_start for c in eq.contacts]
    assert starts == pytest.approx([c.x_start for c in flat.contacts], abs=1e-12)
    assert eq.platform_forces == pytest.approx([eq.weight], rel=1e-12)


def test_flat_ground_results_do_not_change():
    eq = solve(PAPER, V_ON)
    assert eq.ground is None and eq.platform_forces is None
    assert "platform_forces_N" not in eq.summary()


# ------------------------------------------------------------ the paper's rig
def test_unpowered_strip_on_the_rig_puts_one_actuator_on_each_scale():
    """Zero voltage: each actuator is one period of the rig (a platform under its middle,
    half a gap or a 5 mm overhang each side), so by symmetry each scale carries exactly
    one actuator's weight; the strip lies flat on each platform and rests on its edges."""
    eq = solve(PAPER, [0] * 5, ground=RIG)
    assert eq.success
    assert eq.platform_forces == pytest.approx([eq.weight / 5] * 5, rel=1e-12)
    kinds = [c.kind for c in eq.contacts]
    assert kinds.count("flat") == 5
    assert kinds.count("point") == 10  # the corners, reported as touch points
    corners = sorted(c.x_start for c in eq.contacts if c.kind == "point")
    edges = sorted(x for p in RIG for x in (p.start, p.end))
    assert corners == pytest.approx(edges, abs=1e-15)


@pytest.mark.parametrize("rig", [RIG, WIDE])
@pytest.mark.parametrize("volts", [V_ON, [300] * 5, [0, 300, 1000, 300, 0], [0] * 5])
def test_symmetric_voltages_give_symmetric_scale_readings(rig, volts):
    eq = solve(PAPER, volts, ground=rig)
    f = np.array(eq.platform_forces)
    assert f == pytest.approx(f[::-1], abs=1e-12 * eq.weight)
    assert f.sum() == pytest.approx(eq.weight, rel=1e-12)


def _invariants(eq, rig):
    assert eq.success
    assert eq.force_balance_error <= 1e-9 and eq.moment_balance_error <= 1e-9
    assert eq.certificate.min_height_m >= -1e-13 * 0.5
    for p in rig:
        x = np.linspace(max(p.start, -0.25), min(p.end, 0.25), 801)
        assert np.min(eq.height(x) - p.height) >= -1e-13
    assert all(f >= -1e-10 * eq.weight for _, f in eq.point_forces())
    assert all(c.force >= -1e-10 * eq.weight for c in eq.contacts)
    assert sum(eq.platform_forces) == pytest.approx(eq.weight, rel=1e-9)
    # every contact lies on a platform
    for c in eq.contacts:
        assert any(p.start - 1e-15 <= c.x_start and c.x_end <= p.end + 1e-15 for p in rig)


@solver_settings(25)
@given(volt_sets())
def test_invariants_on_the_paper_rig(volts):
    _invariants(solve(PAPER, volts, ground=RIG), RIG)


@solver_settings(25)
@given(volt_sets())
def test_invariants_on_a_rig_with_wider_gaps(volts):
    _invariants(solve(PAPER, volts, ground=WIDE), WIDE)


# ------------------------------------------------------------ brute force
def _brute_force(robot, volts, platforms, n_elements):
    """Scale readings of the discretised problem (:func:`brute_force_qp`, every node over
    a platform, edges included, bounded by y >= its height, none in the gaps)."""
    t = robot.table
    nodes = np.linspace(t.edges[0], t.edges[-1], n_elements + 1)

    def bound(x):
        tops = [p.height for p in platforms if p.start - 1e-12 <= x <= p.end + 1e-12]
        return max(tops) if tops else None

    y, force = brute_force_qp(robot, volts, nodes, bound)
    forces = [force[(nodes >= p.start - 1e-12) & (nodes <= p.end + 1e-12)].sum()
              for p in platforms]
    return np.array(forces), nodes, y


def brute_force_qp(robot, volts, nodes, bound):
    """(nodal heights, nodal ground forces) of the discretised problem: Hermite cubic
    elements on ``nodes``, each node with ``bound(x)`` not None held above that height;
    Clarabel."""
    t = robot.table
    kappa = robot.natural_curvature(volts)
    mid = 0.5 * (nodes[1:] + nodes[:-1])
    seg = np.clip(np.searchsorted(t.edges, mid) - 1, 0, len(t.EI) - 1)
    EI, q = np.asarray(t.EI)[seg], np.asarray(t.mass_per_length)[seg]
    k0, g = np.asarray(kappa)[seg], robot.gravity
    n = nodes.size
    P = sparse.lil_matrix((2 * n, 2 * n))
    c = np.zeros(2 * n)
    for e, ell in enumerate(np.diff(nodes)):
        ke = EI[e] / ell**3 * np.array(
            [[12, 6 * ell, -12, 6 * ell], [6 * ell, 4 * ell**2, -6 * ell, 2 * ell**2],
             [-12, -6 * ell, 12, -6 * ell], [6 * ell, 2 * ell**2, -6 * ell, 4 * ell**2]]
        )
        w = g * q[e] * ell
        # gravity's consistent load and the natural curvature's -EI k0 (theta_2 - theta_1)
        fe = np.array([w / 2, w * ell / 12, w / 2, -w * ell / 12])
        fe += EI[e] * k0[e] * np.array([0, 1, 0, -1])
        dofs = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3]
        for i in range(4):
            c[dofs[i]] += fe[i]
            for j in range(4):
                P[dofs[i], dofs[j]] += ke[i, j]
    bounded = [i for i, x in enumerate(nodes) if bound(x) is not None]
    heights = np.array([bound(nodes[i]) for i in bounded])
    A = sparse.csc_matrix(
        (-np.ones(len(bounded)), (np.arange(len(bounded)), 2 * np.array(bounded))),
        shape=(len(bounded), 2 * n),
    )
    scale = 1e3  # mm, and the objective in units of the largest load: O(1) numbers
    obj = 1.0 / (np.max(np.abs(c)) / scale)
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-9
    settings.max_iter = 500
    solver = clarabel.DefaultSolver(
        sparse.triu(P.tocsc(), format="csc") * (obj / scale**2), c * (obj / scale), A,
        -heights * scale, [clarabel.NonnegativeConeT(len(bounded))], settings,
    )
    sol = solver.solve()
    assert str(sol.status) in ("Solved", "AlmostSolved"), sol.status
    force = np.zeros(n)
    force[bounded] = np.array(sol.z) * (scale / obj)  # the duals of the scaled problem
    return np.array(sol.x)[0::2] / scale, force


@pytest.mark.parametrize("rig", [RIG, WIDE])
def test_scale_readings_converge_to_the_brute_force_qp(rig):
    """The exact readings are the limit of the discretised problem's. Observed from
    L/50 to L/400 (three halvings): the error falls as h^1.8 on the paper rig and h^2.8
    on the wide one (one refinement at a time it jitters, the QP's touch points being
    pinned to its nodes); the shape converges alike."""
    volts = [0, 100, 0, 0, 50]
    eq = solve(PAPER, volts, ground=rig)
    force_errors, shape_errors = [], []
    for n in (50, 400):
        forces, nodes, y = _brute_force(PAPER, volts, rig, n)
        force_errors.append(np.max(np.abs(forces - eq.platform_forces)))
        shape_errors.append(np.max(np.abs(y - eq.height(nodes))))
    assert force_errors[1] < 1e-4 * eq.weight
    assert np.log2(force_errors[0] / force_errors[1]) / 3 > 1.5
    assert np.log2(shape_errors[0] / shape_errors[1]) / 3 > 1.5


# ------------------------------------------------------------ errors
def test_a_foundation_goes_to_its_own_solver_and_not_through_prepared():
    from piezocrawl.solver import Prepared

    eq = solve(PAPER, V_ON, ground=Foundation(1e6))
    assert eq.success and "Winkler foundation" in eq.message
    assert sum(c.force for c in eq.contacts) == pytest.approx(eq.weight, rel=1e-9)
    with pytest.raises(ConfigError, match="solved by solve"):
        Prepared(PAPER).solve(V_ON, ground=Foundation(1e6))


def test_platforms_that_cannot_carry_the_strip():
    with pytest.raises(NoEquilibriumError, match="do not carry the strip"):
        solve(PAPER, V_ON, ground=Platforms((Platform(0.05, 0.2),)))
    with pytest.raises(NoEquilibriumError, match="no platform lies under the strip"):
        solve(PAPER, V_ON, ground=Platforms((Platform(0.3, 0.4),)))


def test_clamps_and_zero_gravity_are_refused_on_platforms():
    with pytest.raises(ConfigError, match="clamp"):
        solve(PAPER, V_ON, ground=RIG, clamp="left")
    with pytest.raises(ConfigError, match="g: 0"):
        solve(PAPER, V_ON, ground=RIG, g=0)


def test_a_failure_is_returned_when_asked(monkeypatch):
    from piezocrawl import _ground_search

    monkeypatch.setattr(_ground_search, "BUDGET", 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        eq = solve(PAPER, V_ON, ground=RIG, raise_on_failure=False)
    assert not eq.success and eq.status == 2 and eq.ground is RIG
    with pytest.raises(NoEquilibriumError):
        solve(PAPER, V_ON, ground=RIG)


# ------------------------------------------------------------ spring-mounted platforms
@pytest.mark.parametrize("volts", [[0] * 5, [300] * 5, V_ON])
def test_a_strip_on_one_spring_platform_sinks_by_its_weight_over_k(volts):
    k = 1000.0
    eq = solve(PAPER, volts, ground=Platforms((Platform(-1.0, 1.0, stiffness=k),)))
    flat = solve(PAPER, volts)
    assert eq.success
    assert eq.platform_heights[0] == pytest.approx(-eq.weight / k, rel=1e-12)
    x = _grid()
    assert np.max(np.abs(eq.height(x) - (flat.height(x) - eq.weight / k))) < 1e-12
    assert eq.spring_residual <= 1e-9 * eq.weight


def test_stiff_scales_approach_the_rigid_rig():
    """The readings differ from the rigid rig's by O(1/k): a hundred times stiffer, a
    hundred times closer."""
    volts = [0, 100, 0, 0, 50]
    rigid = np.array(solve(PAPER, volts, ground=RIG).platform_forces)
    gaps = []
    for k in (1e6, 1e8):
        eq = solve(PAPER, volts, ground=paper_rig(stiffness=k))
        gaps.append(np.max(np.abs(np.array(eq.platform_forces) - rigid)))
    assert gaps[1] < 1e-6 * rigid.sum()
    assert 50 < gaps[0] / gaps[1] < 200


@pytest.mark.parametrize("volts", [[300, 300, 1000, 300, 250], [0, 100, 0, 0, 50]])
def test_soft_scales_hold_their_own_spring_law(volts):
    k = [1000.0, 500.0, None, 2000.0, 1000.0]
    rig = Platforms(tuple(Platform(p.start, p.end, s, 0.001 * i)
                          for i, (p, s) in enumerate(zip(RIG, k, strict=True))))
    eq = solve(PAPER, volts, ground=rig)
    _invariants(eq, Platforms(tuple(Platform(p.start, p.end, None, h) for p, h in
                                    zip(rig, eq.platform_heights, strict=True))))
    for p, h, f in zip(rig, eq.platform_heights, eq.platform_forces, strict=True):
        if p.stiffness is None:
            assert h == p.height
        else:
            assert p.stiffness * (p.height - h) == pytest.approx(f, abs=1e-9 * eq.weight)
    assert eq.spring_residual <= 1e-9 * eq.weight
    summary = eq.summary()
    assert summary["platform_forces_N"] == list(eq.platform_forces)
    assert summary["spring_residual_N"] == eq.spring_residual


# ------------------------------------------------------------ compiled and reference
@pytest.mark.parametrize("volts", [V_ON, [0, 100, 0, 0, 50], [300, 0, -200, 200, 200]])
def test_compiled_and_reference_paths_give_the_same_bits(volts):
    from piezocrawl import _beam

    results = []
    for compiled in (True, False):
        previous = _beam.set_compiled(compiled)
        try:
            results.append(solve(PAPER, volts, ground=RIG))
        finally:
            _beam.set_compiled(previous)
    fast, slow = results
    assert fast.platform_forces == slow.platform_forces
    for a, b in zip(fast.pieces, slow.pieces, strict=True):
        assert np.array_equal(a, b)


def test_solve_many_and_prepared_take_the_ground():
    from piezocrawl import solve_many
    from piezocrawl.solver import Prepared

    rows = [[0, 100, 0, 0, 50], [0, 110, 0, 0, 50]]
    many = solve_many(PAPER, rows, ground=RIG)
    for eq, volts in zip(many, rows, strict=True):
        alone = solve(PAPER, volts, ground=RIG)
        assert eq.platform_forces == alone.platform_forces
        assert Prepared(PAPER).solve(volts, ground=RIG).platform_forces == alone.platform_forces
