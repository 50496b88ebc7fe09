"""The compiled kernels (:mod:`piezocrawl._kernel`) on their own and against the reference.

The kernels are checked first against values derived another way (numerical
quadrature of a span's moment over EI, the closed-form cantilever moment, the
closed-form lift-off length of a curled strip), then against the pure-Python
reference path of :mod:`piezocrawl._beam`, which must give the same numbers bit for
bit: the regression configurations solved both ways, failures included.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

from beam_checks import regression_recorder
from piezocrawl import _beam, _kernel, load_robot
from piezocrawl._beam import CLAMPED, FLAT, POINT, Feature, PieceTable

ROOT = Path(__file__).resolve().parents[1]
G = 9.8


@pytest.fixture
def reference():
    """Run the test body on the pure-Python path, then restore the setting."""
    previous = _beam.set_compiled(False)
    yield
    _beam.set_compiled(previous)


def _three_piece_table(masses=()):
    # 3 pieces of different EI, curvature and mass per length (invented, SI)
    return PieceTable.build(
        [-0.15, -0.05, 0.02, 0.15],
        [0.010, 0.004, 0.020],
        [1.2, -0.7, 0.3],
        [0.030, 0.050, 0.020],
        list(masses),
        G,
    )


def _particular_moment(tab, a, x):
    """P(x) = -g int_a^x (x - s) q(s) ds - g sum m_k (x - x_k) over payloads in (a, x),
    by quadrature of the piecewise-constant q (the span with M_a = V_a = 0)."""
    pts = [p for p in tab.x if a < p < x]
    dist, _ = quad(lambda s: (x - s) * tab.q[tab.piece_at(s)], a, x, points=pts or None)
    point = sum(m * (x - p) for p, m in zip(tab.x, tab.mass, strict=True) if a < p < x)
    return -tab.g * (dist + point)


def test_span_integrals_match_quadrature_on_a_piecewise_table():
    """A0 = int 1/EI, B0 = int (x-a)/EI, B1 = int (x-a)^2/EI, c0 = int y'', c1 =
    int (x-a) y'' with y'' = kappa0 + P/EI, and P, P' at b: all by adaptive quadrature
    over a span crossing all three pieces and a 5 g payload."""
    tab = _three_piece_table([(0.0, 0.005)])
    a, b = -0.12, 0.11
    px, EI, kappa, q, mass, g = tab.kernel_arrays
    got = _kernel.span_integrals(px, EI, kappa, q, mass, g, a, b)
    pts = [p for p in tab.x if a < p < b]

    def integral(f):
        return quad(f, a, b, points=pts, epsabs=0.0, epsrel=1e-12, limit=200)[0]

    def curvature(x):
        j = tab.piece_at(x)
        return tab.kappa[j] + _particular_moment(tab, a, x) / tab.EI[j]

    expected = [
        integral(lambda x: 1.0 / tab.EI[tab.piece_at(x)]),
        integral(lambda x: (x - a) / tab.EI[tab.piece_at(x)]),
        integral(lambda x: (x - a) ** 2 / tab.EI[tab.piece_at(x)]),
        integral(curvature),
        integral(lambda x: (x - a) * curvature(x)),
        _particular_moment(tab, a, b),
        -g * (integral(lambda x: tab.q[tab.piece_at(x)]) + 0.005),
    ]
    assert got == pytest.approx(expected, rel=1e-10, abs=1e-14)


def test_clamped_free_span_has_the_cantilever_moment():
    """A uniform strip clamped at x0 and free at x1 (length L) carries
    M(x) = -q g (L - x)^2 / 2: M_a = -q g L^2 / 2, V_a = M'(0) = q g L, nothing at the
    free end; the clamp holds y = y' = 0."""
    L, EI, q = 0.1, 0.0104, 0.0366
    tab = PieceTable.build([0.0, L], [EI], [2.0], [q], [], G)
    out = np.empty(_kernel.N_SPAN_VALUES)
    status = _kernel.solve_span(*tab.kernel_arrays, 0.0, L, _kernel.E_CLAMP, _kernel.E_FREE, out)
    assert status == _kernel.OK
    scale = q * G * L**2
    Ma, Va, Mb, Vb, ya, ypa = out
    assert Ma == pytest.approx(-q * G * L**2 / 2, rel=1e-14)
    assert Va == pytest.approx(q * G * L, rel=1e-14)
    assert abs(Mb) < 1e-15 * scale and abs(Vb) < 1e-15 * q * G * L
    assert ya == 0.0 and ypa == 0.0


def test_the_exact_lift_off_length_has_zero_residual_and_newton_finds_it():
    """A uniform strip of half-length l with natural curvature kappa0 > 0 lies flat in
    the middle; each end lifts off as a cantilever of length s whose clamp moment
    -q g s^2 / 2 must equal the flat region's -EI kappa0: s = sqrt(2 EI kappa0 / (q g))
    (the paper's L_SUS). At that s the kernel's residuals vanish to round-off, and
    Newton from 2 cm off returns it (both paths, the same bits)."""
    half, EI, q, kappa = 0.25, 0.0104, 0.0366, 0.8
    tab = PieceTable.build([-half, half], [EI], [kappa], [q], [], G)
    s = math.sqrt(2 * EI * kappa / (q * G))
    topo = np.array([_kernel.K_FLAT]), np.array([0]), np.array([0])
    m = 2
    work = (np.empty(m), np.empty(m), np.empty((m, 2), np.int64), np.empty((m, 6)))
    r = np.empty(2)
    fa, fb = np.array([-half + s]), np.array([half - s])
    status, n_res, n_spans = _kernel.residuals(tab.kernel_arrays, topo[0], fa, fb, work, r)
    assert (status, n_res, n_spans) == (_kernel.OK, 2, 2)
    assert np.max(np.abs(r)) < 1e-13 * EI * kappa
    start = [Feature(FLAT, -half + s - 0.02, half - s + 0.01)]
    solved = {}
    for compiled in (True, False):
        previous = _beam.set_compiled(compiled)
        try:
            feats, spans, it = _beam.newton(tab, start, scale=EI * kappa)
        finally:
            _beam.set_compiled(previous)
        assert feats[0].a == pytest.approx(-half + s, abs=1e-12)
        assert feats[0].b == pytest.approx(half - s, abs=1e-12)
        solved[compiled] = (feats, spans, it)
    assert solved[True] == solved[False]


def _many_contact_problem(n_points=12):
    """A curled uniform strip with a flat region and many touch points (ordered,
    invented positions): any ordered positions have a Jacobian."""
    tab = PieceTable.build(
        [-0.3, -0.1, 0.1, 0.3],
        [0.01, 0.02, 0.01],
        [0.5, -0.4, 0.9],
        [0.03, 0.04, 0.03],
        [(0.05, 0.004)],
        G,
    )
    xs = np.linspace(-0.27, 0.27, n_points + 2)
    feats = [Feature(POINT, float(x), float(x)) for x in xs[:5]]
    feats.append(Feature(FLAT, float(xs[5]), float(xs[6])))
    feats += [Feature(POINT, float(x), float(x)) for x in xs[7:]]
    return tab, feats


def _kernel_inputs(tab, feats):
    slots = _beam.unknowns(tab, feats)
    kinds = np.array([{POINT: 0, FLAT: 1, CLAMPED: 3}[f.kind] for f in feats])
    topo = kinds, np.array([i for i, _ in slots]), np.array([s for _, s in slots])
    fa = np.array([f.a for f in feats])
    fb = np.array([f.b for f in feats])
    z = np.array([feats[i].a if s == 0 else feats[i].b for i, s in slots])
    m = len(feats) + 1
    work = (np.empty(m), np.empty(m), np.empty((m, 2), np.int64), np.empty((m, 6)))
    return slots, topo, fa, fb, z, work


def test_coloured_jacobian_is_the_dense_one_bit_for_bit():
    """Every residual depends only on its own and its two neighbouring unknowns, so
    three residual evaluations (every third unknown stepped at once) give the dense
    Jacobian exactly, and that is the reference's forward-difference Jacobian. The
    band is checked too: no entry further than one off the diagonal is non-zero."""
    tab, feats = _many_contact_problem()
    slots, topo, fa, fb, z, work = _kernel_inputs(tab, feats)
    n = len(z)
    assert n >= 12
    r = np.empty(n)
    status, m, _ = _kernel.residuals(tab.kernel_arrays, topo[0], fa, fb, work, r)
    assert status == _kernel.OK and m == n
    h = _beam.JACOBIAN_STEP * (tab.x1 - tab.x0)
    dense, coloured = np.empty((n, n)), np.empty((n, n))
    for jac, out in ((_kernel.jacobian_dense, dense), (_kernel.jacobian_coloured, coloured)):
        status = jac(
            tab.kernel_arrays, topo, fa.copy(), fb.copy(), z, r, 1.0, h, work, out, z.copy()
        )
        assert status == _kernel.OK
    reference = _beam._jacobian(tab, feats, slots, z, r, 1.0, {})
    assert np.array_equal(dense, reference)
    assert np.array_equal(coloured, dense)
    assert np.array_equal(np.signbit(coloured), np.signbit(dense))
    assert not np.any(np.triu(dense, 2)) and not np.any(np.tril(dense, -2))
    assert np.all(np.diag(dense) != 0.0)



@pytest.mark.parametrize("pick", [slice(0, 2), slice(3, 6), slice(0, 5), slice(None)])
def test_the_jacobian_reusing_kept_spans_is_the_reference_bit_for_bit(pick):
    """A Jacobian column moves one position, so only the spans that end there change;
    ``jacobian_reusing`` copies the others from the spans at z instead of solving them
    again. Its entries equal the reference's forward differences (``_beam._jacobian``,
    every span solved) bit for bit, dense and coloured, on ordered random positions of
    parts of the many-contact problem (two to fourteen unknowns); and with base spans
    that are not z's (a stale base) nothing is copied that does not match."""
    tab, feats = _many_contact_problem()
    feats = feats[pick]
    rng = np.random.default_rng(len(feats))
    h = _beam.JACOBIAN_STEP * (tab.x1 - tab.x0)
    for _ in range(20):
        slots, topo, fa, fb, z, work = _kernel_inputs(tab, feats)
        z = z + rng.uniform(-2e-3, 2e-3, z.size)
        if not np.all(np.diff(z) > 1e-3):
            continue
        n = len(z)
        moved = _beam.set_positions(feats, slots, z)
        r = np.empty(n)
        kinds = topo[0]
        _kernel.set_positions(topo[1], topo[2], kinds, z, fa, fb)
        status, m, n_spans = _kernel.residuals(tab.kernel_arrays, kinds, fa, fb, work, r)
        assert status == _kernel.OK and m == n
        base = tuple(a.copy() for a in work)
        reference = _beam._jacobian(tab, moved, slots, z, r, 1.0, {})
        for colour in (False, True):
            got = np.empty((n, n))
            status = _kernel.jacobian_reusing(
                tab.kernel_arrays, topo, fa.copy(), fb.copy(), z, r, 1.0, h,
                tuple(a.copy() for a in work), base, n_spans, got, z.copy(), colour,
            )
            assert status == _kernel.OK
            assert np.array_equal(got, reference)
            assert np.array_equal(np.signbit(got), np.signbit(reference))
        stale = tuple(a.copy() for a in base)
        stale[0][:] += 1e-3  # no span of z starts there: everything is solved
        got = np.empty((n, n))
        _kernel.jacobian_reusing(tab.kernel_arrays, topo, fa.copy(), fb.copy(), z, r, 1.0, h,
                                 tuple(a.copy() for a in work), stale, n_spans, got, z.copy(),
                                 True)
        assert np.array_equal(got, reference)


# --------------------------------------------------------------------------- the two paths
REC = regression_recorder()
RECORD = json.loads((ROOT / "tests" / "data" / "regression.json").read_text())
CONFIGS = RECORD["configurations"]
FAST_STRIDE = 6
"""The default run compares every sixth regression configuration; the slow run all."""


def _solve_both_ways(cfg):
    robot = REC.robot_for(cfg["robot"], RECORD["custom_robots"])
    out = []
    for compiled in (True, False):
        previous = _beam.set_compiled(compiled)
        try:
            out.append(json.dumps(REC.observe(REC.solve_configuration(robot, cfg))))
        finally:
            _beam.set_compiled(previous)
    return out


@pytest.mark.parametrize("index", range(0, len(CONFIGS), FAST_STRIDE))
def test_compiled_and_reference_agree_bit_for_bit(index):
    """Everything the regression set observes (contacts, forces, heights, status,
    iteration counts) is the same, bit for bit, on the two paths."""
    compiled, reference = _solve_both_ways(CONFIGS[index])
    assert compiled == reference


@pytest.mark.slow
@pytest.mark.parametrize("index", [i for i in range(len(CONFIGS)) if i % FAST_STRIDE])
def test_compiled_and_reference_agree_on_the_rest_of_the_set(index):
    compiled, reference = _solve_both_ways(CONFIGS[index])
    assert compiled == reference


def _outcome(tab, feats, **kw):
    try:
        return "ok", _beam.newton(tab, feats, **kw)
    except _beam.NewtonFailure as exc:
        return type(exc), str(exc), exc.features


def _failing_topologies():
    tab, feats = _many_contact_problem()
    paper = load_robot("paper").table
    flat = PieceTable.build(
        paper.edges, paper.EI, [0.0] * len(paper.EI), paper.mass_per_length, [], G
    )
    x0 = flat.x0
    return [
        # no contact at all: one span free at both ends cannot be in equilibrium
        (flat, [], {}),
        # a touch point on the left end: no span ends there
        (flat, [Feature(POINT, x0, x0), Feature(POINT, 0.0, 0.0)], {}),
        # one iteration is not enough from an arbitrary start
        (tab, feats, {"max_iter": 1}),
        # three touch points 1 nm apart: the middle one cannot be stepped either way
        (flat, [Feature(POINT, -0.1 + d, -0.1 + d) for d in (-1e-9, 0.0, 1e-9)], {}),
    ]


@pytest.mark.parametrize("case", range(4))
def test_failures_are_the_same_on_both_paths(case):
    """The same exception type, message and last iterate from both paths; at least
    the degenerate, the iteration-budget and one run-together case fail."""
    tab, feats, kw = _failing_topologies()[case]
    previous = _beam.set_compiled(True)
    try:
        compiled = _outcome(tab, feats, **kw)
        _beam.set_compiled(False)
        reference = _outcome(tab, feats, **kw)
    finally:
        _beam.set_compiled(previous)
    assert compiled == reference
    if case in (0, 1):
        assert compiled[0] is _beam.DegenerateTopology
    if case == 2:
        assert compiled[0] is _beam.NoConvergence
    if case == 3:
        assert compiled[0] is _beam.ContactsCollide


@pytest.fixture(scope="module")
def recorded_calls():
    """The Newton and bounded-fallback calls the search makes while solving every
    sixth regression configuration, recorded on the reference path."""
    calls = {"newton": [], "solve_bounded": []}
    real = {name: getattr(_beam, name) for name in calls}

    def recorder(name):
        def record(tab, features, **kw):
            calls[name].append((tab, list(features), kw))
            return real[name](tab, features, **kw)

        return record

    previous = _beam.set_compiled(False)
    try:
        for name in calls:
            setattr(_beam, name, recorder(name))
        for cfg in CONFIGS[::FAST_STRIDE]:
            robot = REC.robot_for(cfg["robot"], RECORD["custom_robots"])
            REC.solve_configuration(robot, cfg)
    finally:
        for name, function in real.items():
            setattr(_beam, name, function)
        _beam.set_compiled(previous)
    return calls


def _replay(calls, name):
    function = getattr(_beam, name)

    def outcome(tab, feats, kw):
        try:
            return "ok", function(tab, feats, **kw)
        except _beam.NewtonFailure as exc:
            return type(exc), str(exc), exc.features

    previous = _beam.set_compiled(False)
    try:
        reference = [outcome(*c) for c in calls]
        _beam.set_compiled(True)
        compiled = [outcome(*c) for c in calls]
    finally:
        _beam.set_compiled(previous)
    return compiled, reference


def test_every_newton_call_of_real_solves_ends_the_same_on_both_paths(recorded_calls):
    """Replayed on both paths, every recorded Newton call gives the same solution
    (features, spans, iterations) or the same failure (type, message, last iterate).
    Step rejections and stalled Newtons (``_beam.Stalled``, which since 2026-12-24 stop
    what ran out its budget before) are among them."""
    compiled, reference = _replay(recorded_calls["newton"], "newton")
    assert compiled == reference
    kinds = {o[0] for o in reference}
    assert {"ok", _beam.StepRejected, _beam.Stalled} <= kinds


def test_every_bounded_fallback_of_real_solves_ends_the_same_on_both_paths(recorded_calls):
    """The bounded fallback (scipy's trust-region least squares on the kernels'
    residuals, then Newton's polish) ends as on the reference residuals: the same
    solutions and the same failures, solved and bound-reached cases among them."""
    calls = recorded_calls["solve_bounded"]
    compiled, reference = _replay(calls, "solve_bounded")
    assert compiled == reference
    kinds = {o[0] for o in reference}
    assert {"ok", _beam.BoundReached} <= kinds


def test_the_setting_selects_the_path(monkeypatch):
    """set_compiled returns the previous setting; with False the kernels are never
    called, with True they are."""
    tab, feats = _many_contact_problem(6)
    calls = []
    real = _beam._kernel_module

    def spy():
        calls.append(1)
        return real()

    monkeypatch.setattr(_beam, "_kernel_module", spy)
    previous = _beam.set_compiled(False)
    try:
        assert _beam.set_compiled(False) is False
        _outcome(tab, feats)
        assert calls == [] and not _beam.compiled()
        assert _beam.set_compiled(True) is False
        _outcome(tab, feats)
        assert calls and _beam.compiled()
    finally:
        _beam.set_compiled(previous)


@pytest.mark.parametrize(("value", "expected"), [("1", "False"), ("", "True"), ("0", "True")])
def test_the_environment_variable_selects_the_reference(value, expected):
    """PIEZOCRAWL_PURE_PYTHON=1, read at import, starts on the reference path."""
    env = {**os.environ, _beam.PURE_PYTHON_ENV: value}
    out = subprocess.run(
        [sys.executable, "-c", "from piezocrawl import _beam; print(_beam.compiled())"],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.strip() == expected


def test_fallback_jacobian_is_scipys_two_point_one_bit_for_bit():
    """The compiled fallback's Jacobian (three residual evaluations) against scipy's
    own "2-point" differences of the reference residuals, in a box where one position
    sits within a step of its upper bound (scipy steps the other way) and one box is
    narrower than a step (scipy steps to the farther bound)."""
    from scipy.optimize._numdiff import approx_derivative

    tab, feats = _many_contact_problem()
    slots, topo, fa, fb, z, work = _kernel_inputs(tab, feats)
    n = len(z)
    lo, hi = z - 1e-3, z + 1e-3
    z = z.copy()
    # a step of ~1.5e-8 (its sign is the position's) would leave the box
    z[3] = lo[3] + 1e-9 if z[3] < 0 else hi[3] - 1e-9
    lo[7], hi[7] = z[7] - 6e-9, z[7] + 4e-9  # no step of ~1.5e-8 fits either way

    def reference_fun(x):
        r, _ = _beam.residuals(tab, _beam.set_positions(feats, slots, x))
        return np.asarray(r) / 2.0

    expected = approx_derivative(reference_fun, z, method="2-point", bounds=(lo, hi))
    ints = np.concatenate([[len(feats), n, 0, 0], topo[0], topo[1], topo[2]]).astype(np.int64)
    ok, transposed = _kernel.fallback_jacobian(
        tab.kernel_table, ints, np.concatenate([fa, fb, z]), lo, hi, 2.0, _beam.SCIPY_REL_STEP
    )
    assert ok
    assert np.array_equal(transposed.T, expected)


def test_shape_pieces_are_the_same_on_both_paths(recorded_calls):
    """The solution's polynomials (breaks, quartic y and quadratic M coefficients) of
    every solved recorded topology, compiled and reference, bit for bit; they join up:
    y and M at each break equal the previous piece's at its end (continuity of the
    exact solution, to round-off)."""
    solved = []
    for tab, feats, kw in recorded_calls["newton"]:
        try:
            solved.append((tab, *_beam.newton(tab, feats, **kw)[:2]))
        except _beam.NewtonFailure:
            pass
    assert len(solved) > 20
    for tab, feats, spans in solved:
        out = {}
        for compiled in (True, False):
            previous = _beam.set_compiled(compiled)
            try:
                out[compiled] = _beam.shape_pieces(tab, feats, spans)
            finally:
                _beam.set_compiled(previous)
        for got, ref in zip(out[True], out[False], strict=True):
            assert got.shape == ref.shape and np.array_equal(got, ref)
        breaks, ycoef, mcoef = out[True]
        h = np.diff(breaks)[:-1]
        y_end = sum(ycoef[i, :-1] * h ** (4 - i) for i in range(5))
        m_end = sum(mcoef[i, :-1] * h ** (2 - i) for i in range(3))
        assert np.allclose(y_end, ycoef[4, 1:], rtol=0, atol=1e-12)
        assert np.allclose(m_end, mcoef[2, 1:], rtol=1e-9, atol=1e-12 * np.max(np.abs(mcoef)))


def test_a_broken_numba_falls_back_to_the_reference(tmp_path):
    """numba installed but failing to import (a broken install): the solve runs the
    pure-Python kernels, warns once, and gives the reference's numbers (the paper's
    hump case, whose contact points the reference path gives at +-141.92 mm)."""
    fake = tmp_path / "numba"
    fake.mkdir()
    (fake / "__init__.py").write_text("raise ImportError('this numba is broken')\n")
    script = (
        "import warnings\n"
        "from piezocrawl import load_robot, solve\n"
        "with warnings.catch_warnings(record=True) as w:\n"
        "    warnings.simplefilter('always')\n"
        "    eq = solve(load_robot('paper'), [300, 300, 1000, 300, 300])\n"
        "    solve(load_robot('paper'), [300, 300, 900, 300, 300])\n"
        "print(round(eq.contacts[0].x_start * 1e3, 2), sum('numba' in str(x.message) for x in w))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "PIEZOCRAWL_PURE_PYTHON"}
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), env.get("PYTHONPATH", "")])
    out = subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True
    )
    assert out.stdout.split() == ["-141.92", "1"], out.stderr


# --------------------------------------------------------------------------- bounded fallback
def _lift_off_problem():
    """A uniform curled strip lying flat from its left end, its right end lifted: one
    unknown, the flat's right edge b. The overhang is a cantilever of length
    L = x1 - b whose clamp moment -q g L^2 / 2 must equal the flat's -EI kappa0, so the
    residual is EI kappa0 - q g (x1 - b)^2 / 2 (increasing in b) and its root
    b* = x1 - sqrt(2 EI kappa0 / (q g)) (the paper's L_SUS)."""
    half, EI, q, kappa = 0.25, 0.0104, 0.0366, 0.8
    tab = PieceTable.build([-half, half], [EI], [kappa], [q], [], G)
    b_star = half - math.sqrt(2 * EI * kappa / (q * G))
    return tab, [Feature(FLAT, -half, 0.0)], b_star, EI * kappa


def _trf(tab, feats, z0, lo, hi, scale, max_nfev=_beam.FALLBACK_MAX_NFEV):
    slots = _beam.unknowns(tab, feats)
    ints = [len(feats), len(slots), 0, 0]
    ints += [_beam._KIND_CODES[f.kind] for f in feats]
    ints += [i for i, _ in slots] + [s for _, s in slots]
    ends = [f.a for f in feats] + [f.b for f in feats]
    params = [scale, _beam.FALLBACK_X_SCALE * (tab.x1 - tab.x0)] + [_beam.FALLBACK_TOL] * 3
    params += [_beam.SCIPY_REL_STEP, _beam.FALLBACK_BAD_RESIDUAL]
    return _kernel.bounded_trf(
        tab.kernel_table,
        np.array(ints, dtype=np.int64),
        np.concatenate([ends, np.asarray(z0, dtype=float)]),
        np.asarray(lo, dtype=float),
        np.asarray(hi, dtype=float),
        np.array(params, dtype=float),
        max_nfev,
    )


def _bisect(f, lo, hi, steps=200):
    # the root of an increasing function by bisection (brute force, no derivative)
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if f(mid) > 0 else (mid, hi)
    return 0.5 * (lo + hi)


def _one_residual(tab, feats):
    def r(b):
        res, _ = _beam.residuals(tab, [feats[0].moved(feats[0].a, b)])
        return res[0]

    return r


def test_bounded_trf_finds_the_lift_off_edge_of_one_unknown():
    """The kernel's least squares in a box [-0.2, 0.2] m around the lift-off edge end
    at b* = x1 - sqrt(2 EI kappa0 / (q g)) (closed form), which bisection of the
    reference residual also finds, and say which tolerance stopped them."""
    tab, feats, b_star, scale = _lift_off_problem()
    assert _bisect(_one_residual(tab, feats), -0.2, 0.2) == pytest.approx(b_star, abs=1e-14)
    status, x, r, nfev = _trf(tab, feats, [0.0], [-0.2], [0.2], scale)
    assert status in (
        _kernel.TRF_BUDGET,
        _kernel.TRF_FTOL,
        _kernel.TRF_XTOL,
        _kernel.TRF_GTOL,
        _kernel.TRF_FTOL_XTOL,
    )
    assert x[0] == pytest.approx(b_star, abs=1e-12)
    assert abs(r[0]) < 1e-12 and 1 < nfev <= _beam.FALLBACK_MAX_NFEV


def test_bounded_trf_ends_on_the_bound_nearest_an_outside_root():
    """With the root below the box [b* + 0.03, 0.2] the least squares of a monotone
    residual are least at the lower bound: the kernel ends there (within ON_BOUND of
    the box), the case solve_bounded reports as two contacts merging."""
    tab, feats, b_star, scale = _lift_off_problem()
    lo, hi = b_star + 0.03, 0.2
    status, x, r, _ = _trf(tab, feats, [0.1], [lo], [hi], scale)
    assert status != _kernel.TRF_FAILED
    assert lo <= x[0] < lo + _beam.ON_BOUND * (hi - lo)
    assert r[0] == pytest.approx(_one_residual(tab, feats)(lo) / scale, rel=1e-9)


def _reference_trf(tab, feats, z0, lo, hi, scale, max_nfev=_beam.FALLBACK_MAX_NFEV):
    """scipy's least_squares on the pure-Python residuals (the algorithm the kernel ports)."""
    from scipy.optimize import least_squares

    slots = _beam.unknowns(tab, feats)
    bad = np.full(len(z0), _beam.FALLBACK_BAD_RESIDUAL)

    def fun(z):
        try:
            r, _ = _beam.residuals(tab, _beam.set_positions(feats, slots, z))
        except _beam.DegenerateTopology:
            return bad
        return np.asarray(r) / scale

    return least_squares(
        fun,
        z0,
        bounds=(lo, hi),
        method="trf",
        xtol=_beam.FALLBACK_TOL,
        ftol=_beam.FALLBACK_TOL,
        gtol=_beam.FALLBACK_TOL,
        x_scale=_beam.FALLBACK_X_SCALE * (tab.x1 - tab.x0),
        max_nfev=max_nfev,
    )


def test_bounded_trf_is_scipys_trf_on_the_regression_fallbacks(recorded_calls):
    """Every bounded fallback the regression solves make, run by the kernel and by
    scipy's least_squares on the pure-Python residuals from the same start in the same
    box: the same status, evaluation count, end point and residuals, bit for bit (the
    kernel's sums are BLAS's, as numpy's), with solved, bound-reached and stalled
    (a residual above FALLBACK_RESIDUAL) ends among them."""
    calls = recorded_calls["solve_bounded"]
    assert len(calls) >= 5
    ends = set()
    for tab, feats, kw in calls:
        slots = _beam.unknowns(tab, feats)
        z0, lo, hi = _beam._bounded_box(tab, feats, slots)
        scale = kw.get("scale", 1.0)
        ref = _reference_trf(tab, feats, z0, lo, hi, scale)
        status, x, r, nfev = _trf(tab, feats, z0, lo, hi, scale)
        assert (status, nfev) == (ref.status, ref.nfev)
        assert np.array_equal(x, ref.x) and np.array_equal(r, ref.fun)
        span = hi - lo
        if np.any((x - lo < _beam.ON_BOUND * span) | (hi - x < _beam.ON_BOUND * span)):
            ends.add("bound")
        else:
            ends.add("solved" if np.max(np.abs(r)) <= _beam.FALLBACK_RESIDUAL else "stalled")
    assert ends == {"solved", "bound", "stalled"}


def test_bounded_trf_stops_at_its_budget_where_scipy_does():
    """Three evaluations from 2 cm off on the many-contact problem: status 0 (the budget),
    and the iterate scipy's least_squares reaches with the same budget, bit for bit (the
    third step ends 4 nm from a bound, where the Coleman-Li scaling makes the step
    sensitive to the last bit of every sum)."""
    tab, feats = _many_contact_problem(6)
    slots = _beam.unknowns(tab, feats)
    z0, lo, hi = _beam._bounded_box(tab, feats, slots)
    ref = _reference_trf(tab, feats, z0, lo, hi, 1.0, max_nfev=3)
    status, x, r, nfev = _trf(tab, feats, z0, lo, hi, 1.0, max_nfev=3)
    assert ref.status == 0 and (status, nfev) == (_kernel.TRF_BUDGET, 3)
    assert np.array_equal(x, ref.x) and np.array_equal(r, ref.fun) and not np.array_equal(x, z0)


def test_the_degenerate_statuses_are_the_kernels():
    """_beam names the kernels' degenerate statuses by number (it imports the kernels
    lazily); they are the kernel's BAD_ENDS, ZERO_DETERMINANT and NO_SPAN_AT_CONTACT."""
    expected = (_kernel.BAD_ENDS, _kernel.ZERO_DETERMINANT, _kernel.NO_SPAN_AT_CONTACT)
    assert _beam._DEGENERATE_STATUSES == expected


# ----------------------------------------------------------------- the warm solve's kernel
def test_point_forces_of_a_propped_cantilever_are_the_beam_tables():
    """The warm kernel's point forces (:func:`piezocrawl._warm.point_forces`) on a
    uniform strip clamped at the left and resting on its right tip (a propped
    cantilever under its own weight w = q g): beam tables give the prop 3 w L / 8, the
    clamp 5 w L / 8 and a fixed-end moment of w L^2 / 8 (hogging: M(x0) = -w L^2 / 8,
    the clamp's counterclockwise couple on the strip -M)."""
    from piezocrawl import _warm

    length, q = 0.3, 0.04
    tab = PieceTable.build([0.0, length], [0.01], [0.0], [q], [], G)
    packed = _kernel.unpack_table(tab.kernel_table)
    kinds = np.array([3, 2])
    fa, fb = np.array([0.0, length]), np.array([0.0, length])
    work = (np.empty(3), np.empty(3), np.empty((3, 2), np.int64), np.empty((3, 6)))
    status, _, n_spans = _kernel.residuals(packed, kinds, fa, fb, work, np.empty(4))
    assert status == _kernel.OK and n_spans == 1
    forces, clamps = np.empty((4, 2)), np.empty((2, 5))
    status, nf, nc = _warm.point_forces(packed, kinds, fa, fb, work, n_spans, forces, clamps)
    w = q * G
    assert (status, nf, nc) == (_kernel.OK, 1, 1)
    assert forces[0, 0] == length
    assert forces[0, 1] == pytest.approx(3 * w * length / 8, rel=1e-12)
    left, x, force, couple, moment = clamps[0]
    assert (left, x) == (1.0, 0.0)
    assert force == pytest.approx(5 * w * length / 8, rel=1e-12)
    assert moment == pytest.approx(-w * length**2 / 8, rel=1e-12)
    assert couple == -moment


def test_solve_checked_on_a_symmetric_strip_gives_each_contact_half_the_weight():
    """Two touch points on a uniform strip curled up at both ends (kappa > 0), started
    off the symmetric places: Newton moves them to mirror images, and by symmetry and
    the force balance each carries half the weight, w L / 2; the polynomials span the
    strip and the lowest point is between the contacts, by symmetry at the middle
    (the strip sags there: the check would ask for a flat)."""
    length, q, ei = 0.5, 0.04, 0.01
    tab = PieceTable.build([-length / 2, length / 2], [ei], [0.5], [q], [], G)
    feats = [Feature(POINT, -0.1, -0.1), Feature(POINT, 0.12, 0.12)]
    out, it, pieces, (x_low, y_low), forces, clamps = _beam.solve_checked(tab, feats, scale=0.1)
    assert it > 0 and clamps == []
    assert out[0].a == pytest.approx(-out[1].a, abs=1e-12)
    weight = q * G * length
    for _, f in forces:
        assert f == pytest.approx(weight / 2, rel=1e-9)
    assert [x for x, _ in forces] == [out[0].a, out[1].a]
    assert pieces[0][0] == -length / 2 and pieces[0][-1] == length / 2
    assert abs(x_low) < 1e-9 and y_low < 0


def test_solve_checked_is_newton_then_the_checks_parts_on_both_paths(recorded_calls):
    """Every recorded Newton call of real solves, through the one warm call
    (:func:`piezocrawl._beam.solve_checked`) compiled and on the reference, and as the
    four calls it replaces (Newton, polynomials, lowest point, point forces): the same
    solution, iterations, polynomials, lowest point, forces and clamp forces bit for
    bit, or the same failure (type, message, last iterate)."""
    from piezocrawl._lowest import lowest_of_quartics

    def parts(tab, feats, kw):
        feats, spans, it = _beam.newton(tab, feats, **kw)
        pieces = _beam.shape_pieces(tab, feats, spans)
        low = lowest_of_quartics(pieces[0], pieces[1])
        return (feats, it, pieces, low, *_beam.point_forces(tab, feats, spans))

    def outcome(call, tab, feats, kw):
        try:
            got = call(tab, feats, kw)
        except _beam.NewtonFailure as exc:
            return type(exc), str(exc), exc.features
        pieces = tuple(a.tolist() for a in got[2])
        return "ok", got[:2], pieces, got[3:]

    def checked(tab, feats, kw):
        return _beam.solve_checked(tab, feats, **kw)

    runs = {}
    for name, call, compiled in (("warm", checked, True), ("reference", checked, False),
                                 ("parts", parts, True)):
        previous = _beam.set_compiled(compiled)
        try:
            runs[name] = [outcome(call, *c) for c in recorded_calls["newton"]]
        finally:
            _beam.set_compiled(previous)
    assert runs["warm"] == runs["reference"] == runs["parts"]
    kinds = {o[0] for o in runs["warm"]}
    assert {"ok", _beam.StepRejected, _beam.Stalled} <= kinds
    clamped = [o for o in runs["warm"] if o[0] == "ok" and o[3][2]]
    assert clamped  # clamp forces among them
