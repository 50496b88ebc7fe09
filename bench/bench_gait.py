"""Benchmark of one Coulomb gait cycle: the paper's forward gait, 4 steps x 20 substeps.

Run: python bench/bench_gait.py [--repeat 5] [--compare DIR]. Paper robot, mu = 0.3,
one cycle with ``substeps=20, tolerance=None`` (exactly 20 substeps per step, plus the
bisections that place each friction event). Prints the process time per cycle (median
of the repeats) and where it goes: the solves (those that kept the warm start's contact
layout and those that changed it), the friction rule's increments (contact samples,
horizontal positions, stick-slip), within them the shape slips
(``friction_rules.shape_slips``, which builds each new shape's projection table in the
same pass), the horizontal positions alone, and the rest of the gait loop.
The breakdown wraps the functions the gait calls, so it adds a little overhead of its
own; the per-cycle total is measured without it. Target (issue #10): <= 20 ms.

``--compare DIR``: that cycle, and the default ramp over two cycles (:data:`CASES`),
timed on another checkout of the package (its ``DIR/src``, e.g. an unchanged main:
``git worktree add --detach /tmp/base main``) in a child process, interleaved with
this one's runs (absolute times drift with the machine's load), and printed as ratios,
with both checkouts' motion per cycle.

Measured on the actuators2 branch against main at 719b6d6 (2 busy cores, both ways
round, 7 runs each): the 4 x 20 cycle 0.85-0.89 of main, the default two-cycle ramp
0.87-0.89, the same motion per cycle to 12 digits; in the breakdown the friction
increments 51 -> 38 ms per cycle, of which the shape slips 25.5 -> 13 ms (compiled
projection kernels); the solves (~80 ms, the warm path's) and the rest of the loop
(~20 ms: the contact tracks of ``_motion``, the ramp's bookkeeping, the wrappers)
unchanged.

Measured on the gait branch against main at 780568e (loaded machine, 7 interleaved
runs): the 4 x 20 cycle 0.86 of main, the default two-cycle ramp 0.88, the same motion
per cycle to 12 digits. One Prepared per run (the loads built once), a lean result's
point forces read from its kernel rows instead of built again in Python, and the
contact samples in one compiled call (``friction.sample_points``). Breakdown after:
solves kept 29.0 ms (92, 315 us each), layout changed 30.4 ms (19, 1.6 ms each),
friction increments 40.7 ms (117, 348 us each; shape slips 13.7 of it), the rest of
the loop 23.8 ms (the wrappers' own cost included). The solves (~60 ms) are the
solver's: a warm solve's Python stages and, for a new contact layout, the search and
its QP.

Measured on the s17gait branch against main at dfc5122 (load ~5 on 2 cores, 15
interleaved runs): the 4 x 20 cycle 0.840 of main (153.9 against 183.1 ms), the default
two-cycle ramp 0.819, the same motion per cycle to 12 digits. The shape slips in one
compiled call per table and per set of points (``_projection_kernel``, 0.90 alone) and
the stick-slip decision in one (``_stick_slip_kernel``). Breakdown after (wrapped run,
169.8 ms): solves kept 41.4 ms (92), layout changed 47.8 ms (19), friction increments
42.3 ms (117; shape slips 10.2 of it), the rest of the loop 38.4 ms; on main in the same
hour the increments were 72.4 of a 209.5 ms wrapped run. Of the 92 kept-layout solves, 5
are searches (~2.5 ms each here) whose first warm start did not fit: they, not the gait's
Python around ``Prepared.solve``, make the kept solves' mean exceed a warm solve's.
Since then the solver tries the other warm starts before searching: 19 searches a cycle
instead of 25 (0.91-0.96 x the cycle).

Measured on the gait branch against main at 061dfd6 (load 6-11 on 2 cores, 7
interleaved runs): the friction increment in one compiled call
(``_increment_kernel``, "fused increment" in the breakdown) 0.887 of main (4 x 20) and
0.890 (default ramp), the same motion per cycle to 12 digits; friction increments 30.0
-> 15.3 ms per cycle (117 calls), of which the compiled call and its Python ~14 ms. With
the projection tables on the shapes and the contact tracks read off the lean rows, the
branch's last runs gave 0.75-0.96 of main (the final one 0.878 and 0.895, load ~8): on
that machine the ratios scatter by +-0.07 between runs. What is left per cycle: the
solves (~45 ms: 93 kept layouts at ~150-190 us, 18 layout changes at ~1.7 ms) and the
rest of the loop (~25 ms: ``_ramp``'s Fractions, caches and records, the tracks, and
``simulate_gait``'s own cold rest solve).

The loop alone (``the loop alone`` in the breakdown, :func:`loop_alone`): the 4 x 20
cycle with every solve and friction increment answered from a first run's, so that only
the loop's own Python is timed, unwrapped; ``--compare`` times it on both checkouts too.
Measured on the ramp branch against 514c6d9 (the gait branch's merge; load 2-5 on 2
cores, 7 interleaved runs): the loop alone 9.5 against 13.4 ms (0.708), the 4 x 20
cycle 0.933, the default two-cycle ramp 0.811, the same motion per cycle to 12 digits
(every figure of the four Coulomb paper gaits over 3 cycles identical). Where the
loop's Python went on 514c6d9 (the loop alone, sections timed by process_time_ns;
cProfile puts the Fractions at 16 % of it): the contact tracks ~6 ms (85 records of
~10 points, a third of it ``friction.contact_middles``), ``Fraction`` hashing,
comparison and arithmetic ~3-4 ms, ``horizontal_position`` ~2.5 ms (13 calls of
numpy on 16-node arrays), the solver's ``warm_start`` ~1.6 ms, the caches, states and
``simulate_gait``'s checks and result the rest. What changed: the ramp fractions as
exact int pairs in lowest terms (the same keys and floats as Fractions), the contact
tracks built only for the runs the step table shows (a refinement's coarser ramps and
the later cycles build none; the 4 x 20 cycle still builds all 85) and matched without
sorting every pair when no choice is open, the end shape's positions of tips and feet
computed once per step (9 ``horizontal_position`` calls a cycle, not 13).

Measured on the gait20 branch against main at 8b20515 (load 2-5 on 2 cores; each
checkout's own breakdown, run alternately three times, 5 runs each; the quietest pair
below): the 4 x 20 cycle 57.5 against 67.4 ms; friction increments 9.7 against 13.2 ms
(117 calls, 83 against 113 us each), ``horizontal_position`` 0.4 against 1.8 ms, the rest
of the loop 11.8 against 15.9 ms, the loop alone 5.8 against 9.4 ms (0.62-0.65 in all
three pairs); the solves (~41 ms) unchanged. ``--compare`` (9 interleaved runs, load ~4):
the 4 x 20 cycle 0.896, the default two-cycle ramp 0.885, the same motion per cycle to 12
digits. What changed: the fused increment builds both shapes' projection tables in its
compiled call from their pieces (no table built and kept in Python on every
equilibrium), reads the contact rows in place from a lean result's certificate array
and hands back one array, which also carries what the contact tracks take (each
contact's middle and largest slip, the outermost points' slips); ``horizontal_position``
is one compiled call; the step ends' feet are read off the lean rows. Left per
increment: the compiled call ~15 us (dispatch of 24 arguments ~4 us, two tables, samples,
slips and decision ~10 us) and ~25 us of Python around it (the arguments, the array's
head, the two frozen records).

Measured on the gait21 branch against int20 at 901efbf (load 4-6 on 2 cores): a flat
predicted past itself is now a touch point (``_problem.extrapolate``), and two of the
cycle's 18 layout changes keep the predicted layout on the lean path (~0.2 ms instead of
~1 ms each; "layout predicted" in the breakdown: solves whose layout is a prediction's,
not the previous solution's). ``--compare`` (15 interleaved runs): the 4 x 20 cycle
0.984, the default two-cycle ramp 1.021, the loop alone 1.010 (unchanged code): the
saving, ~1.5 ms a cycle, is within this machine's scatter; the same motion per cycle to
12 digits. Breakdown (each checkout's own, run alternately twice): 44.3-50.2 against
46.5-46.7 ms a cycle.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
import warnings
from collections import defaultdict
from contextlib import contextmanager

import numpy as np

from piezocrawl import _ramp, friction_rules, load_robot
from piezocrawl import gait as gait_module
from piezocrawl.equilibrium import Equilibrium
from piezocrawl.friction_rules import CoulombStickSlip
from piezocrawl.gait import paper_gait, simulate_gait

TARGET_MS = 20.0


CASES = {
    "4 x 20 substeps, 1 cycle": dict(cycles=1, substeps=20, tolerance=None),
    "defaults (12 substeps refined to 0.5 um), 2 cycles": dict(cycles=2),
}
"""The runs timed against another checkout: the target's fixed cycle, and the default
ramp (refined until the motion per cycle converges) over two cycles, where the second
cycle and each finer ramp meet the same friction increments again."""


def one_cycle(robot, gait, case: str = "4 x 20 substeps, 1 cycle"):
    return simulate_gait(robot, gait, mode="coulomb", mu=0.3, **CASES[case])


@contextmanager
def timed_parts(spent: dict, counts: dict):
    """Wrap the gait's solve (``_ramp.solve_state``), friction increment and horizontal
    position to add up their process times in ``spent`` (s) and their calls in
    ``counts``."""
    solve0 = _ramp.solve_state
    inc0 = CoulombStickSlip.increment
    hp0 = Equilibrium.horizontal_position
    hd0 = friction_rules.shape_slips
    fu0 = friction_rules._fused_increment

    def solve(ramp, v, initial):
        t0 = time.process_time()
        eq = solve0(ramp, v, initial)
        dt = time.process_time() - t0
        kept = bool(initial) and any(
            isinstance(w, Equilibrium)
            and [f.kind for f in w.topology] == [f.kind for f in eq.topology]
            for w in initial
        )
        predicted = bool(initial) and not kept and any(  # a prediction's new layout
            isinstance(w, list) and [f.kind for f in w] == [f.kind for f in eq.topology]
            for w in initial
        )
        key = ("solves, layout kept" if kept else
               "solves, layout predicted" if predicted else "solves, layout changed")
        spent[key] += dt
        counts[key] += 1
        return eq

    def increment(self, *args, **kwargs):
        t0 = time.process_time()
        out = inc0(self, *args, **kwargs)
        spent["friction increments"] += time.process_time() - t0
        counts["friction increments"] += 1
        return out

    def shape_slips(before, after, s):
        t0 = time.process_time()
        out = hd0(before, after, s)
        spent["shape slips"] += time.process_time() - t0
        counts["shape slips"] += 1
        return out

    def fused(rule, prev, eq, held_at):
        t0 = time.process_time()
        out = fu0(rule, prev, eq, held_at)
        spent["fused increment"] += time.process_time() - t0
        counts["fused increment"] += 1
        return out

    def horizontal_position(self, s):
        t0 = time.process_time()
        out = hp0(self, s)
        spent["horizontal_position"] += time.process_time() - t0
        counts["horizontal_position"] += 1
        return out

    _ramp.solve_state = solve
    CoulombStickSlip.increment = increment
    Equilibrium.horizontal_position = horizontal_position
    friction_rules.shape_slips = shape_slips
    friction_rules._fused_increment = fused
    try:
        yield
    finally:
        _ramp.solve_state = solve0
        CoulombStickSlip.increment = inc0
        Equilibrium.horizontal_position = hp0
        friction_rules.shape_slips = hd0
        friction_rules._fused_increment = fu0


@contextmanager
def replayed(robot, gait):
    """Every solve (``_ramp.solve_state`` and the rest state's ``solve``) and friction
    increment (``Ramp.increment``) of the 4 x 20 cycle answered from a first run's: the
    same objects in the same order, so what is timed inside is the gait loop's own
    Python (its equilibria's lazy fields, already built, excepted)."""
    solves, increments, rests = {}, {}, {}
    solve0, inc0, rest0 = _ramp.solve_state, _ramp.Ramp.increment, gait_module.solve

    def solve(ramp, v, initial):
        key = v.tobytes()
        if key not in solves:
            solves[key] = solve0(ramp, v, initial)
        return solves[key]

    def increment(self, k, prev, eq, held_at, at_rest):
        key = (k, id(prev), id(eq), held_at, at_rest)
        if key not in increments:  # the entry keeps prev and eq alive: ids stay theirs
            increments[key] = (prev, eq, inc0(self, k, prev, eq, held_at, at_rest))
        return increments[key][2]

    def rest(*args, **kwargs):
        if "rest" not in rests:
            rests["rest"] = rest0(*args, **kwargs)
        return rests["rest"]

    _ramp.solve_state, _ramp.Ramp.increment, gait_module.solve = solve, increment, rest
    try:
        one_cycle(robot, gait)  # the first run: solves and increments recorded
        yield
    finally:
        _ramp.solve_state, _ramp.Ramp.increment, gait_module.solve = solve0, inc0, rest0


def loop_alone(robot, gait, repeat: int) -> float:
    """Median process time (s) of the 4 x 20 cycle with its solves and increments
    replayed (:func:`replayed`): the loop around them."""
    with replayed(robot, gait):
        times = []
        for _ in range(repeat):
            t0 = time.process_time()
            one_cycle(robot, gait)
            times.append(time.process_time() - t0)
    return float(np.median(times))


CHILD = """
import sys, time, warnings
warnings.simplefilter("ignore", RuntimeWarning)
from piezocrawl import load_robot
from piezocrawl.gait import paper_gait, simulate_gait
robot = load_robot("paper")
gait = paper_gait(robot, "forward")
cases = CASES
for kw in cases.values():
    res = simulate_gait(robot, gait, mode="coulomb", mu=0.3, **kw)
    print(repr(res.per_cycle), flush=True)
for line in sys.stdin:
    if line.strip() == "loop":
        sys.path.insert(0, BENCH)
        import bench_gait
        print(repr(bench_gait.loop_alone(robot, gait, 5)), flush=True)
        continue
    t0 = time.process_time()
    simulate_gait(robot, gait, mode="coulomb", mu=0.3, **cases[line.strip()])
    print(repr(time.process_time() - t0), flush=True)
""".replace("CASES", repr(CASES)).replace("BENCH", repr(os.path.dirname(os.path.abspath(__file__))))
"""The runs of :data:`CASES` in a child process on another checkout: it prints each
case's motion per cycle (an untimed first run), then answers each line naming a case
with that run's process time ("loop": this file's :func:`loop_alone` run there, a
median of 5)."""


def compared_runs(robot, gait, repeat: int, other: str) -> dict:
    """Per case of :data:`CASES`: the process times of this checkout's run and of
    ``other``'s (a child process), interleaved, and both motions per cycle."""
    env = dict(os.environ, PYTHONPATH=os.path.join(other, "src"))
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD],
        env=env,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    out = {}
    try:
        for case in CASES:
            out[case] = ([], [], one_cycle(robot, gait, case).per_cycle)
            out[case] += (float(child.stdout.readline()),)
        for _ in range(repeat):
            for case in CASES:
                t0 = time.process_time()
                one_cycle(robot, gait, case)
                out[case][0].append(time.process_time() - t0)
                child.stdin.write(case + "\n")
                child.stdin.flush()
                out[case][1].append(float(child.stdout.readline()))
        out["the loop alone (4 x 20, solves and increments replayed)"] = ([], [], None, None)
        for _ in range(repeat):
            out["the loop alone (4 x 20, solves and increments replayed)"][0].append(
                loop_alone(robot, gait, 5))
            child.stdin.write("loop\n")
            child.stdin.flush()
            out["the loop alone (4 x 20, solves and increments replayed)"][1].append(
                float(child.stdout.readline()))
    finally:
        child.stdin.close()
        child.wait()
    return out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--compare", metavar="DIR", help="checkout to time beside this one")
    args = parser.parse_args()
    warnings.simplefilter("ignore", RuntimeWarning)
    robot = load_robot("paper")
    gait = paper_gait(robot, "forward")
    res = one_cycle(robot, gait)  # imports, caches, compilation
    if args.compare:
        runs = compared_runs(robot, gait, args.repeat, args.compare)
        print(f"interleaved with {args.compare} ({args.repeat} runs each, medians):")
        for case, (mine, theirs, motion, their_motion) in runs.items():
            mine_ms, other_ms = (float(np.median(t)) * 1e3 for t in (mine, theirs))
            line = f"  {case}: {mine_ms:.1f} ms against {other_ms:.1f} ms, ratio " + (
                f"{mine_ms / other_ms:.3f}"
            )
            if motion is not None:
                line += (f"; motion per cycle {motion * 1e3:.12f} against "
                         f"{their_motion * 1e3:.12f} mm")
            print(line)
    totals = []
    for _ in range(args.repeat):
        t0 = time.process_time()
        res = one_cycle(robot, gait)
        totals.append(time.process_time() - t0)
    cycle_ms = float(np.median(totals)) * 1e3
    spent, counts = defaultdict(float), defaultdict(int)
    with timed_parts(spent, counts):
        t0 = time.process_time()
        for _ in range(args.repeat):
            one_cycle(robot, gait)
        wrapped = (time.process_time() - t0) / args.repeat
    print(
        f"Coulomb gait cycle, 4 steps x 20 substeps (paper robot, forward, mu 0.3): "
        f"{cycle_ms:.1f} ms per cycle (median of {args.repeat}; target <= {TARGET_MS:g} ms, "
        f"{cycle_ms / TARGET_MS:.2f} x target); {res.per_cycle * 1e3:.6f} mm per cycle"
    )
    print(f"breakdown per cycle (wrapped run, {wrapped * 1e3:.1f} ms):")
    inner = 0.0
    for key in ("solves, layout kept", "solves, layout predicted", "solves, layout changed",
                "friction increments"):
        ms = spent[key] / args.repeat * 1e3
        inner += ms
        n = counts[key] / args.repeat
        per = ms / n * 1e3 if n else 0.0
        print(f"  {key:24s} {ms:7.1f} ms  ({n:.0f} calls, {per:.0f} us each)")
    n_hp = counts["horizontal_position"] / args.repeat
    ms_hp = spent["horizontal_position"] / args.repeat * 1e3
    print(
        f"  {'horizontal_position':24s} {ms_hp:7.1f} ms  ({n_hp:.0f} calls; partly inside the "
        "friction increments)"
    )
    n_fu = counts["fused increment"] / args.repeat
    ms_fu = spent["fused increment"] / args.repeat * 1e3
    print(
        f"  {'fused increment':24s} {ms_fu:7.1f} ms  ({n_fu:.0f} calls, inside the friction "
        "increments: the one compiled call and its Python, friction_rules._fused_increment)"
    )
    n_hd = counts["shape slips"] / args.repeat
    ms_hd = spent["shape slips"] / args.repeat * 1e3
    print(
        f"  {'shape slips':24s} {ms_hd:7.1f} ms  ({n_hd:.0f} calls, inside the friction "
        "increments where not fused: friction_rules.shape_slips)"
    )
    print(f"  {'rest of the gait loop':24s} {wrapped * 1e3 - inner:7.1f} ms")
    loop_ms = loop_alone(robot, gait, args.repeat) * 1e3
    print(
        f"  {'the loop alone':24s} {loop_ms:7.1f} ms  (the cycle with its solves and "
        "increments replayed from a first run: the loop's own Python, unwrapped)"
    )


if __name__ == "__main__":
    main()
