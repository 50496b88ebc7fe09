"""Review of int30 (2026-12-24, issue #10): the junction rule of
``_proposal._off_junctions`` is documented for the finer QPs only (length / 200 and
/ 800): "the first mesh's proposal is left on the junction, where Newton finds the side
itself" (its docstring; measured on the 10^5 stress run: moved there, 117 solves took
more topologies, 51 fewer). ``_proposal._features`` tells the meshes apart by their
element count (more than ``LEAN_MAX_ELEMENTS``), ``solve_qp`` by the nominal element
size (length / h_max). On a strip of 40 actuators (bench/bench_actuators.py's paper
segments repeated) the first mesh, length / 50, has 200 elements
(``_qp.ELEMENTS_PER_STRETCH``: five on each 0.1 m actuator), which ``solve_qp`` solves
as the first mesh (the coarse kernel) but the proposal reads as a finer one, so its
touch points are moved off the junctions there too.

Expected by hand, as tests/test_qp.py's junction test builds it: one loaded node at a
junction, its neighbours' forces noise, so the force-weighted mean is the junction
itself (to a rounding unit); on the first mesh that point stays on the junction.
"""

from __future__ import annotations

import numpy as np

from piezocrawl import load_robot
from piezocrawl._beam import POINT
from piezocrawl._problem import setup
from piezocrawl._proposal import topology_from_qp
from piezocrawl._qp import QPResult, element_size, finer_mesh, mesh


def test_the_first_mesh_of_a_long_strip_leaves_a_junction_point_on_it():
    robot = load_robot("paper").with_segments([i % 5 for i in range(40)], name="paper-40")
    # no two neighbours alike (each actuator a uniform stretch of its own); actuator #3
    # (P1) at 300 V, #4 at 0 V: the flat moment jumps between them
    volts = [50.0 * (i % 2) for i in range(40)]
    volts[2] = 300.0
    p = setup(robot, volts, None, [], None, None, False)
    k_j = 3  # the junction between actuators 3 and 4
    xj = p.tab.x[k_j]
    assert p.tab.moment_jumps[k_j] > p.tol.moment
    h_first = p.tol.length / 50  # the solver's first QP (_problem.cold_starts)
    nodes = mesh(p.tab, element_size(p.tab, h_first))[0]
    assert nodes.size - 1 == 200  # 5 elements on each of the 40 actuators
    # the solver's flag for the proposal (solver._proposal): the first mesh, by its
    # nominal size, as solve_qp solves it; length / 200 a finer one
    assert not finer_mesh(p.tab, h_first) and finer_mesh(p.tab, p.tol.length / 200)
    k = int(np.argmin(np.abs(nodes - xj)))
    assert nodes[k] == xj
    y, force = np.full(nodes.size, 1e-3), np.zeros(nodes.size)
    y[k], force[k], force[k - 1] = 0.0, 1e-2, 2e-13
    finer = finer_mesh(p.tab, h_first)
    features = topology_from_qp(p.tab, QPResult(nodes, y, force, "Solved"), False, False,
                                p.tol, finer)  # fmt: skip
    (point,) = [f for f in features if f.kind == POINT]
    # on it: the weighted mean w x / w, a rounding unit off x_j at most (moved, it
    # would be 1e-6 of a 20 mm element, 2e-8 m, off)
    assert abs(point.a - xj) <= 1e-12 * p.tol.length
