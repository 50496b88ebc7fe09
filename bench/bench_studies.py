"""Benchmark of ``piezocrawl sweep`` (piezocrawl.studies) for equilibrium-only outputs.

Run: python bench/bench_studies.py [--levels 6] [--chunk 2000] [--reps 5] [--rows 20000]

The spec varies the five voltages of the paper robot over a grid of ``levels`` points
per actuator across its ratings (6^5 = 7,776 configurations by default; 16^5 =
1,048,576 is bench_sweep.py's grid), outputs the equilibrium ones (actuator forces,
half forces, max height, end clearances, asymmetry). It prints, as process CPU times
and medians:

1. one chunk in one process: :func:`piezocrawl.studies.evaluate_chunk` against
   :func:`piezocrawl.sweep.sweep` on the same voltages (the batched, warm-started path
   it runs on), interleaved, and their ratio: the studies layer's overhead;
2. a whole sweep to Parquet on two worker processes (``run_sweep``, wall time,
   start-up included) beside ``sweep(..., workers=2)`` of the same rows, each as
   configurations per second and the 10^6 projection beside the <= 5 min target;
3. peak memory (tracemalloc, in-process sweep) for ``rows`` and 4 x ``rows``
   configurations at the same chunk size: flat when chunks are streamed (what grows
   is the design matrix itself, 8 bytes per parameter and row, printed beside).

``--base SRC`` (e.g. the src of a copy of main) instead runs part 1 in two worker
processes, one on this checkout and one on the package at SRC, asked in turn (order
swapped every round) for the same chunk (a stretch of the grid from a seeded place),
first through ``evaluate_chunk``, then through ``sweep.sweep``; each ratio is per
round, this / base, so the machine's drift cancels; medians over the rounds.
``--levels 16 --chunk 1000`` is a chunk of the 10^6 grid.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np

from piezocrawl import load_robot
from piezocrawl.sweep import sweep

try:  # a --base worker runs this file on a package without piezocrawl.studies
    from piezocrawl.studies import design_values, evaluate_chunk, spec_from_dict
    from piezocrawl.studies.runner import run_sweep
except ImportError:
    pass

TARGET_MIN = 5.0
OUTPUTS = ["actuator_force_N", "half_force_N", "max_height_m", "end_clearance_m", "asymmetry"]


def voltage_spec(levels: int, chunk: int, robot) -> dict:
    vary = {}
    for k in range(robot.n_actuators):
        t = robot.actuator_type(k)
        vary[f"voltages[{k + 1}]"] = {"min": t.voltage_min, "max": t.voltage_max, "n": levels}
    return {"robot": "paper", "outputs": OUTPUTS, "vary": vary, "chunk": chunk}


def one_chunk(spec, values, reps: int) -> None:
    ids = np.arange(len(values))
    robot = load_robot("paper")
    evaluate_chunk(spec, ids[:20], values[:20], 5)  # compile, caches
    t_st, t_sw = [], []
    for _ in range(reps):
        t = time.process_time()
        evaluate_chunk(spec, ids, values, 5)
        t_st.append(time.process_time() - t)
        t = time.process_time()
        sweep(robot, values)
        t_sw.append(time.process_time() - t)
    st, sw = statistics.median(t_st), statistics.median(t_sw)
    n = len(values)
    print(f"1. one chunk of {n} configurations, one process, CPU, median of {reps}:")
    print(f"   studies.evaluate_chunk {st / n * 1e6:7.1f} us/config")
    print(f"   sweep.sweep            {sw / n * 1e6:7.1f} us/config")
    print(f"   ratio studies / sweep  {st / sw:.3f}")


def whole_sweep(spec_dict, values, workers: int) -> None:
    robot = load_robot("paper")
    n = len(values)
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        run_sweep(spec_from_dict(spec_dict), Path(d) / "t.parquet", workers=workers,
                  progress=False)
        t_st = time.perf_counter() - t
    t = time.perf_counter()
    sweep(robot, values, workers=workers)
    t_sw = time.perf_counter() - t
    print(f"2. the whole sweep of {n} configurations on {workers} processes, wall time "
          "(start-up included):")
    for label, dt in (("piezocrawl sweep -> Parquet", t_st), ("sweep.sweep (arrays)", t_sw)):
        print(f"   {label:28s} {n / dt:8.0f} config/s; 10^6 in {1e6 / (n / dt) / 60:5.2f} min "
              f"(target <= {TARGET_MIN:g} min)")
    print(f"   ratio studies / sweep wall {t_st / t_sw:.3f}")


def memory(spec_dict, rows: int, chunk: int) -> None:
    print(f"3. peak memory of an in-process sweep (tracemalloc), chunk {chunk}, after a "
          "warm-up sweep (imports and first-call allocations are not the sweep's):")
    for n in (min(rows, 200), rows, 4 * rows):
        levels = int(round(n ** (1 / 5)))
        d_spec = {**spec_dict, "chunk": chunk, "design": "random", "samples": n, "seed": 1}
        d_spec["vary"] = {k: {"min": v["min"], "max": v["max"]} for k, v in
                          spec_dict["vary"].items()}
        spec = spec_from_dict(d_spec)
        del levels
        with tempfile.TemporaryDirectory() as d:
            tracemalloc.start()
            run_sweep(spec, Path(d) / "t.parquet", workers=1, progress=False)
            _, peak = tracemalloc.get_traced_memory()
            tracemalloc.stop()
        if n == min(rows, 200):
            continue  # the warm-up
        design = n * len(spec.parameters) * 8
        print(f"   {n:8d} configurations: peak {peak / 2**20:6.1f} MiB "
              f"(of which the design matrix {design / 2**20:5.1f} MiB)")


def serve(kind: str, levels: int, chunk: int, start: int) -> None:
    """A worker of :func:`compare_with`: one line in (``chunk`` or ``sweep``), that
    path's CPU time for one chunk out."""
    warnings.simplefilter("ignore")
    robot = load_robot("paper")
    axes = [np.linspace(robot.actuator_type(k).voltage_min, robot.actuator_type(k).voltage_max,
                        levels) for k in range(robot.n_actuators)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 5)
    values = grid[start:start + chunk]
    ids = np.arange(start, start + len(values))
    spec = spec_from_dict(voltage_spec(levels, chunk, robot))
    runs = {"chunk": lambda: evaluate_chunk(spec, ids, values, 5),
            "sweep": lambda: sweep(robot, values)}
    for run in runs.values():
        run()
    for line in sys.stdin:
        run = runs[line.strip()]
        t = time.process_time()
        run()
        print(json.dumps(time.process_time() - t), flush=True)


def compare_with(base: str, levels: int, chunk: int, rounds: int) -> None:
    """This checkout against the package at ``base``, each path of part 1 in turn in two
    worker processes (the order swapped every round), ratios per round."""
    here = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "src")
    start = int(np.random.default_rng(0).integers(0, max(levels ** 5 - chunk, 1)))
    workers = {
        name: subprocess.Popen(
            [sys.executable, __file__, "--worker", name, "--levels", str(levels), "--chunk",
             str(chunk), "--start", str(start)], env=dict(os.environ, PYTHONPATH=src),
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        for name, src in (("base", base), ("this", here))
    }
    print(f"one chunk of {chunk} configurations (rows {start}.. of the {levels}^5 grid), "
          f"CPU, {rounds} rounds, this checkout against {base}:")
    for path, label in (("chunk", "studies.evaluate_chunk"), ("sweep", "sweep.sweep")):
        ratios, times = [], {"this": [], "base": []}
        for r in range(rounds):
            got = {}
            for name in ("base", "this") if r % 2 == 0 else ("this", "base"):
                workers[name].stdin.write(path + "\n")
                workers[name].stdin.flush()
                got[name] = json.loads(workers[name].stdout.readline())
                times[name].append(got[name])
            ratios.append(got["this"] / got["base"])
        this, ref = statistics.median(times["this"]), statistics.median(times["base"])
        print(f"  {label:23s} this {this / chunk * 1e6:7.1f}, base {ref / chunk * 1e6:7.1f} "
              f"us/config; ratio this / base {statistics.median(ratios):.3f} (rounds' p10 "
              f"{np.percentile(ratios, 10):.3f}, p90 {np.percentile(ratios, 90):.3f}); 10^6 on "
              f"2 cores at this rate: {this / chunk * 1e6 / 2 / 60:.2f} min CPU, base "
              f"{ref / chunk * 1e6 / 2 / 60:.2f} (target <= {TARGET_MIN:g} min)")
    for w in workers.values():
        w.stdin.close()
        w.wait()


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--levels", type=int, default=6)
    parser.add_argument("--chunk", type=int, default=2000)
    parser.add_argument("--reps", type=int, default=5)
    parser.add_argument("--rows", type=int, default=5000, help="memory: rows and 4 x rows")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--skip", default="", help="parts to skip, e.g. 3 or 1,3")
    parser.add_argument("--base", help="compare part 1 with sweep.sweep of the package here")
    parser.add_argument("--rounds", type=int, default=8, help="rounds of --base")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    parser.add_argument("--start", type=int, default=0, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        serve(args.worker, args.levels, args.chunk, args.start)
        return
    if args.base:
        compare_with(args.base, args.levels, args.chunk, args.rounds)
        return
    warnings.simplefilter("ignore")
    robot = load_robot("paper")
    spec_dict = voltage_spec(args.levels, args.chunk, robot)
    spec = spec_from_dict(spec_dict)
    values = design_values(spec)
    skip = set(args.skip.split(","))
    if "1" not in skip:
        one_chunk(spec, values[: args.chunk], args.reps)
    if "2" not in skip:
        whole_sweep(spec_dict, values, args.workers)
    if "3" not in skip:
        memory(spec_dict, args.rows, min(args.chunk, args.rows))


if __name__ == "__main__":
    main()
