"""The banded kernel on the finer QP meshes (length / 200 and / 800).

Expected values come another way: the whole weight of a free strip carried by the
ground (force balance, a closed form), the straight strip's y = 0 (a closed form),
Clarabel (an independent solver) at 1e-11 on the same QP where it reports 'Solved',
the KKT conditions evaluated with dense matrices built from the Hermite basis, and the
pure-Python twin for the compiled kernel's bits.
"""

from __future__ import annotations

import numpy as np
import pytest

import piezocrawl._qp as qp_module
from piezocrawl import _beam, _obstacle, load_robot
from piezocrawl._problem import setup
from piezocrawl._qp import (
    FINE_BANDED_GAP_TOLERANCE,
    FINE_BANDED_ROUNDING,
    FINE_BANDED_TOLERANCE,
    NearFlatQP,
    element_size,
    qp_structure,
    solve_qp,
)
from test_obstacle import clarabel_reference, dense_B, dense_P, random_configurations

G = 9.8
FREE = [c for c in random_configurations(40, 3) if c[3] is None and c[4] != 0.0][:6]
ANY = [c for c in random_configurations(40, 5) if c[4] != 0.0][:8]


@pytest.fixture(autouse=True)
def fine_banded(monkeypatch):
    """The finer meshes on the banded kernel (the solver's setting, set here whatever
    it is: _qp.FINE_BANDED)."""
    monkeypatch.setattr(qp_module, "FINE_BANDED", True)


def fine(config, divisions):
    """(problem, structure, h) of a configuration's QP at length / ``divisions``."""
    preset, volts, masses, clamp, g = config
    p = setup(load_robot(preset), volts, None, list(masses), clamp, g, False)
    h = p.tol.length / divisions
    st = qp_structure(p.tab.x, p.tab.EI, p.clamp_left, p.clamp_right, element_size(p.tab, h))
    return p, st, h


def weight(tab) -> float:
    """The strip's and its point masses' weight, N: g (sum q_k l_k + sum m_j)."""
    return tab.g * (float(np.sum(np.asarray(tab.q) * np.diff(tab.x))) + float(np.sum(tab.mass)))


@pytest.mark.parametrize("divisions", [200, 800])
@pytest.mark.parametrize("config", FREE)
def test_a_free_strip_rests_its_whole_weight_on_the_ground(config, divisions):
    """No clamp: the ground alone holds the strip, so its nodal forces add up to the
    weight (the rigid translation is in the stiffness's null space: the stationarity
    condition's y-rows summed give sum f = sum of the y-loads, the weight). The banded
    fine QP meets it to its stationarity tolerance (1e-9 of the largest load per dof,
    times the dofs: 1e-6 relative asserted). Clarabel's full settings end these
    AlmostSolved at length / 800 and miss it by up to 0.3 % (measured), the reason its
    answer is no reference there."""
    p, st, h = fine(config, divisions)
    qp = solve_qp(p.tab, False, False, h)
    assert qp.method == "banded" and qp.solved
    assert qp.force.sum() == pytest.approx(weight(p.tab), rel=1e-6)
    assert qp.y.min() >= 0.0 and qp.force.min() >= 0.0


@pytest.mark.parametrize("divisions", [200, 800])
def test_a_straight_strip_lies_flat_on_a_fine_mesh(divisions):
    """Every actuator off: y = 0 is the only minimiser (test_obstacle's closed form),
    the forces add up to the strip's weight. Near flat, yet on a finer mesh the banded
    answer is read alone (a plain QPResult, no Clarabel answer at hand), and Clarabel's
    full settings (an independent solver) give the same y = 0 to the same 1e-12 m."""
    robot = load_robot("paper")
    p, st, h = fine(("paper", [0] * 5, [], None, None), divisions)
    qp = solve_qp(p.tab, False, False, h)
    assert not isinstance(qp, NearFlatQP) and qp.method == "banded" and qp.solved
    assert np.max(np.abs(qp.y)) < 1e-12  # metres: 1e-9 mm
    assert qp.force.sum() == pytest.approx(robot.strip_mass * G, rel=1e-9)
    full = solve_qp(p.tab, False, False, h, banded=False)
    assert full.method == "clarabel" and np.max(np.abs(full.y)) < 1e-12


@pytest.mark.parametrize("config", ANY)
def test_the_fine_banded_solution_is_clarabels_where_clarabel_solves_it(config):
    """At length / 200, where Clarabel at 1e-11 (an independent solver, the QP built from
    _qp's sparse matrices) reports 'Solved': the same nodal heights to 1e-6 of the
    highest node plus 1e-8 mm (both stop a hair above the active bounds: the banded
    gap bound 1e-12 leaves slacks of ~1e-9 mm where a contact's multiplier is ~1e-3),
    and the same energy to 1e-9 in the scaled units (loads of order 1)."""
    p, st, h = fine(config, 200)
    res = st.solve_fine(p.tab)
    assert res.converged, res.status
    c = st.linear_term(p.tab)
    obj = 1.0 / (float(np.max(np.abs(c))) * qp_module.MM)
    scale, q = qp_module.MM**2 * obj, c * qp_module.MM * obj
    u_ref, _ = clarabel_reference(st, scale, q)
    y, y_ref = res.u[0::2] / qp_module.MM, u_ref[0::2]  # both in mm
    assert np.max(np.abs(y - y_ref)) <= 1e-6 * np.max(np.abs(y_ref)) + 1e-8
    P = dense_P(st.element_stiffness * scale)
    u = res.u / qp_module.MM

    def energy(v):
        return 0.5 * v @ P @ v + q @ v

    assert energy(u) == pytest.approx(energy(u_ref), abs=1e-9 * max(1.0, abs(energy(u_ref))))


@pytest.mark.parametrize("config", ANY[:4])
def test_the_fine_kkt_conditions_hold_to_the_rounding_floor(config):
    """At length / 800, dense: stationarity P u + q - B'z on the free dofs within
    FINE_BANDED_TOLERANCE plus FINE_BANDED_ROUNDING times max_i sum_j |P_ij| |u_j| (the
    rounding the kernel's residual carries: ~eps times that, 1e-8 to 5e-7 here, more
    than the absolute bound), feasibility within the tolerance, the gap s'z within
    FINE_BANDED_GAP_TOLERANCE, s and z positive; the fused call (solve_fine, its band
    scaled in another order) the same heights to 1e-6 of the highest."""
    p, st, h = fine(config, 800)
    c = st.linear_term(p.tab)
    obj = 1.0 / (float(np.max(np.abs(c))) * qp_module.MM)
    K = st.element_stiffness * (qp_module.MM**2 * obj)
    q = c * qp_module.MM * obj
    nodes_b, mid = st.rows
    args = (K, st.fixed, nodes_b, mid, q, FINE_BANDED_TOLERANCE, 80)
    res = _obstacle.solve_obstacle(*args, FINE_BANDED_GAP_TOLERANCE, FINE_BANDED_ROUNDING)
    assert res.converged, res.status_name
    fused = st.solve_fine(p.tab).y
    assert np.max(np.abs(res.u[0::2] * qp_module.MM - fused)) <= 1e-6 * fused.max() + 1e-12
    P, B = dense_P(K), dense_B(st.nodes, st.bounded)
    free = ~st.fixed
    floor = np.max((np.abs(P) @ np.abs(res.u))[free])
    stat = np.max(np.abs((P @ res.u + q - B.T @ res.z)[free]))
    assert stat <= FINE_BANDED_TOLERANCE + FINE_BANDED_ROUNDING * floor
    assert np.max(np.abs(B @ res.u - res.s)) <= FINE_BANDED_TOLERANCE
    assert res.s.min() > 0 and res.z.min() > 0
    assert res.s @ res.z <= FINE_BANDED_GAP_TOLERANCE


def test_the_absolute_bound_alone_cannot_stop_on_the_finest_mesh():
    """A strongly curled strip at length / 800: eps times max_i sum_j |P_ij| |u_j| is
    past 1e-9, so the absolute stationarity bound alone is never met (the kernel fails:
    a Newton matrix no longer positive definite in floating point, or its iteration
    limit), while the bound with the rounding floor is, in a few dozen iterations."""
    p, st, h = fine(("paper", [300, 300, 1000, 300, 300], [], None, None), 800)
    c = st.linear_term(p.tab)
    obj = 1.0 / (float(np.max(np.abs(c))) * qp_module.MM)
    K = st.element_stiffness * (qp_module.MM**2 * obj)
    nodes_b, mid = st.rows
    args = (K, st.fixed, nodes_b, mid, c * qp_module.MM * obj, FINE_BANDED_TOLERANCE, 200)
    floor = np.max(np.abs(dense_P(K)) @ np.abs(st.solve_fine(p.tab).u / qp_module.MM))
    assert floor * np.finfo(float).eps > FINE_BANDED_TOLERANCE
    absolute = _obstacle.solve_obstacle(*args, FINE_BANDED_GAP_TOLERANCE)
    assert absolute.status in (_obstacle.NOT_POSITIVE, _obstacle.MAX_ITERATIONS)
    relative = _obstacle.solve_obstacle(*args, FINE_BANDED_GAP_TOLERANCE, FINE_BANDED_ROUNDING)
    assert relative.converged and relative.iterations < 60


def test_the_pure_python_twin_gives_the_same_bits_on_a_fine_mesh():
    """The relative stationarity bound and the gap bound in the reference path
    (``_beam.set_compiled(False)``) too: at length / 200 the same heights and forces bit
    for bit, the same status and iteration count."""
    p, st, h = fine(ANY[0], 200)
    fast = st.solve_fine(p.tab)
    previous = _beam.set_compiled(False)
    try:
        slow = st.solve_fine(p.tab)
    finally:
        _beam.set_compiled(previous)
    assert (fast.status, fast.iterations) == (slow.status, slow.iterations)
    assert np.array_equal(fast.y, slow.y) and np.array_equal(fast.force, slow.force)


def test_a_failed_fine_banded_solve_is_clarabels_full_answer(monkeypatch):
    """When the kernel reports a failure on a finer mesh (its iteration limit cut to 2)
    the QP is Clarabel's with the full settings, bit for bit what ``banded=False``
    gives (the path of the finer QPs before the kernel took them)."""
    p, st, h = fine(("paper", [300, 300, 1000, 300, 300], [], None, None), 200)
    fast = solve_qp(p.tab, False, False, h)
    monkeypatch.setattr(qp_module, "FINE_BANDED_MAX_ITER", 2)
    slow = solve_qp(p.tab, False, False, h)
    full = solve_qp(p.tab, False, False, h, banded=False)
    assert fast.method == "banded" and slow.method == "clarabel"
    assert np.array_equal(slow.y, full.y) and np.array_equal(slow.force, full.force)
    assert np.max(np.abs(fast.y - full.y)) < 1e-6 * full.y.max()


def test_zero_gravity_stays_on_clarabel():
    """Without gravity the finer QP is Clarabel's at the tight tolerance, as before."""
    p, st, h = fine(("paper", [300, 0, 0, 0, 300], [], "left", 0.0), 200)
    qp = solve_qp(p.tab, True, False, h)
    assert qp.method == "clarabel"


def _stress(preset, segments, volts, masses, clamp):
    robot = load_robot(preset) if segments is None else load_robot(preset).with_segments(segments)
    return setup(robot, volts, None, masses, clamp, None, False)


def _clarabel_on_the_finer_meshes(monkeypatch):
    """The solver's finer QPs solved by Clarabel's full settings instead of the banded
    kernel (``banded=False``: the path before the kernel took them), an independent
    solver of the same QP for the proposals."""
    from piezocrawl import solver

    def clarabel_qp(tab, cl, cr, h, banded=True, **kw):
        fine_mesh = (tab.x[-1] - tab.x[0]) / h > qp_module.LEAN_MAX_ELEMENTS
        return qp_module.solve_qp(tab, cl, cr, h, banded=banded and not fine_mesh, **kw)

    monkeypatch.setattr(solver, "solve_qp", clarabel_qp)


PAPER_64970 = ("paper", None, [356.2307397751493, 68.51471234507659, 0.0,
               0.010526126132750141, 46.95244291030278],
               [(0.060544558462157394, 0.005854143856217302), (0.25, 0.007441406877316541)])
DATASHEET_97543 = ("datasheet", [3, 3, 0, 3], [0.0, -0.15464819611652356, 0.0,
                   342.82730025820666], [(0.007505043575374654, 0.012814754113840312)])  # fmt: skip


def test_a_weighted_touch_point_is_read_off_the_banded_answer():
    """Stress case #64970's QP at length / 200 proposes interior touch points, each
    placed at two nodes' force-weighted mean, digits in which the two solvers differ
    (their split of the redundant node and midpoint multipliers). The proposal reads
    the banded answer alone (no Clarabel answer at hand: a plain QPResult), and
    Clarabel's full settings' answer proposes the same contact kinds, each feature
    within one element of the banded one's."""
    from piezocrawl._proposal import topology_from_qp

    p = _stress(*PAPER_64970, None)
    h = p.tol.length / 200
    qp = solve_qp(p.tab, False, False, h)
    assert not isinstance(qp, NearFlatQP) and qp.method == "banded"
    got = topology_from_qp(p.tab, qp, False, False, p.tol)
    full = solve_qp(p.tab, False, False, h, banded=False)
    other = topology_from_qp(p.tab, full, False, False, p.tol)
    assert any(f.kind == "point" for f in got)
    assert [f.kind for f in got] == [f.kind for f in other]
    assert max(max(abs(f.a - g.a), abs(f.b - g.b)) for f, g in zip(got, other, strict=True)) <= h


@pytest.mark.parametrize("case", [PAPER_64970, DATASHEET_97543], ids=["64970", "97543"])
def test_the_banded_proposals_certify_what_clarabels_certify(case, monkeypatch):
    """Stress cases #64970 and #97543 search the finer QPs' proposals (a weighted
    touch point each). Read off the banded answer they certify the same equilibrium
    as the solver certifies from Clarabel's full settings' answers on every finer mesh
    (:func:`_clarabel_on_the_finer_meshes`, an independent QP solver): the heights on
    2001 points within 1e-12 m, the same contact kinds, the total ground force to 1e-14
    of the weight and each contact's within 1e-11 of it (#64970's two touch points near
    a junction split their load within 6.7e-13 of its 0.31 N differently, equal and
    opposite: measured)."""
    from piezocrawl import solve

    preset, segments, volts, masses = case
    robot = load_robot(preset) if segments is None else load_robot(preset).with_segments(segments)
    eq = solve(robot, volts, masses=masses)
    _clarabel_on_the_finer_meshes(monkeypatch)
    other = solve(robot, volts, masses=masses)
    assert eq.success and other.success and eq.limit is None and other.limit is None
    x = np.linspace(*eq.x_range, 2001)
    assert np.max(np.abs(eq.height(x) - other.height(x))) <= 1e-12
    assert [c.kind for c in eq.contacts] == [c.kind for c in other.contacts]
    weight_n = G * (robot.strip_mass + sum(m for _, m in masses))
    forces = np.array([c.force for c in eq.contacts]) - [c.force for c in other.contacts]
    assert abs(forces.sum()) <= 1e-14 * weight_n
    assert np.max(np.abs(forces)) <= 1e-11 * weight_n


def test_the_switch_off_keeps_the_finer_qps_on_clarabel(monkeypatch):
    """_qp.FINE_BANDED off (the solver's setting before 2026-12-24): the finer QP is Clarabel's full
    settings' answer bit for bit, the first QP still the kernel's."""
    monkeypatch.setattr(qp_module, "FINE_BANDED", False)
    p, st, h = fine(("paper", [300, 300, 1000, 300, 300], [], None, None), 200)
    qp, full = solve_qp(p.tab, False, False, h), solve_qp(p.tab, False, False, h, banded=False)
    assert qp.method == "clarabel" and np.array_equal(qp.y, full.y)
    assert solve_qp(p.tab, False, False, 4 * h).method == "banded"
