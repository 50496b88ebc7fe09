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
