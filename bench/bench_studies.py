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
from piezocrawl.solver import iter_solutions
from piezocrawl.sweep import serpentine_order, sweep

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
    walk = values[serpentine_order(values)]

    def solves():  # the solves alone, in the order both paths solve them
        for _ in iter_solutions(robot, walk):
            pass

    runs = {"chunk": lambda: evaluate_chunk(spec, ids, values, 5),
            "sweep": lambda: sweep(robot, values), "solve": solves}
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
    medians = {}
    for path, label in (("chunk", "studies.evaluate_chunk"), ("sweep", "sweep.sweep"),
                        ("solve", "iter_solutions alone")):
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
        medians[path] = {"this": this, "base": ref}
        print(f"  {label:23s} this {this / chunk * 1e6:7.1f}, base {ref / chunk * 1e6:7.1f} "
              f"us/config; ratio this / base {statistics.median(ratios):.3f} (rounds' p10 "
              f"{np.percentile(ratios, 10):.3f}, p90 {np.percentile(ratios, 90):.3f}); 10^6 on "
              f"2 cores at this rate: {this / chunk * 1e6 / 2 / 60:.2f} min CPU, base "
              f"{ref / chunk * 1e6 / 2 / 60:.2f} (target <= {TARGET_MIN:g} min)")
    for w in workers.values():
        w.stdin.close()
        w.wait()
    print("  outside the solves (path's median less the solves' median), us/config:")
    for path in ("chunk", "sweep"):
        extra = {name: (medians[path][name] - medians["solve"][name]) / chunk * 1e6
                 for name in ("this", "base")}
        print(f"    {path}: this {extra['this']:6.1f}, base {extra['base']:6.1f}")


def pool_stretch(levels: int, chunk: int, k: int, workers: int) -> dict:
    """A worker of :func:`project`: ``k`` chunks from seeded places of the ``levels``^5
    spec, run as ``run_sweep`` runs them (its local pool, ``workers`` processes, each
    part written as it arrives), wall times in seconds."""
    from piezocrawl.studies import runner
    from piezocrawl.studies.evaluate import column_type, table_columns
    from piezocrawl.studies.writer import PartStore

    warnings.simplefilter("ignore")
    robot = load_robot("paper")
    spec = spec_from_dict(voltage_spec(levels, chunk, robot))
    values = design_values(spec)
    n_chunks = -(-len(values) // chunk)
    pick = sorted(np.random.default_rng(0).choice(n_chunks, size=k, replace=False).tolist())
    jobs = [(c, np.arange(c * chunk, min((c + 1) * chunk, len(values))),
             values[c * chunk:(c + 1) * chunk]) for c in pick]
    columns = table_columns(spec, 5)
    with tempfile.TemporaryDirectory() as d:
        store = PartStore(Path(d) / "t.parquet", {"digest": spec.digest(), "rows": len(values),
                          "chunk": chunk, "columns": columns},
                          {c: column_type(c) for c in columns})
        store.start(False, True)
        tiny = [(c, ids[:2], vals[:2]) for c, ids, vals in jobs[:workers]]
        t = time.perf_counter()
        import pyarrow.parquet as pq  # the first part's write imports it: once a sweep

        cpu = _cpu()
        for _ in runner._local(spec, tiny, 5, workers, None):
            pass
        startup, startup_cpu = time.perf_counter() - t, _cpu() - cpu
        t, writes, cpu = time.perf_counter(), [], _cpu()
        for c, table in runner._local(spec, jobs, 5, workers, None):
            t_w = time.perf_counter()
            store.write(c, table)
            writes.append(time.perf_counter() - t_w)
        # less a new pool's start-up (its processes import the package, load the
        # kernels): a 10^6 sweep pays it once
        wall, cpu = time.perf_counter() - t - startup, _cpu() - cpu - startup_cpu

        t = time.perf_counter()
        writer = pq.ParquetWriter(Path(d) / "final.parquet", store.schema)
        for c in pick:
            writer.write_table(pq.read_table(store.part(c), schema=store.schema))
        writer.close()
        finish = time.perf_counter() - t
    return {"rows": sum(len(j[1]) for j in jobs), "chunks": k, "n_chunks": n_chunks,
            "n": len(values), "startup": startup, "wall": wall,
            "write": statistics.median(writes) * k,
            "finish": finish, "cpu": cpu}


def _cpu() -> float:
    """CPU seconds of this process and of its finished children (the pool's workers,
    once the pool has shut down)."""
    import resource

    me, kids = (resource.getrusage(w) for w in (resource.RUSAGE_SELF,
                                                 resource.RUSAGE_CHILDREN))
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def project(base: str | None, levels: int, chunk: int, k: int, workers: int,
            rounds: int) -> None:
    """The 10^6 projection from ``k`` chunks on ``workers`` processes, wall time: this
    checkout, and (``base``) the package there, in turn, a fresh process each round."""
    here = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "src")
    trees = [("this", here)] + ([("base", base)] if base else [])
    got = {name: [] for name, _ in trees}
    for r in range(rounds):
        for name, src in trees if r % 2 == 0 else trees[::-1]:
            out = subprocess.run(
                [sys.executable, __file__, "--worker", "pool", "--levels", str(levels),
                 "--chunk", str(chunk), "--chunks", str(k), "--workers", str(workers)],
                env=dict(os.environ, PYTHONPATH=src), capture_output=True, text=True,
                check=True)
            got[name].append(json.loads(out.stdout.splitlines()[-1]))
    print(f"4. {k} chunks of {chunk} from seeded places of the {levels}^5 grid on {workers} "
          f"processes, as run_sweep runs them ({rounds} rounds; wall and CPU less a pool's "
          "start-up, writing parts: the median chunk's):")

    def minutes(m: dict) -> float:
        # the pool's start-up once, the chunks' wall time (parts written as they come)
        # scaled to every chunk, and streaming every part into the final table
        per_chunk = m["wall"] / m["chunks"]
        return (m["startup"] + per_chunk * m["n_chunks"] + m["finish"] / m["chunks"] *
                m["n_chunks"]) / 60

    for name, runs in got.items():
        m = {key: statistics.median(run[key] for run in runs) for key in runs[0]}
        per = {key: m[key] / m["rows"] * 1e6 for key in ("wall", "write", "finish", "cpu")}
        total = statistics.median(minutes(run) for run in runs)
        ideal = (per["cpu"] * m["n"] / workers + per["finish"] * m["n"]) / 1e6 / 60
        print(f"   {name}: {per['wall']:6.1f} us/config wall ({per['write']:4.1f} of it "
              f"writing parts), start-up {m['startup']:.1f} s, final table "
              f"{per['finish']:4.1f} us/config; {m['n']:.0f} configurations in {total:.2f} min "
              f"wall (target <= {TARGET_MIN:g} min); CPU of all processes {per['cpu']:6.1f} "
              f"us/config: {ideal:.2f} min on {workers} idle cores")
    if base:
        for key in ("wall", "cpu"):
            ratios = [a[key] / b[key] for a, b in zip(got["this"], got["base"], strict=True)]
            print(f"   ratio this / base, chunks' {key}: {statistics.median(ratios):.3f} "
                  f"(rounds: {', '.join(f'{x:.3f}' for x in ratios)})")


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
    parser.add_argument("--project", action="store_true",
                        help="part 4 only: the 10^6 projection (with --base: against it)")
    parser.add_argument("--chunks", type=int, default=12, help="chunks of --project")
    args = parser.parse_args()
    if args.worker == "pool":
        print(json.dumps(pool_stretch(args.levels, args.chunk, args.chunks, args.workers)))
        return
    if args.worker:
        serve(args.worker, args.levels, args.chunk, args.start)
        return
    if args.project:
        project(args.base, args.levels, args.chunk, args.chunks, args.workers, args.rounds)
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
