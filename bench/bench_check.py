"""Time of the complementarity check, with its lowest point from the coefficients
(piezocrawl._lowest) beside the former way (build the PPoly, its derivative's roots),
on the exact solutions the search checks while solving random voltage sets.

Run: python bench/bench_check.py [--n 200] [--repeat 20]
Both are timed in the same run, interleaved, on the same checks (process CPU time);
the ratio is what to read, absolute times drift with the machine's load.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.interpolate import PPoly

import piezocrawl._search as search_module
import piezocrawl._topology as topology
from piezocrawl import _beam, load_robot, solve
from piezocrawl._lowest import COMPILED


def lowest_by_ppoly_roots(breaks, coef):
    """The former check's lowest point: a PPoly built, its derivative's roots."""
    poly = PPoly(coef, breaks)
    crit = poly.derivative().roots(extrapolate=False)
    crit = crit[np.isfinite(crit)]
    cand = np.concatenate([crit, poly.x])
    yv = poly(cand)
    k = int(np.nanargmin(yv))
    return float(cand[k]), float(yv[k])


def recorded_checks(n: int, seed: int) -> list[tuple]:
    """The arguments of every check the search makes over ``n`` random solves."""
    robot = load_robot("paper")
    rng = np.random.default_rng(seed)
    lo = np.array([robot.actuator_type(k).voltage_min for k in range(robot.n_actuators)])
    hi = np.array([robot.actuator_type(k).voltage_max for k in range(robot.n_actuators)])
    calls = []
    original = search_module.check

    def recording(*args):
        calls.append(args)
        return original(*args)

    search_module.check = recording
    try:
        for _ in range(n):
            v = lo + (hi - lo) * rng.random(lo.size)
            v[rng.random(lo.size) < 0.3] = 0.0
            solve(robot, v, raise_on_failure=False)
    finally:
        search_module.check = original
    return calls


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--repeat", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    calls = recorded_checks(args.n, args.seed)
    new_fn = topology.lowest_of_quartics
    new_fn(*_beam.shape_pieces(*calls[0][:3])[:2])  # compile (or load) first
    totals = {"coefficients": 0.0, "PPoly roots": 0.0}
    for _ in range(args.repeat):
        for label, fn in (("coefficients", new_fn), ("PPoly roots", lowest_by_ppoly_roots)):
            topology.lowest_of_quartics = fn
            t0 = time.process_time()
            for c in calls:
                topology.check(*c)
            totals[label] += time.process_time() - t0
    topology.lowest_of_quartics = new_fn
    per = {k: v / (args.repeat * len(calls)) * 1e6 for k, v in totals.items()}
    print(f"{len(calls)} checks from {args.n} solves, x{args.repeat}; compiled kernel: {COMPILED}")
    for k, v in per.items():
        print(f"  check with its lowest point by {k}: {v:.1f} us")
    print(f"  ratio (coefficients / PPoly roots): {per['coefficients'] / per['PPoly roots']:.3f}")


if __name__ == "__main__":
    main()
