"""piezocrawl.sweep: many equilibria as arrays, in the rows' order."""

import itertools

import numpy as np
import pytest

from piezocrawl import ConfigError, load_robot, solve
from piezocrawl.sweep import serpentine_order, sweep

PAPER = load_robot("paper")
G = 9.8


@pytest.mark.parametrize("shape", [(2, 2), (3, 2), (2, 3, 2), (3, 3, 3), (2, 2, 2, 2), (4, 3, 2)])
def test_serpentine_order_walks_a_grid_one_step_at_a_time(shape):
    """A snake through a full grid, however its rows are shuffled: every grid point
    once, and consecutive points one step of one coordinate apart (a boustrophedon
    exists for every grid; plain lexicographic order jumps back at each row end)."""
    grid = np.array(list(itertools.product(*[range(k) for k in shape])))
    shuffled = grid[np.random.default_rng(0).permutation(len(grid))]
    order = serpentine_order(shuffled)
    assert sorted(order.tolist()) == list(range(len(grid)))
    steps = np.abs(np.diff(shuffled[order], axis=0)).sum(axis=1)
    assert (steps == 1).all()


def test_a_sweep_gives_each_rows_equilibrium_in_the_rows_order():
    """A shuffled 3 x 3 grid of (V1 = V5, V3): each row of the result is that row's
    own equilibrium (solved alone here), whatever order the sweep solved them in;
    the unique minimiser makes warm and cold starts agree."""
    levels = [0.0, 150.0, 300.0]
    rows = [[a, 0.0, 3 * b, 0.0, a] for a in levels for b in levels]
    volts = np.array(rows)[[4, 0, 8, 2, 6, 1, 7, 3, 5]]
    res = sweep(PAPER, volts)
    assert res.success.all() and len(res) == 9
    np.testing.assert_array_equal(res.voltages, volts)
    for i, v in enumerate(volts):
        eq = solve(PAPER, v)
        assert res.n_contacts[i] == len(eq.contacts)
        np.testing.assert_allclose(res.actuator_force[i], eq.actuator_contact_force, rtol=1e-9)
        np.testing.assert_allclose(
            res.outer_contacts[i], [eq.contacts[0].x_start, eq.contacts[-1].x_end], atol=1e-12
        )
        assert res.max_height[i] == pytest.approx(eq.max_height, rel=1e-9, abs=1e-15)


def test_a_flat_strip_in_a_sweep_carries_each_actuators_own_weight():
    """All actuators off: the strip lies flat, one contact from end to end, and each
    actuator's ground force is its own weight m_k g (the load goes straight down):
    0.0366 N for 1.46362 kg/m^2 x 25 mm x 10 cm;
    the halves carry half the weight each (the paper robot is symmetric)."""
    res = sweep(PAPER, np.zeros((1, 5)))
    # docs/model.md: 1.46362 kg/m^2 of laminate, 25 mm wide, 10 cm per actuator
    weight = np.full(5, 1.46362 * 0.025 * 0.1 * G)
    np.testing.assert_allclose(res.actuator_force[0], weight, rtol=1e-5)
    np.testing.assert_allclose(res.half_force[0], [weight.sum() / 2] * 2, rtol=1e-5)
    assert res.n_contacts[0] == 1 and res.max_height[0] == pytest.approx(0.0, abs=1e-15)
    np.testing.assert_allclose(res.outer_contacts[0], [-0.25, 0.25], atol=1e-12)


def test_two_workers_agree_with_one():
    """Cutting the ordered rows into two processes changes only where a chain of warm
    starts begins, not the certified equilibria."""
    volts = np.array([[v, 0.0, 2 * v, 0.0, 0.0] for v in np.linspace(0, 300, 6)])
    one = sweep(PAPER, volts)
    two = sweep(PAPER, volts, workers=2)
    np.testing.assert_array_equal(one.success, two.success)
    np.testing.assert_allclose(one.actuator_force, two.actuator_force, rtol=1e-9)
    np.testing.assert_allclose(one.end_clearance, two.end_clearance, rtol=1e-9, atol=1e-15)


def test_an_uncertified_row_is_nan_with_its_status(monkeypatch):
    """Tens of microvolts on every actuator, with one topology allowed per start (too
    few for their bumps a tenth of a millimetre wide, which a full search certifies):
    the row is not certified, and the sweep says so in that row (status 2,
    complementarity) without stopping the others."""
    import piezocrawl.solver as solver_module

    monkeypatch.setattr(solver_module, "MAX_ROUNDS", 1)
    volts = np.array([[6.1e-5] * 5, [0.0] * 5])
    with pytest.warns(RuntimeWarning):
        res = sweep(PAPER, volts, order="given")
    assert res.success.tolist() == [False, True]
    assert res.status[0] == 2
    assert np.isnan(res.actuator_force[0]).all() and np.isfinite(res.actuator_force[1]).all()


def test_bad_sweep_arguments_name_the_field():
    with pytest.raises(ConfigError, match=r"voltages: expected shape \(n, 5\)"):
        sweep(PAPER, np.zeros((2, 4)))
    with pytest.raises(ConfigError, match="order: allowed"):
        sweep(PAPER, np.zeros((1, 5)), order="random")
    with pytest.raises(ConfigError, match="workers: allowed an integer >= 1"):
        sweep(PAPER, np.zeros((1, 5)), workers=0)
