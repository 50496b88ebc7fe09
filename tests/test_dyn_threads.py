"""The dynamics' BLAS on one thread (piezocrawl._dyn_setup.one_blas_thread): every
entry point, in this process and in the sweep's worker processes.

A threaded BLAS splits the strip's products differently, and the rigid 10 Hz motion
grows that round-off ~1e7-fold in a gait step: a run's bits then depend on the machine's
thread count. The tests raise the limit to 2 around the call and read it inside."""

import pytest

from piezocrawl import load_robot

threadpoolctl = pytest.importorskip("threadpoolctl")
dyn = pytest.importorskip("piezocrawl.dynamics")


class _Stop(Exception):
    pass


def _blas_threads():
    return sorted({d["num_threads"] for d in threadpoolctl.threadpool_info()
                   if d["user_api"] == "blas"})


@pytest.fixture
def spy(monkeypatch):
    """Replace the dynamics' quasi-static start and loop by probes of the BLAS limit."""
    seen = {}

    def start(*args, **kwargs):
        seen["start"] = _blas_threads()
        raise _Stop

    monkeypatch.setattr(dyn, "initial_state", start)
    return seen


@pytest.mark.parametrize("entry", ["simulate_dynamics", "simulate_voltages"])
def test_every_entry_point_runs_on_one_blas_thread(spy, entry):
    robot = load_robot("paper")
    with threadpoolctl.threadpool_limits(limits=2, user_api="blas"):
        assert _blas_threads() == [2]
        with pytest.raises(_Stop):
            if entry == "simulate_dynamics":
                dyn.simulate_dynamics(robot, "forward", 10.0, cycles=2, settle_cycles=1)
            else:
                dyn.simulate_voltages(robot, [0, 0, 0, 0, 0.0], 1e-3, 1e-4)
        # the limit is lifted on the way out, even by an exception
        assert _blas_threads() == [2]
    assert spy["start"] == [1]
