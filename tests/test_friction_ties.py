"""Friction ties: forces equal to the solver's certified accuracy decided by a stated rule.

The rule (piezocrawl.friction, module docstring "Ties"): a sticking group keeps holding
at need = capacity (Coulomb's inequality is not strict); a group that stuck together and
splits keeps its representative's part on the same terms, and where another part ties
with it in margin, still if the representative held before, none if it was named by
order; an even kinetic median is the middle. The expected values below are closed
forms of two- and three-contact problems, or values computed on main before the rule
(af4eadf), for cases that are not ties and must not change.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from piezocrawl import load_robot
from piezocrawl.friction import TIE_TOLERANCE, coulomb_shift, stick_slip_shift
from piezocrawl.gait import Gait, paper_gait, simulate_gait

MU = np.array([0.3, 0.3])


# ============================================================================ the rule
@pytest.mark.parametrize("excess", [0.0, 1e-13, 1e-10, 0.5 * TIE_TOLERANCE])
def test_held_contact_keeps_holding_when_the_force_it_needs_equals_its_capacity(excess):
    # contact 1 (N = 1) stuck before; contact 0 (N = 1 + excess) slides towards +x with
    # kinetic friction 0.3 N0, so contact 1 needs 0.3 (1 + excess) of capacity 0.3:
    # need - capacity = 0.3 excess <= 1.5e-10, inside the tie band (TIE_TOLERANCE
    # mu W = 1e-9 * 0.6 = 6e-10) for every excess here: it keeps holding, shift -d_1
    d = np.array([-0.2, -0.1])
    r = stick_slip_shift(d, np.array([1.0 + excess, 1.0]), MU, MU, held=1)
    assert r.kept and r.held == 1
    assert r.shift == pytest.approx(0.1, abs=1e-15)
    assert r.tie  # decided by the rule, and flagged


@pytest.mark.parametrize("excess", [1e-6, 0.01])
def test_held_contact_lets_go_beyond_the_tie_band(excess):
    # need - capacity = 0.3 excess > 0.3 (2 + excess) TIE_TOLERANCE: a real excess, not
    # a tie; the kinetic median is then contact 0's shift (it carries more than half)
    d = np.array([-0.2, -0.1])
    r = stick_slip_shift(d, np.array([1.0 + excess, 1.0]), MU, MU, held=1)
    assert not r.kept and not r.tie
    assert r.shift == pytest.approx(0.2, abs=1e-15)


def test_even_kinetic_median_is_the_middle_and_is_flagged():
    # two feet of equal mu N pulled apart: every shift in [-0.1, 0.2] dissipates
    # 0.3 * 0.3 = 0.09; the rule takes the middle, 0.05
    d = np.array([-0.2, 0.1])
    n = np.array([1.0, 1.0 + 1e-14])
    assert coulomb_shift(d, 0.3 * n) == pytest.approx(0.05, abs=1e-15)
    r = stick_slip_shift(d, n, MU, MU)
    assert r.shift == pytest.approx(0.05, abs=1e-15) and r.tie and r.held is None


def test_two_contacts_of_one_group_are_no_tie():
    # equal weights on one shape slip: both stick, whichever is named: no choice made
    r = stick_slip_shift(np.array([0.1, 0.1]), np.array([1.0, 1.0]), MU, MU)
    assert r.shift == pytest.approx(-0.1, abs=1e-15) and not r.tie and r.sticking.all()


@pytest.mark.parametrize("mu_s", [0.3, 0.5])
def test_a_symmetric_split_keeps_the_foot_that_held_before(mu_s):
    # both feet stuck together (held = both, foot 0 the one that held before the other
    # joined); now their shape slips are +-0.1 and their loads equal to round-off: each
    # could hold with the same margin, and static friction keeps the one that held:
    # shift -d_0 = -0.1 (flagged). This is the limit of a vanishing asymmetry either
    # way: the heavier foot held before and holds after.
    ms = np.array([mu_s, mu_s])
    for n in ([1.0, 1.0], [1.0 + 2e-16, 1.0], [1.0, 1.0 + 2e-16]):
        r = stick_slip_shift(np.array([0.1, -0.1]), np.array(n), MU, ms, held=(0, 1))
        assert r.kept and r.held == 0 and r.tie and r.shift == -0.1
        r = stick_slip_shift(np.array([0.1, -0.1]), np.array(n), MU, ms, held=(1, 0))
        assert r.kept and r.held == 1 and r.tie and r.shift == 0.1


def test_a_symmetric_split_of_a_group_named_by_order_moves_symmetrically():
    # both feet came to rest together from the kinetic median with equal loads: the
    # representative was named by order (chosen False), so at the split neither is
    # preferred and the kinetic median's middle, 0, is taken (flagged)
    d0, n = np.array([0.0, 0.0]), np.array([1.0, 1.0 + 2e-16])
    formed = stick_slip_shift(d0, n, MU, MU)
    assert formed.sticking.all() and not formed.chosen and not formed.tie
    r = stick_slip_shift(np.array([0.1, -0.1]), n, MU, MU, held=(formed.held, 1 - formed.held),
                         representative=formed.chosen)
    assert r.shift == pytest.approx(0.0, abs=1e-15) and r.tie and not r.kept
    # loads 2 and 1: the forces name the heavier one
    assert stick_slip_shift(d0, np.array([1.0, 2.0]), MU, MU).chosen


def test_an_asymmetric_split_is_decided_by_the_forces():
    # loads 2 and 1 (mu = 0.3): foot 0 needs 0.3 of capacity 0.6, foot 1 needs 0.6 of
    # 0.3. Named first, foot 0 keeps holding (shift -0.1); foot 1 named first cannot
    # hold, lets go, and the kinetic median (weights 0.6 and 0.3) is foot 0's: -0.1
    r = stick_slip_shift(np.array([0.1, -0.1]), np.array([2.0, 1.0]), MU, MU, held=(0, 1))
    assert r.kept and r.held == 0 and not r.tie
    assert r.shift == pytest.approx(-0.1, abs=1e-15)
    r = stick_slip_shift(np.array([0.1, -0.1]), np.array([2.0, 1.0]), MU, MU, held=(1, 0))
    assert not r.kept and r.held == 0 and not r.tie
    assert r.shift == pytest.approx(-0.1, abs=1e-15)


def test_static_friction_keeps_the_representative_of_an_asymmetric_split():
    # mu_s = 0.5 > mu_k = 0.3, loads 1 and 1.01: either foot could hold (margins
    # 0.5 - 0.303 = 0.197 and 0.505 - 0.3 = 0.205, apart by far more than the tie band):
    # the one that held before (named first) keeps holding, as static friction does
    ms = np.array([0.5, 0.5])
    n = np.array([1.0, 1.01])
    r = stick_slip_shift(np.array([0.1, -0.1]), n, MU, ms, held=(0, 1))
    assert r.kept and r.held == 0 and not r.tie and r.shift == -0.1
    r = stick_slip_shift(np.array([0.1, -0.1]), n, MU, ms, held=(1, 0))
    assert r.kept and r.held == 1 and not r.tie and r.shift == 0.1


def test_a_whole_group_that_does_not_split_is_the_old_rule():
    # three contacts, 0 and 1 stuck together and still share their slip: the group needs
    # mu N_2 = 0.3 of capacity 0.6, holds; shift -d_0, as with one representative
    d = np.array([0.05, 0.05, -0.1])
    n = np.array([1.0, 1.0, 1.0])
    mu = np.full(3, 0.3)
    both = stick_slip_shift(d, n, mu, mu, held=(0, 1))
    one = stick_slip_shift(d, n, mu, mu, held=0)
    assert both.shift == one.shift == -0.05 and both.kept and not both.tie
    assert both.sticking.tolist() == one.sticking.tolist() == [True, True, False]


# ============================================================================ gaits
def _curved(k: float):
    base = load_robot("paper")
    return base.with_residual_curvature([k] * len(base.segments))


def _steady(robot, gait=None, **kw):
    gait = paper_gait(robot, "forward") if gait is None else gait
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_gait(robot, gait, cycles=2, mode="coulomb", mu=0.3,
                            allow_out_of_rating=True, **kw)
    return res


@pytest.mark.parametrize(
    "k",
    [pytest.param(0.13, marks=pytest.mark.slow), 0.14, pytest.param(0.15, marks=pytest.mark.slow)],
)
def test_round_off_changes_of_the_inputs_do_not_change_the_gait(k):
    # the review's cases: on main, voltages x (1 + 1e-13) turned 0.14 1/m from
    # +73.29 to -73.29 um/cycle and x (1 - 1e-13) turned 0.13 from -74.05 to +74.06
    robot = _curved(k)
    gait = paper_gait(robot, "forward")
    ref = _steady(robot, gait)
    scale = 1e-9 * 1e-4  # 1e-9 of the motion scale (0.1 mm per cycle)
    for f in (1 + 1e-13, 1 - 1e-13):
        res = _steady(robot, Gait(gait.name, np.asarray(gait.states) * f, gait.labels))
        assert [s.anchor for s in res.steps] == [s.anchor for s in ref.steps]
        assert abs(res.steady_per_cycle - ref.steady_per_cycle) <= scale
    for f in (1 + 1e-13, 1 - 1e-13):
        res = _steady(_curved(k * f))
        assert [s.anchor for s in res.steps] == [s.anchor for s in ref.steps]
        assert abs(res.steady_per_cycle - ref.steady_per_cycle) <= scale
    assert ref.tie_decisions > 0
    assert any("friction ties" in w for w in ref.warnings)
    assert ref.summary()["tie_decisions"] == ref.tie_decisions


@pytest.mark.parametrize(
    ("k", "mass", "expected"),
    # main at af4eadf (before the tie rule): the same values to the last bit
    [(0.14, 0.002, 2.2304874301715127e-09), (0.0, 0.005, 7.439961424715591e-09)],
)
def test_an_end_mass_is_no_tie_and_changes_nothing(k, mass, expected):
    # a few grams on the right end: the right end carries more in every two-point state,
    # so no force ties and the rule never decides
    res = _steady(_curved(k), masses=[(0.15, mass)])
    assert res.tie_decisions == 0
    assert not any("friction ties" in w for w in res.warnings)
    assert res.steady_per_cycle == expected


def _sweep(curvatures):
    return np.array([_steady(_curved(k)).steady_per_cycle for k in curvatures])


@pytest.mark.slow
def test_motion_is_continuous_in_the_residual_curvature():
    # 0.10-0.20 1/m: the two-point states carry W/2 on each foot. The limit of a
    # vanishing asymmetry either way (an end mass of a few grams on either end: a few
    # nm per cycle, test above) is that the heavier foot holds in both two-point steps,
    # so the cycle closes on itself: the motion per cycle is the substep error only,
    # within the 0.5 um tolerance, and neighbours differ by at most twice that. On main
    # it flipped between -74 and +73 um from 0.13 to 0.14 1/m.
    motion = _sweep(np.round(np.arange(0.10, 0.2001, 0.01), 2))
    assert np.all(np.abs(motion) <= 0.5e-6)
    assert np.all(np.abs(np.diff(motion)) <= 1.0e-6)


def test_motion_is_continuous_where_the_review_saw_it_flip():
    # the default run's share of the sweep above: the two curvatures of the flip
    motion = _sweep([0.13, 0.14])
    assert np.all(np.abs(motion) <= 0.5e-6) and abs(motion[1] - motion[0]) <= 1.0e-6


# ============================================================================ round-off
def test_the_last_bits_of_the_shape_slips_decide_no_friction_increment(monkeypatch):
    """The shape slips are summed node after node (friction_rules.shape_slips, its
    kernel and equilibrium.horizontal_displacement), where a BLAS product (what the
    horizontal positions summed by before) adds in another order: they differ in the
    last bits. Every increment of a Coulomb paper cycle, its exact ties
    (the symmetric states: W/2 on each foot) among them, decides the same with the BLAS
    sums and with slips pushed by ~10 ulps either way: the same sticking point, event
    and tie flag, and the shift moved by round-off only. The tie band is in the forces
    (1e-9 of mu W) and a slip's group in 1e-9 of the largest slip, both far above."""
    from piezocrawl import _ramp, friction_rules
    from piezocrawl.friction_rules import _UNIT_NODES, _UNIT_WEIGHTS

    robot = load_robot("paper")
    seen = []
    real = _ramp.Ramp.increment

    def kept(self, k, prev, eq, held_at, at_rest):
        inc = real(self, k, prev, eq, held_at, at_rest)
        seen.append((self.rule, k, prev, eq, held_at, at_rest, inc))
        return inc

    monkeypatch.setattr(_ramp.Ramp, "increment", kept)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_gait(robot, paper_gait(robot, "forward"), mode="coulomb", mu=0.3,
                            substeps=20, tolerance=None)
    monkeypatch.setattr(_ramp.Ramp, "increment", real)
    assert res.tie_decisions > 0 and sum(e[-1].tie for e in seen) == res.tie_decisions
    ours = friction_rules.shape_slips

    def deficits(slope, widths):  # the Gauss rule's weighted sums by a BLAS product
        x = widths[:, None] * _UNIT_NODES
        yp = ((slope[:, :1] * x + slope[:, 1:2]) * x + slope[:, 2:3]) * x + slope[:, 3:4]
        r = np.sqrt(1 + yp * yp)
        return widths * ((yp * yp / (r * (1 + r))) @ _UNIT_WEIGHTS)

    def blas(before, after, s):
        x = np.append(s, 0.0)
        d = []
        for eq in (after, before):
            br, _, slope = eq.projection_table
            cum = np.concatenate([[0.0], np.cumsum(deficits(slope, np.diff(br)))])
            k = np.searchsorted(br[1:-1], x, side="right")
            d.append(cum[k] + deficits(slope[k], x - br[k]))
        return (s - (d[0][:-1] - d[0][-1])) - (s - (d[1][:-1] - d[1][-1]))

    def up(before, after, s):
        d = ours(before, after, s)
        return d + 1e-15 * float(np.max(np.abs(d))) * (-1.0) ** np.arange(d.size)

    def scaled(before, after, s):
        return ours(before, after, s) * (1 - 2e-15)

    for variant in (blas, up, scaled):
        monkeypatch.setattr(friction_rules, "shape_slips", variant)
        for rule, k, prev, eq, held_at, at_rest, inc in seen:
            # stage by stage: the fused increment computes its slips in its kernel
            again = rule.reference_increment(k, prev, eq, held_at, at_rest)
            assert (again.tie, again.lets_go, again.held_at) == (inc.tie, inc.lets_go, inc.held_at)
            scale = float(np.max(np.abs(inc.shape_slips), initial=0.0))
            assert abs(again.shift - inc.shift) <= 1e-14 * scale + 1e-21
