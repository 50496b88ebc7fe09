"""The lean warm path's merge watch (``_watch.watched_newton``, ``_lean.merged``; issue
#10): Newton stopped where a gap closes as at a double root, the merged layout solved
instead of the ~16 iterations Newton would creep on."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from piezocrawl import _beam, _lean, _merge, load_robot, solve
from piezocrawl._beam import FLAT, POINT, TIP, Feature, packed_topology
from piezocrawl.solver import Prepared, converted

pytest.importorskip("numba")
compiled_only = pytest.mark.skipif(not _beam.compiled(),
                                   reason="the watch is the lean path's, compiled only")

ROBOT = load_robot("paper")
LO = np.array([ROBOT.actuator_type(k).voltage_min for k in range(ROBOT.n_actuators)])
HI = np.array([ROBOT.actuator_type(k).voltage_max for k in range(ROBOT.n_actuators)])
END_MERGE = [118.0, 288.0, 318.0, 0.0, 0.0]
"""A set whose near start (1 % of the ratings up) has its right flat end on the last
actuator's end (226.17 mm); at the set itself the flat reaches the strip's end."""
INNER_MERGE = [104.0, 0.0, 0.0, 0.0, 159.0]
"""A set whose near start's two middle points and flat merge into one flat."""
FITS = [256.0, 166.0, 160.0, 271.0, 67.0]
"""A set whose near start fits in 6 iterations (two touch points)."""


def near(v):
    return solve(ROBOT, np.clip(np.array(v) + 0.01 * (HI - LO), LO, HI))


def test_gaps_by_hand():
    """Gap k before feature k (the first from the left end), the last to the right end;
    a tip at an end has a zero gap there. Strip -0.25..0.25: a tip at -0.25, a flat
    -0.1..-0.05, a point at 0.2: gaps 0, 0.15, 0.25, 0.05."""
    from piezocrawl._watch import gaps

    kinds = np.array([2, 1, 0], dtype=np.int64)
    out = np.empty(4)
    gaps(kinds, np.array([-0.25, -0.1, 0.2]), np.array([-0.25, -0.05, 0.2]), -0.25, 0.25, out)
    assert np.allclose(out, [0.0, 0.15, 0.25, 0.05], rtol=0, atol=1e-15)


def test_merged_layouts_by_hand():
    """Each closing gap joins its two sides: a flat's edge to an end, a point at an end
    a tip, a tip and a flat at the end a flat from the end, a point, a flat and a point
    one flat from the first to the last."""
    x0, x1 = -0.25, 0.25
    p, f = Feature(POINT, -0.1, -0.1), Feature(FLAT, 0.1, 0.2)
    assert _merge.merged([p, f], 0b100, x0, x1) == [p, Feature(FLAT, 0.1, x1)]
    assert _merge.merged([p, f], 0b001, x0, x1) == [Feature(TIP, x0, x0), f]
    tip = Feature(TIP, x0, x0)
    assert _merge.merged([tip, f], 0b010, x0, x1) == [Feature(FLAT, x0, 0.2)]
    q = Feature(POINT, 0.22, 0.22)
    assert _merge.merged([p, f, q], 0b0110, x0, x1) == [Feature(FLAT, -0.1, 0.22)]
    assert _merge.merged([p, f, q], 0b0000, x0, x1) == [p, f, q]


def _newtons(v, start, max_iter):
    """(watched_newton's answer, _kernel.newton's, each with its last iterate) on the
    ``start`` at voltages ``v``, from the same packed arguments."""
    from piezocrawl._kernel import newton, unpack_table
    from piezocrawl._watch import watched_newton

    prepared = Prepared(ROBOT)
    problem = prepared.loads.problem(ROBOT, *converted(ROBOT, v, None, False))
    tab = problem.tab
    ints, floats, params, _ = packed_topology(list(start), tab.x0, tab.x1, max_iter,
                                              problem.tol.moment_scale)
    nf, n = int(ints[0]), int(ints[1])
    topo = (ints[4 : 4 + nf], ints[4 + nf : 4 + nf + n], ints[4 + nf + n : 4 + nf + 2 * n])
    rules = (params[4], params[5], params[6], params[7])
    answers = []
    for fn in (watched_newton, newton):
        fa, fb, z = floats[:nf].copy(), floats[nf : 2 * nf].copy(), floats[2 * nf :].copy()
        out = fn(unpack_table(tab.kernel_table), topo, fa, fb, z, params[0], params[1],
                 max_iter, params[2], params[3], rules, ints[3] != 0)
        answers.append((out, z))
    return answers


@compiled_only
@pytest.mark.parametrize(("v", "stops"), [(END_MERGE, True), (INNER_MERGE, True),
                                          (FITS, False)])
def test_the_watched_newton_is_newtons_iterates_up_to_its_stop(v, stops):
    """The watched Newton stops (MERGING) on both merges, after a few iterations, and
    there its iterate is ``_kernel.newton``'s after as many (its budget run out there:
    BUDGET), bit for bit; where it does not stop, it is ``_kernel.newton`` bit for bit."""
    from piezocrawl._kernel import BUDGET
    from piezocrawl._watch import MERGING, WATCH_ITERATIONS

    start = near(v).topology
    (watched, zw), _ = _newtons(v, start, 24)
    if not stops:
        (_, zn), (plain, zp) = _newtons(v, start, 24)
        assert watched[0] == plain[0] == 0 and watched[1] == plain[1]
        assert np.array_equal(zw, zp) and watched[5] == 0.0
        return
    assert watched[0] == MERGING and WATCH_ITERATIONS <= watched[1] < 8
    assert watched[5] > 0.0
    _, (plain, zp) = _newtons(v, start, int(watched[1]))
    assert plain[0] == BUDGET and np.array_equal(zw, zp)


def _same_contacts(a, b, tol=1e-12):
    return [c.kind for c in a.contacts] == [c.kind for c in b.contacts] and all(
        abs(c.x_start - d.x_start) <= tol and abs(c.x_end - d.x_end) <= tol
        and abs(c.force - d.force) <= tol for c, d in zip(a.contacts, b.contacts, strict=True))


@compiled_only
def test_a_flat_creeping_to_the_end_is_merged_at_once(monkeypatch):
    """END_MERGE's near start: unwatched, Newton halves the flat's 23.8 mm to the end
    at every step and converges in 19 iterations 23.8 mm / 2**19 = 45 nm short of it,
    which the check calls CLOSE (a contact a hair short of a free end, since
    2026-12-24), so the repair puts the flat on the end (two topologies); watched it
    stops after 3 and the merged layout (the flat to the end) needs no iteration more.
    Both are the cold solve's contacts to 1e-12."""
    start = near(END_MERGE)
    cold = solve(ROBOT, END_MERGE)
    watched = solve(ROBOT, END_MERGE, initial=start)
    monkeypatch.setattr(_lean, "WATCH", False)
    plain = solve(ROBOT, END_MERGE, initial=start)
    assert plain.topologies_tried == 2 and plain.iterations == 19
    assert plain.contacts[-1].x_end == 0.25 and _same_contacts(cold, plain)
    assert watched.success and watched.topologies_tried == 2 and watched.iterations <= 2
    assert watched.contacts[-1].x_end == 0.25
    assert _same_contacts(cold, watched)


@compiled_only
def test_two_points_merging_into_a_flat_are_merged_at_once(monkeypatch):
    """INNER_MERGE's near start (point, point, flat, point, point): Newton closes both
    gaps around the flat at every step; unwatched it converges in 19 iterations, the
    check then merges (two topologies, 19 iterations and the merged one's); watched the
    merged layout is solved after a few: the cold solve's contacts to 1e-12, in fewer
    Newton iterations in all."""
    start = near(INNER_MERGE)
    assert [f.kind for f in start.topology] == [POINT, POINT, FLAT, POINT, POINT]
    cold = solve(ROBOT, INNER_MERGE)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        watched = solve(ROBOT, INNER_MERGE, initial=start)
        monkeypatch.setattr(_lean, "WATCH", False)
        plain = solve(ROBOT, INNER_MERGE, initial=start)
    assert plain.iterations >= 19
    assert [c.kind.value for c in watched.contacts] == [POINT, FLAT, POINT]
    assert watched.iterations < 8
    assert _same_contacts(cold, watched) and _same_contacts(cold, plain)


@compiled_only
@pytest.mark.parametrize(("v", "kinds"), [
    ([123.2, 191.2, 497.7, 113.8, 0.0], [POINT, POINT, TIP]),  # a point past the end
    ([352.9, -39.9, 0.0, -19.1, 172.8], [POINT, POINT, POINT]),  # a flat shrinking away
])
def test_a_point_past_the_end_or_a_flat_past_zero_length_is_merged_at_once(v, kinds):
    """Near starts whose damped Newton keeps wanting a point past the strip's end (its
    full step crossing it, the step halved to stay inside) or a flat's length below
    zero: unwatched it stalls after 8 iterations (``_beam.Stalled``) and the QP's start
    follows; watched, after two such steps the point is a tip there, the flat a point,
    and that layout certifies: the cold solve's contacts to 1e-12, two topologies."""
    from piezocrawl._kernel import STALLED
    from piezocrawl._watch import MERGING

    start = near(v)
    (watched, _), (plain, _) = _newtons(v, start.topology, 24)
    assert plain[0] == STALLED and watched[0] == MERGING and watched[1] <= 3
    cold = solve(ROBOT, v)
    eq = solve(ROBOT, v, initial=start)
    assert [c.kind.value for c in eq.contacts] == kinds
    assert eq.topologies_tried == 2 and _same_contacts(cold, eq)
