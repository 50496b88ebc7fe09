"""The lean warm path's compiled call from voltages (``_warm.solve_lean``, issue #10)
tested on its own. Expected values come from the Python path it replaces: the
voltages through ``_voltages.converted`` and ``Loads.problem``'s piece table,
``_problem.is_normal_on`` on the features, ``_warm.solve_certified`` on the table the
Python path fills (bit for bit)."""

from __future__ import annotations

import numpy as np
import pytest

from piezocrawl import _beam, load_robot
from piezocrawl._beam import FLAT, POINT, TIP, Feature, compiled
from piezocrawl._lean import LeanLoads
from piezocrawl._problem import is_normal_on
from piezocrawl._voltages import converted
from piezocrawl.solver import LEAN_NEWTON_ITERATIONS, Prepared

pytestmark = pytest.mark.skipif(not compiled(), reason="a compiled kernel")


def _warm():
    from piezocrawl import _warm

    return _warm


def _lean(robot, **loads):
    prepared = Prepared(robot, **loads)
    return prepared, LeanLoads(robot, prepared.loads)


def _python_table(lean: LeanLoads, robot, v, allow=False) -> np.ndarray:
    """The packed table the Python path solves: converted's kappa of every piece of the
    robot's table, on each of the layout's pieces (as ``Loads.problem``)."""
    kappa = np.asarray(converted(robot, v, None, allow)[0], dtype=float)
    layout = lean.loads.layout
    table = lean.template.copy()
    n = len(layout.EI)
    table[2 * n + 2 : 3 * n + 2] = kappa[list(layout.segment)]
    return table


def _packed(features, lean):
    return _beam.packed_topology(features, lean.x0, lean.x1, LEAN_NEWTON_ITERATIONS,
                                 lean.moment_scale)


@pytest.mark.parametrize("bent", [False, True])
def test_the_curvatures_and_model_voltages_are_the_python_paths(bent):
    """Random voltages over the ratings (zeros and -0.0 among them) on the paper robot
    and on one with passive margins and residual curvature: every curvature written
    into the table, the largest moment and the model voltages equal the Python path's
    bit for bit, and the solved arrays equal ``solve_certified``'s on that table."""
    robot = load_robot("paper-packaged" if bent else "paper")
    if bent:
        robot = robot.with_residual_curvature([0.2, -0.0, 0.3, 0.0, -0.05])
    prepared, lean = _lean(robot)
    warm = _warm()
    rng = np.random.default_rng(3)
    lo, hi = robot.voltage_ratings
    eq = prepared.solve([300.0, 300.0, 1000.0, 300.0, 300.0])
    ints, floats, params, _ = _packed(list(eq.topology), lean)
    layout = lean.loads.layout
    solved = 0
    for _ in range(40):
        v = rng.uniform(lo, hi)
        v[rng.random(5) < 0.3] = 0.0
        v[rng.random(5) < 0.1] = -0.0
        want = _python_table(lean, robot, v)
        kappa = np.empty(len(layout.EI))
        worst = warm._lean_kappa(v, lean.voltage_data, False, kappa)
        n = len(layout.EI)
        assert kappa.tobytes() == want[2 * n + 2 : 3 * n + 2].tobytes()
        assert worst == max(abs(ei * k) for ei, k in zip(layout.EI, kappa.tolist(), strict=True))
        status, model, out, cert = warm.solve_lean(lean.template, v, lean.voltage_data, False,
                                                   ints, floats, params, lean.certificate)
        if worst > lean.moment_scale:
            assert status == warm.LEAN_MOMENT
            continue
        assert status == warm.LEAN_GO
        assert model.tobytes() == converted(robot, v, None, False)[2].tobytes()
        ref_out, ref_cert = warm.solve_certified(want, ints, floats, params, lean.certificate)
        if out[0] != 0:  # Newton failed: entries 2-6 are not written
            out, ref_out = np.delete(out, range(2, 7)), np.delete(ref_out, range(2, 7))
        solved += out[0] == 0
        assert out.tobytes() == ref_out.tobytes() and cert.tobytes() == ref_cert.tobytes()
    assert solved >= 5


def test_voltages_the_python_path_refuses_are_not_the_lean_paths():
    """NaN, out of rating (unless allowed), infinite where allowed, a wrong count: not
    the common case (LEAN_VOLTAGES), as ``VoltageMap.convert`` answers None; a
    curvature moment above the weight's: LEAN_MOMENT."""
    robot = load_robot("paper")
    prepared, lean = _lean(robot)
    warm = _warm()
    eq = prepared.solve([300.0, 300.0, 1000.0, 300.0, 300.0])
    ints, floats, params, _ = _packed(list(eq.topology), lean)

    def status(v, allow=False):
        return warm.solve_lean(lean.template, np.array(v, dtype=float), lean.voltage_data,
                               allow, ints, floats, params, lean.certificate)[0]

    ok = [300.0, 300.0, 1000.0, 300.0, 300.0]
    assert status(ok) == warm.LEAN_GO
    for v, allow in (([np.nan, 0, 0, 0, 0], False), ([np.nan, 0, 0, 0, 0], True),
                     ([300.0, 400.0, 0, 0, 0], False), ([np.inf, 0, 0, 0, 0], True),
                     ([300.0, 0.0], False), ([300.0] * 6, True)):
        assert status(v, allow) == warm.LEAN_VOLTAGES, (v, allow)
        if len(v) == 5:
            assert lean.vmap.convert(list(v), allow) is None
    assert status([300.0, 400.0, 1000.0, 300.0, 300.0], True) == warm.LEAN_GO
    # a hundred times the voltages, allowed: |EI kappa0| far above weight x length
    assert status([100.0 * x for x in ok], True) == warm.LEAN_MOMENT


def _random_topology(rng, x0, x1, gap):
    kinds = [POINT, FLAT, TIP]
    out = []
    if rng.random() < 0.5:
        out.append(Feature(TIP, x0 if rng.random() < 0.9 else x0 + 1e-3, x0))
    x = x0
    for _ in range(rng.integers(0, 4)):
        kind = kinds[rng.integers(0, 3) if rng.random() < 0.2 else rng.integers(0, 2)]
        step = rng.choice([gap * 0.5, gap, 0.02, 0.05, np.nan if rng.random() < 0.05 else 0.03])
        a = x + step if rng.random() < 0.9 else x - 0.01
        b = a if kind != FLAT else a + rng.choice([0.0, 1e-9, 0.01, 0.04])
        if kind == FLAT and rng.random() < 0.2:
            a = x0
        out.append(Feature(kind, a, b))
        x = b
    if rng.random() < 0.5:
        out.append(Feature(TIP, x1 if rng.random() < 0.9 else x1 - 1e-3, x1))
    return out


def test_the_compiled_normal_test_is_the_python_one():
    """``_warm.is_normal`` against ``_problem.is_normal_on`` on 4,000 random topologies
    (tips at and off the ends, features out of order, closer than the merge gap, flats
    near the ends, NaN positions): the same answer on every one, both answers seen."""
    robot = load_robot("paper")
    _, lean = _lean(robot)
    warm = _warm()
    rng = np.random.default_rng(7)
    x0, x1 = lean.x0, lean.x1
    gap, at_end = lean.voltage_data[3], lean.voltage_data[4]
    seen = set()
    for _ in range(4000):
        feats = _random_topology(rng, x0, x1, gap)
        kinds = np.array([_beam._KIND_CODES[f.kind] for f in feats], dtype=np.int64)
        fa = np.array([f.a for f in feats], dtype=float)
        fb = np.array([f.b for f in feats], dtype=float)
        want = is_normal_on(x0, x1, feats, gap)
        assert warm.is_normal(kinds, fa, fb, x0, x1, gap, at_end) == want, feats
        seen.add(want)
    assert seen == {True, False}


def test_the_one_array_holds_solve_leans_four_answers_bit_for_bit():
    """``_lean_call.solve_lean_one`` against ``_warm.solve_lean`` packed in numpy
    (``pack_answers``, its layout spelled out once more here): a solved ramp step, a
    start Newton does not solve in one iteration (no certificate), voltages out of
    rating."""
    from piezocrawl import _lean_call

    robot = load_robot("paper")
    prepared, lean = _lean(robot)
    warm = _warm()
    eq = prepared.solve([300.0, 300.0, 1000.0, 300.0, 300.0])
    cases = [(list(eq.topology), [300.0, 300.0, 990.0, 300.0, 300.0]),
             ([Feature(POINT, 0.05, 0.05)], [300.0, 300.0, 1000.0, 300.0, 300.0]),
             (list(eq.topology), [300.0, 300.0, 5000.0, 300.0, 300.0])]
    statuses = []
    for k, (features, v) in enumerate(cases):
        ints, floats, params, _ = _packed(features, lean)
        if k == 1:
            ints = ints.copy()
            ints[2] = 1  # one Newton iteration: its budget's status
        args = (lean.template, np.array(v), lean.voltage_data, False, ints, floats, params,
                lean.certificate)
        status, model, out, cert = warm.solve_lean(*args)
        got = _lean_call.solve_lean_one(*args)
        want = _lean_call.pack_answers(status, model, out, cert, int(ints[1]))
        if status == warm.LEAN_GO and out[0] != 0.0:  # of Newton's header, status, it, n
            out_at = 1 + warm.WARM_HEADER + warm.CERT_HEADER + int(ints[1]) + 5
            unset = {*range(3, 8), *range(out_at + 2, out_at + 7)}
            defined = [i for i in range(want.size) if i not in unset]
            got, want = got[defined], want[defined]
        assert got.tobytes() == want.tobytes()
        statuses.append((status, out[0] if out.size else None, cert.size > 0))
        if status == warm.LEAN_GO and out[0] == 0.0:  # the layout by hand: front, z, model,
            # out, certificate
            n, w, c = int(ints[1]), warm.WARM_HEADER, warm.CERT_HEADER
            assert got[1 : 1 + w].tobytes() == out[:w].tobytes()
            front = 1 + w + c
            assert got[front + n : front + n + 5].tobytes() == model.tobytes()
            assert got[front + n + 5 : front + n + 5 + out.size].tobytes() == out.tobytes()
            assert got[front + n + 5 + out.size :].tobytes() == cert.tobytes()
    assert statuses[0] == (warm.LEAN_GO, 0.0, True)
    assert statuses[1][0] == warm.LEAN_GO and statuses[1][1] != 0.0 and not statuses[1][2]
    assert statuses[2][0] == warm.LEAN_VOLTAGES
