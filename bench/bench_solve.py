"""Benchmark of piezocrawl.solve on the paper robot: cold solves, warm-started sweeps.

Run: python bench/bench_solve.py [--n 200]. Prints median, p90 and solves per second,
and the accuracy reached (contact points against the paper's case, balance errors).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from piezocrawl import load_robot, solve, solve_many


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=200)
    args = parser.parse_args()
    robot = load_robot("paper")
    rng = np.random.default_rng(0)
    lo = np.array([robot.actuator_type(k).voltage_min for k in range(5)])
    hi = np.array([robot.actuator_type(k).voltage_max for k in range(5)])
    sets = lo + (hi - lo) * rng.random((args.n, 5))

    solve(robot, sets[0])  # imports, caches
    times, worst_f, worst_m = [], 0.0, 0.0
    for v in sets:
        t0 = time.perf_counter()
        eq = solve(robot, v)
        times.append(time.perf_counter() - t0)
        worst_f = max(worst_f, eq.force_balance_error)
        worst_m = max(worst_m, eq.moment_balance_error)
    t = np.array(times) * 1e3
    print(
        f"cold solve (random voltages, n={args.n}): median {np.median(t):.2f} ms, "
        f"p90 {np.percentile(t, 90):.2f} ms, {1e3 / np.mean(t):.0f} solves/s"
    )
    print(f"  worst force balance {worst_f:.1e}, worst moment balance {worst_m:.1e}")

    # a gait-like sweep: V3 ramped with V2 = V4 = 0.3 V3, each warm-started
    v3 = np.linspace(0, 1000, args.n)
    sweep = np.column_stack([np.full_like(v3, 300), 0.3 * v3, v3, 0.3 * v3, np.zeros_like(v3)])
    prev, warm, ok = None, [], 0
    for v in sweep:
        t0 = time.perf_counter()
        eq = solve(robot, v, initial=prev, raise_on_failure=False)
        warm.append(time.perf_counter() - t0)
        ok += eq.success
        prev = eq if eq.success else None
    w = np.array(warm) * 1e3
    print(
        f"warm-started sweep (n={len(w)}): median {np.median(w):.2f} ms, "
        f"p90 {np.percentile(w, 90):.2f} ms, {1e3 / np.mean(w):.0f} solves/s, "
        f"{ok}/{len(w)} certified"
    )
    t0 = time.perf_counter()
    solve_many(robot, sweep)
    print(
        f"solve_many on the same sweep: {(time.perf_counter() - t0) / len(sweep) * 1e3:.2f} "
        "ms per solve"
    )

    eq = solve(robot, [300, 300, 1000, 300, 300])
    xs = [c.x_start * 1e3 for c in eq.contacts]
    print(
        f"paper case contact points {xs[0]:.4f} / {xs[1]:.4f} mm (paper +-141.9); "
        f"forces {eq.contacts[0].force:.9f} / {eq.contacts[1].force:.9f} N "
        f"(half weight {eq.weight / 2:.9f} N)"
    )
    import warnings

    from piezocrawl.gait import paper_gait, simulate_gait

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t0 = time.perf_counter()
        res = simulate_gait(robot, paper_gait(robot), cycles=5, substeps=12)
        dt = time.perf_counter() - t0
    n_eq = 5 * 4 * 12
    print(
        f"gait: 5 cycles x 4 steps x 12 substeps in {dt:.2f} s ({n_eq / dt:.0f} equilibria/s), "
        f"{res.per_cycle * 1e3:.4f} mm/cycle"
    )
    print("target (issue 3): median under 1 ms, >= 1000 solves/s per core")


if __name__ == "__main__":
    main()
