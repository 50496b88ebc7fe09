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
