"""Benchmark of the solves where a warm start's contact layout changes (issue #10).

Run: python bench/bench_layout.py [--repeat 7] [--compare DIR]. The paper robot's
Coulomb gait cycle (forward, mu 0.3, 4 steps x 20 substeps: bench_gait.py's) is run
once with a spy on the solver: every solve whose warm starts all misfit on the lean
path (``solver._run_converted`` called with NOT_FITTED: the search's solves) is kept
with its voltages and warm starts. Each is then solved again through
``solver._run`` (the lean try included, as the gait calls it), and the process time
of all of them is taken ``--repeat`` times; the median is printed per solve, with the
topologies tried. ``--compare DIR``: the same, on another checkout (its ``DIR/src``,
e.g. ``git worktree add --detach /tmp/base main``) in a child process, interleaved run
by run, printed as a ratio (per solve, and the cycle's total where the checkouts
search in different numbers of solves); where they search in the same solves, both
must certify the same topologies.

Measured on the layout branch against main at 8b20515 (load 3-5 on 2 cores, 11
interleaved runs each): 1079 against 1638 us a layout change (0.659) and 1200 against
1617 us (0.742), the same 18 certified topologies and 47 topologies tried. Where a
change's time goes on the branch (process time, wrapped): the lean tries of the two
warm starts ~24 %, the warm start's two rounds ~38 % (the repairs and every dip of
the first in Python ~13 %, the second round's kernel ~11 %), the QP ~10 %, its first
round on the lean path ~8 %, the resumed search ~5 %, the rest (voltages, problem,
starts) ~10 %.

Measured on the gait21 branch against int20 at 901efbf (load ~4, 9 interleaved runs):
16 layout changes against 18 (a flat predicted past itself is now a touch point,
``_problem.extrapolate``: two solves keep the predicted layout on the lean path, ~0.2 ms
each), topologies tried 42 against 47; the cycle's layout changes 29.4 against 30.9 ms
(0.950; 0.964 with the two predicted solves added back), 1838 against 1719 us each
(the two that left were among the cheaper searches).

Measured on the warm27 branch against b6799c8 (2026-12-24, load ~7, 9 interleaved runs):
537 against 561 us a layout change (0.956), the same 16 certified topologies, 42
topologies tried on both. Of what changed (a lone warm start's lean try has the
search's Newton budget) one of the 16 gains, whose Newton converges in 13 iterations
and is no longer solved twice; most of the 0.956 is within this machine's scatter.
"""

from __future__ import annotations

import argparse
import ast
import os
import subprocess
import sys
import time
import warnings

import numpy as np

CHILD = r"""
import sys, time, warnings
sys.path.insert(0, BENCH)
import bench_layout
warnings.simplefilter("ignore", RuntimeWarning)
cases = bench_layout.layout_changes()
print(repr(bench_layout.topologies(cases)), flush=True)
for line in sys.stdin:
    print(repr(bench_layout.timed(cases)), flush=True)
""".replace("BENCH", repr(os.path.dirname(os.path.abspath(__file__))))
"""This file's :func:`timed` in a child process on another checkout: it prints the
certified topologies, then one time per line it reads."""


def layout_changes() -> list:
    """(prepared, voltages, warm starts) of every search's solve of the gait cycle."""
    from piezocrawl import load_robot, solver
    from piezocrawl._beam import NOT_FITTED
    from piezocrawl.gait import paper_gait, simulate_gait

    cases = []
    real = solver._run_converted

    def spy(prepared, kappa, v_phys, v_model, initial, *args):
        if args[3] is NOT_FITTED:  # lean (mesh_size, raise_on_failure, level, lean, ...)
            cases.append((prepared, v_phys.copy(), initial))
        return real(prepared, kappa, v_phys, v_model, initial, *args)

    robot = load_robot("paper")
    solver._run_converted = spy
    try:
        simulate_gait(robot, paper_gait(robot, "forward"), mode="coulomb", mu=0.3, cycles=1,
                      substeps=20, tolerance=None)
    finally:
        solver._run_converted = real
    return cases


def _solve(case):
    from piezocrawl import solver

    prepared, v, initial = case
    return solver._run(prepared, (v.copy(), None, False), initial, None, True)


def topologies(cases) -> list:
    """Each case's certified topology (kinds and positions to 0.1 nm) and topologies tried."""
    out = []
    for case in cases:
        eq = _solve(case)
        out.append(([(str(f.kind), round(f.a, 10), round(f.b, 10)) for f in eq.topology],
                    eq.topologies_tried))
    return out


def timed(cases) -> float:
    """Process time of solving every case once, s."""
    t0 = time.process_time()
    for case in cases:
        _solve(case)
    return time.process_time() - t0


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--compare", metavar="DIR", help="checkout to time beside this one")
    args = parser.parse_args()
    warnings.simplefilter("ignore", RuntimeWarning)
    cases = layout_changes()
    mine = topologies(cases)
    child = None
    if args.compare:
        env = dict(os.environ, PYTHONPATH=os.path.join(args.compare, "src"))
        child = subprocess.Popen([sys.executable, "-c", CHILD], env=env, stdin=subprocess.PIPE,
                                 stdout=subprocess.PIPE, text=True)
        theirs = ast.literal_eval(child.stdout.readline())
        if len(mine) == len(theirs):
            same = sum(a[0] == b[0] for a, b in zip(mine, theirs, strict=True))
            print(f"{len(cases)} layout changes; the same certified topology in {same}; "
                  f"topologies tried {sum(t for _, t in mine)} against "
                  f"{sum(t for _, t in theirs)}")
        else:  # another start (e.g. a better prediction) makes fewer solves search
            print(f"{len(mine)} layout changes here against {len(theirs)} there (the cycle's "
                  f"totals compared); topologies tried {sum(t for _, t in mine)} against "
                  f"{sum(t for _, t in theirs)}")
    times, other = [], []
    try:
        for _ in range(args.repeat):
            times.append(timed(cases))
            if child is not None:
                child.stdin.write("go\n")
                child.stdin.flush()
                other.append(float(child.stdout.readline()))
    finally:
        if child is not None:
            child.stdin.close()
            child.wait()
    per = float(np.median(times)) / len(cases) * 1e6
    print(f"layout changes of one Coulomb gait cycle (paper robot, 4 x 20): {len(cases)} "
          f"solves, {per:.0f} us each (median of {args.repeat})")
    if other:
        theirs_per = float(np.median(other)) / len(theirs) * 1e6
        print(f"  interleaved with {args.compare}: {per:.0f} us against {theirs_per:.0f} us "
              f"each, ratio {per / theirs_per:.3f}; a cycle's layout changes "
              f"{np.median(times) * 1e3:.1f} against {np.median(other) * 1e3:.1f} ms, ratio "
              f"{np.median(times) / np.median(other):.3f}")


if __name__ == "__main__":
    main()
