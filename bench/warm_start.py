"""What a warm start costs when it does not fit: solve(..., initial=unrelated) beside a
cold solve of the same voltages (issue #10: a warm start should never cost more than
a cold one).

Run: python bench/warm_start.py [--n 150] [--zero-rows] [--dump F.npz] [--against G.npz].
Paper robot, random physical voltages over the ratings, each actuator at zero with
probability 0.3 (as the sets of bench_solve.py and record_regression.py); each set is
solved cold, then warm-started from the previous set's solution (an unrelated shape),
then warm-started from the solution of a near set (every voltage 1 % of its rating away,
solved beforehand), then from two near starts (the solution 1 % below, then the one 1 %
above: where the first does not fit the solver tries the second before its search). The
solves of a set take turns going first (a solve that follows another of the same
voltages finds the caches warm: with cold always first, as before, the warm starts
gained a few percent from going second). Prints process-time medians, p90 and maxima,
the topologies each tried, and the ratios warm-unrelated / cold (target <= 1 in median
and p90), warm-near / cold and two-near / cold, and the near starts whose solve changed
the contact layout (more than one topology tried) against the same sets solved cold. The
bounded fallback's kernels are loaded before timing (their first use in a process costs
~55 ms, once: without this it was the warm-unrelated maximum, set 131, on main as on the
branch).

``--dump`` writes each set's times and topologies tried; ``--against`` a dump of
another checkout's run (this bench run with its ``src`` on PYTHONPATH) also prints the
near starts' ratio over the sets whose layout changed there: since the merge watch
(2026-12-24, ``_lean.WATCH``) a near start whose Newton crept to a merge tries two
topologies (the start, the merged layout) where it tried one before, so "layout
changed" (more than one tried) holds other sets on either side.

Until 2026-12-24 the bench zeroed whole sets instead (``sets[rng.random(n) < 0.3] = 0``,
the docstring's "30 % all zero"), a mistake against the other benches' single zeroed
actuators: 48 of the 149 timed sets were the same all-zero set, so 14 of the 149
"unrelated" starts were that set's own solution (a fitting warm start, ~30 us against
~140 us cold), and 48 of the 57 near starts whose layout changed were the zero set, as a
rule three flats that Newton merges into its one flat end to end (21 iterations, past
the lean path's 12). ``--zero-rows`` draws the sets that way, to compare with figures measured
before.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from piezocrawl import _beam, load_robot, solve


def load_kernels() -> None:
    """One bounded fallback (bench_actuators.py's) and one warm call, so that loading
    their kernels is not timed as a solve."""
    tab = _beam.PieceTable.build([-0.25, 0.25], [0.01], [0.8], [0.04], [], 9.8)
    _beam.solve_bounded(tab, [_beam.Feature(_beam.FLAT, -0.25, 0.03)], scale=0.008)
    if hasattr(_beam, "solve_checked"):  # the warm path's kernel (not on older checkouts)
        _beam.solve_checked(tab, [_beam.Feature(_beam.FLAT, -0.25, 0.03)], scale=0.008)
    # the lean warm path's own kernel (solve_certified, where there is one): a warm start
    # that fits (loading it from the cache took ~0.1 s, the near starts' maximum)
    robot = load_robot("paper")
    solve(robot, [300, 300, 990, 300, 300], initial=solve(robot, [300, 300, 1000, 300, 300]))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=150)
    parser.add_argument("--zero-rows", action="store_true",
                        help="zero whole sets (30 %%), as the bench did until 2026-12-24")
    parser.add_argument("--dump", help="write each set's times and topologies tried (.npz)")
    parser.add_argument("--against", help="a --dump of another run (another checkout): the "
                        "ratio also over the sets whose layout changed there")
    args = parser.parse_args()
    warnings.simplefilter("ignore", RuntimeWarning)
    robot = load_robot("paper")
    rng = np.random.default_rng(1)
    lo = np.array([robot.actuator_type(k).voltage_min for k in range(robot.n_actuators)])
    hi = np.array([robot.actuator_type(k).voltage_max for k in range(robot.n_actuators)])
    sets = lo + (hi - lo) * rng.random((args.n, robot.n_actuators))
    if args.zero_rows:
        sets[rng.random(args.n) < 0.3] = 0.0
    else:
        sets[rng.random(sets.shape) < 0.3] = 0.0
    spans = hi - lo
    prev = solve(robot, sets[0])
    load_kernels()
    runs = {name: ([], []) for name in ("cold", "warm, unrelated start", "warm, near start",
                                        "warm, two near starts")}
    names = list(runs)
    for k, v in enumerate(sets[1:]):
        near = solve(robot, np.clip(v + 0.01 * spans, lo, hi), raise_on_failure=False)
        below = solve(robot, np.clip(v - 0.01 * spans, lo, hi), raise_on_failure=False)
        starts = {"cold": None, "warm, unrelated start": prev, "warm, near start": near,
                  "warm, two near starts": [below, near]}
        turn = k % len(names)
        for name in names[turn:] + names[:turn]:
            initial = starts[name]
            t0 = time.process_time()
            eq = solve(robot, v, initial=initial, raise_on_failure=False)
            runs[name][0].append(time.process_time() - t0)
            runs[name][1].append(eq.topologies_tried)
            if name == "warm, near start":
                last = eq
        prev = last
    for name, (t, tried) in runs.items():
        ms = np.array(t) * 1e3
        print(
            f"{name}: median {np.median(ms):.2f} ms, p90 {np.percentile(ms, 90):.2f} ms, "
            f"max {ms.max():.1f} ms; topologies tried median {np.median(tried):g}, "
            f"max {max(tried)}"
        )
    cold = np.array(runs["cold"][0])
    if args.dump:
        np.savez(args.dump, **{f"{name}|{part}": np.array(runs[name][i])
                               for name in runs for i, part in enumerate(("t", "tried"))})
    if args.against:
        other = np.load(args.against)
        _changed_ratio("(the sets whose layout changed in --against)",
                       np.flatnonzero(other["warm, near start|tried"] > 1), runs, cold)
    # the near starts' solves that changed the contact layout (more than one topology
    # tried: the search's solves, solver._layout_change), beside the same sets cold
    _changed_ratio("", [k for k, t in enumerate(runs["warm, near start"][1]) if t > 1], runs,
                   cold)
    for name in ("warm, unrelated start", "warm, near start", "warm, two near starts"):
        t = np.array(runs[name][0])
        print(
            f"{name} / cold: median {np.median(t) / np.median(cold):.2f}, "
            f"p90 {np.percentile(t, 90) / np.percentile(cold, 90):.2f}"
            + (" (target <= 1 in both)" if "unrelated" in name else "")
        )


def _changed_ratio(label: str, changed, runs: dict, cold: np.ndarray) -> None:
    """Print the near starts' times over the sets ``changed`` against cold's."""
    if len(changed):
        t = np.array(runs["warm, near start"][0])[changed]
        print(f"warm, near start, layout changed ({len(changed)} sets{label and ' ' + label}): "
              f"median {np.median(t) * 1e3:.2f} ms; / cold of the same sets: median "
              f"{np.median(t) / np.median(cold[changed]):.2f}, p90 "
              f"{np.percentile(t, 90) / np.percentile(cold[changed], 90):.2f}")


if __name__ == "__main__":
    main()
