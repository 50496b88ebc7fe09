"""The banded interior-point kernel of the coarse QP (``piezocrawl._obstacle``).

Expected values come another way: the KKT conditions evaluated here with dense
matrices built from the Hermite basis functions (not from the kernel's band), a
closed form (a straight strip on flat ground), Clarabel (an independent solver) on
the same QP built from ``_qp``'s own sparse stiffness and constraints, numpy's
dense solve for the banded Cholesky, and the pure-Python twin for the compiled
kernel's bits.
"""

from __future__ import annotations

import clarabel
import numpy as np
import pytest
from scipy import sparse

from piezocrawl import _beam, _obstacle, load_robot
from piezocrawl._problem import setup
from piezocrawl._qp import BANDED_TOLERANCE, MM, NEAR_FLAT_HEIGHT, qp_structure, solve_qp

G = 9.8


def scaled_qp(preset, volts, masses=(), clamp=None, g=None, divisions=50):
    """The solver's first QP of a configuration in the kernel's scaled units (heights
    in mm, loads in units of the largest), as ``solve_qp`` hands it over: the structure,
    the scaled element stiffnesses, the scaled linear term and the stiffness's scale."""
    p = setup(load_robot(preset), volts, None, list(masses), clamp, g, False)
    st = qp_structure(p.tab.x, p.tab.EI, p.clamp_left, p.clamp_right, p.tol.length / divisions)
    c = st.linear_term(p.tab)
    obj = 1.0 / (float(np.max(np.abs(c))) * MM)
    scale = MM * MM * obj
    return st, st.element_stiffness * scale, c * (MM * obj), scale


def dense_P(K):
    """The global stiffness from the element stiffnesses, dense."""
    ne = K.shape[0]
    P = np.zeros((2 * ne + 2, 2 * ne + 2))
    for e in range(ne):
        P[2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += K[e]
    return P


def dense_B(nodes, bounded):
    """The ground bounds from the Hermite basis: a bounded node's height, then each
    element's cubic at t = 1/2: H1 = 1 - 3t^2 + 2t^3, H2 = l (t - 2t^2 + t^3),
    H3 = 3t^2 - 2t^3, H4 = l (t^3 - t^2)."""
    n, t = nodes.size, 0.5
    rows = []
    for i in bounded:
        r = np.zeros(2 * n)
        r[2 * i] = 1.0
        rows.append(r)
    for e, ell in enumerate(np.diff(nodes)):
        r = np.zeros(2 * n)
        r[2 * e : 2 * e + 4] = [
            1 - 3 * t**2 + 2 * t**3,
            ell * (t - 2 * t**2 + t**3),
            3 * t**2 - 2 * t**3,
            ell * (t**3 - t**2),
        ]
        rows.append(r)
    return np.array(rows)


def kkt_residuals(st, K, q, res):
    """(stationarity, primal feasibility, min s, min z, largest s_r z_r, s'z), dense."""
    P, B = dense_P(K), dense_B(st.nodes, st.bounded)
    free = ~st.fixed
    stationarity = np.max(np.abs((P @ res.u + q - B.T @ res.z)[free]))
    feasibility = np.max(np.abs(B @ res.u - res.s))
    return stationarity, feasibility, res.s.min(), res.z.min(), np.max(res.s * res.z), res.s @ res.z


def banded(st, K, q, **kw):
    nodes_b, mid = st.rows
    tol = kw.get("tol", BANDED_TOLERANCE)
    return _obstacle.solve_obstacle(K, st.fixed, nodes_b, mid, q, tol, kw.get("max_iter", 60))


def random_configurations(n, seed):
    """(preset, volts, masses, clamp, g): both presets, voltages over the ratings with
    zeros and a few volts mixed in, end masses, clamps, the Moon's gravity, and zero
    gravity with a clamp (without one the strip could float off at no cost)."""
    rng = np.random.default_rng(seed)
    robots = {p: load_robot(p) for p in ("paper", "datasheet")}
    out = []
    for i in range(n):
        preset = ("paper", "datasheet")[i % 2]
        r = robots[preset]
        lo = np.array([r.actuator_type(k).voltage_min for k in range(r.n_actuators)])
        hi = np.array([r.actuator_type(k).voltage_max for k in range(r.n_actuators)])
        v = lo + (hi - lo) * rng.random(lo.size)
        if rng.random() < 0.2:
            v *= rng.uniform(0.5, 5.0) / np.max(np.abs(v))
        v[rng.random(v.size) < 0.3] = 0.0
        masses = []
        if rng.random() < 0.4:
            masses = [(-0.25, rng.uniform(0.001, 0.015)), (0.25, rng.uniform(0.001, 0.015))]
        clamp = [None, None, "left", "right", "both"][int(rng.integers(5))]
        g = [None, None, None, 1.62, 0.0][int(rng.integers(5))]
        if g == 0.0 and clamp is None:
            clamp = "left"
        if not np.any(v) and g == 0.0:
            v[0] = 100.0  # something must load the strip
        out.append((preset, v.tolist(), masses, clamp, g))
    return out


CONFIGS = random_configurations(40, 3)


# ----------------------------------------------------------------------- the band solve
def test_banded_cholesky_solves_as_numpy_does():
    """The banded LDL' factorisation and its triangular solves against numpy's dense solve
    on random symmetric positive definite matrices of half-bandwidth 3 (a random band
    plus a dominant diagonal); a matrix with a negative eigenvalue is refused."""
    rng = np.random.default_rng(0)
    for n in (1, 2, 4, 7, 30):
        M = np.zeros((n, n))
        for k in range(1, min(4, n)):
            d = rng.normal(size=n - k)
            M += np.diag(d, k) + np.diag(d, -k)
        M += np.diag(np.abs(M).sum(axis=1) + rng.uniform(0.1, 1.0, n))
        band = np.zeros((4, n))
        for k in range(min(4, n)):
            band[k, : n - k] = np.diag(M, -k)
        assert _obstacle._cholesky(band, np.empty(n))
        rhs = rng.normal(size=n)
        x = np.empty(n)
        _obstacle._solve_factored(band, rhs, x)
        assert x == pytest.approx(np.linalg.solve(M, rhs), rel=1e-12, abs=1e-12)
    band = np.zeros((4, 2))
    band[0] = [1.0, 1.0]
    band[1, 0] = 2.0  # [[1, 2], [2, 1]]: eigenvalues 3 and -1
    assert not _obstacle._cholesky(band, np.empty(2))


def test_element_stiffness_assembles_to_the_sparse_stiffness():
    """The kernel's element stiffnesses, assembled, are the QP's sparse stiffness
    (built by ``_qp`` on its own, as Clarabel takes it): one Hermite stiffness."""
    st, _, _, _ = scaled_qp("paper", [300, 300, 1000, 300, 300], [(0.0123, 0.004)])
    P = dense_P(st.element_stiffness)
    upper = st._with_values(st.stiffness).toarray()
    full = upper + np.triu(upper, 1).T
    assert P == pytest.approx(full, rel=1e-13, abs=1e-13 * np.abs(full).max())


# ----------------------------------------------------------------------- a closed form
def test_a_straight_strip_on_flat_ground_lies_flat():
    """Every actuator off: the strip is straight and y = 0 is the only minimiser (the
    consistent load of a uniform weight w on a cubic element is Simpson's rule,
    w l / 6 (y_i + 4 y_mid + y_i+1), exact for cubics, so q'u >= 0 wherever the node and
    midpoint bounds hold, and u'Pu >= 0 with equality only for rigid motions, which
    the bounds and a zero load pin at 0). Each node's height stays at the
    interior-point method's slack (below 1e-9 mm) and each node's force, its bound's
    multiplier plus half of each neighbouring midpoint's, is the weight of its share of
    the strip, w h inside and w h / 2 at the ends: the y-row of the stationarity
    condition says so, whichever split between the redundant node and midpoint bounds
    the method ends at, up to the stiffness times the slack's heights (EI / h^3 times
    picometres: 1.7e-4 of a share measured, so 1e-3 asserted). The rigid translation
    is in the stiffness's null space, so the forces add up to the weight to the
    tolerance."""
    robot = load_robot("paper")
    st, K, q, scale = scaled_qp("paper", [0, 0, 0, 0, 0])
    res = banded(st, K, q)
    assert res.converged
    assert np.max(np.abs(res.u[0::2])) < 1e-9
    nb = st.bounded.size
    force = np.zeros(st.nodes.size)
    force[st.bounded] = res.z[:nb]
    force[:-1] += 0.5 * res.z[nb:]
    force[1:] += 0.5 * res.z[nb:]
    force /= scale / MM  # the scaled multipliers in newtons, as solve_qp reads them
    w = float(np.asarray(robot.table.mass_per_length)[0]) * G
    h = np.diff(st.nodes)
    share = np.concatenate([[h[0] / 2], (h[:-1] + h[1:]) / 2, [h[-1] / 2]])
    assert force == pytest.approx(w * share, rel=1e-3)
    assert force.sum() == pytest.approx(robot.strip_mass * G, rel=1e-9)


def test_a_nearly_flat_strip_is_left_to_clarabel():
    """Below NEAR_FLAT_HEIGHT the first QP's heights and forces are Clarabel's, whatever
    the kernel found (a proposal's force-weighted touch points follow the solver's last
    digits), solved when first read (the kernel's answer kept beside them for the
    proposal, piezocrawl._qp.NearFlatQP); a strip curled millimetres up is the
    kernel's."""
    from piezocrawl._qp import NearFlatQP

    robot = load_robot("paper")
    flat = setup(robot, [0, 0, 0, 0, 0], None, [], None, None, False)
    curled = setup(robot, [300, 300, 1000, 300, 300], None, [], None, None, False)
    h = flat.tol.length / 50
    low = solve_qp(flat.tab, False, False, h)
    high = solve_qp(curled.tab, False, False, h)
    assert isinstance(low, NearFlatQP) and low.banded_y.max() < NEAR_FLAT_HEIGHT
    assert low.method == "banded"  # nothing read yet
    assert low.y.max() < NEAR_FLAT_HEIGHT and low.method == "clarabel"
    assert high.method == "banded" and high.y.max() > 1e3 * NEAR_FLAT_HEIGHT


# ----------------------------------------------------------------------- KKT, directly
@pytest.mark.parametrize("config", CONFIGS[:20])
def test_the_kkt_conditions_hold(config):
    """Stationarity P u + q - B'z = 0 on the free dofs, B u = s, s >= 0, z >= 0 and
    complementarity s'z = 0, each to the kernel's tolerance, evaluated with dense
    matrices from the Hermite basis: the solution is the QP's minimiser (the QP is
    convex, so the KKT conditions are sufficient) to that tolerance."""
    st, K, q, scale = scaled_qp(*config)
    res = banded(st, K, q)
    assert res.converged, res.status_name
    stat, feas, s_min, z_min, sz_max, gap = kkt_residuals(st, K, q, res)
    tol = BANDED_TOLERANCE * (1 + 1e-6)  # evaluated in another order: round-off
    assert stat <= tol and feas <= tol and gap <= tol
    assert s_min > 0 and z_min > 0 and sz_max <= gap
    assert np.all(res.u[st.fixed] == 0.0)


# ----------------------------------------------------------------------- Clarabel
def clarabel_reference(st, scale, q):
    """Clarabel with its default settings at 1e-11 on the same QP built from ``_qp``'s
    sparse stiffness and constraint matrix (A u + s = 0, clamp equalities first): the
    dofs and the bounds' multipliers."""
    upper = st._with_values(st.stiffness * scale)
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    for name in ("tol_gap_abs", "tol_gap_rel", "tol_feas"):
        setattr(settings, name, 1e-11)
    settings.max_iter = 400
    cones = st.cones
    sol = clarabel.DefaultSolver(
        sparse.csc_matrix(upper), q, st.A, np.zeros(st.A.shape[0]), cones, settings
    ).solve()
    assert str(sol.status) in ("Solved", "AlmostSolved")
    return np.array(sol.x), np.array(sol.z)[st.n_eq :]


def energy(K, q, u):
    P = dense_P(K)
    return 0.5 * u @ P @ u + q @ u


@pytest.mark.parametrize("config", CONFIGS)
def test_the_banded_solution_is_clarabels(config):
    """On random configurations (both presets, masses, clamps, the Moon's gravity, zero
    gravity with a clamp) the banded solution has Clarabel's energy to 1e-8 (scaled
    units, loads of order 1) and its nodal heights to 1e-3 of the highest node plus
    1e-7 mm (0.1 nm: both methods stop a hair above the active bounds, by their
    tolerances), and the nodal ground forces agree to 2e-3 of the largest load (each is
    its node's load less the stiffness times the heights, and in a flat contact the
    stiffness, EI / h^3, turns slack heights of 1e-8 mm into forces of 1e-4 of the
    largest load; measured up to 1e-3; a clamped node's force is the clamp's, left
    out)."""
    st, K, q, scale = scaled_qp(*config)
    res = banded(st, K, q)
    assert res.converged, res.status_name
    u_ref, z_ref = clarabel_reference(st, scale, q)
    f, f_ref = energy(K, q, res.u), energy(K, q, u_ref)
    assert f == pytest.approx(f_ref, abs=1e-8 * max(1.0, abs(f_ref)))
    y, y_ref = res.u[0::2], u_ref[0::2]
    assert np.max(np.abs(y - y_ref)) <= 1e-3 * np.max(np.abs(y_ref)) + 1e-7

    def nodal(z):
        nb = st.bounded.size
        force = np.zeros(st.nodes.size)
        force[st.bounded] = z[:nb]
        force[:-1] += 0.5 * z[nb:]
        force[1:] += 0.5 * z[nb:]
        return force

    held = st.fixed[0::2]
    assert np.max(np.abs(nodal(res.z) - nodal(z_ref))[~held]) <= 2e-3


# ----------------------------------------------------------------------- twin, failures
@pytest.mark.parametrize("config", CONFIGS[:6])
def test_the_pure_python_twin_gives_the_same_bits(config):
    """The reference path (``_beam.set_compiled(False)``, as PIEZOCRAWL_PURE_PYTHON=1)
    runs the kernel's functions as plain Python: the same u, s, z bit for bit, the same
    status and iteration count."""
    st, K, q, scale = scaled_qp(*config)
    fast = banded(st, K, q)
    previous = _beam.set_compiled(False)
    try:
        slow = banded(st, K, q)
    finally:
        _beam.set_compiled(previous)
    assert (fast.status, fast.iterations) == (slow.status, slow.iterations)
    for a, b in ((fast.u, slow.u), (fast.s, slow.s), (fast.z, slow.z)):
        assert np.array_equal(a, b)


def test_failures_are_reported_not_returned():
    """The iteration limit (MAX_ITERATIONS) and a singular Newton matrix (a free strip
    held by no bound, or by one node only, so a rigid motion is free:
    NOT_POSITIVE) are reported as failures."""
    st, K, q, scale = scaled_qp("paper", [300, 300, 1000, 300, 300])
    cut = banded(st, K, q, max_iter=2)
    assert cut.status == _obstacle.MAX_ITERATIONS and not cut.converged
    none = np.zeros(0, dtype=np.int64)
    no_mid = np.zeros((0, 4))
    for nodes_b in (none, np.array([3], dtype=np.int64)):
        res = _obstacle.solve_obstacle(K, st.fixed, nodes_b, no_mid, q, 1e-9, 60)
        assert res.status == _obstacle.NOT_POSITIVE and not res.converged


def test_a_failed_banded_solve_falls_back_to_clarabel(monkeypatch):
    """When the kernel reports a failure (here its iteration limit cut to 2) the first
    QP is Clarabel's lean one, read as Clarabel's (method 'clarabel'), and it proposes
    the same heights as the banded solve to the tolerances above."""
    import piezocrawl._qp as qp_module

    p = setup(load_robot("paper"), [300, 300, 1000, 300, 300], None, [], None, None, False)
    h = p.tol.length / 50
    fast = solve_qp(p.tab, False, False, h)
    monkeypatch.setattr(qp_module, "BANDED_MAX_ITER", 2)
    slow = solve_qp(p.tab, False, False, h)
    assert fast.method == "banded" and slow.method == "clarabel"
    assert fast.solved and slow.solved
    assert np.max(np.abs(fast.y - slow.y)) < 1e-3 * slow.y.max()


# ----------------------------------------------------------------------- the fused call
def coarse(config):
    """The structure, problem and fused kernel answer (``solve_coarse``) of a config."""
    preset, volts, masses, clamp, g = config
    p = setup(load_robot(preset), volts, None, list(masses), clamp, g, False)
    st = qp_structure(p.tab.x, p.tab.EI, p.clamp_left, p.clamp_right, p.tol.length / 50)
    return st, p, st.solve_coarse(p.tab)


LOADED = [c for c in CONFIGS if c[4] != 0.0]


@pytest.mark.parametrize("config", LOADED[:12])
def test_the_fused_kernel_solves_clarabels_qp_in_newtons(config):
    """The one-call kernel (linear term, scaling, solve, answer in m and N): its
    linear term is ``linear_term``'s (numpy's sums, bit for bit), and its heights and
    nodal forces are Clarabel's on the same QP (built from ``_qp``'s sparse matrices,
    scaled here), to the tolerances of the scaled comparison above, converted: heights
    to 1e-3 of the highest plus 1e-7 mm, forces to 2e-3 of the largest load."""
    st, p, res = coarse(config)
    assert res.converged, res.status
    c = st.linear_term(p.tab)
    assert np.array_equal(res.c, c)
    load = float(np.max(np.abs(c)))
    assert res.load == load
    obj = 1.0 / (load * MM)
    u_ref, z_ref = clarabel_reference(st, MM * MM * obj, c * (MM * obj))
    y_ref = u_ref[0::2] * MM
    assert np.max(np.abs(res.y - y_ref)) <= 1e-3 * np.max(np.abs(y_ref)) + 1e-7 * MM
    assert res.top == res.y.max()
    nb = st.bounded.size
    force = np.zeros(st.nodes.size)
    force[st.bounded] = z_ref[:nb]
    force[:-1] += 0.5 * z_ref[nb:]
    force[1:] += 0.5 * z_ref[nb:]
    held = st.fixed[0::2]
    assert np.max(np.abs(res.force - force * load)[~held]) <= 2e-3 * load


@pytest.mark.parametrize("config", LOADED[:6])
def test_the_fused_kernel_twin_gives_the_same_bits(config):
    """The fused call's pure-Python twin: the same heights, forces, dofs, linear term,
    status and iterations, bit for bit."""
    st, p, fast = coarse(config)
    previous = _beam.set_compiled(False)
    try:
        slow = st.solve_coarse(p.tab)
    finally:
        _beam.set_compiled(previous)
    def counts(r):
        return r.status, r.iterations, r.load, r.top

    assert counts(fast) == counts(slow)
    for a, b in ((fast.y, slow.y), (fast.force, slow.force), (fast.u, slow.u), (fast.c, slow.c)):
        assert np.array_equal(a, b)


def test_the_fused_kernel_reports_no_load():
    """Zero gravity and no natural curvature: nothing loads the strip, the kernel says
    so (load 0) and solves nothing; ``solve_qp`` returns the strip lying flat."""
    p = setup(load_robot("paper"), [0, 0, 0, 0, 0], None, [], "left", 0.0, False)
    st = qp_structure(p.tab.x, p.tab.EI, True, False, p.tol.length / 50)
    res = st.solve_coarse(p.tab)
    assert res.load == 0.0 and res.iterations == 0
