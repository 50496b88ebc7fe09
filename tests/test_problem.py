"""The solve's set-up: the cached piece layout gives the table a fresh build gives."""

import numpy as np
import pytest

from piezocrawl import load_robot
from piezocrawl._beam import PieceTable
from piezocrawl._problem import piece_layout, setup


def _built(robot, kappa, pm, g):
    t = robot.table
    return PieceTable.build(t.edges, t.EI, kappa, t.mass_per_length, pm, g)


@pytest.mark.parametrize("preset", ["paper", "datasheet", "paper-packaged"])
@pytest.mark.parametrize(
    "masses",
    [(), [(-0.25, 0.005), (0.25, 0.005)], [(0.05, 0.002), (0.05, 0.003), (-0.1, 0.001)]],
)
def test_the_layout_gives_the_table_a_fresh_build_gives(preset, masses):
    """The reference is PieceTable.build on the same inputs (what setup called before
    the layout was cached): every field equal bit for bit, twice (cold and cached)."""
    robot = load_robot(preset)
    rng = np.random.default_rng(len(masses))
    lo, hi = robot.voltage_ratings
    for _ in range(2):
        volts = lo + (hi - lo) * rng.random(robot.n_actuators)
        problem = setup(robot, volts, None, masses, None, None, False)
        kappa = robot.natural_curvature(volts)
        masses_in = [(p, m) for p, m in masses]
        ref = _built(robot, kappa, masses_in, robot.gravity)
        assert problem.tab == ref
        # every payload reported at the boundary that carries it
        for (pos, m), (at, m2) in zip(masses_in, problem.payloads, strict=True):
            assert m == m2 and at in ref.x and abs(at - pos) <= 1e-9 * (ref.x1 - ref.x0)


def test_a_layout_is_never_shared_by_two_robots():
    """Same payload positions, different strips: each gets its own boundaries."""
    paper = load_robot("paper")
    three = paper.with_segments([1, 2, 3])
    a = piece_layout(paper, ())
    b = piece_layout(three, ())
    assert a.x == tuple(paper.table.edges) and b.x == tuple(three.table.edges)
    assert a.x != b.x
