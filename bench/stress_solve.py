"""Robustness run of piezocrawl.solve: random voltage sets, count the failures.

Run: python bench/stress_solve.py [--preset paper] [--n 3000] [--seed 0] [--small]
Voltages are drawn over each actuator's rating (30 % exactly zero, 20 % scaled down
to a few volts); --small draws them log-uniformly from 10 mV to 30 V instead, the
regime of the known limitation (README). A third of the sets carry 5 g at each end.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from piezocrawl import NoEquilibriumError, load_robot, solve


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--preset", default="paper")
    parser.add_argument("--n", type=int, default=3000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--small", action="store_true")
    args = parser.parse_args()
    robot = load_robot(args.preset)
    rng = np.random.default_rng(args.seed)
    lo = np.array([robot.actuator_type(k).voltage_min for k in range(robot.n_actuators)])
    hi = np.array([robot.actuator_type(k).voltage_max for k in range(robot.n_actuators)])
    failures, worst_balance = [], 0.0
    t0 = time.perf_counter()
    for _ in range(args.n):
        if args.small:
            v = rng.choice([-1.0, 1.0], lo.size) * 10 ** rng.uniform(-2, 1.5, lo.size)
            v = np.clip(v, lo, hi)
        else:
            v = lo + (hi - lo) * rng.random(lo.size)
            if rng.random() < 0.2:
                v = np.sign(v) * np.clip(np.abs(v) * rng.random(lo.size) * 0.02, 0.1, None)
        v[rng.random(lo.size) < 0.3] = 0.0
        masses = [(-0.25, 0.005), (0.25, 0.005)] if rng.random() < 0.3 else []
        try:
            eq = solve(robot, v, masses=masses)
            worst_balance = max(worst_balance, eq.force_balance_error, eq.moment_balance_error)
        except NoEquilibriumError as exc:
            failures.append((v.round(4).tolist(), bool(masses), str(exc)[:70]))
    dt = time.perf_counter() - t0
    print(
        f"{args.preset}: {args.n - len(failures)}/{args.n} solved in {dt:.1f} s, "
        f"worst balance error {worst_balance:.1e}"
    )
    for f in failures[:20]:
        print("  failed:", f)


if __name__ == "__main__":
    main()
