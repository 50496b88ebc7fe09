"""What a warm start costs when it does not fit: solve(..., initial=unrelated) beside a
cold solve of the same voltages (issue #10: a warm start should never cost more than
a cold one).

Run: python bench/warm_start.py [--n 150]. Paper robot, random physical voltages over
the ratings (30 % all zero); each set is solved cold, then warm-started from the
previous set's solution (an unrelated shape). Prints process-time medians, p90 and
maxima, and the topologies each tried.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from piezocrawl import load_robot, solve


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=150)
    args = parser.parse_args()
    warnings.simplefilter("ignore", RuntimeWarning)
    robot = load_robot("paper")
    rng = np.random.default_rng(1)
    lo = np.array([robot.actuator_type(k).voltage_min for k in range(robot.n_actuators)])
    hi = np.array([robot.actuator_type(k).voltage_max for k in range(robot.n_actuators)])
    sets = lo + (hi - lo) * rng.random((args.n, robot.n_actuators))
    sets[rng.random(args.n) < 0.3] = 0.0
    prev = solve(robot, sets[0])
    cold, warm, tried_cold, tried_warm = [], [], [], []
    for v in sets[1:]:
        t0 = time.process_time()
        a = solve(robot, v, raise_on_failure=False)
        t1 = time.process_time()
        b = solve(robot, v, initial=prev, raise_on_failure=False)
        t2 = time.process_time()
        cold.append(t1 - t0)
        warm.append(t2 - t1)
        tried_cold.append(a.topologies_tried)
        tried_warm.append(b.topologies_tried)
        prev = a
    for name, t, tried in (("cold", cold, tried_cold), ("warm, unrelated start", warm, tried_warm)):
        ms = np.array(t) * 1e3
        print(
            f"{name}: median {np.median(ms):.2f} ms, p90 {np.percentile(ms, 90):.2f} ms, "
            f"max {ms.max():.1f} ms; topologies tried median {np.median(tried):g}, "
            f"max {max(tried)}"
        )
    print(f"ratio of medians warm/cold: {np.median(warm) / np.median(cold):.2f}")


if __name__ == "__main__":
    main()
