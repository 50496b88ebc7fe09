"""Where a warm-started solve's time goes, timed in place (issue #10).

Run: python bench/warm_lines.py [--rounds 300]. An instrumented copy of the lean path
of :meth:`piezocrawl.solver.Prepared.solve` (the paper robot's ramp of bench_solve.py,
each solve warm-started from :func:`~piezocrawl.solver.warm_start` of the two before,
the steps whose predicted topology fits): a process-time stamp between its stages,
summed over every solve, beside the whole ``Prepared.solve`` of the same steps
interleaved with it. The copy's results are checked against ``Prepared.solve``'s bit
for bit first. Unlike ``bench_solve.py --stages``, which times each stage alone in a
loop (warm caches), every stage here runs in the solve's own order, so the kernel
and the Python around it pay their cache misses as in a real solve. One stamp costs
about a microsecond (printed, and included in every row).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from piezocrawl import _beam, load_robot, solver
from piezocrawl._beam import NOT_FITTED, certified_answer, packed_topology
from piezocrawl._lean import lean_start, lean_voltages
from piezocrawl.equilibrium import BALANCE_TOLERANCE, Equilibrium, certified_result

STAMP = time.process_time_ns


def cases(n: int = 60):
    """(prepared, [(voltages, initial)]) of the ramp's steps the lean path solves."""
    robot = load_robot("paper")
    prepared = solver.Prepared(robot)
    v3 = np.linspace(0.0, 1000.0, n)
    ramp = np.column_stack([np.full(n, 300.0), 0.3 * v3, v3, 0.3 * v3, np.zeros(n)])
    eqs = list(solver.iter_solutions(robot, ramp))
    steps = [(ramp[k], solver.warm_start(eqs[k - 2], eqs[k - 1])) for k in range(5, n, 3)]
    return prepared, steps


def lean_copy(prepared, v, initial, acc: dict):
    """The lean path of ``prepared.solve(v, initial=initial)``, stamped (None: not it)."""
    t = t0 = STAMP()

    def mark(name, t):
        t1 = STAMP()
        acc[name] = acc.get(name, 0) + t1 - t
        return STAMP()

    lean = prepared.lean
    v_phys = lean_voltages(v)
    t = mark("voltages as an array (lean_voltages)", t)
    topology = lean_start(lean, v_phys, initial)
    t = mark("first start that fits (lean_start)", t)
    features = list(topology)
    ints, floats, params, slots = packed_topology(
        features, lean.x0, lean.x1, solver.LEAN_NEWTON_ITERATIONS, lean.moment_scale
    )
    t = mark("topology packed (packed_topology)", t)
    status, model, out, cert = _beam.warm_kernels().solve_lean(
        lean.template, v_phys, lean.voltage_data, False, ints, floats, params, lean.certificate
    )
    t = mark("kernel: voltages to certificate (solve_lean)", t)
    if status != 0:
        return None
    fitted = certified_answer(out, cert, features, slots, BALANCE_TOLERANCE)
    t = mark("its arrays read, solved features (certified_answer)", t)
    if fitted is NOT_FITTED or type(fitted) is not tuple:
        return None
    eq = certified_result(lean.result, v_phys, model, *fitted)
    t = mark("result object (certified_result)", t)
    acc["sum of the copy's stages"] = acc.get("sum of the copy's stages", 0) + t - t0
    return eq


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rounds", type=int, default=300)
    args = parser.parse_args()
    prepared, steps = cases()
    good = []
    for v, initial in steps:
        want = prepared.solve(v, initial=initial)
        got = lean_copy(prepared, v, initial, {})
        if isinstance(got, Equilibrium):
            assert got.topology == want.topology
            assert got.pieces[1].tobytes() == want.pieces[1].tobytes()
            good.append((v, initial))
    acc: dict[str, int] = {}
    whole = 0
    for _ in range(args.rounds):
        for v, initial in good:
            lean_copy(prepared, v, initial, acc)
        t0 = STAMP()
        for v, initial in good:
            prepared.solve(v, initial=initial)
        whole += STAMP() - t0
    stamps = {}
    for _ in range(args.rounds * len(good)):
        t0 = STAMP()
        stamps["x"] = stamps.get("x", 0) + STAMP() - t0
    count = args.rounds * len(good)
    print(f"lean path in place, {len(good)} ramp steps x {args.rounds} rounds (process time)")
    print(f"  {'whole Prepared.solve (interleaved)':52s} {whole / count / 1e3:7.1f} us")
    for name, ns in acc.items():
        print(f"  {name:52s} {ns / count / 1e3:7.1f} us")
    print(f"  {'one stamp (in every row)':52s} {stamps['x'] / count / 1e3:7.1f} us")


if __name__ == "__main__":
    main()
