"""The driver :func:`piezocrawl.solve` and the result contract of its failures
(SciPy's ``OptimizeResult``: ``success``, ``status``, ``message``, ``nit``, the
certificate), on the paper robot.

The failure case: 6.1e-5 V on every actuator bends the strip by a few nanometres, far
below what the topology search resolves (see
``test_equilibrium.test_tiny_voltage_bumps_known_limitation``), so the search spends
its budget and the solve fails with exact solutions found but none certified.
"""

import warnings

import pytest

from piezocrawl import load_robot, solve

TINY = [6.1e-5] * 5


@pytest.fixture(scope="module")
def paper():
    return load_robot("paper")


def test_a_failure_warning_names_the_callers_line(paper):
    """raise_on_failure=False warns; the warning points at this file (the line that
    called solve), not inside the package."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        eq = solve(paper, TINY, raise_on_failure=False)
    assert not eq.success
    runtime = [w for w in caught if issubclass(w.category, RuntimeWarning)]
    assert runtime, "a failed solve must warn"
    assert all(w.filename == __file__ for w in runtime)


def test_a_programming_error_in_the_bounded_fallback_propagates(monkeypatch, paper):
    """A ValueError raised by the residuals while the least-squares fallback runs is a
    bug, not "no bounded solution from this start": it must reach the caller instead of
    turning into a NoConvergence and a failed (or differently certified) solve. Newton
    is made to fail without two contacts merging, so every topology takes the fallback."""
    from piezocrawl import _beam

    def newton_fails(tab, features, **kwargs):
        raise _beam.NoConvergence("made to fail", features)

    def residuals_bug(*args, **kwargs):
        raise ValueError("a bug in the residuals")

    monkeypatch.setattr(_beam, "newton", newton_fails)
    monkeypatch.setattr(_beam, "residuals", residuals_bug)
    with pytest.raises(ValueError, match="a bug in the residuals"):
        solve(paper, [300, 300, 1000, 300, 300], raise_on_failure=False)


def test_the_bounded_fallback_cannot_start_from_empty_bounds(paper):
    """Two touch points 1e-10 m and 2e-10 m from the left end: both positions are held
    1e-9 m inside the strip, so the first one's interval [x0 + 1e-9, x0 + 1.5e-10] is
    empty. That is no bounded solution from this start (NoConvergence, a typed failure
    the search handles), not an error."""
    from piezocrawl import _beam
    from piezocrawl._beam import POINT, Feature, PieceTable

    t = paper.table
    tab = PieceTable.build(t.edges, t.EI, [0.0] * len(t.EI), t.mass_per_length, [], 9.8)
    feats = [Feature(POINT, tab.x0 + k * 1e-10, tab.x0 + k * 1e-10) for k in (1, 2)]
    with pytest.raises(_beam.NoConvergence, match="cannot start"):
        _beam.solve_bounded(tab, feats)


def test_the_starts_are_typed_and_follow_the_documented_order(paper):
    """Without a warm start the search starts from the QP on the default mesh
    (length / 50), the rest position, then QPs four and sixteen times finer; a warm
    start (a list of topologies) comes first, as its own kind. The problem they start
    from cannot be changed behind the search's back (frozen)."""
    import dataclasses

    from piezocrawl._beam import POINT, Feature
    from piezocrawl._problem import Start, StartKind, setup
    from piezocrawl.solver import _starts

    problem = setup(paper, [300, 300, 1000, 300, 300], None, (), None, None, False)
    length = paper.table.edges[-1] - paper.table.edges[0]
    starts = _starts(problem, None, None)
    assert all(isinstance(s, Start) for s in starts)
    assert [s.kind for s in starts] == [StartKind.QP, StartKind.REST, StartKind.QP, StartKind.QP]
    qp_h = [s.mesh_size for s in starts if s.kind == StartKind.QP]
    assert qp_h == pytest.approx([length / 50, length / 200, length / 800], rel=1e-12)
    topology = [Feature(POINT, -0.1, -0.1), Feature(POINT, 0.1, 0.1)]
    warm = _starts(problem, [topology], None)
    assert warm[0] == Start(StartKind.WARM, tuple(topology))
    with pytest.raises(dataclasses.FrozenInstanceError):
        problem.g = 0.0
