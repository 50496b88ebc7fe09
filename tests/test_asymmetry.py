import pytest

from piezocrawl import closed_forms as cf
from piezocrawl import load_robot
from piezocrawl.asymmetry import contact_asymmetry

PAPER = load_robot("paper")


def test_formula_matches_the_closed_forms():
    a = contact_asymmetry(PAPER, [300, 50, 120, 50, 0], masses=[(-0.25, 0.005), (0.25, 0.005)])
    assert a.raised_end == "left"
    p = cf.UniformParameters.from_robot(PAPER)
    vm = PAPER.physical_to_model([300, 50, 120, 50, 0])
    mu = 0.005 / p.mass_per_length
    left = cf.end_lifted_length(p.gamma * 300, p.w, 0.1, mass_ratio=mu)
    mid = cf.hump_suspended_length(p.gamma * (abs(vm[2]) + 50), p.w, 0.1)
    assert a.formula_ratio_paper == pytest.approx(cf.asymmetry_ratio_paper(left, mid, 0.1, mu))
    assert a.formula_ratio_paper == pytest.approx(0.68, abs=0.005)
    assert a.formula_ratio_right_half < a.formula_ratio_paper
    # exact: the halves carry the weight between them, per actuator adds up
    assert a.left_half + a.right_half == pytest.approx(a.equilibrium.weight, rel=1e-9)
    assert a.per_actuator.sum() == pytest.approx(a.equilibrium.weight, rel=1e-9)
    assert a.exact_force == pytest.approx(a.left_half - a.right_half)


def test_mirror_state_mirrors_the_asymmetry():
    a = contact_asymmetry(PAPER, [300, 300, 1000, 300, 0])
    b = contact_asymmetry(PAPER, [0, 300, 1000, 300, 300])
    assert b.raised_end == "right"
    assert b.exact_force == pytest.approx(a.exact_force, rel=1e-6, abs=1e-12)
    assert b.formula_force == pytest.approx(a.formula_force, rel=1e-12)
    assert b.per_actuator[::-1] == pytest.approx(a.per_actuator, rel=1e-6, abs=1e-12)


def test_level_seesaw_without_a_raised_end():
    a = contact_asymmetry(PAPER, [0, 300, 1000, 300, 0])
    assert a.raised_end is None and a.formula_force == 0.0
    assert abs(a.left_half - a.right_half) < 1e-9 * a.equilibrium.weight
