"""Which sweeps say their motion per cycle is verified (README, docs/model.md: a run on
a Winkler foundation at its automatic step is, a rigid-ground run is not).

A sweep whose every run failed has no motion at all: nothing in it was verified, and
its JSON and plot must not say it was (before, ``motion_verified`` was ``all`` over
the runs' notes, true for a sweep of failed rows, which carry none)."""

import pytest

from piezocrawl import load_robot

pytest.importorskip("piezocrawl.dynamics")


def always_fail(robot, gait, frequency, **kwargs):
    raise RuntimeError(f"made to fail at {frequency} Hz")


def test_a_sweep_without_a_successful_run_is_not_verified(monkeypatch):
    from piezocrawl import dynamics_sweep
    from piezocrawl.plotting_dynamics import _title

    monkeypatch.setattr(dynamics_sweep, "_quasi_static", lambda *a: (None, "not run here"))
    sweep = dynamics_sweep.frequency_sweep(load_robot("paper"), [40.0, 20.0], workers=1,
                                           progress=False, simulate=always_fail)
    assert [r.success for r in sweep.runs] == [False, False]
    assert sweep.motion_verified is False
    assert sweep.summary()["motion_verified"] is False
    title = _title(sweep)
    assert "unverified" in title and "omega_c" not in title  # no foundation step here
