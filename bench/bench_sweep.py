"""Benchmark of piezocrawl.sweep and its projection to 10^6 configurations.

Run: python bench/bench_sweep.py [--rows 1200] [--levels 16]. The grid is levels^5
physical voltages over the paper robot's ratings (16^5 = 1,048,576 by default). It
times the serpentine ordering of the whole grid, then sweeps a contiguous stretch of
``--rows`` rows of that walk (from a random place: what each worker of a full sweep
sees), in one process and on two worker processes, and prints:

- wall time per configuration and the 10^6 projection for each (target <= 5 min on
  two cores); the two workers' time is taken less their start-up (a new process
  imports the package and, with the compiled kernels, loads them), measured on a
  two-row sweep, since a 10^6 sweep pays it once;
- where a configuration's time goes in one process: inside the solve proper
  (``solver._answer``) and outside it (the warm-start chain, each row's problem,
  the numbers kept per row, the arrays);
- for comparison, cold solves of the same rows one by one.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from piezocrawl import load_robot, solve, solver
from piezocrawl.sweep import serpentine_order, sweep

TARGET_MIN = 5.0


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rows", type=int, default=1200)
    parser.add_argument("--levels", type=int, default=16)
    args = parser.parse_args()
    warnings.simplefilter("ignore", RuntimeWarning)
    robot = load_robot("paper")
    axes = [
        np.linspace(
            robot.actuator_type(k).voltage_min, robot.actuator_type(k).voltage_max, args.levels
        )
        for k in range(robot.n_actuators)
    ]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))
    t0 = time.perf_counter()
    walk = grid[serpentine_order(grid)]
    t_order = time.perf_counter() - t0
    print(f"{len(grid)} configurations ({args.levels}^5 grid); serpentine order: {t_order:.2f} s")
    start = int(np.random.default_rng(0).integers(0, len(walk) - args.rows))
    rows = walk[start : start + args.rows]
    solve(robot, rows[0])  # imports, caches, compilation

    inside = [0.0]
    real_answer = solver._answer

    def timed_answer(*a, **k):
        t = time.perf_counter()
        eq = real_answer(*a, **k)
        inside[0] += time.perf_counter() - t
        return eq

    # iter_solutions builds each row's problem and calls _answer (the solve proper:
    # starts, search, result) through the module; it no longer calls solve
    solver._answer = timed_answer
    try:
        t0 = time.perf_counter()
        res = sweep(robot, rows, order="given")
        one = (time.perf_counter() - t0) / len(rows)
    finally:
        solver._answer = real_answer
    per_solve = inside[0] / len(rows)
    t0 = time.perf_counter()
    sweep(robot, rows[:2], order="given", workers=2)  # each worker: start, import, 1 solve
    startup = time.perf_counter() - t0
    t0 = time.perf_counter()
    sweep(robot, rows, order="given", workers=2)
    two = (time.perf_counter() - t0 - startup) / len(rows)
    sample = rows[:: max(len(rows) // 150, 1)]
    t0 = time.perf_counter()
    for v in sample:
        solve(robot, v)
    cold = (time.perf_counter() - t0) / len(sample)

    def minutes(per: float, cores: int) -> float:
        return per * 1e6 / cores / 60

    print(f"stretch of {len(rows)} rows of the walk: {res.success.sum()}/{len(res)} certified")
    print(
        f"  one process: {one * 1e3:.3f} ms per configuration ({per_solve * 1e3:.3f} ms in "
        f"solve, {(one - per_solve) * 1e3:.3f} ms outside it, {1 - per_solve / one:.0%}); "
        f"10^6 on two cores if they divide it: {minutes(one, 2):.1f} min"
    )
    print(
        f"  two workers: {two * 1e3:.3f} ms per configuration (wall, less the pool's start-up "
        f"of {startup:.2f} s, paid once per sweep); 10^6 would take "
        f"{minutes(two, 1):.1f} min (target <= {TARGET_MIN:g} min, "
        f"{minutes(two, 1) / TARGET_MIN:.2f} x target)"
    )
    print(
        f"  cold solves of the same rows one by one: {cold * 1e3:.3f} ms each "
        f"(the sweep's warm chain: {one / cold:.2f} x cold)"
    )


if __name__ == "__main__":
    main()
