"""Solves on platforms and profiles (``solve(..., ground=)``): time per solve and
failures, on voltage sets drawn like tests/beam_checks.volt_sets (per actuator a third
exactly 0 V, a third a magnitude log-uniform from 10 mV to 30 V of either sign, a third
anywhere in the rating).

Run: python bench/bench_ground.py [--n 30] [--preset paper] [--seed 0]
[--grounds rig,wide,step,ridge,valley,stepdown,springs]. Prints, per ground, the
failures and the median, p90 and largest process CPU time per solve. The default takes
well under a minute; the figures in the commit messages used --n 100 to 200.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from piezocrawl import load_robot, solve
from piezocrawl.ground import Profile, paper_rig

GROUNDS = {
    "rig": paper_rig(),
    "wide": paper_rig(platform_length=0.06),
    "springs": paper_rig(stiffness=1e4),
    "step": Profile((-0.3, 0.02, 0.02, 0.3), (0.0, 0.0, 0.0005, 0.0005)),
    "stepdown": Profile((-0.3, -0.1, -0.1, 0.3), (0.0, 0.0, -0.001, -0.001)),
    "ridge": Profile((-0.3, 0.0, 0.3), (0.0, 0.001, 0.0)),
    "valley": Profile((-0.3, 0.05, 0.3), (0.002, 0.0, 0.0015)),
}


def draw(robot, rng) -> list[float]:
    volts = []
    for k in range(robot.n_actuators):
        kind = robot.actuator_type(k)
        lo, hi = kind.voltage_min, kind.voltage_max
        pick = rng.integers(3)
        if pick == 0:
            volts.append(0.0)
        elif pick == 1:
            small = rng.choice([-1.0, 1.0]) * 10 ** rng.uniform(-2, np.log10(30.0))
            volts.append(float(np.clip(small, lo, hi)))
        else:
            volts.append(float(rng.uniform(lo, hi)))
    return volts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=30, help="voltage sets")
    parser.add_argument("--preset", default="paper")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--grounds", default="rig,wide,step,ridge")
    args = parser.parse_args()
    robot = load_robot(args.preset)
    rng = np.random.default_rng(args.seed)
    names = args.grounds.split(",")
    times = {name: [] for name in names}
    failures = {name: 0 for name in names}
    solve(robot, [0.0] * robot.n_actuators, ground=GROUNDS[names[0]])  # numba's first call
    for _ in range(args.n):
        volts = draw(robot, rng)
        for name in names:
            start = time.process_time()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                eq = solve(robot, volts, ground=GROUNDS[name], raise_on_failure=False)
            times[name].append(time.process_time() - start)
            if not eq.success:
                failures[name] += 1
                print(f"  {name}: not certified at {np.round(volts, 4).tolist()} V")
    print(f"{args.n} voltage sets, preset {args.preset}, seed {args.seed}")
    for name in names:
        t = np.array(times[name]) * 1e3
        print(
            f"  {name:9s} failures {failures[name]:3d}   per solve: median {np.median(t):7.1f} ms, "
            f"p90 {np.percentile(t, 90):7.1f} ms, max {t.max():7.1f} ms"
        )


if __name__ == "__main__":
    main()
