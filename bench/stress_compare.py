"""Stress configurations solved by this checkout and another, interleaved (issue #10).

Run: python bench/stress_compare.py --base /tmp/base/src [--n 2000] [--kind g0]
[--rounds 3] [--seed 0]

Two worker processes, one on this checkout's ``src`` and one on ``--base`` (the ``src``
of a throwaway worktree of the unchanged main), each kept alive; every round each
solves the same selection of bench/stress_solve.py's configurations (the first
``--n`` at ``--seed``, only those of ``--kind`` if given), the order of the two swapped
every round, so that the machine's drifting load cancels in each round's ratios.
Times are process CPU time of ``solve`` alone. Printed per kind (zero gravity
without a clamp ``g0``, with one ``g0_clamp``, a clamp with gravity ``clamp``, the
rest ``plain``; and ``n>=8``: 8 or 9 actuators of any kind): the medians over the
rounds of median, p99, max and total time, this / base; and, machine-independent,
topologies tried and Newton iterations per solve on each side (from the last round).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import warnings

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def kind_of(cfg: dict) -> str:
    """The configuration's kind (module docstring)."""
    if cfg["g"] == 0.0:
        return "g0_clamp" if cfg["clamp"] else "g0"
    return "clamp" if cfg["clamp"] else "plain"


def serve(seed: int, indices: list[int]) -> None:
    """The worker: one line in, one round's (ms, topologies, iterations) per case out."""
    warnings.simplefilter("ignore", RuntimeWarning)
    sys.path.insert(0, HERE)
    from piezocrawl import NoEquilibriumError, solve
    from stress_solve import _robot, configuration, first_call

    first_call()
    cases = [configuration(seed, i, False) for i in indices]
    for line in sys.stdin:
        if not line.strip():
            break
        rows = []
        for cfg in cases:
            robot = _robot(cfg["preset"], cfg["segments"])
            t0 = time.process_time()
            try:
                eq = solve(robot, cfg["voltages"], masses=cfg["masses"], clamp=cfg["clamp"],
                           g=cfg["g"])
                counts = (eq.topologies_tried, eq.iterations)
            except NoEquilibriumError:
                counts = (-1, -1)
            rows.append(((time.process_time() - t0) * 1e3, *counts))
        print(json.dumps(rows), flush=True)


def _worker(src: str, seed: int, indices: list[int]) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=src)
    code = (f"import sys; sys.path.insert(0, {HERE!r}); import stress_compare; "
            f"stress_compare.serve({seed}, {indices!r})")
    return subprocess.Popen([sys.executable, "-c", code], env=env, stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)


def _ask(proc: subprocess.Popen) -> np.ndarray:
    proc.stdin.write("go\n")
    proc.stdin.flush()
    return np.array(json.loads(proc.stdout.readline()))


def _figures(rows: np.ndarray) -> dict:
    ms = rows[:, 0]
    return {"median": np.median(ms), "p99": np.percentile(ms, 99), "max": ms.max(),
            "total": ms.sum()}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--base", required=True, help="the src directory to compare with")
    parser.add_argument("--n", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--kind", default=None)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    sys.path.insert(0, HERE)
    from stress_solve import configuration

    kinds = [kind_of(configuration(args.seed, i, False)) for i in range(args.n)]
    indices = [i for i in range(args.n) if args.kind in (None, kinds[i])]
    this_src = os.path.join(os.path.dirname(HERE), "src")
    procs = {"this": _worker(this_src, args.seed, indices),
             "base": _worker(args.base, args.seed, indices)}
    groups = {k: [j for j, i in enumerate(indices) if kinds[i] == k] for k in sorted(set(kinds))}
    sizes = [len(configuration(args.seed, i, False)["voltages"]) for i in indices]
    groups["n>=8"] = [j for j, n in enumerate(sizes) if n >= 8]
    groups["all"] = list(range(len(indices)))
    groups = {k: v for k, v in groups.items() if v}
    ratios: dict = {k: [] for k in groups}
    last = {}
    for r in range(args.rounds):
        order = ("this", "base") if r % 2 == 0 else ("base", "this")
        got = {name: _ask(procs[name]) for name in order}
        last = got
        for k, sel in groups.items():
            a, b = _figures(got["this"][sel]), _figures(got["base"][sel])
            ratios[k].append({f: a[f] / b[f] for f in a} | {"this": a, "base": b})
        print(f"round {r + 1}: all, this / base total {ratios['all'][-1]['total']:.3f}", flush=True)
    for proc in procs.values():
        proc.stdin.write("\n")
        proc.stdin.flush()
        proc.wait()
    print(f"{len(indices)} configurations (seed {args.seed}, kind {args.kind or 'any'}), "
          f"{args.rounds} rounds; ratios this / base (median over rounds), then this | base")
    for k, sel in groups.items():
        med = {f: float(np.median([x[f] for x in ratios[k]]))
               for f in ("median", "p99", "max", "total")}
        a, b = ratios[k][-1]["this"], ratios[k][-1]["base"]
        tops = [float(np.mean(last[s][sel][:, 1])) for s in ("this", "base")]
        nits = [float(np.mean(last[s][sel][:, 2])) for s in ("this", "base")]
        print(f"  {k:9s} n={len(sel):5d}  median {med['median']:.3f}  p99 {med['p99']:.3f}  "
              f"max {med['max']:.3f}  total {med['total']:.3f} | ms median {a['median']:.3g} | "
              f"{b['median']:.3g}, p99 {a['p99']:.3g} | {b['p99']:.3g}, max {a['max']:.3g} | "
              f"{b['max']:.3g}; topologies {tops[0]:.2f} | {tops[1]:.2f}, "
              f"Newton {nits[0]:.1f} | {nits[1]:.1f}")


if __name__ == "__main__":
    main()
