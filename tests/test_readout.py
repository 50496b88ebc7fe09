"""The compiled read-out of many equilibria (piezocrawl._readout): the same bits as the
results' own properties (an independent Python implementation), the highest point
against dense sampling, the forces against the weight they balance."""

import warnings

import numpy as np
import pytest

from piezocrawl import load_robot
from piezocrawl._readout import Readout, read_out
from piezocrawl.solver import iter_solutions
from piezocrawl.sweep import serpentine_order


def _walk(robot, levels: int, rows: int, seed: int) -> np.ndarray:
    """A stretch of the serpentine walk through a voltage grid over the ratings."""
    axes = [np.linspace(robot.actuator_type(k).voltage_min, robot.actuator_type(k).voltage_max,
                        levels) for k in range(robot.n_actuators)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, robot.n_actuators)
    walk = grid[serpentine_order(grid)]
    start = int(np.random.default_rng(seed).integers(0, len(walk) - rows))
    return walk[start:start + rows]


CASES = {
    "paper": dict(preset="paper", kw={}),
    "datasheet, masses": dict(preset="datasheet", kw={"masses": [(-0.02, 0.003), (0.03, 0.002)]}),
    "paper, end masses, left clamp": dict(
        preset="paper", kw={"masses": [(-0.25, 0.004), (0.25, 0.01)], "clamp": "left"}),
}


@pytest.fixture(scope="module", params=list(CASES))
def solved(request):
    case = CASES[request.param]
    robot = load_robot(case["preset"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        eqs = [e for e in iter_solutions(robot, _walk(robot, 7, 150, 1), **case["kw"])
               if e.success]
    assert len(eqs) > 100
    return robot, eqs, case["kw"], read_out(robot, eqs)


def _bits(values) -> list[bytes]:
    return [np.float64(v).tobytes() for v in values]


def test_the_readout_has_the_bits_of_the_results_properties(solved):
    robot, eqs, _, got = solved
    for i, eq in enumerate(eqs):
        assert _bits([got["max_height"][i]]) == _bits([eq.max_height])
        assert _bits(got["end_clearance"][i]) == _bits(eq.end_clearance)
        assert _bits(got["segment_force"][i]) == _bits(eq.segment_contact_force)
        assert _bits(got["half_force"][i]) == _bits(eq.half_contact_force)


def test_the_highest_point_is_the_dense_samples_maximum(solved):
    """Sampled at 20,001 points and every breakpoint, no sample is higher, and the
    highest sample is within a sampling step's curvature of it."""
    _, eqs, _, got = solved
    for i, eq in enumerate(eqs[::10]):
        lo, hi = eq.x_range
        x = np.unique(np.concatenate([np.linspace(lo, hi, 20001), eq.pieces[0]]))
        sampled = float(np.max(eq.shape(x)))
        top = got["max_height"][10 * i]
        assert sampled <= top + 1e-15
        assert top - sampled < 1e-9


def test_the_ground_forces_carry_the_weight(solved):
    """Without a clamp the ground carries the whole weight: the halves' and the
    segments' forces each sum to it (strip and masses), N."""
    robot, eqs, kw, got = solved
    if kw.get("clamp"):
        pytest.skip("a clamp carries part of the weight")
    weight = (robot.strip_mass + sum(m for _, m in kw.get("masses", ())) +
              sum(p.mass for p in robot.payloads)) * eqs[0].g
    np.testing.assert_allclose(got["half_force"].sum(axis=1), weight, rtol=1e-9)
    np.testing.assert_allclose(got["segment_force"].sum(axis=1), weight, rtol=1e-9)


def test_what_is_not_asked_for_is_nan_and_nothing_else_changes(solved):
    robot, eqs, _, got = solved
    readout = Readout(robot, heights=False, forces=False)
    for eq in eqs[:20]:
        readout.add(eq)
    part = readout.finish()
    assert np.isnan(part["max_height"]).all() and np.isnan(part["half_force"]).all()
    assert np.isnan(part["segment_force"]).all()
    assert _bits(part["end_clearance"].ravel()) == _bits(got["end_clearance"][:20].ravel())


def test_no_rows_and_the_rest_without_gravity():
    robot = load_robot("paper")
    empty = read_out(robot, [])
    n_segments = len(robot.table.segment_edges) - 1
    assert empty["max_height"].shape == (0,)
    assert empty["segment_force"].shape == (0, n_segments)
    eqs = list(iter_solutions(robot, [[0, 0, 500, 0, 0], [300, 0, 0, 0, 300]], g=0.0))
    assert all(e.success for e in eqs)
    got = read_out(robot, eqs)
    assert _bits(got["max_height"]) == _bits([e.max_height for e in eqs])
    assert (got["half_force"] == 0).all()


def test_only_results_of_the_flat_rigid_ground_fit():
    from piezocrawl import solve
    from piezocrawl.ground import paper_rig

    robot = load_robot("paper")
    assert Readout.fits(solve(robot, [0, 0, 500, 0, 0]))
    on_rig = solve(robot, [0, 0, 0, 0, 0], ground=paper_rig(), raise_on_failure=False)
    assert not Readout.fits(on_rig)
