"""The gait's ground pass-through: every solve of a run gets ``ground=`` when one is
given, and none gets it on the rigid flat ground (so the gait runs on a solver without
the keyword). The solver is replaced by a recorder that strips the keyword before
calling the real one, so these tests do not depend on which grounds the solver knows."""

import warnings

import pytest

import piezocrawl._ramp as ramp_module
import piezocrawl.gait as gait_module
from piezocrawl import load_robot
from piezocrawl.gait import paper_gait, simulate_gait


@pytest.fixture
def recorded(monkeypatch):
    calls = []
    real = gait_module.solve

    def recorder(*args, **kwargs):
        calls.append(kwargs.pop("ground", "absent"))
        return real(*args, **kwargs)

    monkeypatch.setattr(gait_module, "solve", recorder)
    monkeypatch.setattr(ramp_module, "solve", recorder)
    return calls


def _run(**kw):
    robot = load_robot("paper")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return simulate_gait(robot, paper_gait(robot), cycles=1, substeps=4, tolerance=None, **kw)


def test_flat_ground_calls_solve_without_the_keyword(recorded):
    _run()
    assert recorded and set(recorded) == {"absent"}


def test_a_ground_reaches_every_solve_of_the_run(recorded):
    marker = object()  # the recorder strips it: the real solve sees the flat ground
    with_marker = _run(ground=marker)
    assert recorded and all(g is marker for g in recorded)
    # and the rest of the run is what it is without it (the recorder solved flat)
    recorded.clear()
    without = _run()
    assert with_marker.per_cycle == without.per_cycle


def test_solve_keywords():
    assert ramp_module.solve_keywords(None) == {}
    assert ramp_module.solve_keywords(3) == {"ground": 3}
