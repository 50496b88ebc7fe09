"""piezocrawl.sensitivity: derivatives of the ground forces and anchoring margins.

Expectations come from elsewhere: the voltage parameterisation of the same curvature
(kappa_r = gamma V on a uniform laminate), finite differences taken here with much
smaller steps, dense scans of the parameter, the mirror symmetry of a symmetric
state, force balance (no perturbation here changes the weight), and a closed form:
a residual curvature that uncurls the raised end (or curls the other one as much)
makes the robot mirror-symmetric, so the ends carry equal force there.
"""

import json

import numpy as np
import pytest

from piezocrawl import load_robot, solve
from piezocrawl import sensitivity as sens
from piezocrawl.errors import ConfigError
from piezocrawl.ground import Foundation, Platform, Platforms, Profile

PAPER = load_robot("paper")
GAMMA = PAPER.table.curvature_per_volt[PAPER.table.actuator_segments]
END_MASSES = [(-0.25, 0.005), (0.25, 0.005)]
RAISED_LEFT = [300, 300, 1000, 300, 0]


def _forces(eq):
    return np.concatenate([eq.half_contact_force, eq.actuator_contact_force])


def _bent(k, segment, robot=PAPER):
    values = [s.residual_curvature for s in robot.segments]
    values[segment] += k
    return robot.with_residual_curvature(values)


def test_the_residual_curvature_derivative_is_the_voltage_derivative_over_gamma():
    """d F / d kappa_r of segment i = (d F / d V_i) / gamma_i, the voltage derivative
    by central differences here (steps 0.1 and 0.05 mV-equivalents, Richardson)."""
    volts = np.array([300.0, 0.0, 1000.0, 300.0, 0.0])
    result = sens.sensitivity(PAPER, volts, masses=[(-0.1, 0.004)], margins=False)
    for i in range(5):
        d = result.derivatives[i]
        assert d.kind == "central"

        def fd(dv, i=i):
            up, down = volts.copy(), volts.copy()
            up[i] += dv
            down[i] -= dv
            kw = {"masses": [(-0.1, 0.004)], "allow_out_of_rating": True}
            return (_forces(solve(PAPER, up, **kw)) - _forces(solve(PAPER, down, **kw))) / (2 * dv)

        dv = 0.004 / abs(GAMMA[i])
        wide, narrow = fd(dv), fd(dv / 2)
        by_voltage = (narrow + (narrow - wide) / 3) / GAMMA[i]
        got = np.array([*d.half_forces, *d.actuator_forces])
        scale = np.max(np.abs(by_voltage)) + 1e-3
        assert np.max(np.abs(got - by_voltage)) <= 10 * d.error + 1e-7 * scale


def test_derivatives_agree_with_a_64_times_finer_step():
    """Central differences at 1/64 of the module's step, taken here, lie within the
    module's error estimate (plus round-off). The robot's own parameters only: the
    ground step's is checked against plain solves at 1 um (its solver certifies
    positions to ~1e-9 of the length, too coarse for differences 64 times finer)."""
    masses = [(-0.1, 0.004), (0.2, 0.003)]
    state = sens.State(PAPER, tuple(RAISED_LEFT), masses=tuple(masses))
    own = [p for p in sens.default_perturbations(state) if not p.name.startswith("ground")]
    result = sens.sensitivity(
        PAPER, RAISED_LEFT, masses=masses, perturbations=own, margins=False
    )
    for p, d in zip(result.perturbations, result.derivatives, strict=True):
        assert d.kind == "central", p.name
        h = d.step / 64
        if p.name.startswith("residual"):
            seg = int(p.name.split("[")[1][0])
            f = [_forces(solve(_bent(s * h, seg), RAISED_LEFT, masses=masses)) for s in (1, -1)]
        else:
            k = int(p.name.split("[")[1][0])
            f = []
            for s in (1, -1):
                moved = list(masses)
                moved[k] = (masses[k][0] + s * h, masses[k][1])
                f.append(_forces(solve(PAPER, RAISED_LEFT, masses=moved)))
        fine = (f[0] - f[1]) / (2 * h)
        got = np.array([*d.half_forces, *d.actuator_forces])
        assert np.max(np.abs(got - fine)) <= 2 * d.error + 1e-6 * np.max(np.abs(fine)) + 1e-9


def test_derivatives_keep_the_weight_on_the_ground():
    """No perturbation here changes the weight: the derivatives of the two halves, and
    of the actuators, sum to 0."""
    result = sens.sensitivity(PAPER, RAISED_LEFT, masses=END_MASSES, margins=False)
    for d in result.derivatives:
        assert abs(sum(d.half_forces)) <= 1e-9
        assert abs(sum(d.actuator_forces)) <= 1e-9


def _scan_margin(solve_at, reach, n):
    """The smallest |delta| on a grid of n points over each side where left - right
    changes sign from its value at 0: the (low, high) bracket of it, or None."""
    f0 = np.subtract(*solve_at(0.0).half_contact_force)
    best = None
    for side in (1, -1):
        prev = 0.0
        for t in np.linspace(0, reach, n)[1:]:
            f = np.subtract(*solve_at(side * t).half_contact_force)
            if f * f0 <= 0:
                if best is None or t < max(abs(best[0]), abs(best[1])):
                    best = (side * prev, side * t)
                break
            prev = t
    return best


@pytest.mark.parametrize("segment", [1, 3, 4])
def test_the_anchoring_margin_is_where_a_dense_scan_finds_the_reversal(segment):
    result = sens.sensitivity(
        PAPER, RAISED_LEFT, masses=END_MASSES,
        perturbations=[sens.residual_curvature(segment)],
    )
    m = result.margins[0]
    assert result.heavier_end == "left" and m.kind == "root"

    def solve_at(k):
        return solve(_bent(k, segment), RAISED_LEFT, masses=END_MASSES)

    bracket = _scan_margin(solve_at, 1.0, 201)
    assert bracket is not None
    lo, hi = sorted(bracket)
    assert lo - 1e-9 <= m.value <= hi + 1e-9
    eq = solve_at(m.value)
    assert abs(np.subtract(*eq.half_contact_force)) <= 1e-6 * eq.weight


def test_the_margins_of_the_end_actuators_make_the_robot_mirror_symmetric():
    """With #1 at 300 V and #5 at 0, kappa_r = gamma 300 V on #5 (or -gamma 300 V on
    #1) makes the two ends alike: the closed form of the reversal."""
    result = sens.sensitivity(
        PAPER, RAISED_LEFT, masses=END_MASSES,
        perturbations=[sens.residual_curvature(0), sens.residual_curvature(4)],
    )
    k = GAMMA[0] * 300
    assert result.margins[0].value == pytest.approx(-k, abs=1e-6)
    assert result.margins[1].value == pytest.approx(k, abs=1e-6)


def test_a_symmetric_state_is_balanced_and_its_derivatives_mirror():
    volts = [300, 300, 1000, 300, 300]
    result = sens.sensitivity(PAPER, volts, masses=END_MASSES)
    assert result.heavier_end == "balanced"
    assert all(m.kind == "balanced" and m.value == 0.0 for m in result.margins)
    d = {p.name: x for p, x in zip(result.perturbations, result.derivatives, strict=True)}
    for i in range(5):
        a, b = d[f"residual_curvature[{i}]"], d[f"residual_curvature[{4 - i}]"]
        assert a.half_forces[0] == pytest.approx(b.half_forces[1], abs=1e-9)
        assert np.allclose(a.actuator_forces, b.actuator_forces[::-1], atol=1e-9)
    # moving the left mass right mirrors moving the right mass left
    left, right = d["mass_position[0]"], d["mass_position[1]"]
    assert (left.kind, right.kind) == ("one-sided +", "one-sided -")
    assert left.half_forces[0] == pytest.approx(-right.half_forces[1], abs=1e-7)

    # the symmetric direction (both ends curled alike) keeps the ends equal
    def both_ends(state, delta):
        once = sens.residual_curvature(0).apply(state, delta)
        return sens.residual_curvature(4).apply(once, delta)

    symmetric = sens.Perturbation("both ends", "1/m", 0.01, 1.0, both_ends)
    r = sens.sensitivity(PAPER, volts, masses=END_MASSES, perturbations=[symmetric])
    dl, dr = r.derivatives[0].half_forces
    assert abs(dl - dr) <= 1e-9 and r.margins[0].kind == "balanced"


def _tip_lift_curvature():
    """kappa_r of #5 (at 0 V beside #4 at 300 V) where its tip leaves the ground:
    bisection on the number of contacts, by plain solves."""
    lo, hi = -0.05, 0.05
    n = len(solve(_bent(lo, 4), RAISED_LEFT).contacts)
    assert len(solve(_bent(hi, 4), RAISED_LEFT).contacts) == n - 1
    for _ in range(40):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if len(solve(_bent(mid, 4), RAISED_LEFT).contacts) == n else (lo, mid)
    return lo


def test_a_topology_change_inside_the_stencil_gives_a_one_sided_or_no_derivative():
    k_lift = _tip_lift_curvature()
    robot = _bent(k_lift - 1e-9, 4)  # the tip still touches, barely
    result = sens.sensitivity(
        robot, RAISED_LEFT, perturbations=[sens.residual_curvature(4)], margins=False
    )
    d = result.derivatives[0]
    assert d.kind == "one-sided -" and "one-sided" in d.note
    h = 1e-4
    here, below = (_forces(solve(_bent(-s, 4, robot), RAISED_LEFT)) for s in (0.0, h))
    backward = (here - below) / h
    got = np.array([*d.half_forces, *d.actuator_forces])
    assert np.max(np.abs(got - backward)) <= 2e-3 * np.max(np.abs(backward))

    # a parameter that crosses the change whichever way it moves has no derivative
    def either_way(state, delta):
        return sens.residual_curvature(4).apply(state, abs(delta))

    folded = sens.Perturbation("folded", "1/m", 0.01, 1.0, either_way)
    r = sens.sensitivity(robot, RAISED_LEFT, perturbations=[folded], margins=False)
    assert r.derivatives[0].kind == "undefined" and r.derivatives[0].half_forces is None


def test_no_reversal_within_the_range_says_so():
    """The right end mass moving inward only unloads the lighter right end further."""
    result = sens.sensitivity(
        PAPER, RAISED_LEFT, masses=END_MASSES, perturbations=[sens.mass_position(1)]
    )
    m = result.margins[0]
    assert m.kind == "none" and m.value is None
    assert m.searched[0] == pytest.approx(-0.5) and m.searched[1] == pytest.approx(0.0)


def test_the_summary_is_json_ready():
    result = sens.sensitivity(PAPER, RAISED_LEFT, masses=END_MASSES)
    data = json.loads(json.dumps(result.summary()))
    assert data["heavier_end"] == "left" and len(data["parameters"]) == 8
    row = data["parameters"][0]
    assert row["name"] == "residual_curvature[0]" and row["unit"] == "1/m"
    assert len(row["derivative"]["d_actuator_contact_force_N_per_unit"]) == 5
    assert row["anchoring_margin"]["kind"] == "root"


def test_the_ground_perturbations_build_their_grounds():
    """Checked on the grounds themselves (solve does not take them on this branch)."""
    strip = (-0.25, 0.25)
    flat = sens.stepped_ground(None, 0.0, 0.0, strip)
    assert isinstance(flat, Profile) and flat.flat
    step = sens.stepped_ground(None, 0.02, 1e-4, strip)
    assert step(np.array([-0.2, 0.0, 0.1])).tolist() == [0.0, 0.0, 1e-4]
    ramp = Profile((-1.0, 1.0), (0.0, 0.002))
    stepped = sens.stepped_ground(ramp, 0.0, 1e-4, strip)
    assert stepped(np.array([-0.5, 0.5])) == pytest.approx([0.0005, 0.0015 + 1e-4])
    rig = Platforms((Platform(-0.2, -0.01), Platform(0.01, 0.2, 1e4)))
    raised = sens.stepped_ground(rig, 0.0, 1e-4, strip)
    assert [p.height for p in raised] == [0.0, 1e-4] and raised.platforms[1].stiffness == 1e4
    with pytest.raises(ConfigError, match="falls on platforms"):
        sens.stepped_ground(rig, 0.1, 1e-4, strip)
    with pytest.raises(ConfigError, match="foundation"):
        sens.stepped_ground(Foundation(1e6), 0.0, 1e-4, strip)
    state = sens.State(PAPER, tuple(RAISED_LEFT), ground=Foundation(1e6))
    assert sens.foundation_modulus().apply(state, 5e4).ground.modulus == pytest.approx(1.05e6)


def test_the_ground_step_is_listed_and_its_derivative_matches_plain_solves():
    """A step of the flat ground at x = 0 (everything right of it raised): the default
    list has it, a step of 0 is the flat ground, and the derivative agrees with central
    differences of plain solves on hand-built profiles (h = 1 um, far finer than the
    sensitivity's 10 um step: O(h^2) apart)."""
    names = [p.name for p in sens.default_perturbations(sens.State(PAPER, (0,) * 5))]
    assert "ground_step[0 m]" in names
    on_soil = sens.State(PAPER, (0,) * 5, ground=Foundation(1e6))
    assert [p.name for p in sens.default_perturbations(on_soil)][-1] == "foundation_modulus"
    step = [p for p in sens.default_perturbations(sens.State(PAPER, tuple(RAISED_LEFT)))
            if p.name.startswith("ground_step")]
    result = sens.sensitivity(PAPER, RAISED_LEFT, perturbations=step, margins=False)
    (derivative,) = result.derivatives

    def halves(height):
        ground = Profile((-1.0, 0.0, 0.0, 1.0), (0.0, 0.0, height, height))
        eq = solve(PAPER, RAISED_LEFT, ground=ground)
        return np.array(eq.half_contact_force)

    flat = np.array(solve(PAPER, RAISED_LEFT).half_contact_force)
    assert halves(0.0) == pytest.approx(flat, abs=1e-12)
    h = 1e-6
    expected = (halves(h) - halves(-h)) / (2 * h)
    assert np.array(derivative.half_forces) == pytest.approx(expected, rel=0.02, abs=1.0)


def test_cli_prints_the_sensitivity(capsys):
    from piezocrawl.cli import main

    args = ["shape", "--volts", "300,300,1000,300,0", "--mass", "-250:5", "--mass", "250:5"]
    assert main(args + ["--sensitivity", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    rows = {r["name"]: r for r in data["sensitivity"]["parameters"]}
    assert rows["residual_curvature[4]"]["anchoring_margin"]["value"] == pytest.approx(
        GAMMA[0] * 300, abs=1e-6
    )
    assert main(args + ["--sensitivity"]) == 0
    out = capsys.readouterr().out
    assert "anchoring margin" in out and "residual_curvature[4]" in out
    assert main(args[:3] + ["--json"]) == 0
    assert "sensitivity" not in json.loads(capsys.readouterr().out)


def test_a_state_without_equilibrium_is_refused():
    from piezocrawl.errors import NoEquilibriumError

    d = PAPER.model_dump()
    for lam in d["laminates"].values():
        for layer in lam["layers"]:
            layer["density"] = 0.0
    with pytest.raises(NoEquilibriumError):
        sens.sensitivity(type(PAPER).model_validate(d), RAISED_LEFT)


def test_a_payload_margin_is_the_move_to_the_centre_of_a_symmetric_strip():
    """On a strip that hovers on its two hump feet (both ends at 300 V: a symmetric
    robot), a payload at -0.1 m makes the left half heavier; moved to the centre it
    leaves the robot symmetric, so the reversal is at +0.1 m, and nowhere nearer
    (a dense scan, 2.5 mm apart, finds the same bracket)."""
    from piezocrawl.robot import Payload

    volts = [300, 300, 1000, 300, 300]
    robot = PAPER.model_copy(update={"payloads": [Payload(position=-0.1, mass=0.003)]})
    result = sens.sensitivity(robot, volts, perturbations=[sens.payload_position(0)])
    assert result.heavier_end == "left"
    assert result.margins[0].value == pytest.approx(0.1, abs=1e-6)

    def solve_at(dx):
        moved = PAPER.model_copy(update={"payloads": [Payload(position=-0.1 + dx, mass=0.003)]})
        return solve(moved, volts)

    lo, hi = sorted(_scan_margin(solve_at, 0.14, 57))
    assert lo - 1e-9 <= result.margins[0].value <= hi + 1e-9
