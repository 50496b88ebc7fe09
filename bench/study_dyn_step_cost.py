"""The cost of a dynamic time step, foundation and rigid ground (issue #12).

Run: python bench/study_dyn_step_cost.py [--ground foundation|rigid|both] [--repeat 3]
[--cycles 1]. Paper robot, forward gait at 10 Hz, the defaults of
:func:`piezocrawl.dynamics.simulate_dynamics` (the automatic step: 38 us on
``Foundation(1e9)``, 2.1 mm elements there; 5 mm elements and the rigid step on the
rigid flat). Prints per ground the process CPU time of ``cycles`` cycles (median of
``--repeat`` after one warm-up, compilation not counted), the time per step and the
motion of each cycle (``per_cycle_each_m``, all digits: to compare two trees' results).

To compare a change with main, run it alternately on the two trees (interleaved, since
the shared machine's load drifts) and take the ratio of the medians.
"""

from __future__ import annotations

import argparse
import statistics
import time

from piezocrawl import load_robot
from piezocrawl.dynamics import simulate_dynamics
from piezocrawl.ground import Foundation


def run(robot, ground, cycles):
    return simulate_dynamics(robot, "forward", 10.0, cycles=cycles, settle_cycles=0,
                             ground=ground, frames_per_cycle=10)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ground", choices=("foundation", "rigid", "both"), default="both")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cycles", type=int, default=1)
    args = ap.parse_args()
    robot = load_robot("paper")
    grounds = {"foundation": Foundation(1e9), "rigid": None}
    names = list(grounds) if args.ground == "both" else [args.ground]
    for name in names:
        ground = grounds[name]
        run(robot, ground, 1)  # warm-up: compilation and caches
        times = []
        for _ in range(args.repeat):
            start = time.process_time()
            res = run(robot, ground, args.cycles)
            times.append(time.process_time() - start)
        cpu = statistics.median(times)
        each = " ".join(f"{x:.17g}" for x in res.per_cycle_each_m)
        print(f"{name}: {cpu:.3f} s CPU for {args.cycles} cycle(s), {res.n_steps} steps "
              f"of {res.dt:.3g} s, {cpu / res.n_steps * 1e3:.3f} ms per step "
              f"(median of {args.repeat}); per cycle m: {each}")


if __name__ == "__main__":
    main()
