"""The discretised contact QP (``piezocrawl._qp``) on its own.

The QP minimises E[y] = 1/2 int EI (y'' - kappa0)^2 + int q g y + sum m g y over Hermite
cubic elements with y >= 0 at every node and element midpoint; the bounds' duals are the
nodal ground forces. Three kinds of check:

* cases whose contact set is known, where Hermite elements are *nodally exact*: with
  the load vector integrated consistently, the Green's function of y'''' = f for a
  nodal value is a piecewise cubic with its kinks at nodes, so it lies in the element
  space and the Galerkin solution matches the exact one at every node, whatever h;
* a convergence-rate test (scikit-fem's style) on a contact problem with a closed
  form, where the free boundary falls inside elements and limits the order;
* the QP's job in the solver: proposing where the paper robot touches the ground.
"""

import math

import numpy as np
import pytest

from piezocrawl import load_robot, solve
from piezocrawl._beam import PieceTable
from piezocrawl._qp import mesh, solve_qp
from piezocrawl._tolerances import Tolerances

G = 9.8


@pytest.fixture(scope="module")
def paper():
    return load_robot("paper")


def paper_table(robot, kappa, point_masses=(), g=G):
    t = robot.table
    return PieceTable.build(t.edges, t.EI, kappa, t.mass_per_length, list(point_masses), g)


# --------------------------------------------------------------------------- the mesh
def test_mesh_keeps_every_piece_boundary_and_the_element_size(paper):
    """Every piece boundary (segment junctions and payload positions) is a node, so each
    element lies in one piece; elements are as long as possible up to h_max."""
    tab = paper_table(paper, np.zeros(5), point_masses=[(0.0123, 0.005)])
    h_max = 0.5 / 37
    nodes, piece = mesh(tab, h_max)
    assert nodes[0] == tab.x0 and nodes[-1] == tab.x1
    assert np.all(np.diff(nodes) > 0)
    for xb in tab.x:
        assert np.min(np.abs(nodes - xb)) < 1e-15
    ell = np.diff(nodes)
    assert ell.max() <= h_max * (1 + 1e-9)
    assert piece.size == nodes.size - 1
    for j in range(len(tab.EI)):
        in_piece = ell[piece == j]
        # ceil((hi - lo) / h_max) equal elements: the fewest that respect h_max
        assert in_piece.size == math.ceil((tab.x[j + 1] - tab.x[j]) / h_max - 1e-9)
        assert np.allclose(in_piece, in_piece[0], rtol=1e-9)
    mids = 0.5 * (nodes[:-1] + nodes[1:])
    assert [tab.piece_at(m) for m in mids] == piece.tolist()


# --------------------------------------------------------------------------- known contact sets
def test_all_actuators_off_lie_flat(paper):
    """With every actuator off the strip is straight and y = 0 is the minimiser: the
    energy's only load is gravity, which the ground takes everywhere. The ground force
    density is then q g, so a node carries q g times its share of the length
    (h at an inner node, h/2 at the two ends), and the nodal forces add up to the
    weight. The interior-point method stops a hair above the bound (its slack shrinks
    with its tolerance, QP_TOLERANCE): every node stays below the height the proposal
    still counts as on the ground (Tolerances.qp_height_floor)."""
    tab = paper_table(paper, np.zeros(5))
    h = 0.01
    res = solve_qp(tab, False, False, h)
    assert res.status == "Solved"
    assert np.max(np.abs(res.y)) < Tolerances.qp_height_floor
    qg = np.asarray(paper.table.mass_per_length)[0] * G  # one laminate: q is uniform
    share = np.concatenate([[h / 2], np.full(res.nodes.size - 2, h), [h / 2]])
    # with the whole strip down, the node and midpoint bounds are all active and
    # redundant, so how the force splits between a node's and its elements' midpoint
    # duals is not unique; the interior-point method stops near the centre of that
    # face, each node's reading within a percent of its share (the total is exact)
    assert res.force == pytest.approx(qg * share, rel=1e-2)
    assert res.force.sum() == pytest.approx(paper.strip_mass * G, rel=1e-9)


@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("tip_mass", [0.0, 0.002])
def test_clamped_cantilever_clear_of_the_ground(side, tip_mass):
    """A uniform strip clamped at one end, curled up by kappa0 enough to stay off the
    ground: a cantilever under self-weight w = q g, a tip load P = m g at the free end
    and the natural curvature. Beam tables (x from the clamp):
    y = kappa0 x^2 / 2 - w x^2 (6 L^2 - 4 L x + x^2) / (24 EI) - P x^2 (3 L - x) / (6 EI).
    It stays clear when y > 0 for x > 0; near the clamp y ~ x^2 (kappa0 / 2 - w L^2 /
    (4 EI) - P L / (2 EI)), so kappa0 = 2 (w L^2 / (2 EI) + P L / EI) is well clear.
    Hermite elements are nodally exact here, so on a coarse mesh (5 elements) every nodal
    height matches to the QP's tolerance, and no node carries a ground force: what the
    interior-point method leaves on the bounds' duals is two orders of magnitude below
    the share of the force scale the proposal reads as contact
    (Tolerances.qp_force_noise)."""
    L, EI, q = 0.1, 0.0104, 0.0366
    w, P = q * G, tip_mass * G
    kappa = 2 * (w * L**2 / (2 * EI) + P * L / EI)
    tip_at = L if side == "left" else 0.0
    tab = PieceTable.build([0.0, L], [EI], [kappa], [q], [(tip_at, tip_mass)], G)
    res = solve_qp(tab, side == "left", side == "right", L / 5)
    x = res.nodes if side == "left" else L - res.nodes
    exact = (
        kappa * x**2 / 2
        - w * x**2 * (6 * L**2 - 4 * L * x + x**2) / (24 * EI)
        - P * x**2 * (3 * L - x) / (6 * EI)
    )
    assert np.all(exact[x > 0] > 0)
    assert res.y == pytest.approx(exact, rel=1e-8, abs=1e-9 * exact.max())
    assert np.max(np.abs(res.force)) < 1e-2 * Tolerances.qp_force_noise * (w * L + P)


# ----------------------------------------------------------- a closed form with contact
def curled_strip(overhang: float, L: float = 0.5, EI: float = 0.0104, q: float = 0.0366):
    """A uniform strip of length L with one natural curvature kappa0 on flat ground, and
    its exact shape (the paper's single clamped actuator, both ends at once).

    A flat region has M = -EI kappa0 and a free end M = 0, so each end lifts off over
    the length d over which gravity builds that moment up, q g d^2 / 2 = EI kappa0, i.e.
    d = sqrt(2 EI kappa0 / (q g)) (the paper's L_SUS). With s the distance from the
    lift-off point towards the end, M(s) = -q g (d - s)^2 / 2, and integrating
    y'' = kappa0 + M / EI twice from y(0) = y'(0) = 0:
    y(s) = kappa0 s^2 / 2 - q g ((d - s)^4 - d^4 + 4 d^3 s) / (24 EI).
    The ground carries q g on the flat part and a point force q g d at each lift-off
    point. Returns (table, kappa0, y(x)) for the overhang d given.
    """
    w = q * G
    kappa = w * overhang**2 / (2 * EI)
    tab = PieceTable.build([-L / 2, L / 2], [EI], [kappa], [q], [], G)
    lift_off = L / 2 - overhang

    def height(x):
        s = np.clip(np.abs(x) - lift_off, 0.0, None)
        d = overhang
        return kappa * s**2 / 2 - w * ((d - s) ** 4 - d**4 + 4 * d**3 * s) / (24 * EI)

    return tab, kappa, height


def test_curled_strip_closed_form_on_the_default_mesh():
    """At the solver's default element size (L/50) the QP is already within a few
    micrometres of the closed form (the tips rise 1.3 mm), carries the whole weight,
    and each lift-off point force q g d sits within an element of its exact place."""
    L, d = 0.5, 0.1 * (1 + 1 / math.pi)  # d chosen so the lift-off is not at a node
    tab, kappa, height = curled_strip(d, L)
    res = solve_qp(tab, False, False, L / 50)
    exact = height(res.nodes)
    assert exact.max() == pytest.approx(1.30e-3, rel=0.01)
    assert np.max(np.abs(res.y - exact)) < 2e-3 * exact.max()
    w = tab.q[0] * G
    assert res.force.sum() == pytest.approx(w * L, rel=1e-9)
    h = L / 50
    for sign in (-1, 1):
        near = np.abs(res.nodes - sign * (L / 2 - d)) < 1.5 * h
        # the point force plus the flat part's q g over about 3 h either side
        assert res.force[near].sum() == pytest.approx(w * d + w * 3 * h, rel=0.15)
    lifted = np.abs(res.nodes) > L / 2 - d + 1.5 * h
    assert np.all(res.force[lifted] < 1e-9 * w * L)


def test_qp_converges_at_second_order_through_the_free_boundary():
    """Order of the QP's nodal error against the closed form of :func:`curled_strip`.

    Away from contact the elements are nodally exact, so all the error comes from the
    free boundary: the ground is imposed only at nodes and midpoints, and the exact
    lift-off point x_c lies inside an element. The discrete solution lifts off at an
    effective point a distance delta = O(h) from x_c. The lift-off point of the exact
    solution is where the energy is stationary with respect to it (y'' = 0 there, since
    M = -EI kappa0 on both sides), so the shape errs only at second order in delta: the
    overhang of length l clamped at its lift-off has tip height
    kappa0 l^2 / 2 - q g l^4 / (8 EI), whose l-derivative vanishes at l = d and whose
    second derivative is -2 kappa0; the tip error is about kappa0 delta^2 = O(h^2),
    not the O(h^4) of smooth solutions.

    delta depends on where x_c falls in its element (the fraction theta), so on nested
    meshes the error ratio jumps about. Each h therefore takes the worst of four strips
    whose lift-off sits at theta = 1/8, 3/8, 5/8, 7/8 of an element, the error divided
    by kappa0 (which varies by O(h) between them). Measured: 9.9e-5, 3.5e-5, 8.2e-6,
    1.9e-6, 4.4e-7 m^2 for L/h = 10 ... 160; fitted order 1.98 (each halving 4.3x
    past the coarsest). Finer meshes reach Clarabel's tolerance (status AlmostSolved
    from about L/h = 300).
    """
    L = 0.5
    hs, errors = [], []
    for n in (10, 20, 40, 80, 160):
        h = L / n
        worst = 0.0
        for theta in (0.125, 0.375, 0.625, 0.875):
            overhang = (round(0.23 * n) + theta) * h
            tab, kappa, height = curled_strip(overhang, L)
            res = solve_qp(tab, False, False, h)
            worst = max(worst, float(np.max(np.abs(res.y - height(res.nodes)))) / kappa)
        hs.append(h)
        errors.append(worst)
    order = np.polyfit(np.log(hs), np.log(errors), 1)[0]
    assert 1.8 < order < 2.4, (order, errors)
    ratios = np.array(errors[1:-1]) / np.array(errors[2:])
    assert np.all(ratios > 3.0), ratios


# --------------------------------------------------------------------------- the QP's job
def test_qp_finds_where_the_paper_robot_touches(paper):
    """The QP proposes the topology the exact solver then solves. On the paper robot at
    (300, 300, 1000, 300, 300) V the exact solution rests on two points (the paper's
    +-141.9 mm; the hump between and the curled ends lifted): on the default mesh the
    QP's ground force is all within two elements of those points, splits the weight
    equally by the strip's mirror symmetry, and its nodal heights are within 2 % of the
    hump's height of the exact shape.

    (Point contacts converge erratically under refinement: the discrete contact locks
    onto the nearest node or midpoint, and how far that is from the exact point changes
    from mesh to mesh; the free-boundary argument of the rate test above holds only on
    average. The solver needs the topology from the QP, not its accuracy.)
    """
    v = [300, 300, 1000, 300, 300]
    eq = solve(paper, v)
    points = sorted(c.x_start for c in eq.contacts)
    assert [c.kind for c in eq.contacts] == ["point", "point"]
    assert points[1] == pytest.approx(0.1419, abs=5e-5)
    h = paper.total_length / 50
    res = solve_qp(paper_table(paper, paper.natural_curvature(v)), False, False, h)
    loaded = res.force > 1e-6 * res.force.sum()
    near = np.min(np.abs(res.nodes[:, None] - np.array(points)[None, :]), axis=1) < 2 * h
    assert np.all(near[loaded])
    weight = paper.strip_mass * G
    # balance and mirror symmetry to the QP's feasibility tolerance (QP_TOLERANCE, in
    # units of the largest load, here the 1000 V actuator's EI kappa0)
    assert res.force.sum() == pytest.approx(weight, rel=1e-8)
    assert res.force[res.nodes < 0].sum() == pytest.approx(weight / 2, rel=1e-6)
    assert np.max(np.abs(res.y - eq.height(res.nodes))) < 0.02 * eq.max_height


@pytest.mark.parametrize("n_elements", [50, 200])
def test_a_solved_qp_carries_the_weight(paper, n_elements):
    """On the meshes the solver uses first (L/50, solved by the banded kernel, and its
    first fallback L/200, by Clarabel) the QP reports "Solved" and the nodal forces,
    the duals of y >= 0, balance the weight: the QP is a complete force balance of
    the discretised strip (no clamp here)."""
    v = [300, 300, 1000, 300, 300]
    tab = paper_table(paper, paper.natural_curvature(v))
    res = solve_qp(tab, False, False, paper.total_length / n_elements)
    assert res.status == "Solved"
    assert res.force.sum() == pytest.approx(paper.strip_mass * G, rel=1e-8)
    assert res.y.min() > -1e-12


def test_qp_solves_on_the_solvers_finest_fallback_mesh(paper):
    """``solve`` falls back to QP meshes of length/200 and length/800 when the coarse
    one's topology cannot be certified. With Clarabel's default equilibration and static
    regularisation the finest failed (InsufficientProgress, no ground force, the strip
    floating 0.5 mm up): the element stiffness ~ EI / h^3 against loads ~ q g h spoil
    them. The QP then retries with its lean settings (no equilibration), which solve
    it, and the result converges to the exact solution on the
    paper robot at (300, 300, 1000, 300, 300) V (two point contacts, each carrying half
    the weight by the mirror symmetry): at L/800 (h = 0.625 mm) all the ground force lies
    within 1.5 h of the exact points (at L/50 it is 2 h = 2 cm), each half carries half the
    weight, and the nodal heights are within 0.2 % of the hump of the exact shape (2 % at
    L/50; point contacts converge erratically, see above, but a 16 times finer mesh brings
    them closer). The weight balance holds to the dual residual Clarabel allows, about
    QP_TOLERANCE in units of the largest load (the 1000 V actuator's EI kappa0, 0.04 of
    the weight) on each of the 1,600 dofs: 1e-6 of the weight."""
    v = [300, 300, 1000, 300, 300]
    eq = solve(paper, v)
    points = sorted(c.x_start for c in eq.contacts)
    assert [c.kind for c in eq.contacts] == ["point", "point"]
    tab = paper_table(paper, paper.natural_curvature(v))
    h = paper.total_length / 800
    res = solve_qp(tab, False, False, h)
    assert res.status == "Solved"
    weight = paper.strip_mass * G
    assert res.force.sum() == pytest.approx(weight, rel=1e-6)
    assert res.force[res.nodes < 0].sum() == pytest.approx(weight / 2, rel=1e-6)
    loaded = res.force > 1e-6 * weight
    near = np.min(np.abs(res.nodes[:, None] - np.array(points)[None, :]), axis=1) < 1.5 * h
    assert np.all(near[loaded])
    assert np.max(np.abs(res.y - eq.height(res.nodes))) < 2e-3 * eq.max_height


def test_the_paper_case_reads_as_solved(paper):
    """What the driver acts on is the status's reading, not its text: on the paper robot at
    (300, 300, 1000, 300, 300) V on the default mesh (length / 50) the banded kernel
    meets its tolerances (see test_a_solved_qp_carries_the_weight), so the result
    says solved, neither inaccurate nor failed, and its status is Clarabel's name of
    that outcome, Solved. The readings of the other statuses follow Clarabel's
    documentation: AlmostSolved met only the reduced tolerances; NumericalError and
    InsufficientProgress (seen at L/800 with Clarabel's default settings) are
    failures."""
    import clarabel

    from piezocrawl._qp import QPResult

    v = [300, 300, 1000, 300, 300]
    tab = paper_table(paper, paper.natural_curvature(v))
    res = solve_qp(tab, False, False, paper.total_length / 50)
    assert res.status == str(clarabel.SolverStatus.Solved)
    assert res.solved and not res.inaccurate and not res.failed
    empty = np.zeros(0)
    for status, solved, inaccurate in [
        (clarabel.SolverStatus.AlmostSolved, False, True),
        (clarabel.SolverStatus.NumericalError, False, False),
        (clarabel.SolverStatus.InsufficientProgress, False, False),
    ]:
        other = QPResult(empty, empty, empty, str(status))
        assert (other.solved, other.inaccurate, other.failed) == (
            solved,
            inaccurate,
            not (solved or inaccurate),
        )


# --------------------------------------------------------------------------- the cached structure
def test_no_load_lies_flat_whatever_was_solved_before(paper):
    """With no gravity and every actuator off nothing loads the strip: the energy
    1/2 int EI y''^2 is never negative and the straight strip on the ground (y = 0, no
    ground force) reaches its minimum, 0. The QP must say so also right after a loaded
    QP on the same mesh (the cached solver then holds another problem's data; the
    all-zero linear term cannot be scaled to a largest load of 1)."""
    h = paper.total_length / 50
    loaded = paper_table(paper, paper.natural_curvature([300, 300, 1000, 300, 300]), g=0.0)
    solve_qp(loaded, True, False, h)
    res = solve_qp(paper_table(paper, np.zeros(5), g=0.0), True, False, h)
    assert res.solved
    assert np.all(res.y == 0.0) and np.all(res.force == 0.0)


def test_a_solve_does_not_depend_on_the_one_before(paper):
    """The cached solver takes each QP's data anew: the same QP solved after two other
    configurations on the same mesh (one with end masses, which move no node since the
    ends are nodes already) gives bit for bit what it gave first."""
    h = paper.total_length / 50
    first = paper_table(paper, paper.natural_curvature([12, 0, -40, 300, 7]))
    a = solve_qp(first, False, False, h)
    solve_qp(
        paper_table(paper, paper.natural_curvature([300, 300, 1000, 300, 300])), False, False, h
    )
    masses = [(-0.25, 0.005), (0.25, 0.005)]
    solve_qp(
        paper_table(paper, paper.natural_curvature([0.1, 0, 0, 0, 0]), masses), False, False, h
    )
    b = solve_qp(first, False, False, h)
    assert np.array_equal(a.y, b.y) and np.array_equal(a.force, b.force)


def test_a_different_robot_or_mesh_never_reuses_a_structure(paper):
    """The cache is keyed by everything the stiffness and constraints depend on. A
    payload between nodes adds a node (a piece boundary), a clamp adds equalities, a
    stiffer strip scales the stiffness: each must give the result of a QP built afresh,
    checked here on the cantilever closed form of
    test_clamped_cantilever_clear_of_the_ground after the same mesh was used unclamped
    and with another EI."""
    L, EI, q = 0.1, 0.0104, 0.0366
    w = q * G
    kappa = 2 * w * L**2 / (2 * EI)
    for other_EI, clamp in [(2 * EI, True), (EI, False)]:
        solve_qp(PieceTable.build([0.0, L], [other_EI], [kappa], [q], [], G), clamp, False, L / 5)
    tab = PieceTable.build([0.0, L], [EI], [kappa], [q], [], G)
    res = solve_qp(tab, True, False, L / 5)
    x = res.nodes
    exact = kappa * x**2 / 2 - w * x**2 * (6 * L**2 - 4 * L * x + x**2) / (24 * EI)
    assert res.y == pytest.approx(exact, rel=1e-8, abs=1e-9 * exact.max())
    with_mass = PieceTable.build([0.0, L], [EI], [kappa], [q], [(0.0123, 0.0)], G)
    assert solve_qp(with_mass, True, False, L / 5).nodes.size == res.nodes.size + 1


@pytest.mark.parametrize(
    "preset,volts,masses,clamp",
    [
        ("paper", [300, 300, 1000, 300, 300], [], None),
        ("paper", [0, 120, -300, 0, 45], [(-0.25, 0.005), (0.25, 0.005)], None),
        ("datasheet", [12, 0, 700, 300, 0], [(0.1, 0.004)], "left"),
        ("datasheet", [0.3, 0, 0, 2.0, 0.1], [], "both"),
    ],
)
def test_the_lean_qp_proposes_what_the_reference_proposes(preset, volts, masses, clamp):
    """The cached QP (the banded kernel on this mesh; in the nearly flat last case the lean
    Clarabel QP, without equilibration or iterative refinement) stops at a looser
    tolerance; the reference (``reference=True``: built afresh, Clarabel's full
    settings at 1e-11) is the QP as it was. The QP only proposes: on a few
    configurations (both presets, masses, clamps) both propose the same contact
    topology (points within a micrometre), and their nodal heights differ by less
    than 1e-3 of the highest node. (In the nearly flat last case, 36 nm high, the
    lean QP leaves the nodes on the ground up to 2.6 pm up, above the proposal's
    height floor; the ground forces mark them, and the topology is the same.)"""
    from piezocrawl._problem import setup
    from piezocrawl._proposal import topology_from_qp

    robot = load_robot(preset)
    p = setup(robot, volts, None, masses, clamp, None, False)
    h = p.tol.length / 50
    lean = solve_qp(p.tab, p.clamp_left, p.clamp_right, h)
    ref = solve_qp(p.tab, p.clamp_left, p.clamp_right, h, reference=True)
    assert lean.solved and ref.solved
    args = (p.clamp_left, p.clamp_right, p.tol)
    got, want = topology_from_qp(p.tab, lean, *args), topology_from_qp(p.tab, ref, *args)
    assert [f.kind for f in got] == [f.kind for f in want]
    # a point's place is its nodes' force-weighted mean: the same to a micrometre
    ends = np.array([(f.a, f.b) for f in got]) - np.array([(f.a, f.b) for f in want])
    assert np.max(np.abs(ends)) < 1e-6
    assert np.max(np.abs(lean.y - ref.y)) < 1e-3 * ref.y.max()


def test_a_failed_qp_still_proposes(paper, monkeypatch):
    """A QP that stops short (here the banded kernel's iteration limit cut to 2, so it reports
    a failure and Clarabel solves the first mesh's QP instead, and the lean settings'
    iteration limit cut to 4, so that QP ends MaxIterations) still proposes from its
    last iterate, and the exact search certifies from it the same equilibrium as from a
    solved QP: the paper case's two contact points at +-141.9 mm, each carrying half the
    weight. (Measured on 200 random configurations with the first QP cut at 5
    iterations: proposing from it tried 1,040 topologies against 1,802 when that start
    is skipped, at the same mean time, 79 ms; every configuration certified either way:
    bench/bench_qp.py's configurations, see the final report of issue #10.)"""
    import piezocrawl._qp as qp_module

    v = [300, 300, 1000, 300, 300]
    monkeypatch.setattr(qp_module, "QP_MAX_ITER", 4)
    monkeypatch.setattr(qp_module, "BANDED_MAX_ITER", 2)
    qp_module.qp_structure.cache_clear()  # the kept solvers hold the settings
    try:
        tab = paper_table(paper, paper.natural_curvature(v))
        cut = solve_qp(tab, False, False, paper.total_length / 50)
        assert cut.failed and cut.status == "MaxIterations" and cut.method == "clarabel"
        eq = solve(paper, v)
    finally:
        qp_module.qp_structure.cache_clear()
    assert eq.success
    assert [c.kind for c in eq.contacts] == ["point", "point"]
    assert eq.contacts[1].x_start == pytest.approx(0.1419, abs=5e-5)
    for c in eq.contacts:
        assert c.force == pytest.approx(eq.weight / 2, rel=1e-9)


def test_the_fallback_meshes_keep_the_full_settings():
    """The solver's fallback QPs (length / 200 and / 800) meet the hard cases. On a
    sub-volt set with end masses (0.021 V on #3 alone: the strip lies flat but for
    picometre bumps at the #3 junctions) the banded kernel's answer there is the
    reference's (Clarabel's full settings, an independent solver) to 1e-13 m, the same
    weight carried to 1e-9, and the solve certifies (its exact solution was once
    reached only from the length / 800 proposal of the full settings)."""
    robot = load_robot("datasheet")
    volts = [0.0, 0.0, 0.021256953101191866, 0.0, 0.0]
    masses = [(-0.25, 0.00852209541106588), (0.25, 0.002041795273391776)]
    from piezocrawl._problem import setup

    p = setup(robot, volts, None, masses, None, None, False)
    for d in (200, 800):
        h = p.tol.length / d
        res = solve_qp(p.tab, False, False, h)
        ref = solve_qp(p.tab, False, False, h, reference=True)
        assert ref.solved or ref.inaccurate
        assert res.method == "banded" and res.solved
        assert np.max(np.abs(res.y - ref.y)) <= 1e-13
        assert res.force.sum() == pytest.approx(ref.force.sum(), rel=1e-9)
    assert solve(robot, volts, masses=masses).success


def test_contact_runs_are_the_maximal_runs_of_contact_nodes():
    """The proposal groups the nodes read as touching into runs (each becomes a contact
    feature): every maximal run of consecutive True values, first and last index, as a
    brute force finds them (each True node whose left neighbour is not True starts a
    run, which ends before the next False node or at the end)."""
    from piezocrawl._proposal import _runs

    rng = np.random.default_rng(7)
    for _ in range(500):
        contact = rng.random(int(rng.integers(0, 25))) < rng.random()
        want = []
        for i, on in enumerate(contact):
            if on and (i == 0 or not contact[i - 1]):
                j = i
                while j + 1 < contact.size and contact[j + 1]:
                    j += 1
                want.append((i, j))
        assert _runs(contact) == want


def test_a_failed_banded_first_qp_falls_back_to_clarabel(monkeypatch):
    """When the banded kernel does not converge (forced here on every call), the first
    QP is Clarabel's on the kernel's own linear term, and the certified equilibria are
    the ones the banded proposals lead to (the review found this fallback untested)."""
    import dataclasses

    from piezocrawl import _qp

    robot = load_robot("paper")
    sets = [[300, 300, 1000, 300, 300], [0, 0, 1000, 0, 0], [300, 0, 1000, 0, 300],
            [120, -40, 500, 200, 0], [360, 360, -500, 360, 360]]
    plain = [solve(robot, v) for v in sets]
    real = _qp.QPStructure.solve_coarse
    calls = []

    def failing(self, tab):
        ip = real(self, tab)
        calls.append(ip.load)
        return dataclasses.replace(ip, status=ip.status + 100) if ip.converged else ip

    monkeypatch.setattr(_qp.QPStructure, "solve_coarse", failing)
    forced = [solve(robot, v) for v in sets]
    assert calls
    for a, b in zip(plain, forced, strict=True):
        assert a.success and b.success
        assert [c.kind for c in a.contacts] == [c.kind for c in b.contacts]
        np.testing.assert_allclose(b.height(b.grid(301)), a.height(a.grid(301)),
                                   rtol=0, atol=1e-12)


# --------------------------------------------------------------------------- long strips
def test_a_long_strip_has_five_elements_per_actuator(paper):
    """length / 50 puts 80 mm elements on a 40-actuator strip of 10 cm actuators (4 m):
    the QP's elements are at most a fifth of the longest stretch of uniform pieces
    instead, 100 mm / 5 = 20 mm, 5 per actuator, solved by the banded kernel still; the
    paper robot (5 stretches, 10 mm elements) keeps length / 50, and so does a strip
    whose actuators all have one voltage (one uniform stretch: the whole strip)."""
    from piezocrawl._qp import element_size

    long = paper.with_segments([i % 5 for i in range(40)], name="paper-40")
    rng = np.random.default_rng(3)
    kappa = rng.uniform(-1.0, 1.0, 40)
    tab = paper_table(long, kappa)
    L = 4.0
    assert long.total_length == pytest.approx(L, rel=1e-12)
    assert element_size(tab, L / 50) == pytest.approx(0.02, rel=1e-12)
    res = solve_qp(tab, False, False, L / 50)
    assert res.method == "banded"
    assert np.diff(res.nodes).max() == pytest.approx(0.02, rel=1e-9)
    assert res.nodes.size == 40 * 5 + 1
    flat = paper_table(long, np.zeros(40))
    assert element_size(flat, L / 50) == L / 50
    short = paper_table(paper, [0.3, 0.2, -1.0, 0.2, 0.3])
    assert element_size(short, 0.5 / 50) == 0.5 / 50


def test_a_contact_run_the_junction_bump_swallows_is_two_touch_points():
    """Three contact nodes at -20, 0, 20 mm around a junction at 0 whose bump start
    half-width, 0.25 sqrt(2 dM / (q g)) = 0.25 sqrt(2 x 0.05 / 0.01) = 0.79 m, covers
    them all: the run is not dropped (it was) but read as a touch point at each node
    beside the junction, where the exact touch points straddle the bump."""
    from piezocrawl._proposal import topology_from_qp
    from piezocrawl._qp import QPResult

    # EI 0.05 N m^2, kappa0 0 | 1 1/m: a moment jump of 0.05 N m at 0; q g = 0.01 N/m
    tab = PieceTable.build([-0.1, 0.0, 0.1], [0.05, 0.05], [0.0, 1.0], [0.01 / G] * 2, [], G)
    nodes = np.linspace(-0.1, 0.1, 11)
    y = np.abs(nodes) * 1e-3
    force = np.where(np.abs(nodes) < 0.025, 1e-3, 0.0)
    qp = QPResult(nodes, y, force, "Solved", "banded")
    tol = Tolerances.for_table(tab, 0.01 * 0.2)
    feats = topology_from_qp(tab, qp, False, False, tol)
    assert [(f.kind, f.a) for f in feats] == [("point", nodes[4]), ("point", nodes[6])]
    assert nodes[4] == pytest.approx(-0.02) and nodes[6] == pytest.approx(0.02)


# --------------------------------------------------------------------------- near-flat strips
NEAR_FLAT_SETS = [([2, 0, -3, 0, 2], []), ([1, 1, 1, 1, 1], []),
                  ([3, 0, 0, 0, 3], [(-0.25, 0.005), (0.25, 0.005)]), ([0, 2, 0, -2, 0], [])]


def _near_flat_qp(robot, volts, masses, clamp_left=False, clamp_right=False):
    from piezocrawl._problem import setup

    p = setup(robot, volts, None, masses, None, None, False)
    h = p.tol.length / 50
    return p, solve_qp(p.tab, clamp_left, clamp_right, h), h


@pytest.mark.parametrize("volts, masses", NEAR_FLAT_SETS)
def test_a_near_flat_qp_reads_clarabels_answer_only_on_demand(paper, volts, masses):
    """A strip of a few volts lies within a micrometre of the ground: the first QP keeps
    the banded answer for the proposal and Clarabel's (the path these QPs took before)
    unsolved until read. Read, its heights and forces are bit for bit those of the same
    QP solved by Clarabel alone (``banded=False``: the same linear term, the same kept
    solver). Its proposal needs no force-weighted touch point here, so it is read from
    the banded answer without solving Clarabel's, and it is the very list Clarabel's
    answer gives."""
    from piezocrawl._proposal import _features, topology_from_qp
    from piezocrawl._qp import NEAR_FLAT_HEIGHT, NearFlatQP

    p, qp, h = _near_flat_qp(paper, volts, masses)
    assert isinstance(qp, NearFlatQP)
    assert 0 < qp.banded_y.max() < NEAR_FLAT_HEIGHT
    feats = topology_from_qp(p.tab, qp, False, False, p.tol)
    assert qp.method == "banded"  # Clarabel was not asked
    ref = solve_qp(p.tab, False, False, h, banded=False)
    assert np.array_equal(qp.y, ref.y) and np.array_equal(qp.force, ref.force)
    assert qp.method == "clarabel"
    assert feats == _features(p.tab, ref.nodes, ref.y, ref.force, False, False, p.tol)[0]


def test_a_near_flat_touch_point_at_two_nodes_reads_clarabels_answer():
    """Where the proposal places a touch point at two nodes' force-weighted mean (regression
    configuration 222: the packaged paper robot, clamped right, 75 nm high), the
    banded and Clarabel answers put it a few nm apart, and Newton's certified digits
    follow the start: the proposal is read from Clarabel's answer there, the list
    Clarabel alone proposes, bit for bit."""
    import json
    from pathlib import Path

    from beam_checks import regression_recorder
    from piezocrawl._proposal import _features, topology_from_qp
    from piezocrawl._qp import NearFlatQP

    rec = regression_recorder()
    record = json.loads((Path(__file__).parent / "data" / "regression.json").read_text())
    cfg = record["configurations"][222]
    robot = rec.robot_for(cfg["robot"], record["custom_robots"])
    assert cfg["clamp"] == "right" and not cfg["masses"]
    p, qp, h = _near_flat_qp(robot, cfg["voltages"], [], clamp_right=True)
    assert isinstance(qp, NearFlatQP)
    banded, weighted = _features(p.tab, qp.nodes, qp.banded_y, qp.banded_force,
                                 False, True, p.tol)
    assert weighted and any(f.kind == "point" for f in banded)
    feats = topology_from_qp(p.tab, qp, False, True, p.tol)
    assert qp.method == "clarabel"
    ref = solve_qp(p.tab, False, True, h, banded=False)
    assert feats == _features(p.tab, ref.nodes, ref.y, ref.force, False, True, p.tol)[0]
    assert feats != banded  # the point moved: why Clarabel's answer is read there


@pytest.mark.parametrize("volts, masses", NEAR_FLAT_SETS)
def test_a_near_flat_strip_certifies_as_from_clarabels_proposal(paper, volts, masses,
                                                                monkeypatch):
    """The whole solve of a near-flat strip from the banded proposal against the solve
    from Clarabel's (the proposal made to read Clarabel's answer, as before the banded
    reading): both certified, the same contacts, heights and forces bit for bit."""
    import piezocrawl._proposal as proposal

    now = solve(paper, volts, masses=masses)

    class Never:  # no result is a NearFlatQP: the proposal reads .y and .force
        pass

    monkeypatch.setattr(proposal, "NearFlatQP", Never)
    before = solve(paper, volts, masses=masses)
    assert now.success and before.success
    assert [(c.kind, c.x_start, c.x_end, c.force) for c in now.contacts] == \
        [(c.kind, c.x_start, c.x_end, c.force) for c in before.contacts]
    x = now.grid(201)
    assert np.array_equal(now.height(x), before.height(x))


def test_a_touch_point_on_a_junction_is_proposed_off_it():
    """A finer QP's answer (length / 200) loaded at one node, the junction between
    actuators 3 and 4 (x = 50 mm, where the flat moment jumps: 300 V against 0 V), its
    neighbours carrying noise: the force-weighted mean is the junction itself, and the
    proposal moves it JUNCTION_OFFSET of an element toward the heavier neighbour (by
    hand: x_j + 1e-6 (x_{k-1} - x_j) with the left one heavier, x_j + 1e-6 (x_{k+1} -
    x_j) with the right), never onto the junction; a touch point two elements away is
    left where the weights put it. On the first mesh (length / 50) the same answer's
    point stays on the junction."""
    from piezocrawl._beam import POINT
    from piezocrawl._problem import setup
    from piezocrawl._proposal import JUNCTION_OFFSET, topology_from_qp
    from piezocrawl._qp import QPResult

    p = setup(load_robot("paper"), [0.0, 0.0, 300.0, 0.0, 0.0], None, [], None, None, False)
    xj = p.tab.x[3]
    assert p.tab.moment_jumps[3] > p.tol.moment and abs(xj - 0.05) < 1e-12
    nodes = mesh(p.tab, p.tol.length / 200)[0]
    k = int(np.argmin(np.abs(nodes - xj)))
    assert nodes[k] == xj and JUNCTION_OFFSET == 1e-6
    y = np.full(nodes.size, 1e-3)
    y[k] = 0.0
    for heavier, expected in ((k - 1, xj + 1e-6 * (nodes[k - 1] - xj)),
                              (k + 1, xj + 1e-6 * (nodes[k + 1] - xj))):  # fmt: skip
        force = np.zeros(nodes.size)
        force[k], force[heavier] = 1e-2, 2e-13
        features = topology_from_qp(p.tab, QPResult(nodes, y, force, "Solved"), False, False,
                                    p.tol, finer=True)  # fmt: skip
        (point,) = [f for f in features if f.kind == POINT]
        assert point.a == point.b == pytest.approx(expected, abs=1e-15)
        assert point.a != xj
    first = mesh(p.tab, p.tol.length / 50)[0]
    kf = int(np.argmin(np.abs(first - xj)))
    yf, ff = np.full(first.size, 1e-3), np.zeros(first.size)
    yf[kf], ff[kf], ff[kf - 1] = 0.0, 1e-2, 2e-13
    features = topology_from_qp(p.tab, QPResult(first, yf, ff, "Solved"), False, False, p.tol)
    assert [f.a for f in features if f.kind == POINT] == [xj]
    # two elements to the left: the weighted mean of the node and its right neighbour
    force = np.zeros(nodes.size)
    force[k - 3], force[k - 2] = 3e-3, 1e-3
    y = np.full(nodes.size, 1e-3)
    y[k - 3] = y[k - 2] = 0.0
    features = topology_from_qp(p.tab, QPResult(nodes, y, force, "Solved"), False, False,
                                p.tol, finer=True)  # fmt: skip
    (point,) = [f for f in features if f.kind == POINT]
    assert point.a == pytest.approx(0.75 * nodes[k - 3] + 0.25 * nodes[k - 2], abs=1e-15)
