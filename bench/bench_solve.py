"""The issue #10 target table: the solver's figures beside the same run's reference.

Run: python bench/bench_solve.py [--n 200]. Measures, on the paper robot (process CPU
time, so the other processes on the machine count less):

- cold solves of random physical voltages over the ratings (each actuator 30 % zero,
  a fifth of the sets scaled to a few volts, a third with end masses of 2-15 g):
  median and p90;
- warm-started solves along a continuation (V3 ramped from 0 to 1000 V with V2 = V4 =
  0.3 V3, each solve warm-started from the ones before, :func:`solve_many`): median;
- one Coulomb gait cycle, 4 steps x 20 substeps (bench/bench_gait.py has its
  breakdown);
- the projected time of a 10^6-configuration :func:`~piezocrawl.sweep.sweep` on two
  cores: CPU time per configuration of stretches of the serpentine walk through a
  16^5 grid over the ratings (1,048,576 configurations), times 10^6 over two
  processes (chunks are independent, so two cores divide it; bench/bench_sweep.py
  measures real two-worker wall times).

Then it runs itself in a subprocess with ``PIEZOCRAWL_PURE_PYTHON=1`` (the reference
path: the pure-Python kernel instead of the compiled one, where there is one) and
prints each figure beside the reference's, their ratio and the issue's target. The
default takes well under a minute; ``--n`` sets the sample sizes.

``--stages`` prints where a warm-started solve of the ramp goes when its start fits
(the lean path of :func:`piezocrawl.solver.Prepared.solve`, from the continuation's
predicted topology): each stage timed on its own, repeated, medians over the ramp's
steps (the lean path without a Problem, :mod:`piezocrawl._lean`). The stages sum to
less than the whole solve: the calls between them are not in any row, and a stage
timed alone in a loop runs from warm caches (bench/warm_lines.py times them in
place, in the solve's own order).

``--base SRC`` measures the cold and warm medians (the warm ones through
:func:`solve_many` and through ``Prepared.solve``) of this checkout and of the package
at ``SRC`` (e.g. the ``src`` of a worktree of the unchanged main, put on
``PYTHONPATH``): one worker process each, asked in turn for a batch (``--n`` cold
solves and two ramps of ``--n`` warm-started ones), ``--rounds`` times, and prints the
median of the rounds' ratios (absolute times drift with the machine's load; the
ratio of back-to-back batches much less).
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

from piezocrawl import load_robot, solve
from piezocrawl.solver import iter_solutions
from piezocrawl.sweep import serpentine_order, sweep

PURE_PYTHON_ENV = "PIEZOCRAWL_PURE_PYTHON"
GRID_LEVELS = 16
"""Levels per actuator of the 10^6 grid (16^5 = 1,048,576 configurations)."""
TARGETS = {
    "cold median": ("ms", 0.3),
    "cold p90": ("ms", 1.0),
    "warm-started median": ("ms", 0.05),
    "gait cycle (4 x 20, Coulomb)": ("ms", 20.0),
    "10^6 sweep on 2 cores": ("min", 5.0),
}


def random_sets(robot, n: int, rng: np.random.Generator):
    """(voltages, masses) pairs over the ratings: zeros, small voltages, end masses."""
    lo = np.array([robot.actuator_type(k).voltage_min for k in range(robot.n_actuators)])
    hi = np.array([robot.actuator_type(k).voltage_max for k in range(robot.n_actuators)])
    half = robot.total_length / 2
    out = []
    for _ in range(n):
        v = rng.uniform(lo, hi)
        v[rng.random(v.size) < 0.3] = 0.0
        if rng.random() < 0.2:
            v *= rng.uniform(0.5, 5.0) / max(np.max(np.abs(v)), 1.0)
        masses = []
        if rng.random() < 1 / 3:
            masses = [(-half, rng.uniform(0.002, 0.015)), (half, rng.uniform(0.002, 0.015))]
        out.append((v, masses))
    return out


def cold_times(robot, sets) -> np.ndarray:
    times = []
    for v, masses in sets:
        t0 = time.process_time()
        solve(robot, v, masses=masses, raise_on_failure=False)
        times.append(time.process_time() - t0)
    return np.array(times)


def warm_times(robot, n: int) -> np.ndarray:
    v3 = np.linspace(0.0, 1000.0, n)  # V2 = V4 = 0.3 V3 stays within their 360 V
    ramp = np.column_stack([np.full(n, 300.0), 0.3 * v3, v3, 0.3 * v3, np.zeros(n)])
    times = []
    t0 = time.process_time()
    for _ in iter_solutions(robot, ramp):
        t1 = time.process_time()
        times.append(t1 - t0)
        t0 = t1
    return np.array(times[1:])  # the first solve of the ramp is a cold one


def prepared_times(robot, n: int) -> np.ndarray:
    """:func:`warm_times`' ramp through ``Prepared.solve``, each solve warm-started
    from :func:`~piezocrawl.solver.warm_start` of the two before (the explorer's and
    a caller's own loop): process time of each solve alone."""
    from piezocrawl.solver import Prepared, warm_start

    v3 = np.linspace(0.0, 1000.0, n)
    ramp = np.column_stack([np.full(n, 300.0), 0.3 * v3, v3, 0.3 * v3, np.zeros(n)])
    prepared = Prepared(robot)
    older = prev = None
    times = []
    for v in ramp:
        initial = warm_start(older, prev)
        t0 = time.process_time()
        eq = prepared.solve(v, initial=initial)
        times.append(time.process_time() - t0)
        older, prev = prev, eq
    return np.array(times[1:])


def gait_cycle_time(robot, repeat: int) -> float:
    from piezocrawl.gait import paper_gait, simulate_gait

    gait = paper_gait(robot, "forward")
    # untimed: a process's first cycle loads the friction kernels (~70 ms from the cache)
    simulate_gait(robot, gait, cycles=1, substeps=20, tolerance=None)
    times = []
    for _ in range(repeat):
        t0 = time.process_time()
        simulate_gait(robot, gait, cycles=1, substeps=20, tolerance=None)
        times.append(time.process_time() - t0)
    return float(np.median(times))


def sweep_projection(robot, n: int, rng: np.random.Generator) -> float:
    """Minutes for 10^6 configurations on two cores (see the module docstring)."""
    axes = [
        np.linspace(
            robot.actuator_type(k).voltage_min, robot.actuator_type(k).voltage_max, GRID_LEVELS
        )
        for k in range(robot.n_actuators)
    ]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))
    walk = grid[serpentine_order(grid)]
    # untimed: a process's first sweep compiles or loads its read-out kernel (~8 s
    # compiling on a cold numba cache), which a 10^6 sweep pays once, not per row
    sweep(robot, walk[:4], order="given")
    per = []
    for start in rng.integers(0, len(walk) - n, 2):
        t0 = time.process_time()
        sweep(robot, walk[start : start + n], order="given")
        per.append((time.process_time() - t0) / n)
    return float(np.mean(per)) * 1e6 / 2 / 60


def measure(n: int) -> dict[str, float]:
    warnings.simplefilter("ignore", RuntimeWarning)
    robot = load_robot("paper")
    rng = np.random.default_rng(0)
    solve(robot, [300, 300, 1000, 300, 300])  # imports, caches, compilation
    cold = cold_times(robot, random_sets(robot, n, rng)) * 1e3
    warm = warm_times(robot, n) * 1e3
    return {
        "cold median": float(np.median(cold)),
        "cold p90": float(np.percentile(cold, 90)),
        "warm-started median": float(np.median(warm)),
        "gait cycle (4 x 20, Coulomb)": gait_cycle_time(robot, 3) * 1e3,
        "10^6 sweep on 2 cores": sweep_projection(robot, max(n // 2, 50), rng),
    }


def measure_solves(n: int) -> dict[str, float]:
    """The cold and warm-started medians only (what ``--base`` compares)."""
    warnings.simplefilter("ignore", RuntimeWarning)
    robot = load_robot("paper")
    solve(robot, [300, 300, 1000, 300, 300])
    cold = cold_times(robot, random_sets(robot, n, np.random.default_rng(0))) * 1e3
    return {
        "cold median": float(np.median(cold)),
        "warm-started median": float(np.median(warm_times(robot, n) * 1e3)),
    }


INSIDE = "  inside: "
"""Rows that time part of another row (not summed): the kernels without their wrappers."""


def warm_stages(n: int, repeat: int = 40) -> dict[str, float]:
    """Microseconds per stage of a warm-started ramp solve whose first start fits."""
    from piezocrawl import solver
    from piezocrawl._beam import NOT_FITTED, certified_rows, packed_topology
    from piezocrawl._lean import LeanLoads, lean_result, lean_start, lean_voltages
    from piezocrawl._lean import _answer as lean_answer
    from piezocrawl._voltages import voltage_map
    from piezocrawl.equilibrium import BALANCE_TOLERANCE, _lazy_fields

    robot = load_robot("paper")
    prepared = solver.Prepared(robot)
    lean = LeanLoads(robot, prepared.loads)
    v3 = np.linspace(0.0, 1000.0, n)
    ramp = np.column_stack([np.full(n, 300.0), 0.3 * v3, v3, 0.3 * v3, np.zeros(n)])
    eqs = list(solver.iter_solutions(robot, ramp))
    rows: dict[str, list[float]] = {}
    lean_args = {"max_iter": solver.LEAN_NEWTON_ITERATIONS, "balance": BALANCE_TOLERANCE}

    def timed(name, call):
        t0 = time.process_time()
        for _ in range(repeat):
            out = call()
        rows.setdefault(name, []).append((time.process_time() - t0) / repeat * 1e6)
        return out

    def step(older, prev, v):
        initial = timed(
            "next start (warm_start), outside the solve", lambda: solver.warm_start(older, prev)
        )
        v_phys = timed("voltages as an array (lean_voltages)", lambda: lean_voltages(v))
        timed(f"{INSIDE}in solve_many instead, a row of its batch", lambda: per_row(v))
        first = timed("the first start that fits (lean_start)",
                      lambda: lean_start(lean, v_phys, initial))
        if not isinstance(initial[0], list) or first is not initial[0]:
            return  # no predicted topology: not this table's case
        eq = lean_result(lean, v_phys, False, first, **lean_args)
        if eq is None or eq is NOT_FITTED:
            return  # a layout change (the search) or not the common case
        timed("lean_result: voltages, Newton, check, certificate, result",
              lambda: lean_result(lean, v_phys, False, first, **lean_args))
        feats = list(first)
        x0, x1, scale = lean.x0, lean.x1, lean.moment_scale
        packed = timed(f"{INSIDE}topology packed (_beam.packed_topology)",
                       lambda: packed_topology(feats, x0, x1, lean_args["max_iter"], scale))
        ints, floats, params, slots = packed
        from piezocrawl import _lean_call as call

        args = (lean.template, v_phys, lean.voltage_data, False, ints, floats, params,
                lean.certificate)
        res = timed(f"{INSIDE}its kernel alone (_lean_call.solve_lean_one)",
                    lambda: call.solve_lean_one(*args))
        one = call.solve_lean_one
        overload = one.overloads[one.signatures[0]].entry_point
        timed(f"{INSIDE}  the kernel without numba's dispatch", lambda: overload(*args))
        eq = timed(f"{INSIDE}its array read, features, result (_lean._answer)",
                   lambda: lean_answer(lean, call, res, v_phys, feats, slots,
                                       lean_args["balance"]))
        timed(f"{INSIDE}contacts etc. on first access",
              lambda: _lazy_fields(*certified_rows(*eq._lazy)))
        timed("whole Prepared.solve", lambda: prepared.solve(v, initial=initial))
        timed("whole solve()", lambda: solve(robot, v, initial=initial))

    vm = voltage_map(robot)

    def per_row(v):
        """What iter_solutions spends per row on its voltages: its share of the batch
        conversion of the ramp, and the row's copies the result keeps."""
        batch = vm.convert_rows(ramp, False)
        return [(v.copy(), batch[1][k], batch[2][k].copy()) for k in range(len(ramp))]

    for k in range(2, n, max(n // 25, 1)):
        step(eqs[k - 2], eqs[k - 1], ramp[k])
    for name, times in rows.items():  # the batch row timed the whole ramp: per row
        if name.endswith("a row of its batch"):
            rows[name] = [t / len(ramp) for t in times]
    return {name: float(np.median(t)) for name, t in rows.items()}


def print_stages(n: int) -> None:
    stages = warm_stages(n)
    whole = stages["whole Prepared.solve"]
    print("where a warm-started solve goes (lean path, paper ramp, medians over its steps)")
    parts = 0.0
    for name, us in stages.items():
        counted = not name.startswith(("whole", INSIDE)) and "outside" not in name
        share = f"{100 * us / whole:5.1f} %" if counted else ""
        parts += us if counted else 0.0
        print(f"  {name:52s} {us:7.1f} us {share}")
    rest = "the rest: the calls between them"
    print(f"  {'sum of the stages':52s} {parts:7.1f} us ({rest})")


def compare_with(base: str, n: int, rounds: int = 12) -> None:
    """This checkout against the package at ``base``: one worker process each, kept
    alive, asked in turn (the order swapped every round) for a batch of cold solves
    and a warm-started ramp; each round's ratio is this / base from back-to-back
    batches, so the machine's drift cancels; medians over the rounds."""
    here_src = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "src")
    workers = {}
    for name, src in (("base", base), ("this", here_src)):
        workers[name] = subprocess.Popen(
            [sys.executable, __file__, "--n", str(n), "--worker"],
            env=dict(os.environ, PYTHONPATH=src),
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
    ratios: dict[str, list[float]] = {
        "cold median": [], "warm-started median": [], "warm Prepared.solve median": []
    }
    medians: dict[str, dict[str, list[float]]] = {"this": {}, "base": {}}
    for r in range(rounds):
        got = {}
        for name in ("base", "this") if r % 2 == 0 else ("this", "base"):
            workers[name].stdin.write("go\n")
            workers[name].stdin.flush()
            got[name] = json.loads(workers[name].stdout.readline())
            for key, value in got[name].items():
                medians[name].setdefault(key, []).append(value)
        for key in ratios:
            ratios[key].append(got["this"][key] / got["base"][key])
    for w in workers.values():
        w.stdin.close()
        w.wait()
    print(f"this checkout against {base} ({rounds} rounds of back-to-back batches, n = {n})")
    for key, rs in ratios.items():
        this, ref = np.median(medians["this"][key]), np.median(medians["base"][key])
        print(
            f"  {key:26s} this {this:.3f} ms, base {ref:.3f} ms, ratio {np.median(rs):.3f} "
            f"(rounds' ratios p10 {np.percentile(rs, 10):.3f}, p90 {np.percentile(rs, 90):.3f})"
        )


def serve(n: int) -> None:
    """The worker of :func:`compare_with`: one line in, the medians of a batch out."""
    warnings.simplefilter("ignore", RuntimeWarning)
    robot = load_robot("paper")
    solve(robot, [300, 300, 1000, 300, 300])
    sets = random_sets(robot, n, np.random.default_rng(0))
    warm_times(robot, n)  # every kernel the ramp needs loaded before timing
    for _ in sys.stdin:
        cold = cold_times(robot, sets) * 1e3
        warm = warm_times(robot, n) * 1e3
        out = {"cold median": float(np.median(cold)), "warm-started median": float(np.median(warm)),
               "warm Prepared.solve median": float(np.median(prepared_times(robot, n) * 1e3))}
        print(json.dumps(out), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=200, help="solves per sample")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON only")
    parser.add_argument("--solves-json", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--stages", action="store_true", help="the warm solve's stages")
    parser.add_argument("--base", help="compare with the package at this src directory")
    parser.add_argument("--rounds", type=int, default=12, help="rounds of --base")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.json:
        print(json.dumps(measure(args.n)))
        return
    if args.solves_json:
        print(json.dumps(measure_solves(args.n)))
        return
    if args.stages:
        print_stages(args.n)
        return
    if args.worker:
        serve(args.n)
        return
    if args.base:
        compare_with(args.base, args.n, args.rounds)
        return
    env = dict(os.environ, **{PURE_PYTHON_ENV: "1"})
    here = measure(args.n)
    ref_run = subprocess.run(
        [sys.executable, __file__, "--n", str(args.n), "--json"],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    ref = json.loads(ref_run.stdout.strip().splitlines()[-1])
    print(f"paper robot, n = {args.n} per sample; reference: {PURE_PYTHON_ENV}=1 in a subprocess")
    print(f"{'figure':30s} {'this run':>10s} {'reference':>10s} {'ratio':>7s} {'target':>9s}  met")
    for name, (unit, target) in TARGETS.items():
        ratio = here[name] / ref[name]
        met = "yes" if here[name] <= target else "no"
        print(
            f"{name:30s} {here[name]:7.3f} {unit:3s}{ref[name]:7.3f} {unit:3s}{ratio:6.2f}  "
            f"{target:6g} {unit:3s} {met}"
        )


if __name__ == "__main__":
    main()
