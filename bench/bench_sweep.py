"""Benchmark of piezocrawl.sweep on a grid over the paper robot's ratings.

Run: python bench/bench_sweep.py [--levels 4]. A levels^5 grid of physical voltages
(each actuator from its voltage_min to its voltage_max), shuffled, solved in the given
order (each row warm-started from an unrelated one), in serpentine order, and in
serpentine order on two worker processes; beside it the same rows solved cold one by
one (a sample). Prints wall time per configuration and the extrapolation to 10^6.
"""

from __future__ import annotations

import argparse
import itertools
import time

import numpy as np

from piezocrawl import load_robot, solve
from piezocrawl.sweep import sweep


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--levels", type=int, default=4)
    args = parser.parse_args()
    robot = load_robot("paper")
    axes = [
        np.linspace(
            robot.actuator_type(k).voltage_min, robot.actuator_type(k).voltage_max, args.levels
        )
        for k in range(robot.n_actuators)
    ]
    grid = np.array(list(itertools.product(*axes)))
    grid = grid[np.random.default_rng(0).permutation(len(grid))]
    sample = grid[:200]
    t0 = time.perf_counter()
    for v in sample:
        solve(robot, v)
    cold = (time.perf_counter() - t0) / len(sample)
    print(f"{len(grid)} configurations; cold solves one by one: {cold * 1e3:.2f} ms each")
    for label, kw in (
        ("given (shuffled) order", {"order": "given"}),
        ("serpentine order", {}),
        ("serpentine order, 2 workers", {"workers": 2}),
    ):
        t0 = time.perf_counter()
        res = sweep(robot, grid, **kw)
        per = (time.perf_counter() - t0) / len(grid)
        print(
            f"{label}: {per * 1e3:.2f} ms per configuration (wall, {per / cold:.2f} x cold), "
            f"{res.success.sum()}/{len(res)} certified; 10^6 would take {per * 1e6 / 60:.0f} min"
        )


if __name__ == "__main__":
    main()
