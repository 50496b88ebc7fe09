"""The limit case's search takes the finest QP start first (``solver.LIMIT_FINEST_FIRST``,
2026-12-25).

Stress #91477 of seed 0 (bench/stress_solve.py; gravity, no clamp, junction bumps
below the limit's height): the exact problem's coarse QP and its h / 4 leg spend
LIMIT_PATIENCE topologies, then the limit case (the bumps dropped) is searched. Its
finest QP's proposal certifies at once; from the coarse QP first the limit took 55
topologies. Both orders must give the same equilibrium (the order of the starts is
not physics): checked against the old order, heights on 4,001 points to 1e-12 m and
the same contact list.
"""

from __future__ import annotations

import numpy as np

import piezocrawl._search as search_module
import piezocrawl.solver as solver_module
from piezocrawl import load_robot, solve

ROBOT = load_robot("datasheet").with_segments([2, 3, 0, 3, 1, 4, 0])
VOLTS = [0.0, 0.06476639335885498, 0.22561771252728188, 218.1881728314234,
         131.79078153528377, 111.76309716249881, 118.2758323012693]  # fmt: skip
MASSES = [(0.35, 0.01507425396938076), (0.25983602823369845, 0.011597825192449306),
          (0.24960401320639947, 0.01529381796913555)]  # fmt: skip


def _legs(monkeypatch):
    """Each search leg's (problem id, start kind, mesh size, topologies, certified)."""
    legs = []
    leg_search = search_module._leg_search

    def watched(problem, leg, rounds, seen, propose, searcher):
        label, sol = leg_search(problem, leg, rounds, seen, propose, searcher)
        failed = isinstance(sol, search_module.SearchFailure)
        tried = sol.tried if failed else sol.topologies_tried
        legs.append((id(problem), leg.start.kind, leg.start.mesh_size, tried, not failed))
        return label, sol

    monkeypatch.setattr(search_module, "_leg_search", watched)
    return legs


def test_limit_case_certifies_from_its_finest_qp(monkeypatch):
    legs = _legs(monkeypatch)
    eq = solve(ROBOT, VOLTS, masses=MASSES)
    problems = list(dict.fromkeys(p for p, *_ in legs))
    assert len(problems) == 3  # the exact problem, the limit, the exact from the limit
    exact = [leg for leg in legs if leg[0] == problems[0]]
    limit = [leg for leg in legs if leg[0] == problems[1]]
    assert sum(leg[3] for leg in exact) == search_module.LIMIT_PATIENCE
    finest = min(leg[2] for leg in exact + limit if leg[1] == "qp")
    assert limit[0][1:3] == ("qp", finest) and limit[0][4]  # the finest QP, certified
    monkeypatch.setattr(solver_module, "LIMIT_FINEST_FIRST", False)
    legs.clear()
    before = solve(ROBOT, VOLTS, masses=MASSES)
    assert eq.topologies_tried < before.topologies_tried
    assert [(c.kind, round(c.x_start, 9), round(c.x_end, 9)) for c in eq.contacts] == [
        (c.kind, round(c.x_start, 9), round(c.x_end, 9)) for c in before.contacts
    ]
    x = eq.grid(4001)
    assert np.max(np.abs(eq.height(x) - before.height(x))) <= 1e-12
