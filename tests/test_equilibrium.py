import copy
import tomllib
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from beam_checks import first_variation, solver_settings, volt_sets
from piezocrawl import NoEquilibriumError, load_robot, solve, solve_many
from piezocrawl import closed_forms as cf
from piezocrawl.config import preset_path, robot_from_dict

PAPER = load_robot("paper")
V_ON = [300, 300, 1000, 300, 300]


def sub_robot(segments):
    """The paper's stack with only some of its segments (by index)."""
    data = tomllib.loads(preset_path("paper").read_text())
    data["segments"] = [copy.deepcopy(data["segments"][i]) for i in segments]
    del data["drive"]
    return robot_from_dict(data)


# ----------------------------------------------------------------- the paper's numbers
def test_two_contact_points_with_gravity():
    eq = solve(PAPER, V_ON)
    assert eq.success
    assert [c.kind for c in eq.contacts] == ["point", "point"]
    xs = [c.x_start * 1e3 for c in eq.contacts]
    assert xs == pytest.approx([-141.92, 141.92], abs=0.005)
    for c in eq.contacts:
        assert c.force == pytest.approx(eq.weight / 2, rel=1e-9)
    assert eq.model_voltages[2] == pytest.approx(-588.235, rel=1e-5)


def test_contact_points_without_gravity():
    eq = solve(PAPER, V_ON, g=0)
    xs = [c.x_start * 1e3 for c in eq.contacts]
    assert xs == pytest.approx([-148.04, 148.04], abs=0.005)
    # the free shape: y'' = kappa0 everywhere
    x = np.linspace(-0.2475, 0.2475, 100)  # avoids the junctions
    kappa = PAPER.natural_curvature(V_ON)
    seg = np.searchsorted(PAPER.table.edges, x) - 1
    assert eq.curvature(x) == pytest.approx(kappa[seg], rel=1e-9)


def test_printed_model_voltage_580():
    eq = solve(PAPER, model_voltages=[300, 300, -580, 300, 300])
    assert [c.x_start * 1e3 for c in eq.contacts] == pytest.approx([-141.37, 141.37], abs=0.005)


def test_vanishing_gravity_limit():
    """The zero-gravity rest position is the limit of small gravity."""
    eq0 = solve(PAPER, V_ON, g=0)
    gaps = [
        abs(solve(PAPER, V_ON, g=g).contacts[1].x_start - eq0.contacts[1].x_start)
        for g in (9.8e-2, 9.8e-4, 9.8e-6)  # m/s^2
    ]
    assert gaps[0] > gaps[1] > gaps[2] and gaps[2] < 1e-7


# ----------------------------------------------------------------- closed forms
@pytest.mark.parametrize("volts", [30, 100, 200, 250, 320])
def test_single_clamped_actuator_matches_closed_form(volts):
    robot = sub_robot([0])
    eq = solve(robot, [volts], clamp="left")
    p = cf.UniformParameters.from_robot(robot)
    k = p.gamma * volts
    L = p.actuator_length
    ls = cf.clamped_suspended_length(k, p.w, L)
    lifted = eq.suspended_length
    assert lifted == pytest.approx(ls, abs=1e-6)  # 1 um
    assert eq.end_clearance[1] == pytest.approx(cf.clamped_tip_height(k, p.w, L), rel=1e-8)
    if ls < L:
        flat = eq.contacts[0]
        assert flat.kind == "flat"
        # contact force: q g on the flat part plus q g L_SUS at lift-off (clamp apart)
        assert flat.edge_forces[1] == pytest.approx(p.weight_per_length * ls, rel=1e-8)
        assert flat.distributed_force == pytest.approx(p.weight_per_length * (L - ls), rel=1e-8)
    else:
        assert eq.contacts == ()


@pytest.mark.parametrize("v3,v4", [(100, 60), (250, 200), (588.2, 300)])
def test_three_actuators_clamped_flat_match_closed_form(v3, v4):
    robot = sub_robot([1, 2, 3])
    eq = solve(robot, model_voltages=[v4, -v3, v4], clamp="both", allow_out_of_rating=True)
    p = cf.UniformParameters.from_robot(robot)
    ks = p.gamma * (v3 + v4)
    L = p.actuator_length
    ls = cf.hump_suspended_length(ks, p.w, L)
    assert 4 * L / 3 < ls <= 3 * L
    lifted = eq.suspended_length
    assert lifted == pytest.approx(ls, abs=1e-6)
    assert float(eq.height(0.0)) == pytest.approx(cf.hump_centre_height(ks, p.w, L), rel=1e-8)
    x = np.linspace(-ls / 2, ls / 2, 41)
    assert eq.height(x) == pytest.approx(
        cf.hump_shape(x, p.gamma * v3, p.gamma * v4, p.w, L), abs=1e-12
    )
    # the exact contraction of the hump equals the closed form (small-slope)
    assert eq.contraction_small_slope == pytest.approx(cf.hump_contraction(ks, p.w, L), rel=1e-8)


# ------------------------------------------------------- phenomena (docs/model.md, section 5)
def test_passive_neighbour_lifts_when_end_actuator_curls():
    eq = solve(PAPER, [300, 0, 0, 0, 0])
    first = eq.contacts[0]
    assert first.kind == "point" and -0.25 < first.x_start < -0.15  # inside actuator #1
    # the passive actuator #2 is lifted (tens of um), not lying flat from the junction
    x2 = np.linspace(-0.15, -0.05, 101)
    assert eq.height(x2).max() > 10e-6
    assert eq.actuator_contact_force[1] < 0.5 * PAPER.actuator_masses()[1] * eq.g


def test_bump_at_junction_between_powered_and_unpowered_grounded_actuators():
    eq = solve(PAPER, [0, 0, 0, 100, 300])
    # actuators 1-3 unpowered lie flat; actuator 4 (powered) lies flat too, but the
    # junction 3/4 at x = 50 mm cannot be inside a flat region: a small bump forms
    flats = [c for c in eq.contacts if c.kind == "flat"]
    assert flats[0].x_end < 0.05 < flats[1].x_start < 0.15
    assert 0 < float(eq.height(0.05)) < 1e-4


def test_hovering_or_touching_passive_end_is_reported():
    """Actuator #5 unpowered: the right overhang beyond the touch point near 142 mm is
    uncurled and droops under its own weight, so its tip rests on the ground (a TIP
    at x1, clearance exactly 0) while the curled left end hovers (millimetres)."""
    eq = solve(PAPER, [300, 300, 1000, 300, 0])
    left, right = eq.end_clearance
    assert left > 1e-3  # the curled end
    tip = eq.contacts[-1]
    assert tip.kind == "tip" and tip.x_start == eq.x_range[1]
    assert right == 0.0


# ----------------------------------------------------------------- errors
def test_no_mass_no_clamp_is_an_error():
    data = tomllib.loads(preset_path("paper").read_text())
    for layer in data["laminates"]["mfc"]["layers"]:
        layer["density"] = 0
    robot = robot_from_dict(data)
    with pytest.raises(NoEquilibriumError, match="no mass"):
        solve(robot, V_ON)


def test_bad_arguments():
    with pytest.raises(ValueError, match="g: out of range"):
        solve(PAPER, V_ON, g=-1)
    # g is an acceleration, not a factor: 96 m/s^2 passes, a factor typo like 980 does not
    with pytest.raises(ValueError, match="not a factor"):
        solve(PAPER, V_ON, g=980)
    with pytest.raises(TypeError):
        solve(PAPER, V_ON, gravity=1.0)  # the old multiplier is gone, not silently kept
    with pytest.raises(ValueError, match="clamp"):
        solve(PAPER, V_ON, clamp="middle")
    with pytest.raises(ValueError, match=r"masses\[0\]\.position"):
        solve(PAPER, V_ON, masses=[(0.3, 0.005)])
    with pytest.raises(ValueError, match=r"masses\[0\]\.mass"):
        solve(PAPER, V_ON, masses=[(0.1, float("nan"))])


def test_mass_at_the_end_of_a_long_robot():
    """Issue #8 item 9: on 9 actuators the summed length and the table's edges differ in
    the last bit, and a mass at -0.45 m was rejected as outside -0.45 m .. 0.45 m."""
    data = tomllib.loads(preset_path("paper").read_text())
    data["segments"] = [copy.deepcopy(data["segments"][k % 5]) for k in range(9)]
    for k, seg in enumerate(data["segments"]):
        seg["label"] = f"#{k + 1}"
    del data["drive"]
    robot = robot_from_dict(data)
    lo, hi = robot.table.edges[0], robot.table.edges[-1]
    eq = solve(robot, [0] * 9, masses=[(-0.45, 0.005), (0.45, 0.005)])
    assert eq.success
    # the masses sit on the very ends (snapped onto the table's edges)
    assert sorted(p for p, _ in eq.payloads) == [lo, hi]
    assert eq.force_balance_error < 1e-9
    with pytest.raises(ValueError, match=r"masses\[0\]\.position: out of range"):
        solve(robot, [0] * 9, masses=[(-0.4501, 0.005)])


def test_repr_is_a_short_summary(monkeypatch):
    eq = solve(PAPER, V_ON, clamp="left")
    text = repr(eq)
    assert len(text) < 600 and "PPoly" not in text and "array" not in text
    assert "success=True" in text and "clamp='left'" in text
    # the contacts (mm) and the clamp's reaction are readable in it
    assert f"point {eq.contacts[-1].x_start * 1e3:.2f} mm" in text
    assert f"clamp left: {eq.clamp_reactions[0].force:.4g} N" in text
    with pytest.warns(RuntimeWarning):
        failed = _failed_solve(monkeypatch)
    text = repr(failed)
    assert len(text) < 600 and "success=False" in text and "message='not certified" in text


def test_a_predicted_topology_is_passed_as_a_list_of_topologies():
    """solve's ``initial`` takes a list of starts, and a topology is itself a list of
    features: one predicted topology is ``[[...]]``. Started from a certified
    solution's own topology (its exact positions), Newton has nothing left to do:
    the first start is certified with 0 iterations. A bare list of features is a list
    of starts that are no topologies, and is refused."""
    eq = solve(PAPER, V_ON)
    warm = solve(PAPER, V_ON, initial=[list(eq.topology)])
    assert warm.success and warm.topologies_tried == 1 and warm.nit == 0
    assert [c.x_start for c in warm.contacts] == [c.x_start for c in eq.contacts]
    with pytest.raises(TypeError):
        solve(PAPER, V_ON, initial=list(eq.topology))


def test_solve_many_warm_start_equals_cold():
    sets = np.array([[0, 0, v, 0, 0] for v in np.linspace(0, 1000, 6)])
    sets[:, 1] = sets[:, 3] = 0.3 * sets[:, 2]
    warm = solve_many(PAPER, sets)
    for v, eq in zip(sets, warm, strict=True):
        cold = solve(PAPER, v)
        assert eq.success
        assert [c.kind for c in eq.contacts] == [c.kind for c in cold.contacts]
        for a, b in zip(eq.contacts, cold.contacts, strict=True):
            assert a.x_start == pytest.approx(b.x_start, abs=1e-9)
            assert a.force == pytest.approx(b.force, rel=1e-8, abs=1e-15)


def _failed_solve(monkeypatch):
    """A solve whose every search fails (no solve in the ratings fails any more): the
    search replaced by one that spends its budget on a topology it cannot certify."""
    import piezocrawl.solver as solver_module
    from piezocrawl._search import SearchFailure

    def spent(*args, **kwargs):
        raise SearchFailure("topology search budget exhausted", 1, 1, 3)

    monkeypatch.setattr(solver_module, "search", spent)
    return solve(PAPER, V_ON, raise_on_failure=False)


# ----------------------------------------------------------------- invariants
def rated_volt_sets(robot):
    """Physical voltage sets anywhere in the robot's ratings: per actuator exactly 0 V, a
    magnitude drawn log-uniformly from 10 uV to 30 V with either sign (the sub-volt
    junction bumps), or any value of the rating (beam_checks.volt_sets)."""
    return volt_sets(robot, smallest=1e-5)


@solver_settings(520)
@given(volts=rated_volt_sets(PAPER), payload=st.booleans(), seed=st.integers(0, 2**31 - 1))
def test_equilibrium_invariants(volts, payload, seed):
    masses = [(-0.25, 0.005), (0.25, 0.005)] if payload else []
    eq = solve(PAPER, list(volts), masses=masses)
    assert eq.success
    w = eq.weight
    assert abs(eq.total_contact_force - w) <= 1e-9 * w
    assert eq.force_balance_error <= 1e-9
    # the five scales and the two halves carry the whole weight
    assert eq.actuator_contact_force.sum() == pytest.approx(w, rel=1e-9)
    assert sum(eq.half_contact_force) == pytest.approx(w, rel=1e-9)
    assert eq.moment_balance_error <= 1e-9
    x = eq.grid(4001)
    assert eq.height(x).min() >= -1e-12
    crit = eq.shape.derivative().roots(extrapolate=False)
    crit = crit[np.isfinite(crit)]
    if crit.size:
        assert eq.height(crit).min() >= -1e-12
    assert all(c.force >= -1e-12 for c in eq.contacts)
    assert all(f >= -1e-12 for _, f in eq.point_forces())
    # optimality: admissible perturbations (phi >= 0 wherever y = 0) never lower the
    # energy to first order: dE = sum F phi + int_flat q g phi >= 0
    rng = np.random.default_rng(seed)
    lo, hi = eq.x_range
    ks = np.arange(1, 7)
    c = rng.normal(size=6) / ks**2
    a0, a1 = rng.normal(size=2)
    L = hi - lo

    def base(x):
        x = np.asarray(x, dtype=float)
        return a0 + a1 * (x - lo) / L + np.sin(np.outer(x - lo, ks) * np.pi / L) @ c

    def dphi2(x):
        x = np.asarray(x, dtype=float)
        return -(np.sin(np.outer(x - lo, ks) * np.pi / L) * (ks * np.pi / L) ** 2) @ c

    touching = np.concatenate([np.linspace(cc.x_start, cc.x_end, 50) for cc in eq.contacts])
    shift = max(0.0, -float(np.min(base(touching))))

    def phi(x):
        return base(x) + shift

    assert first_variation(eq, phi, dphi2) >= -1e-9 * w * L
    # and the first variation is the work of the contact forces (integration by parts)
    work = sum(f * float(phi(np.array([xf]))[0]) for xf, f in eq.point_forces())
    xs = np.linspace(lo, hi, 20001)
    work += np.trapezoid(eq.force_density(xs) * phi(xs), xs)
    assert first_variation(eq, phi, dphi2) == pytest.approx(work, rel=1e-3, abs=1e-9 * w * L)


@pytest.mark.parametrize(
    "volts,masses",
    [
        ([6.1e-5] * 5, []),
        ([0.01, 0.0, -0.02, 0.0, 0.005], []),
        # found by the property test: two junctions in one flat beside a spurious gap
        ([-3.98e-31, 0.0, 7.14e-298, -2.6143e-05, 0.0], [(-0.25, 0.005), (0.25, 0.005)]),
        # a flat solved 0.25 nm short of the end once had Newton step its edge onto the
        # end (a ValueError); V5 = 0.02 V under 5 g lifts the end over
        # EI kappa0 / (m g) = 9.9 um
        ([5e-7, 5e-7, 5e-7, 5e-7, 0.02], [(-0.25, 0.005), (0.25, 0.005)]),
        # a concave-down end under a 5 g mass: its tip touches, lifting behind it
        ([-3.0e-4, -2.8184, 1.0, -0.019792, -0.0084192], [(-0.25, 0.005), (0.25, 0.005)]),
    ],
)
def test_sub_volt_junction_bumps_are_resolved(volts, masses):
    """Sub-volt voltages give a bump at each junction a tenth of a millimetre wide and
    femtometres high: with 61 uV on every actuator the jump of -EI kappa0 at +-50 mm is
    dM = 2.35e-9 N m, so l = sqrt(2 dM / (q g)) = 0.114 mm and the bump reaches
    1.038 l = 0.119 mm into the centre actuator (kappa0 < 0, the smaller) and
    0.278 l = 0.032 mm into the neighbour (test_topology's ``_bump_extent``); the
    ends (kappa0 > 0, M = -1.48e-9 N m) lift off over sqrt(2 |M| / (q g)) = 0.091 mm.
    Once the search failed on each of these (160 topologies, then NoEquilibriumError)."""
    eq = solve(PAPER, volts, masses=masses)
    assert eq.success and eq.moment_balance_error <= 1e-9 and eq.force_balance_error <= 1e-9
    assert eq.height(eq.grid(4001)).min() >= -1e-12
    assert all(c.force >= 0 for c in eq.contacts)
    if volts[0] == 6.1e-5:
        t = PAPER.table
        kappa = PAPER.natural_curvature(volts)
        qg = t.mass_per_length[0] * eq.g
        dm = t.EI[2] * (kappa[1] - kappa[2])
        ell = np.sqrt(2 * dm / qg)
        lift = np.sqrt(2 * t.EI[0] * kappa[0] / qg)
        flats = [(c.x_start, c.x_end) for c in eq.contacts]
        assert len(flats) == 3
        assert flats[0][0] == pytest.approx(t.edges[0] + lift, abs=1e-9)
        assert flats[0][1] == pytest.approx(-0.05 - 0.27811916 * ell, abs=1e-9)
        assert flats[1][0] == pytest.approx(-0.05 + 1.03795485 * ell, abs=1e-9)


def test_sub_volt_bumps_beside_end_masses_take_few_topologies():
    """The issue's example: sub-volt voltages with unequal end masses once took 85
    topologies and 419 Newton iterations (3.1 s). Each bump started at its exact edges
    (test_sub_volt_junction_bumps_are_resolved) leaves a handful."""
    eq = solve(
        load_robot("datasheet"),
        [0.105, 0.0, -0.473, 0.0, -0.033],
        masses=[(-0.25, 0.0077), (0.25, 0.0132)],
    )
    assert eq.success and eq.topologies_tried <= 4


def test_mixed_laminates_and_passive_segments_balance():
    """Per-segment EI and q (a passive steel strip between actuators) are handled exactly."""
    data = tomllib.loads(preset_path("paper").read_text())
    data["laminates"]["foil"] = {
        "layers": [{"youngs_modulus": "203 GPa", "thickness": "100 um", "density": "7.9 g/cm^3"}]
    }
    data["segments"].insert(2, {"kind": "passive", "length": "4 cm", "laminate": "foil"})
    del data["drive"]
    robot = robot_from_dict(data)
    assert robot.table.EI[2] != robot.table.EI[1]
    for volts in ([300, 300, 1000, 300, 300], [0, 300, 1000, 300, 0], [300, 0, 0, 0, 0]):
        eq = solve(robot, volts, masses=[(0.05, 0.002)])
        assert eq.success
        assert eq.force_balance_error < 1e-9 and eq.moment_balance_error < 1e-9
        assert eq.height(eq.grid(3001)).min() >= -1e-12
        assert eq.segment_contact_force.sum() == pytest.approx(eq.weight, rel=1e-9)
        # the passive strip has no natural curvature: M = EI y'' there
        e = robot.table.edges
        x = np.linspace(e[2], e[3], 9)[1:-1]
        assert eq.moment(x) == pytest.approx(
            robot.table.EI[2] * eq.curvature(x), rel=1e-9, abs=1e-12
        )
    with pytest.raises(ValueError, match="closed forms"):
        cf.UniformParameters.from_robot(robot)


def test_contact_beside_a_payload_counts_its_weight_once():
    """A point contact under a payload converged a hair (1e-17 m) beside the payload's
    position; the payload was then in the span's shear and added again to the contact
    force (1.275 N on a 0.767 N robot, returned as success). The independent balance:
    the ground carries the strip's and the payload's weight, nothing more."""
    m = 0.06
    eq = solve(PAPER, [0.0, -60.0, -174.21487695250642, -60.0, 0.0], masses=[(0.0, m)])
    weight = (PAPER.strip_mass + m) * PAPER.gravity
    assert eq.total_contact_force == pytest.approx(weight, rel=1e-9)
    # symmetric robot and load: the middle contact carries what the two ends do not
    ends = [c for c in eq.contacts if c.kind == "flat"]
    assert ends[0].force == pytest.approx(ends[1].force, rel=1e-9)


# ----------------------------------------------------------------- no memory between calls
HISTORY_CASES = [
    # (voltages, keywords): free and clamped, with and without gravity and masses,
    # and sub-volt bumps a tenth of a millimetre wide (once a failure)
    (V_ON, {}),
    (V_ON, {"g": 0.0}),
    ([300, 0, 0, 0, 300], {}),
    ([0, 300, 0, 300, 0], {"masses": [(-0.1, 0.005), (0.2, 0.02)]}),
    ([-1.5, 0, 0, 352.25, 0], {"clamp": "left", "g": 0.0}),
    ([0, 352.25, 0, 0, -1.5], {"clamp": "right", "g": 0.0, "masses": [(0.03, 0.005)]}),
    ([-60, 300, 1000, 300, -60], {"clamp": "both", "g": 9.8}),
    ([300, -3, 500, 2, 300], {"clamp": "left", "g": 1.62}),
    ([4.4, 335.1, 1.2, 1.08, -36.58], {"clamp": "right", "g": 0.0}),
    ([6.1e-5] * 5, {}),
]


def _fingerprint(eq):
    """What a solve returns, as numbers: success, topology, contacts, reactions, shape."""
    if not eq.success:
        return (False, eq.message)
    x = eq.grid(501)
    return (
        True,
        [f.kind for f in eq.topology],
        np.array([[f.a, f.b] for f in eq.topology]),
        np.array([[c.x_start, c.x_end, c.force] for c in eq.contacts]).reshape(-1, 3),
        np.array([[r.force, r.moment] for r in eq.clamp_reactions]).reshape(-1, 2),
        eq.height(x),
    )


def _same(a, b):
    assert a[0] == b[0]
    if not a[0]:
        assert a[1] == b[1]
        return
    assert a[1] == b[1]
    for u, v in zip(a[2:], b[2:], strict=True):
        scale = max(float(np.max(np.abs(u), initial=0.0)), 1e-300)
        np.testing.assert_allclose(u, v, rtol=0, atol=1e-12 * scale)


def test_results_do_not_depend_on_earlier_solves():
    """A solve remembers nothing: the same cases forward, in reverse after them, and on
    a freshly loaded robot (its cached segment table rebuilt) after unrelated solves
    (another preset, a warm-started sweep) give the same results and the same
    successes. (The property tests' order dependence was Hypothesis's: it mixes the
    literals of every loaded module into its examples, so earlier test files changed
    which cases were drawn even with derandomize=True.)"""

    def run(robot, order):
        out = {}
        for k in order:
            volts, kw = HISTORY_CASES[k]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                eq = solve(robot, volts, raise_on_failure=False, **kw)
            out[k] = _fingerprint(eq)
        return out

    n = len(HISTORY_CASES)
    forward = run(PAPER, range(n))
    backward = run(PAPER, reversed(range(n)))
    other = load_robot("datasheet")
    solve(other, V_ON)
    solve(other, [-1.5, 0, 0, 352.25, 0], clamp="left", g=0.0)
    solve_many(PAPER, [[0, 0.3 * v, v, 0.3 * v, 0] for v in np.linspace(0, 1000, 8)])
    fresh = run(load_robot("paper"), [3, 7, 0, 9, 5, 1, 8, 2, 6, 4])
    for k in range(n):
        _same(forward[k], backward[k])
        _same(forward[k], fresh[k])
    assert sum(f[0] for f in forward.values()) >= n - 1  # the cases mostly solve


@pytest.mark.parametrize("compiled", [True, False])
def test_a_step_onto_an_end_is_a_failed_topology_not_a_crash(compiled):
    """A damped Newton step that puts a flat region's edge on an end of the strip leaves
    that topology with fewer equations than unknowns: the search must try the next one.
    It used to raise numpy's ValueError (max of an empty residual). Found by the stress
    run on a 7-actuator strip; the expectation is physical, not the solver's own flags:
    y >= 0 on a fine grid, every contact force >= 0, and force balance."""
    from piezocrawl import _beam

    robot = PAPER.with_segments([0, 1, 2, 0, 4, 2, 1])
    volts = [88.10214204545946, 344.77492999247704, 1237.1550480845276, 0.0,
             0.29778543243723093, 101.11494731052392, 286.6182362676172]
    masses = [(-0.35, 0.007260608442546837), (0.35, 0.018879562163004043)]
    before = _beam.set_compiled(compiled)
    try:
        eq = solve(robot, volts, masses=masses)
    finally:
        _beam.set_compiled(before)
    lo, hi = eq.x_range
    assert eq.height(np.linspace(lo, hi, 20001)).min() >= -1e-12
    assert all(c.force >= -1e-12 for c in eq.contacts)
    weight = eq.weight
    assert abs(eq.total_contact_force - weight) <= 1e-9 * weight
