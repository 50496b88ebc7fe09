"""Substep convergence of the gait's motion per cycle (scikit-fem's style: the order).

``simulate_gait(robot, paper_gait(robot), substeps=n, tolerance=None)`` ramps each step
of the paper's four-step cycle through exactly n substeps. The motion per cycle P(n)
should converge as n grows, at an order that follows from how a substep moves the
strip. The tests fit the order to the successive differences D(n) = |P(2n) - P(n)|,
which fall at the same order as the error P(n) - P(oo) and need no reference value.

How a substep integrates the motion. Let X(s, t) be the horizontal position of the
material point s in the shape at ramp time t (in the strip's own frame). A contact
that holds does not move, so the strip's rigid shift rate is u' = -dX/dt at the held
material point s(t), which rolls along the strip as the shape changes. A substep
[t_k, t_k+1] takes the material point at the *new* contact, s_k+1, and shifts by
-(X(s_k+1, t_k+1) - X(s_k+1, t_k)). Its error against the exact integral is
int (dX/dt(s_k+1, t) - dX/dt(s(t), t)) dt ~ d2X/(ds dt) * s' * Delta^2 / 2 to first
order. In the small-slope model dX/ds = 1 - y'^2 / 2 (the contraction), so
d2X/(ds dt) = -y' dy'/dt, which vanishes at a ground contact (y' = 0 there, for a
point contact as for a flat region's edge). The first surviving term is
O(Delta^3) per substep, O(Delta^2) = O(1/n^2) over a step: second order.
"""

import numpy as np
import pytest

from piezocrawl import load_robot
from piezocrawl.gait import paper_gait, simulate_gait


def per_cycle(robot, n, mode, **kwargs):
    res = simulate_gait(
        robot, paper_gait(robot), substeps=n, tolerance=None, mode=mode, cycles=2, **kwargs
    )
    return res.steady_per_cycle


def fitted_order(ns, values):
    """Order p of D(n) = |P(2n) - P(n)| ~ C n^-p, least squares in log-log."""
    diffs = np.abs(np.diff(values))
    return -np.polyfit(np.log(ns[:-1]), np.log(diffs), 1)[0], diffs


def test_ideal_anchoring_converges_at_second_order():
    """Ideal anchoring (the paper's rule): the raised side's outermost ground contact
    holds throughout a step, so the shift is exactly the rolling integral of the module
    docstring and the order is 2, with no friction events to spoil it.

    Measured (paper preset): P(n) = 168.36756, 168.35384, 168.34957, 168.34854 um for
    n = 4, 8, 16, 32; D(n) = 13.7, 4.27, 1.04 nm (ratios 3.2, 4.1), fitted order 1.9.
    The motion itself is the README's 0.168 mm.
    """
    robot = load_robot("paper")
    ns = np.array([4, 8, 16, 32])
    values = [per_cycle(robot, int(n), "ideal") for n in ns]
    order, diffs = fitted_order(ns, values)
    assert 1.6 < order < 2.5, (order, diffs)
    # the last two differences are already in the asymptotic regime
    assert diffs[-2] / diffs[-1] == pytest.approx(4.0, rel=0.2)
    assert values[-1] == pytest.approx(0.168e-3, abs=0.5e-6)


def test_coulomb_paper_gait_reaches_the_stated_tolerance():
    """Coulomb mode with the default adaptive refinement (tolerance 0.5 um per cycle)
    agrees within that tolerance with a fixed, much finer ramp (48 substeps per step,
    whose own substep error is measured below the event floor of the next test)."""
    robot = load_robot("paper")
    fine = per_cycle(robot, 48, "coulomb")
    adaptive = simulate_gait(robot, paper_gait(robot), cycles=2).steady_per_cycle
    assert abs(adaptive - fine) <= 0.5e-6
    assert fine == pytest.approx(0.162e-3, abs=0.5e-6)  # the README's 0.162 mm


@pytest.mark.slow
def test_coulomb_substeps_converge_past_the_friction_history():
    """Coulomb stick-slip (datasheet preset, mu = 0.3): the order above the event floor.

    Within a stick phase the held contact rolls and the shift is the second-order
    rolling integral of the module docstring. On top of it come the friction events
    (the group that sticks lets go, another takes over). The gait loop locates each by
    bisection within its substep, to an event tolerance that does not shrink with n
    (a quarter of the default 0.5 um per cycle over the four steps, about 0.03 um per
    step): below that floor P(n) wanders by some 0.01 um and no order is defined.
    Above it the coarse ramps err mostly in the friction *history*, which is not a
    truncation error and has no order we can derive: while the middle switches off the
    two hump feet carry almost equal loads and the holding foot changes back and forth
    (a dozen events in the step, contacts appearing and lifting in between), and a
    substep long enough to step over a short stick phase records a different sequence
    of holds. So the derived order is only a lower bound, 2 (the rolling), reached once
    every phase is resolved; what is measured in between is faster.

    Measured: P(n) = 130.852, 129.578, 129.437, 129.421 um for n = 8, 16, 32, 64
    (n = 2 and 4 give 134.4 and 134.2 um, before the history is resolved); D(n) = 1.27,
    0.140, 0.0158 um (ratios 9.1, 8.9), fitted order 3.2; the paper preset gives the
    same ratio (0.222 / 0.018 um from n = 8 to 16). The assertion keeps the band
    between the rolling order 2 and the measured 3.2 plus a margin.
    """
    robot = load_robot("datasheet")
    ns = np.array([8, 16, 32, 64])
    values = [per_cycle(robot, int(n), "coulomb") for n in ns]
    order, diffs = fitted_order(ns, values)
    assert 2.0 < order < 4.5, (order, diffs)
    assert diffs[-1] < 0.05e-6  # at the event floor by 32 -> 64 substeps
    assert values[-1] == pytest.approx(0.129e-3, abs=0.5e-6)  # the README's 0.129 mm
