"""The cheap path of a layout change (``_relayout``, issue #10) in corners that
``tests/test_relayout.py`` does not reach, against the path as it was before it.

Every solve whose warm starts all misfit on the lean path is solved three ways: as
before the layout change's cheap path (``solver.RELAYOUT`` off and the warm starts
looked for again by ``fitting_for``, not taken from the lean try), with the warm starts
the lean try found but the search alone, and by the cheap path. All three must agree
bit for bit in every field, counters included, with ``_relayout.QP_AFTER_FAILURE`` off;
a fourth way, with it on (a failed warm Newton goes to the QP's start at once), must
give the same equilibrium to 1e-12. The corners: voltages beyond the
ratings where the caller allows them (the lean rounds of the cheap path run with
``allow_out_of_rating`` set: the voltages were checked already), heavy payloads inside
the strip, and one solve reused as the warm start of voltages in reverse order and back
(a start whose layout is far from the answer's).
"""

from __future__ import annotations

import warnings

import numpy as np

from piezocrawl import _relayout, load_robot, solve, solve_many
from piezocrawl import solver as solver_module
from piezocrawl._beam import NOT_FITTED
from test_relayout import random_walk
from test_warm import assert_same_equilibrium, assert_same_result


def three_ways(monkeypatch) -> dict:
    """Solve every layout change three ways (module docstring), compare, and count them
    in the returned dict (``changes``, and ``cheap``: those the cheap path answered)."""
    counts = {"changes": 0, "cheap": 0}
    real_run, real_change = solver_module._run_converted, solver_module._layout_change

    def change(*args):
        eq = real_change(*args)
        counts["cheap"] += eq is not None and _relayout.QP_AFTER_FAILURE  # the last run
        return eq

    def run(prepared, kappa, v_phys, v_model, initial, mesh_size, raise_on_failure, level,
            lean=None, first=None):
        if lean is not NOT_FITTED:
            return real_run(prepared, kappa, v_phys, v_model, initial, mesh_size,
                            raise_on_failure, level, lean, first)

        def once(on: bool, given):
            monkeypatch.setattr(solver_module, "RELAYOUT", on)
            return real_run(prepared, kappa, v_phys, v_model, initial, mesh_size, False, level,
                            lean, given)

        counts["changes"] += 1
        assert first and len(first) == 5  # the lean try's misfit, its round, the starts
        monkeypatch.setattr(_relayout, "QP_AFTER_FAILURE", False)
        before, searched = once(False, None), once(False, first)
        cheap = once(True, first)
        assert_same_result(before, searched)
        assert_same_result(before, cheap)
        monkeypatch.setattr(_relayout, "QP_AFTER_FAILURE", True)
        quick = once(True, first)  # the QP's start right after a failed warm Newton
        assert_same_equilibrium(before, quick)
        return quick

    monkeypatch.setattr(solver_module, "_layout_change", change)
    monkeypatch.setattr(solver_module, "_run_converted", run)
    return counts


def ratings(robot) -> tuple[np.ndarray, np.ndarray]:
    lo = np.array([robot.actuator_type(k).voltage_min for k in range(robot.n_actuators)])
    hi = np.array([robot.actuator_type(k).voltage_max for k in range(robot.n_actuators)])
    return lo, hi


def test_layout_changes_beyond_the_ratings_the_same_way(monkeypatch):
    robot = load_robot("paper")
    lo, hi = ratings(robot)
    walk = random_walk(robot, 8, 0.05, 3) * 1.25
    assert ((walk < lo) | (walk > hi)).any()  # the corner: some sets beyond the ratings
    counts = three_ways(monkeypatch)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        solve_many(robot, walk, allow_out_of_rating=True, raise_on_failure=False)
    assert counts["changes"] >= 4 and counts["cheap"] >= 0.8 * counts["changes"]


def test_layout_changes_under_heavy_inner_payloads_the_same_way(monkeypatch):
    robot = load_robot("paper")
    counts = three_ways(monkeypatch)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        solve_many(robot, random_walk(robot, 14, 0.05, 3), masses=[(-0.05, 0.05), (0.1, 0.02)])
    assert counts["changes"] >= 4 and counts["cheap"] >= 0.8 * counts["changes"]


def test_a_solve_reused_for_reversed_voltages_changes_layout_the_same_way(monkeypatch):
    robot = load_robot("paper")
    counts = three_ways(monkeypatch)
    prev = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for v in random_walk(robot, 30, 0.05, 3)[::3]:
            eq = solve(robot, v, initial=prev, raise_on_failure=False)
            solve(robot, v[::-1].copy(), initial=eq, raise_on_failure=False)
            prev = eq
    assert counts["changes"] >= 3 and counts["cheap"] == counts["changes"]
