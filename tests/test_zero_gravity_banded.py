"""The first zero-gravity QP on the banded kernel (``_qp.solve_qp``, 2026-12-25) and
the search from Clarabel's proposals after a zero-gravity failure
(``solver._clarabel_search``).

Checked against an independent solver of the same QP: Clarabel's full settings, the
path every zero-gravity QP took before (``solve_qp(..., banded=False)``). A clamped
strip's energy is strictly convex (the clamp holds its rigid motions), so its
equilibrium shape is unique: both paths must certify the same heights and clamp
reactions, whatever contact list each reports for a stretch that lies on the ground
carrying no force. The cases are bench/stress_solve.py's at seed 0 that took Clarabel's
tight QP 400 iterations (25-50 ms; 12-19 for the kernel).
"""

from __future__ import annotations

import numpy as np
import pytest

import piezocrawl._qp as qp_module
import piezocrawl.solver as solver_module
from piezocrawl import load_robot, solve

# (preset, segments, voltages, masses, clamp): stress #97907, #99648, #26948 (seed 0)
CREEPING = {
    97907: ("datasheet", [4, 1, 2, 0, 3, 2, 0],
            [0.0, 0.0, 0.0, 230.7683939354044, -14.29192659092294, 0.0, 179.09726465506813],
            [], "left"),
    99648: ("paper", [3, 2, 4, 4, 0, 2, 4, 1],
            [176.9484353098685, 0.0, -16.1898145430891, 0.0, 357.99607330794794, 0.0,
             0.03144098340013782, -0.14975701625066898],
            [(-0.39999999999999997, 0.004608579480621376),
             (0.39999999999999997, 0.007064559720856818)], "right"),
    26948: ("paper", None,
            [329.38503288944923, 0.0, 0.0, 0.14166463423120468, -0.013067493419722038],
            [(-0.11341006909355522, 0.006857895002461747),
             (-0.09630281793760515, 0.012157082264865636)], "right"),
}  # fmt: skip


def _robot(preset, segments):
    robot = load_robot(preset)
    return robot if segments is None else robot.with_segments(segments)


def _all_clarabel(monkeypatch):
    """Every QP of the solver on Clarabel (``banded=False``), the path before."""
    qp_of = solver_module.solve_qp
    monkeypatch.setattr(solver_module, "solve_qp",
                        lambda tab, cl, cr, h, **kw: qp_of(tab, cl, cr, h, banded=False))


@pytest.mark.parametrize("index", sorted(CREEPING))
def test_banded_first_qp_certifies_clarabels_shape(index, monkeypatch):
    preset, segments, volts, masses, clamp = CREEPING[index]
    robot = _robot(preset, segments)
    methods = []
    qp_of = solver_module.solve_qp

    def watched(tab, cl, cr, h, **kw):
        qp = qp_of(tab, cl, cr, h, **kw)
        methods.append(qp.method)
        return qp

    monkeypatch.setattr(solver_module, "solve_qp", watched)
    now = solve(robot, volts, masses=masses, clamp=clamp, g=0.0)
    assert methods[0] == "banded"
    _all_clarabel(monkeypatch)
    before = solve(robot, volts, masses=masses, clamp=clamp, g=0.0)
    x = now.grid(4001)
    assert np.max(np.abs(now.height(x) - before.height(x))) <= 1e-12
    weight_scale = 1e-12 * max(abs(r.force) for r in before.clamp_reactions) + 1e-15
    for a, b in zip(now.clamp_reactions, before.clamp_reactions, strict=True):
        assert a.side == b.side
        assert a.force == pytest.approx(b.force, abs=weight_scale)
        assert a.moment == pytest.approx(b.moment, abs=weight_scale * robot.total_length)
    assert sum(c.force for c in now.contacts) == pytest.approx(
        sum(c.force for c in before.contacts), abs=weight_scale
    )
    assert min(c.force for c in now.contacts) >= 0.0 if now.contacts else True


def test_clarabel_search_after_a_zero_gravity_failure(monkeypatch):
    """tests/test_clamp.py's touch points either side of a junction (g = 0, clamp left):
    from the banded first QP's proposal the search cycles between a flat region and two
    points left of the junction and certifies nothing; from Clarabel's proposals it
    certifies the two touch points (that test's hand derivation places them)."""
    volts = [-60.0, -56.853401254220145, 1.0, 128.78968464416323, -1.9]
    robot = load_robot("paper")
    failures = []
    search = solver_module._clarabel_search

    def seen(problem, starts, failed):
        failures.append(failed)
        return search(problem, starts, failed)

    monkeypatch.setattr(solver_module, "_clarabel_search", seen)
    eq = solve(robot, volts, clamp="left", g=0)
    (failed,) = failures
    assert not failed.success
    assert eq.success
    assert [c.kind for c in eq.contacts] == ["point", "point"]
    assert eq.topologies_tried > failed.topologies_tried  # the counters summed
    # a search that certifies runs once: no second try at gravity or where it succeeds
    failures.clear()
    assert solve(robot, volts, clamp="left").success
    assert solve(robot, [300.0, 0.0, 0.0, 0.0, 300.0], clamp="left", g=0).success
    assert failures == []


@pytest.mark.parametrize("index", sorted(CREEPING))
def test_first_zero_gravity_qp_is_nearer_the_exact_shape_than_clarabels(index):
    """The first zero-gravity QP reads the kernel's answer (method 'banded'). Measured
    against the certified equilibrium (the exact beam solution, evaluated at the QP's
    nodes), it is 12-70 times nearer than Clarabel's full settings' answer to the same
    QP (``banded=False``: AlmostSolved after its 400 iterations), and within 1e-5 of the
    strip's height (1.6e-8 - 1e-7 m; Clarabel's 1.9e-7 - 6.3e-6 m)."""
    from piezocrawl._problem import StartKind, setup, start_list

    preset, segments, volts, masses, clamp = CREEPING[index]
    robot = _robot(preset, segments)
    p = setup(robot, volts, None, masses, clamp, 0.0, False)
    first = next(s for s in start_list(p, None, None) if s.kind == StartKind.QP)
    cl, cr = p.clamp_left, p.clamp_right
    band = qp_module.solve_qp(p.tab, cl, cr, first.mesh_size)
    clar = qp_module.solve_qp(p.tab, cl, cr, first.mesh_size, banded=False)
    assert band.method == "banded" and clar.method == "clarabel"
    assert np.array_equal(band.nodes, clar.nodes)
    exact = solve(robot, volts, masses=masses, clamp=clamp, g=0.0).height(band.nodes)
    band_err = np.max(np.abs(band.y - exact))
    clar_err = np.max(np.abs(clar.y - exact))
    assert band_err <= 1e-5 * np.max(exact)
    assert band_err * 5 <= clar_err
