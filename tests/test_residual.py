"""Residual (fabrication) curvature of a segment: kappa0 = gamma V + kappa_r.

The expectations come from another parameterisation of the same energy: on a uniform
laminate a residual curvature k is the voltage k / gamma, so the two equilibria must
agree; and from the paper's closed form of a clamped actuator (Eq. 2), which a
residual curvature alone must reproduce.
"""

import json
import math
import warnings

import numpy as np
import pytest

from piezocrawl import load_robot, solve
from piezocrawl.cli import main
from piezocrawl.closed_forms import clamped_suspended_length
from piezocrawl.config import robot_from_dict
from piezocrawl.errors import ConfigError, PlausibilityWarning

PAPER = load_robot("paper")
TOL = 1e-12


def _gammas(robot):
    t = robot.table
    return t.curvature_per_volt[t.actuator_segments]


def assert_same_equilibrium(a, b, tol=TOL):
    """Shape, contacts, forces per actuator and half, clamps: equal to ``tol`` (m, N)."""
    assert a.success and b.success
    assert [c.kind for c in a.contacts] == [c.kind for c in b.contacts]
    for ca, cb in zip(a.contacts, b.contacts, strict=True):
        assert abs(ca.x_start - cb.x_start) <= tol and abs(ca.x_end - cb.x_end) <= tol
        assert abs(ca.force - cb.force) <= tol
    lo, hi = a.x_range
    x = np.linspace(lo, hi, 4001)
    assert np.max(np.abs(a.height(x) - b.height(x))) <= tol
    assert np.max(np.abs(a.actuator_contact_force - b.actuator_contact_force)) <= tol
    assert np.max(np.abs(np.subtract(a.half_contact_force, b.half_contact_force))) <= tol
    for ra, rb in zip(a.clamp_reactions, b.clamp_reactions, strict=True):
        assert abs(ra.force - rb.force) <= tol and abs(ra.moment - rb.moment) <= tol


CASES = [
    # (preset, base voltages, residual curvatures per segment (1/m), masses, clamp)
    ("paper", [300, 300, 1000, 300, 300], [0.3, 0, 0, 0, 0], (), None),
    ("paper", [300, 300, 1000, 300, 300], [0, 0, 0, 0, -0.25], (), None),
    ("paper", [300, 0, 1000, 300, 0], [0.05, -0.1, 0.2, 0.0, 0.15], (), None),
    ("paper", [0, 300, 0, 300, 0], [-0.2, 0.0, 0.4, -0.1, 0.0], [(-0.25, 0.005), (0.25, 0.005)],
     None),
    ("datasheet", [300, 300, -300, 300, 0], [0.1, 0.1, -0.1, 0.2, 0.3], (), None),
    ("datasheet", [100, 0, 0, 0, 0], [0.5, 0, 0, 0, 0], (), "right"),
]


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("preset, volts, residual, masses, clamp", CASES)
def test_residual_curvature_is_the_equivalent_voltage(
    preset, volts, residual, masses, clamp, compiled
):
    """On a uniform laminate (no margins) kappa_r on a segment is the voltage
    kappa_r / gamma added to its actuator: the whole equilibrium agrees to 1e-12,
    on the compiled and on the pure-Python path."""
    from piezocrawl import _beam

    robot = load_robot(preset)
    bent = robot.with_residual_curvature(residual)
    equivalent = np.array(volts, float) + np.array(residual) / _gammas(robot)
    before = _beam.set_compiled(compiled)
    try:
        a = solve(bent, volts, masses=masses, clamp=clamp, allow_out_of_rating=True)
        b = solve(robot, equivalent, masses=masses, clamp=clamp, allow_out_of_rating=True)
    finally:
        _beam.set_compiled(before)
    assert_same_equilibrium(a, b)


def test_compiled_and_pure_python_paths_agree_with_residual_curvature():
    from piezocrawl import _beam

    bent = load_robot("paper-packaged").with_residual_curvature([0.2, -0.1, 0.3, 0.0, -0.05])
    out = []
    for compiled in (True, False):
        before = _beam.set_compiled(compiled)
        try:
            out.append(solve(bent, [300, 0, 1000, 300, 0], masses=[(0.2, 0.003)]))
        finally:
            _beam.set_compiled(before)
    assert_same_equilibrium(*out)


def test_a_clamped_actuator_curled_only_by_its_residual_curvature_lifts_off_as_eq_2():
    """Clamped at the left on the ground, no voltage: L_SUS = sqrt(2 EI kappa_r / (q g))
    (paper Eq. 2 with gamma V replaced by kappa_r)."""
    one = PAPER.with_segments([0]).with_residual_curvature([0.1])
    eq = solve(one, [0.0], clamp="left")
    t = one.table
    w = float(t.mass_per_length[0] * one.gravity / t.EI[0])
    expected = clamped_suspended_length(0.1, w, one.total_length)
    assert expected < one.total_length
    assert eq.suspended_length == pytest.approx(expected, rel=1e-9)


def test_residual_curvature_covers_the_margins_and_passive_segments():
    """Every piece of a segment gets its residual curvature, margins included; the
    expected table is built from the segment of each piece (piece_segment)."""
    packaged = load_robot("paper-packaged")
    residual = [0.1, -0.2, 0.3, 0.0, 0.05]
    bent = packaged.with_residual_curvature(residual)
    t = bent.table
    volts = np.array([300.0, 0.0, 1000.0, 300.0, 0.0])
    expected = np.array([residual[s] for s in t.piece_segment])
    expected[t.actuator_segments] += t.curvature_per_volt[t.actuator_segments] * volts
    assert np.allclose(bent.natural_curvature(volts), expected, rtol=0, atol=1e-15)
    margins = np.setdiff1d(np.arange(len(t.EI)), t.actuator_segments)
    assert len(margins) == 10
    assert np.array_equal(bent.natural_curvature(np.zeros(5))[margins], expected[margins])
    # a passive segment curls by its own residual curvature; it raises the end
    d = PAPER.model_dump()
    d["segments"][0] = {"kind": "passive", "length": 0.1, "laminate": "mfc"}
    d["drive"] = None
    passive_end = robot_from_dict(d).with_residual_curvature([0.2, 0, 0, 0, 0])
    assert passive_end.segment_natural_curvature([0, 0, 0, 0]).tolist() == [0.2, 0, 0, 0, 0]
    assert passive_end.raised_ends([0, 0, 0, 0]) == (True, False)


def test_zero_residual_curvature_changes_nothing():
    """All zeros: no residual table, so the perfect strip's bits (signs of zeros)."""
    flat = PAPER.with_residual_curvature([0] * 5)
    assert flat.table.residual_curvature is None
    a = solve(flat, [300, 300, 1000, 300, 300])
    b = solve(PAPER, [300, 300, 1000, 300, 300])
    assert a.contacts == b.contacts


def test_the_fast_conversion_gives_the_robots_bits_with_residual_curvature():
    from piezocrawl._problem import setup

    bent = load_robot("paper-packaged").with_residual_curvature([0.1, 0, -0.3, 0.0, 2.5])
    rng = np.random.default_rng(3)
    lo, hi = bent.voltage_ratings
    for _ in range(10):
        volts = lo + (hi - lo) * rng.random(5)
        volts[rng.random(5) < 0.3] = 0.0
        problem = setup(bent, volts, None, (), None, None, False)
        kappa = bent.natural_curvature(volts)
        assert problem.tab.kappa == tuple(kappa[s] for s in _layout_segments(bent))
    from piezocrawl._voltages import voltage_map

    rows = lo + (hi - lo) * rng.random((6, 5))
    common, kappa_rows, _ = voltage_map(bent).convert_rows(rows, False)
    assert common.all()
    for row, k in zip(rows, kappa_rows, strict=True):
        assert np.array_equal(k, bent.natural_curvature(row))


def _layout_segments(robot):
    from piezocrawl._problem import piece_layout

    return piece_layout(robot, ()).segment


@pytest.mark.parametrize(
    "values, message",
    [
        ([0.1, 0.2], "expected 5 values"),
        ("0.1", "expected 5 numbers"),
        ([0.1, "x", 0, 0, 0], "residual_curvature[1]"),
        ([0.1, math.nan, 0, 0, 0], "residual_curvature[1]: must be a finite"),
        ([0.1, math.inf, 0, 0, 0], "residual_curvature[1]"),
        ([True, 0, 0, 0, 0], "residual_curvature[0]"),
        ([0, 0, "3 mm", 0, 0], "residual_curvature[2]"),
    ],
)
def test_residual_curvature_is_validated(values, message):
    with pytest.raises(ConfigError) as exc:
        PAPER.with_residual_curvature(values)
    assert message in str(exc.value)


def test_an_implausible_residual_curvature_warns_but_is_kept():
    with pytest.warns(PlausibilityWarning, match=r"residual_curvature\[3\].*100 1/m"):
        r = PAPER.with_residual_curvature([0, 0, 0, -150, 0])
    assert r.segments[3].residual_curvature == -150
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        PAPER.with_residual_curvature([0, 0, 0, -100, "0.5 1/cm"])


def test_robot_files_take_residual_curvature_with_units(paper_dict):
    paper_dict["segments"][1]["residual_curvature"] = "0.5 1/cm"
    r = robot_from_dict(paper_dict)
    assert r.segments[1].residual_curvature == pytest.approx(50.0)
    paper_dict["segments"][1]["residual_curvature"] = 250
    with pytest.warns(PlausibilityWarning, match=r"segments\[1\]\.residual_curvature"):
        robot_from_dict(paper_dict)
    paper_dict["segments"][1]["residual_curvature"] = "3 mm"
    with pytest.raises(ConfigError, match=r"segments\[1\]\.residual_curvature"):
        robot_from_dict(paper_dict)


def test_cli_residual_curvature(capsys):
    args = ["shape", "--volts", "300,300,1000,300,300", "--json"]
    assert main(args + ["--residual-curvature", "0.3,0,0,0,0"]) == 0
    bent = json.loads(capsys.readouterr().out)
    volts = [300 + 0.3 / _gammas(PAPER)[0], 300, 1000, 300, 300]
    ref = solve(PAPER, volts, allow_out_of_rating=True)
    assert np.allclose(bent["actuator_contact_force_N"], ref.actuator_contact_force, atol=1e-12)
    for text, expected in [
        ("0.3,0", "--residual-curvature: expected 5 values"),
        ("0.3,a,0,0,0", "--residual-curvature: value 2 ('a')"),
        ("0.3,nan,0,0,0", "--residual-curvature: residual_curvature[1]: must be a finite"),
    ]:
        assert main(args + ["--residual-curvature", text]) == 2
        assert expected in capsys.readouterr().err


def test_the_paper_imperfect_preset_is_paper_packaged_with_the_narrower_pzt():
    """Its numbers against paper-packaged's (the values its comments derive): the MFC,
    the epoxy under it and the margins' Kapton 0.8 of the width, the MFC package mass
    0.8 x 0.672 kg/m^2, the same alpha, ratings and drive, residual curvature 0."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        imperfect = load_robot("paper-imperfect")
    packaged = load_robot("paper-packaged")
    assert imperfect.table.residual_curvature is None
    assert all(s.residual_curvature == 0 for s in imperfect.segments)
    mfc = imperfect.laminates["mfc"].layers
    assert [layer.width_fraction for layer in mfc] == [0.8, 0.8, 1.0]
    assert [layer.width_fraction for layer in imperfect.laminates["mfc-margin"].layers] == [
        0.8, 0.8, 1.0,
    ]
    for a, b in zip(imperfect.segments, packaged.segments, strict=True):
        assert a.package_mass_per_area == pytest.approx(0.8 * b.package_mass_per_area)
        assert (a.length, a.inactive_left, a.inactive_right) == (
            b.length, b.inactive_left, b.inactive_right,
        )
    assert imperfect.actuator_types == packaged.actuator_types
    assert imperfect.drive == packaged.drive
