"""Where a cold solve of the paper robot goes, stage by stage (issue #10).

Run: PYTHONPATH=src python bench/bench_stages.py [--n 300] [--repeats 3] [--clock wall]

bench_solve.py's random sets (voltages over the ratings, zeros, small voltages, end
masses) solved cold, each stage timed with ``perf_counter_ns`` by wrappers put round
the solver's calls: validation (the loads, the voltages, the problem), the first QP
(the banded kernel and, where it hands over, Clarabel's lean QP), the proposal read
from it, Newton, the certificate's check and the result. What no wrapper covers (the
search's loop, signatures, normalising, the starts) is the glue. The wrappers cost a
few hundred nanoseconds each; absolute times drift with the machine's load, so
compare two checkouts by running both in turn (or bench_cold.py for the ratios).
"""

from __future__ import annotations

import argparse
import collections
import os
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

STAGES = (
    "validation: loads",
    "validation: voltages",
    "validation: problem",
    "QP (all)",
    "  of it the banded kernel",
    "  of it Clarabel lean",
    "proposal",
    "Newton",
    "certificate check",
    "result",
)


def _wrap(acc, mod, name: str, stage: str, clock) -> None:
    """Put a timer (``clock``, ns) round ``mod.name`` adding into ``acc[stage]``."""
    f = getattr(mod, name)

    def timed(*args, **kwargs):
        t0 = clock()
        try:
            return f(*args, **kwargs)
        finally:
            acc[stage] += clock() - t0

    setattr(mod, name, timed)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--clock", choices=("cpu", "wall"), default="cpu")
    args = parser.parse_args()
    clock = time.process_time_ns if args.clock == "cpu" else time.perf_counter_ns
    warnings.simplefilter("ignore", RuntimeWarning)
    import piezocrawl._problem as problem_mod
    import piezocrawl._qp as qp_mod
    import piezocrawl._search as search_mod
    import piezocrawl.solver as solver_mod
    from bench_solve import random_sets
    from piezocrawl import load_robot, solve

    acc: collections.Counter = collections.Counter()
    for mod, name, stage in (
        (solver_mod, "_prepared", STAGES[0]),
        (solver_mod, "converted", STAGES[1]),
        (problem_mod.Loads, "problem", STAGES[2]),
        (solver_mod, "solve_qp", STAGES[3]),
        (qp_mod.QPStructure, "solve_coarse", STAGES[4]),
        (qp_mod, "_lean_clarabel", STAGES[5]),
        (solver_mod, "topology_from_qp", STAGES[6]),
        (search_mod, "_solve_topology", STAGES[7]),
        (search_mod, "check", STAGES[8]),
        (solver_mod, "_result", STAGES[9]),
    ):
        _wrap(acc, mod, name, stage, clock)
    robot = load_robot("paper")
    sets = random_sets(robot, args.n, np.random.default_rng(args.seed))
    for v, m in sets[:30]:  # compiled kernels loaded, caches warm
        solve(robot, v, masses=m, raise_on_failure=False)
    rows, total = [], []
    for _ in range(args.repeats):
        for v, m in sets:
            acc.clear()
            t0 = clock()
            solve(robot, v, masses=m, raise_on_failure=False)
            total.append(clock() - t0)
            rows.append(dict(acc))
    total_us = np.array(total) / 1e3
    top = [k for k in STAGES if not k.startswith(" ")]
    glue = total_us - np.array([sum(r.get(k, 0) for k in top) for r in rows]) / 1e3
    print(f"cold solve ({args.clock} time), {args.n} sets x {args.repeats}: "
          f"median {np.median(total_us):.1f} us, p90 {np.percentile(total_us, 90):.1f}, "
          f"mean {total_us.mean():.1f}")
    print(f"  {'stage':26s} {'median us':>10s} {'mean us':>10s} {'% of mean':>10s}")
    for k in STAGES:
        a = np.array([r.get(k, 0) for r in rows]) / 1e3
        print(f"  {k:26s} {np.median(a):10.1f} {a.mean():10.1f} "
              f"{100 * a.mean() / total_us.mean():10.1f}")
    print(f"  {'glue (the rest)':26s} {np.median(glue):10.1f} {glue.mean():10.1f} "
          f"{100 * glue.mean() / total_us.mean():10.1f}")


if __name__ == "__main__":
    main()
