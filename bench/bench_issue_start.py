"""Issue #10's "today" column measured again, on this machine, beside this checkout.

Run: python bench/bench_issue_start.py OTHER [--n 200] [--rounds 3]

``OTHER`` is a checkout of the package as it was when issue #10 was filed (the commit
before its first change, dd34c8b: ``git worktree add --detach /tmp/start dd34c8b``).
The issue's targets are absolute times measured on the machines of its day; machines
differ (the one of 2026-12-24's last session ran the same code about 2.7 x faster
than the one before it), so this script times both checkouts on the same machine, in
two child processes kept alive and asked in turn (the order swapped every round), and
prints each figure for both, their ratio, and the issue's own ratio of target to
"today" (cold median 0.3 / 2.0 ms, p90 1 / 6.5 ms, warm 0.05 / 0.57 ms, gait
20 / 154 ms).

Each child imports the package from its ``src`` and answers one line per figure with
process CPU times:

- ``cold``: cold solves of bench/bench_solve.py's random sets (``--n`` of them, seed 0:
  voltages over the ratings, zeros, small voltages, end masses);
- ``warm``: bench/bench_solve.py's continuation ramp (V3 from 0 to 1000 V, V2 = V4 =
  0.3 V3), each solve started with ``solve(..., initial=previous)``, the API both
  checkouts have (this checkout's own warm paths, ``solve_many`` and ``Prepared``,
  are faster still: bench/bench_solve.py);
- ``gait``: one Coulomb gait cycle, 4 steps x 20 substeps (mu 0.3, exactly 20
  substeps: ``tolerance=None``), after an untimed first cycle.

Each child solves every case once before it is timed (imports, caches, compiled
kernels loaded), so the figures are steady-state ones; the first-call compile is
stated in the README.
"""

from __future__ import annotations

import argparse
import inspect
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))

CHILD = r"""
import sys, time, warnings
import numpy as np
warnings.simplefilter("ignore")
RANDOM_SETS
from piezocrawl import load_robot, solve
from piezocrawl.gait import paper_gait, simulate_gait

n = int(sys.argv[1])
robot = load_robot("paper")
sets = random_sets(robot, n, np.random.default_rng(0))
v3 = np.linspace(0.0, 1000.0, n)
ramp = np.column_stack([np.full(n, 300.0), 0.3 * v3, v3, 0.3 * v3, np.zeros(n)])
gait = paper_gait(robot, "forward")


def cold():
    out = []
    for v, masses in sets:
        t0 = time.process_time()
        solve(robot, v, masses=masses, raise_on_failure=False)
        out.append(time.process_time() - t0)
    return out


def warm():
    out, prev = [], None
    for v in ramp:
        t0 = time.process_time()
        prev = solve(robot, v, initial=prev)
        out.append(time.process_time() - t0)
    return out[1:]  # the first solve of the ramp is a cold one


def cycle():
    t0 = time.process_time()
    res = simulate_gait(robot, gait, cycles=1, mode="coulomb", mu=0.3, substeps=20,
                        tolerance=None)
    return [time.process_time() - t0], res.per_cycle


CALLS = {"cold": cold, "warm": warm, "gait": lambda: cycle()[0]}
cold(); warm()
print(repr(cycle()[1]), flush=True)  # the motion per cycle: the same on both
for line in sys.stdin:
    print(" ".join(repr(t) for t in CALLS[line.strip()]()), flush=True)
"""


def child_source() -> str:
    """:data:`CHILD` with bench/bench_solve.py's ``random_sets`` pasted in (importing
    bench_solve would import names the older checkout does not have)."""
    sys.path.insert(0, HERE)
    from bench_solve import random_sets

    return CHILD.replace("RANDOM_SETS", inspect.getsource(random_sets))

ISSUE = {  # figure: (issue's "today", target), ms
    "cold median": (2.0, 0.3),
    "cold p90": (6.5, 1.0),
    "warm-started median": (0.57, 0.05),
    "gait cycle (4 x 20, Coulomb)": (154.0, 20.0),
}


def figures(times: dict[str, list[float]]) -> dict[str, float]:
    cold = np.array(times["cold"]) * 1e3
    return {
        "cold median": float(np.median(cold)),
        "cold p90": float(np.percentile(cold, 90)),
        "warm-started median": float(np.median(np.array(times["warm"]) * 1e3)),
        "gait cycle (4 x 20, Coulomb)": float(np.median(np.array(times["gait"]) * 1e3)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("other", help="a checkout of the package at issue #10's start")
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    srcs = {"start": os.path.join(args.other, "src"),
            "this": os.path.join(os.path.dirname(HERE), "src")}
    children, motion, source = {}, {}, child_source()
    for name, src in srcs.items():
        children[name] = subprocess.Popen(
            [sys.executable, "-c", source, str(args.n)],
            env=dict(os.environ, PYTHONPATH=src), stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, text=True)
    times = {name: {"cold": [], "warm": [], "gait": []} for name in children}
    try:
        for name, child in children.items():
            motion[name] = float(child.stdout.readline())
        for r in range(args.rounds):
            order = list(children) if r % 2 == 0 else list(children)[::-1]
            for what in ("cold", "warm", "gait", "gait", "gait"):
                for name in order:
                    children[name].stdin.write(what + "\n")
                    children[name].stdin.flush()
                    line = children[name].stdout.readline()
                    times[name][what] += [float(t) for t in line.split()]
    finally:
        for child in children.values():
            child.stdin.close()
            child.wait()
    start, this = figures(times["start"]), figures(times["this"])
    print(f"paper robot, n = {args.n} x {args.rounds} rounds, process CPU time, both "
          f"checkouts on this machine, interleaved; start = {args.other}")
    print(f"{'figure':30s} {'start':>10s} {'this':>10s} {'ratio':>7s}"
          f" {'issue today':>12s} {'target':>8s} {'ratio asked':>12s} {'met':>4s}")
    for key, (today, target) in ISSUE.items():
        ratio, asked = this[key] / start[key], target / today
        print(f"{key:30s} {start[key]:7.3f} ms {this[key]:7.3f} ms {ratio:7.3f}"
              f" {today:9.2f} ms {target:5.2f} ms {asked:12.3f}"
              f" {'yes' if this[key] <= target and ratio <= asked else 'no':>4s}")
    print(f"motion per cycle: start {motion['start'] * 1e3:.9f} mm, "
          f"this {motion['this'] * 1e3:.9f} mm")
    print("met: this checkout's time is under the target and its ratio to the start under "
          "the issue's ratio of target to today (both, since machines differ)")


if __name__ == "__main__":
    main()
