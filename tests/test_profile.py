"""solve(..., ground=Profile): piecewise-linear grounds (slopes, kinks, steps), certified
exactly like the flat ground.

Expected values: the flat-ground solver (a flat profile and a step of height 0 are the
flat ground; a uniform slope only tilts the small-slope shape), the brute-force QP of
tests/test_platforms.py on a fine mesh with the bound y >= h(x) at every node.
"""

import numpy as np
import pytest
from hypothesis import given

from beam_checks import solver_settings, volt_sets
from piezocrawl import ConfigError, load_robot, solve
from piezocrawl.ground import Profile, load_profile
from test_platforms import SETS, brute_force_qp

PAPER = load_robot("paper")
X = np.linspace(-0.25, 0.25, 2001)
STEP = Profile((-0.3, 0.02, 0.02, 0.3), (0.0, 0.0, 0.0005, 0.0005))
RIDGE = Profile((-0.3, 0.0, 0.3), (0.0, 0.001, 0.0))
VALLEY = Profile((-0.3, 0.05, 0.3), (0.002, 0.0, 0.0015))


def _same_as_flat(eq, flat, tilt=0.0, offset=0.0):
    assert eq.success
    assert np.max(np.abs(eq.height(X) - (flat.height(X) + tilt * X + offset))) < 1e-12
    assert eq.actuator_contact_force == pytest.approx(flat.actuator_contact_force, abs=1e-12)
    assert [c.kind for c in eq.contacts] == [c.kind for c in flat.contacts]
    starts = [c.x_start for c in eq.contacts]
    assert starts == pytest.approx([c.x_start for c in flat.contacts], abs=1e-12)


@pytest.mark.parametrize("volts", SETS)
def test_flat_profile_and_zero_step_are_the_flat_ground(volts):
    flat = solve(PAPER, volts)
    _same_as_flat(solve(PAPER, volts, ground=Profile((-0.3, 0.3), (0.0, 0.0))), flat)
    zero_step = Profile((-0.3, 0.02, 0.02, 0.1, 0.3), (0.0, 0.0, 0.0, 0.0, 0.0))
    eq = solve(PAPER, volts, ground=zero_step)
    _same_as_flat(eq, flat)
    assert eq.platform_forces is None and eq.ground is zero_step


@pytest.mark.parametrize("volts", SETS)
@pytest.mark.parametrize("slope", [0.01, -0.05])
def test_a_uniform_slope_tilts_the_flat_shape(volts, slope):
    """Small slopes: the beam equations see only y'' and y - h, so on y = h0 + s x the
    shape is the flat one plus s x + h0 and the forces are the flat ground's."""
    h0 = 0.002
    ground = Profile((-0.3, 0.3), (h0 - 0.3 * slope, h0 + 0.3 * slope))
    _same_as_flat(solve(PAPER, volts, ground=ground), solve(PAPER, volts), slope, h0)


def _invariants(eq, profile):
    assert eq.success
    assert eq.force_balance_error <= 1e-9 and eq.moment_balance_error <= 1e-9
    assert np.min(eq.height(X) - profile(X)) >= -1e-13
    assert eq.certificate.min_height_m >= -1e-13 * 0.5
    assert all(f >= -1e-10 * eq.weight for _, f in eq.point_forces())
    assert eq.total_contact_force == pytest.approx(eq.weight, rel=1e-9)


@pytest.mark.parametrize("profile", [STEP, RIDGE, VALLEY])
@pytest.mark.parametrize("volts", SETS)
def test_steps_ridges_and_valleys_are_certified(profile, volts):
    _invariants(solve(PAPER, volts, ground=profile), profile)


@solver_settings(20)
@given(volt_sets())
def test_invariants_on_a_step(volts):
    _invariants(solve(PAPER, volts, ground=STEP), STEP)


def test_the_step_top_carries_the_strip_as_a_corner():
    """Unpowered, the strip lies flat on the low side up to where it lifts towards the
    step, rests on the step's top edge (a point force at x = 20 mm) and lies flat on
    the high side from some way on."""
    eq = solve(PAPER, [0] * 5, ground=STEP)
    kinds = [(c.kind, c.x_start) for c in eq.contacts]
    assert [k for k, _ in kinds] == ["flat", "point", "flat"]
    assert kinds[1][1] == 0.02
    assert eq.height(0.02) == pytest.approx(0.0005, abs=1e-15)


def test_a_step_converges_to_the_brute_force_qp():
    """Observed from L/50 to L/400: the per-actuator forces converge as h^2.1 and the
    shape as h^1.4 (the QP pins the corner contact at its node on the step)."""
    volts = [0] * 5
    eq = solve(PAPER, volts, ground=STEP)
    edges = PAPER.table.edges
    force_errors, shape_errors = [], []
    for n in (50, 400):
        nodes = np.linspace(edges[0], edges[-1], n + 1)
        y, force = brute_force_qp(PAPER, volts, nodes, lambda x: float(STEP(x)))
        share = np.array([[_share(x, edges[k], edges[k + 1]) for x in nodes] for k in range(5)])
        force_errors.append(np.max(np.abs(share @ force - eq.actuator_contact_force)))
        shape_errors.append(np.max(np.abs(y - eq.height(nodes))))
    assert force_errors[1] < 1e-3 * eq.weight
    assert np.log2(force_errors[0] / force_errors[1]) / 3 > 1.5
    assert np.log2(shape_errors[0] / shape_errors[1]) / 3 > 1.0


def _share(x, lo, hi, tol=1e-12):
    """A nodal force's share of the stretch [lo, hi]: half on an inner boundary."""
    if lo + tol < x < hi - tol:
        return 1.0
    if abs(x - lo) <= tol or abs(x - hi) <= tol:
        at_end = abs(x - PAPER.table.edges[0]) <= tol or abs(x - PAPER.table.edges[-1]) <= tol
        return 1.0 if at_end else 0.5
    return 0.0


def test_a_profile_must_cover_the_strip():
    with pytest.raises(ConfigError, match="extend it past both ends"):
        solve(PAPER, [0] * 5, ground=Profile((-0.2, 0.3), (0.0, 0.0)))


def test_a_profile_file(tmp_path):
    path = tmp_path / "step.csv"
    path.write_text("x_mm,height_mm\n-300,0\n20,0\n20,0.5\n300,0.5\n")
    eq = solve(PAPER, [0] * 5, ground=load_profile(path))
    assert eq.contacts[1].x_start == pytest.approx(0.02, abs=1e-15)


def test_end_clearance_is_measured_from_the_ground_under_the_end():
    """A flat profile 5 mm down is the flat ground shifted: each lifted end's clearance
    above it is the flat ground's (not its height above y = 0)."""
    volts = [300, 300, 1000, 300, 300]
    flat = solve(load_robot("paper"), volts).end_clearance
    low = solve(load_robot("paper"), volts, ground=Profile((-1.0, 1.0), (-5e-3, -5e-3)))
    assert low.end_clearance == pytest.approx(flat, abs=1e-12)
    assert min(flat) > 1e-3  # both ends of this state are lifted
