"""Benchmark of the compiled Newton (issue #10): Newton alone, and cold solves of 5..40 actuators.

Run: python bench/bench_actuators.py [--n 40] [--sizes 5 10 20 40] [--newton 100]

1. Newton alone: the Newton calls the search makes in ``--newton`` cold solves of the
   paper robot (random physical voltages over the ratings, recorded on the reference
   path), replayed on the compiled and the pure-Python path, interleaved; per-call
   process-time median and mean and the ratio compiled / reference.
2. Cold solves of robots of 5..40 actuators (the paper's five segments repeated,
   ``Robot.with_segments``), random voltages over each actuator's rating, ``--n`` per
   size, the two paths interleaved: median and mean per solve, Newton calls per solve,
   residual evaluations per solve on the reference path (the compiled one evaluates
   inside the kernel: a Jacobian costs 3 there instead of n), and the ratios; bounded
   fallbacks (``_beam.solve_bounded``) per solve, and scipy ``least_squares`` calls per
   solve on each path (the compiled path runs its fallback in ``_kernel.bounded_trf``
   and scipy only where that kernel cannot go on).

``--breakdown``: where the compiled cold solves of ``--compare-size`` actuators spend
their time (``--n`` sets): the parts the solve calls wrapped and timed (the QP
proposal, Newton's kernel and the Python around it, the bounded fallback, the checks,
the repairs, the result), per solve, with Newton's calls, iterations and how many of
them ran out of iterations.

``--compare DIR``: the cold solves of ``--compare-size`` actuators (40) timed on
another checkout of the package too (its ``DIR/src``, e.g. an unchanged main:
``git worktree add --detach /tmp/base main``), compiled, in a child process that solves
the same voltage sets one at a time, interleaved with this checkout's solves of them
(``--n`` sets, ``--repeat`` rounds): medians and means of both and their ratios, and
whether both certified each set.

Times are process CPU times; absolute figures drift with the machine's load, the
ratios of the same run much less. Before timing, one bounded fallback loads the
compiled kernels from numba's disk cache (~0.07 s, which counted as the first size's
fallback before: +0.5 ms on the 5-actuator mean).

Measured (``--newton 0 --n 30``, 2 busy cores, this script on main at 59318a0 and on the
bounded branch, interleaved twice), compiled median / mean ms, scipy calls per solve:
40 actuators 7.99 / 18.8 and 8.06 / 18.7, 0.90 on main; 7.69 / 12.2 and 7.79 / 12.4,
0 on the branch (median 0.96x, mean 0.65x; ratio to the reference path 0.095 -> 0.092
median, 0.105 -> 0.067 mean). 20 actuators 3.27 / 13.3 -> 3.39 / 4.9 (mean 0.37x).
All 30 certified per size on both. Issue #10's 5 ms median at 40 actuators is not met:
of a 7.9 ms solve the compiled Newton is 19 %, the fallback ~4 %; the rest is the QP
proposal, the zero-gravity rest start and the checks.

Measured on the actuators2 branch (2 cores, load 4-7, so the absolute figures are
inflated; ``--breakdown --n 30``): of a 13.7 ms mean 40-actuator solve, the QP proposal
31 %, Newton 27 % (the kernel 18 %: 8.8 calls per solve, 9.7 iterations per call, 20
of 263 calls run all 40 iterations without converging, 31 % of the iterations; a
Jacobian is 3 residual evaluations whatever n), the bounded fallback 10 % (0.73 per
solve, its kernel 6.5 %), the checks 11 %, normalize and repairs 9 %, the result 4 %.
``--compare`` against main at 719b6d6, both ways round (parent / child bias a few per
cent), 40 sets x 3, two seeds: median 0.97-1.00, mean 0.98-1.02, 120/120 certified on
both: unchanged within the noise (the branch's cut, the Python around the Newton
kernel, is a few per cent of Newton's 27 %). What is left in Newton: the calls that run
out of iterations stall (a residual that no longer falls, forced line-search steps);
a stall rule (stop when the best residual has not fallen below 0.9 of its value 8
iterations before) fires on all 46 such calls of the regression set, its gaits and
these solves and stops no call that converges, but it also ends 31 calls that end in
StepRejected as NoConvergence earlier, which the search treats differently, and a
failure's last iterate is what the search repairs from where no fallback follows: a
search decision, not a kernel one.

Measured on the s17cold branch (``--compare /tmp/base_s17cold --n 30 --repeat 3``,
against main at dfc5122, 2 cores at load ~4.5): 40 actuators median 4.73 against
8.93 ms (0.530), mean 5.67 against 12.40 (0.457), 90/90 certified on both. The first
QP's elements are now at most a fifth of the longest uniform stretch (``_qp.
element_size``: 20 mm, five per actuator, not 80 mm), so its flats are flats, not touch
points widened one Newton solve at a time. ``--breakdown --n 30``: 5.74 ms mean, the
QP proposal 23 % (201 nodes), Newton 24 % (2.87 calls per solve, was 6.77; 7.7
iterations per call, 3 of 86 calls out of iterations), the fallback 4 % (0.10 per
solve, was 0.50), the checks 10 % (2.43, was 4.93), the result 9 %.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from piezocrawl import _beam, load_robot, solve


def random_voltages(robot, n_sets: int, rng) -> np.ndarray:
    """Physical voltages uniform over each actuator's rating."""
    k = robot.n_actuators
    lo = np.array([robot.actuator_type(i).voltage_min for i in range(k)])
    hi = np.array([robot.actuator_type(i).voltage_max for i in range(k)])
    return lo + (hi - lo) * rng.random((n_sets, k))


class Counter:
    """Counts calls of a ``_beam`` function while installed (a wrapper, removed after)."""

    def __init__(self, name: str):
        self.name, self.calls, self.real = name, 0, getattr(_beam, name)

    def __enter__(self):
        def counted(*args, **kw):
            self.calls += 1
            return self.real(*args, **kw)

        setattr(_beam, self.name, counted)
        return self

    def __exit__(self, *exc):
        setattr(_beam, self.name, self.real)


def newton_calls(robot, volts) -> list:
    """(table, features, keywords) of every Newton call of cold solves, on the reference."""
    calls = []
    real = _beam.newton

    def record(tab, features, **kw):
        calls.append((tab, list(features), kw))
        return real(tab, features, **kw)

    previous = _beam.set_compiled(False)
    _beam.newton = record
    try:
        for v in volts:
            solve(robot, v, raise_on_failure=False)
    finally:
        _beam.newton = real
        _beam.set_compiled(previous)
    return calls


def time_newton(calls, compiled: bool) -> np.ndarray:
    previous = _beam.set_compiled(compiled)
    out = np.empty(len(calls))
    try:
        for i, (tab, feats, kw) in enumerate(calls):
            t0 = time.process_time()
            for _ in range(5):  # process_time ticks are ~1 us: five calls per reading
                try:
                    _beam.newton(tab, feats, **kw)
                except _beam.NewtonFailure:
                    pass
            out[i] = (time.process_time() - t0) / 5
    finally:
        _beam.set_compiled(previous)
    return out


def newton_bench(n_solves: int, rng) -> None:
    robot = load_robot("paper")
    calls = newton_calls(robot, random_voltages(robot, n_solves, rng))
    time_newton(calls[:5], True)  # compile / load the cache
    ref, comp = [], []
    for _ in range(2):  # interleaved rounds
        ref.append(time_newton(calls, False))
        comp.append(time_newton(calls, True))
    r, c = np.concatenate(ref) * 1e6, np.concatenate(comp) * 1e6
    print(f"Newton alone, paper robot ({len(calls)} calls from {n_solves} cold solves):")
    print(
        f"  reference median {np.median(r):7.1f} us, mean {np.mean(r):7.1f} us\n"
        f"  compiled  median {np.median(c):7.1f} us, mean {np.mean(c):7.1f} us\n"
        f"  ratio compiled/reference: median {np.median(c) / np.median(r):.3f}, "
        f"mean {np.mean(c) / np.mean(r):.3f}"
    )


class ScipyCounter(Counter):
    """Counts calls of scipy's ``least_squares`` (the bounded fallback's, where it runs)."""

    def __init__(self):
        import scipy.optimize

        self.module, self.name, self.calls = scipy.optimize, "least_squares", 0
        self.real = scipy.optimize.least_squares

    def __enter__(self):
        def counted(*args, **kw):
            self.calls += 1
            return self.real(*args, **kw)

        setattr(self.module, self.name, counted)
        return self

    def __exit__(self, *exc):
        setattr(self.module, self.name, self.real)


def solve_once(robot, v, compiled: bool):
    previous = _beam.set_compiled(compiled)
    try:
        with Counter("newton") as nc, Counter("residuals") as rc:
            with Counter("solve_bounded") as bc, ScipyCounter() as sc:
                t0 = time.process_time()
                eq = solve(robot, v, raise_on_failure=False)
                elapsed = time.process_time() - t0
    finally:
        _beam.set_compiled(previous)
    return elapsed, nc.calls, rc.calls, eq.success, bc.calls, sc.calls


def actuator_bench(sizes, n_sets: int, rng) -> None:
    paper = load_robot("paper")
    print(f"\nCold solves, random voltages over the ratings, {n_sets} per size:")
    print(
        "  n  | reference median/mean ms | compiled median/mean ms | ratio median/mean"
        " | Newton calls | residual evals (ref) | certified c/r | fallbacks | scipy c/r"
    )
    for n in sizes:
        robot = paper.with_segments([i % 5 for i in range(n)], name=f"paper-{n}")
        volts = random_voltages(robot, n_sets, rng)
        solve_once(robot, volts[0], True)
        rows = {True: [], False: []}
        for v in volts:
            for compiled in (False, True):
                rows[compiled].append(solve_once(robot, v, compiled))
        ref, comp = np.array(rows[False]), np.array(rows[True])
        tr, tc = ref[:, 0] * 1e3, comp[:, 0] * 1e3
        print(
            f"  {n:2d} | {np.median(tr):8.2f} / {np.mean(tr):8.2f}       "
            f"| {np.median(tc):8.2f} / {np.mean(tc):8.2f}      "
            f"| {np.median(tc) / np.median(tr):.3f} / {np.mean(tc) / np.mean(tr):.3f}"
            f"     | {np.mean(comp[:, 1]):6.1f}       | {np.mean(ref[:, 2]):8.0f}"
            f"             | {int(comp[:, 3].sum())}/{int(ref[:, 3].sum())}"
            f"         | {np.mean(comp[:, 4]):5.2f}     | {np.mean(comp[:, 5]):.2f}/"
            f"{np.mean(ref[:, 5]):.2f}"
        )


def load_kernels() -> None:
    """One bounded fallback (a curled strip flat from its left end, its lift-off edge
    2 cm off), so that loading its kernels is not timed as a solve."""
    tab = _beam.PieceTable.build([-0.25, 0.25], [0.01], [0.8], [0.04], [], 9.8)
    _beam.solve_bounded(tab, [_beam.Feature(_beam.FLAT, -0.25, 0.03)], scale=0.008)


CHILD = """
import sys, time, warnings
import numpy as np
warnings.simplefilter("ignore")
from piezocrawl import load_robot, solve
n = int(sys.argv[1])
robot = load_robot("paper").with_segments([i % 5 for i in range(n)], name=f"paper-{n}")
solve(robot, [10.0] * n, raise_on_failure=False)
print("ready", flush=True)
for line in sys.stdin:
    v = np.array([float(x) for x in line.split()])
    t0 = time.process_time()
    eq = solve(robot, v, raise_on_failure=False)
    print(repr(time.process_time() - t0), int(eq.success), flush=True)
"""
"""Cold solves on another checkout (``--compare``): one voltage set a line in, its
process time and success out."""


def compare_bench(other: str, n: int, n_sets: int, repeat: int, rng) -> None:
    """Cold solves of ``n`` actuators here and on ``other`` (a child), interleaved."""
    import os
    import subprocess
    import sys

    robot = load_robot("paper").with_segments([i % 5 for i in range(n)], name=f"paper-{n}")
    volts = random_voltages(robot, n_sets, rng)
    env = dict(os.environ, PYTHONPATH=os.path.join(other, "src"))
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(n)],
        env=env,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    mine, theirs, ok = [], [], [0, 0]
    try:
        child.stdout.readline()
        solve(robot, volts[0], raise_on_failure=False)
        for _ in range(repeat):
            for v in volts:
                t0 = time.process_time()
                eq = solve(robot, v, raise_on_failure=False)
                mine.append(time.process_time() - t0)
                ok[0] += eq.success
                child.stdin.write(" ".join(repr(float(x)) for x in v) + "\n")
                child.stdin.flush()
                t, success = child.stdout.readline().split()
                theirs.append(float(t))
                ok[1] += int(success)
    finally:
        child.stdin.close()
        child.wait()
    a, b = np.array(mine) * 1e3, np.array(theirs) * 1e3
    print(
        f"\n{n} actuators, cold, compiled, interleaved with {other} ({n_sets} sets x {repeat}):"
        f"\n  this checkout median {np.median(a):.2f} ms, mean {np.mean(a):.2f} ms;"
        f" other median {np.median(b):.2f} ms, mean {np.mean(b):.2f} ms"
        f"\n  ratio median {np.median(a) / np.median(b):.3f}, mean {np.mean(a) / np.mean(b):.3f};"
        f" certified {ok[0]}/{len(a)} and {ok[1]}/{len(b)}"
    )


def breakdown(n: int, n_sets: int, rng) -> None:
    """Print where cold solves of ``n`` actuators spend their time (``--breakdown``)."""
    from collections import defaultdict

    from piezocrawl import _kernel, _search, solver

    robot = load_robot("paper").with_segments([i % 5 for i in range(n)], name=f"paper-{n}")
    volts = random_voltages(robot, n_sets, rng)
    solve(robot, volts[0], raise_on_failure=False)
    spent, calls, newton_out = defaultdict(float), defaultdict(int), []
    wrapped = [
        (solver, "_proposal", "QP proposal (solver._proposal)"),  # private-ok: a bench probe
        (_kernel, "newton_packed", "Newton, compiled kernel"),
        (_beam, "newton", "Newton, all (kernel and Python)"),
        (_kernel, "bounded_trf", "bounded fallback, kernel"),
        (_beam, "solve_bounded", "bounded fallback, all (with its polish)"),
        (_search, "check", "checks (_topology.check)"),
        (_kernel, "shape_pieces", "  of which shape_pieces (kernel)"),
        (_search, "normalize", "normalize"),
        (_search, "repairs", "repairs"),
        (_search, "speculative_repairs", "speculative repairs"),
        (solver, "_result", "result (solver._result)"),  # private-ok: a bench probe
    ]
    originals = [(mod, name, getattr(mod, name)) for mod, name, _ in wrapped]

    def timed(real, key):
        def call(*args, **kw):
            t0 = time.process_time()
            try:
                out = real(*args, **kw)
            finally:
                spent[key] += time.process_time() - t0
                calls[key] += 1
            if real is originals[1][2]:
                newton_out.append((out[0], out[1]))
            return out

        return call

    for (mod, name, key), (_, _, real) in zip(wrapped, originals, strict=True):
        setattr(mod, name, timed(real, key))
    try:
        total = 0.0
        for v in volts:
            t0 = time.process_time()
            solve(robot, v, raise_on_failure=False)
            total += time.process_time() - t0
    finally:
        for mod, name, real in originals:
            setattr(mod, name, real)
    per = 1e3 / n_sets
    print(f"\n{n} actuators, cold, compiled: {total * per:.2f} ms per solve (mean, wrapped)")
    for _, _, key in wrapped:
        share = spent[key] / total
        print(
            f"  {key:42s} {spent[key] * per:7.3f} ms {share:6.1%}  {calls[key] / n_sets:5.2f} calls"
        )
    status = np.array([s for s, _ in newton_out])
    its = np.array([i for _, i in newton_out])
    budget = status == _kernel.BUDGET
    print(
        f"  Newton: {its.mean():.1f} iterations per call; {budget.sum()} of {its.size} calls "
        f"ran out of iterations, {its[budget].sum() / its.sum():.0%} of all iterations; "
        "a Jacobian costs 3 residual evaluations (coloured), whatever n"
    )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=40, help="cold solves per size")
    parser.add_argument("--sizes", type=int, nargs="+", default=[5, 10, 20, 40])
    parser.add_argument("--newton", type=int, default=100, help="solves whose Newton calls")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--compare", metavar="DIR", help="checkout to time beside this one")
    parser.add_argument("--compare-size", type=int, default=40)
    parser.add_argument("--repeat", type=int, default=2, help="rounds of --compare")
    parser.add_argument("--breakdown", action="store_true", help="where the time goes")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    load_kernels()
    if args.breakdown:
        breakdown(args.compare_size, args.n, rng)
        return
    if args.compare:
        compare_bench(args.compare, args.compare_size, args.n, args.repeat, rng)
        return
    if args.newton:
        newton_bench(args.newton, rng)
    if args.n:
        actuator_bench(args.sizes, args.n, rng)


if __name__ == "__main__":
    main()
