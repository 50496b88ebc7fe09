"""Where a warm-started solve's time goes, timed in place (issue #10).

Run: python bench/warm_lines.py [--rounds 300]. An instrumented copy of the lean path
of :meth:`piezocrawl.solver.Prepared.solve` (the paper robot's ramp of bench_solve.py,
each solve warm-started from :func:`~piezocrawl.solver.warm_start` of the two before,
the steps whose predicted topology fits), the caller's ``warm_start`` first (the gait
and ``solve_many`` make it before every solve): a ``perf_counter_ns`` stamp between its
stages, the median of each stage over every solve, beside ``warm_start`` and the whole
``Prepared.solve`` of the same steps interleaved with it (process time, median). The
copy's results are checked against ``Prepared.solve``'s bit for bit first. Unlike
``bench_solve.py --stages``, which times each stage alone in a loop (warm caches),
every stage here runs in the solve's own order, so the kernel and the Python around it
pay their cache misses as in a real solve. The stamp and its bookkeeping cost about a
microsecond (the first row, an empty stage; it is in every row).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from piezocrawl import _beam, load_robot, solver
from piezocrawl._lean import lean_start, lean_voltages, positioned
from piezocrawl.equilibrium import BALANCE_TOLERANCE, Equilibrium, certified_result

STAMP = time.perf_counter_ns


def cases(n: int = 60):
    """(prepared, [(voltages, initial)]) of the ramp's steps the lean path solves."""
    robot = load_robot("paper")
    prepared = solver.Prepared(robot)
    v3 = np.linspace(0.0, 1000.0, n)
    ramp = np.column_stack([np.full(n, 300.0), 0.3 * v3, v3, 0.3 * v3, np.zeros(n)])
    eqs = list(solver.iter_solutions(robot, ramp))
    steps = [(ramp[k], (eqs[k - 2], eqs[k - 1])) for k in range(5, n, 3)]
    return prepared, steps


def lean_copy(prepared, v, pair, acc: dict):
    """The lean path of ``prepared.solve(v, initial=warm_start(*pair))`` (the caller's
    ``warm_start``, then ``_lean.lean_result`` and ``_answer``), stamped (None: not it)."""
    t = [STAMP()]

    def mark(name):
        t1 = STAMP()
        acc.setdefault(name, []).append(t1 - t[0])
        t[0] = t1

    mark("(an empty stage: the stamp itself)")
    initial = solver.warm_start(*pair)
    mark("the caller's next start (warm_start)")
    lean = prepared.lean
    v_phys = lean_voltages(v)
    mark("voltages as an array (lean_voltages)")
    topology = lean_start(lean, v_phys, initial)
    mark("first start that fits (lean_start)")
    if topology is None:
        return None
    features = list(topology)
    ints, floats, params, slots = _beam.packed_topology(
        features, lean.x0, lean.x1, solver.LEAN_NEWTON_ITERATIONS, lean.moment_scale
    )
    mark("topology packed (packed_topology)")
    from piezocrawl import _lean_call as call

    res = call.solve_lean_one(lean.template, v_phys, lean.voltage_data, False, ints, floats,
                              params, lean.certificate)
    mark("kernel: voltages to certificate (solve_lean_one)")
    n, front_at = len(slots), call.FRONT
    front = res[: front_at + n].tolist()
    head, verdict = front[1 : 1 + call.WARM_HEADER], front[1 + call.WARM_HEADER : front_at]
    if front[0] != 0 or head[0] != 0 or verdict[0] != 0 or verdict[1]:
        return None
    if not max(verdict[3], verdict[4]) <= BALANCE_TOLERANCE:
        return None
    it, nb, n_forces, n_clamps = int(head[1]), int(head[2]), int(head[3]), int(head[4])
    mark("its front read (one tolist), the verdict")
    if it:
        features = positioned(features, slots, front[front_at:])
    mark("solved features (positioned)")
    model_at = front_at + n
    out_at = model_at + lean.n_actuators
    m = nb - 1
    k = out_at + call.WARM_HEADER + 2 * n
    y_at, m_at, rest_at = k + nb, k + nb + 5 * m, k + nb + 8 * m
    pieces = (res[k:y_at], res[y_at:m_at].reshape(5, m), res[m_at:rest_at].reshape(3, m))
    clamps_at = rest_at + 2 * n_forces
    rows = (res, clamps_at, n_clamps, res[clamps_at + 5 * n_clamps :], int(verdict[5]),
            int(verdict[6]))
    parts = (pieces, head[6], None if n_forces == 0 else verdict[2], verdict[3], verdict[4],
             rows)
    model = res[model_at:out_at]
    mark("pieces, model voltages, lazy rows (views)")
    eq = certified_result(lean.result, v_phys, model, features, it, parts)
    mark("result object (certified_result)")
    return eq


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rounds", type=int, default=300)
    args = parser.parse_args()
    prepared, steps = cases()
    good = []
    for v, pair in steps:
        want = prepared.solve(v, initial=solver.warm_start(*pair))
        got = lean_copy(prepared, v, pair, {})
        if isinstance(got, Equilibrium):
            assert got.topology == want.topology
            assert got.pieces[1].tobytes() == want.pieces[1].tobytes()
            assert got.model_voltages.tobytes() == want.model_voltages.tobytes()
            good.append((v, pair))
    acc: dict[str, list[int]] = {}
    whole = []
    for _ in range(args.rounds):
        for v, pair in good:
            lean_copy(prepared, v, pair, acc)
            t0 = time.process_time_ns()
            prepared.solve(v, initial=solver.warm_start(*pair))
            whole.append(time.process_time_ns() - t0)
    print(f"lean path in place, {len(good)} ramp steps x {args.rounds} rounds "
          "(medians; the whole solve in process time)")
    print(f"  {'warm_start and Prepared.solve (interleaved)':52s} "
          f"{np.median(whole) / 1e3:7.1f} us")
    total = 0.0
    for name, ns in acc.items():
        us = float(np.median(ns)) / 1e3
        total += us
        print(f"  {name:52s} {us:7.1f} us")
    print(f"  {'sum of the stage medians':52s} {total:7.1f} us")


if __name__ == "__main__":
    main()
